"""Checks of a rendered frame against the references, for the gallery's cards.

A `Check` names the oracle a card is checked against and measures, on the
card's own frame, how well the frame agrees with it.  The measures use the
same reference functions as the tests (`raycast`, `shading`, `shadows`,
`csg`); the tests assert bounds on the same figures for their own small
scenes.  Each measure returns a `Measure`: the headline figure, a sentence,
and whether it meets the bound the tests use.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import raycast as rc
from . import shading as sh
from . import shadows as sv

#: Depth agreement: relative error allowed outside the silhouette band (as in tests/test_render_oracles.py).
DEPTH_REL_TOL = 1e-4
#: Colour agreement in 8-bit sRGB steps (the forward-shading test allows 0.7/255 on float targets).
COLOR_TOL_8BIT = 2


@dataclass(frozen=True)
class Measure:
    figure: str      # the headline number, e.g. "99.98 %"
    sentence: str    # what was measured, in one line
    ok: bool         # whether it meets the bound the tests use


@dataclass(frozen=True)
class Check:
    oracle: str                                   # what the card is checked against
    measure: Callable[[object, object], Measure]  # (frame, scene) -> Measure


def _render_items(scene):
    """(trimesh of each object's render triangles, transform) — triangle k is render index row k."""
    import trimesh

    items = []
    for o in scene.objects:
        r = o.mesh.render
        items.append((trimesh.Trimesh(r.positions.astype(np.float64), r.indices.astype(np.int64), process=False), o.transform))
    return items


def _primary_hits(frame, scene):
    camera = frame.camera
    origins, dirs, forward = rc.camera_rays(camera, frame.width, frame.height)
    hit = rc.cast_meshes(_render_items(scene), origins, dirs, require_embree=True)
    eye = np.linalg.inv(np.asarray(camera.view, np.float64))[:3, 3]
    depth = rc.view_depth(origins, dirs, hit["t"], forward, eye)
    return hit, depth, dirs, eye


def _pct(good, keep) -> float:
    return 100.0 * float(good[keep].sum()) / max(int(keep.sum()), 1)


def _geometry(frame, scene) -> Measure:
    hit, ref, _, _ = _primary_hits(frame, scene)
    ids = hit["object"]
    keep = ~rc.silhouette_band(ids, 1)
    gpu = frame.depth
    both = np.isfinite(gpu) & np.isfinite(ref)
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = np.where(both, np.abs(gpu - ref) / np.where(both, ref, 1.0), 0.0)
    depth_ok = (np.isfinite(gpu) == np.isfinite(ref)) & (rel < DEPTH_REL_TOL)
    id_ok = frame.aov("object_id") == ids
    p_depth, p_ids = _pct(depth_ok, keep), _pct(id_ok, keep)
    max_rel = float(rel[keep & both].max()) if (keep & both).any() else 0.0
    return Measure(f"{min(p_depth, p_ids):.2f} %",
                   f"depth within {DEPTH_REL_TOL:g} relative on {p_depth:.2f} % and object ids equal on {p_ids:.2f} % "
                   f"of {int(keep.sum()):,} pixels outside a 1-px silhouette band (max relative depth error {max_rel:.1e})",
                   p_depth >= 99.9 and p_ids >= 99.9)


def _interpolate(scene, hit, attribute):
    """Per-pixel barycentric interpolation of a render attribute ("normals" or "uvs") at the hits."""
    out = np.full(hit["object"].shape + (3 if attribute == "normals" else 2,), np.nan)
    for k, o in enumerate(scene.objects):
        sel = hit["object"] == k
        if not sel.any():
            continue
        r = o.mesh.render
        m = np.asarray(o.transform, np.float64)
        tri = r.indices[hit["triangle"][sel]].astype(np.int64)
        corners = r.positions[tri].astype(np.float64) @ m[:3, :3].T + m[:3, 3]
        p = hit["point"][sel]
        a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
        n = np.cross(b - a, c - a)
        area = np.einsum("ij,ij->i", n, n)
        w1 = np.einsum("ij,ij->i", np.cross(c - p, a - p), n) / area
        w2 = np.einsum("ij,ij->i", np.cross(a - p, b - p), n) / area
        w0 = 1.0 - w1 - w2
        values = getattr(r, attribute)[tri].astype(np.float64)
        v = w0[:, None] * values[:, 0] + w1[:, None] * values[:, 1] + w2[:, None] * values[:, 2]
        if attribute == "normals":
            v = v @ np.linalg.inv(m[:3, :3])  # normals carried by the inverse transpose
            v /= np.linalg.norm(v, axis=1, keepdims=True)
        out[sel] = v
    return out


def _normals(frame, scene) -> Measure:
    hit, _, _, _ = _primary_hits(frame, scene)
    ref = _interpolate(scene, hit, "normals")
    keep = ~rc.silhouette_band(hit["object"], 1) & (hit["object"] >= 0)
    gpu = frame.aov("normal")
    cos = np.clip(np.einsum("...i,...i", np.nan_to_num(gpu), np.nan_to_num(ref)), -1.0, 1.0)
    angle = np.degrees(np.arccos(cos))
    good = angle < 0.5
    p99 = float(np.quantile(angle[keep], 0.99)) if keep.any() else 0.0
    return Measure(f"{_pct(good, keep):.2f} %",
                   f"normal AOV within 0.5° of the interpolated vertex normal at embree hits on {_pct(good, keep):.2f} % "
                   f"of {int(keep.sum()):,} covered pixels (99th percentile {p99:.3f}°)", _pct(good, keep) >= 99.0)


def _texture_footprint(uv, texture_shape):
    """Texels per pixel of the oracle's own uv image (max over x and y differences)."""
    h, w = texture_shape[:2]
    du = np.abs(np.diff(uv, axis=1, append=uv[:, -1:])) * (w, h)
    dv = np.abs(np.diff(uv, axis=0, append=uv[-1:])) * (w, h)
    return np.nan_to_num(np.maximum(du.max(-1), dv.max(-1)), nan=np.inf)


def _shading(unlit: bool):
    def measure(frame, scene) -> Measure:
        from ..scene.material import load_texture

        hit, _, dirs, eye = _primary_hits(frame, scene)
        ids = hit["object"]
        normals = _interpolate(scene, hit, "normals")
        uvs = _interpolate(scene, hit, "uvs")
        ref = np.broadcast_to(np.asarray(scene.background, np.float64), ids.shape + (3,)).copy()
        minified = np.zeros(ids.shape, bool)
        for k, o in enumerate(scene.objects):
            sel = ids == k
            if not sel.any():
                continue
            mat = o.material
            tex = None
            if mat.texture is not None:
                texels = load_texture(mat.texture)
                # Trilinear mip filtering takes over where a pixel covers more than a texel; the
                # reference samples level 0 bilinearly, so those pixels are left out and counted.
                minified |= sel & (_texture_footprint(uvs, texels.shape) > 1.0)
                tex = sh.sample_bilinear_repeat(texels, uvs[sel])
            n = normals[sel]
            if mat.two_sided:  # a two-sided surface is shaded with the normal facing the eye
                n = np.where((np.einsum("ij,ij->i", n, dirs[sel]) > 0)[:, None], -n, n)
            if unlit:
                kd = np.asarray(mat.diffuse) * (tex if tex is not None else 1.0)
                ref[sel] = np.asarray(mat.emissive) + kd
            else:
                ref[sel] = sh.blinn_phong(hit["point"][sel], n, eye, mat, scene.lights, scene.ambient, tex)
        gpu8 = frame.image_array()[..., :3].astype(np.int64)
        ref8 = np.round(sh.linear_to_srgb(ref) * 255.0).astype(np.int64)
        err = np.abs(gpu8 - ref8).max(-1)
        keep = ~rc.silhouette_band(ids, 1) & ~minified
        good = err <= COLOR_TOL_8BIT
        mean = float(err[keep].mean()) if keep.any() else 0.0
        return Measure(f"{_pct(good, keep):.2f} %",
                       f"8-bit colour within {COLOR_TOL_8BIT}/255 of numpy {'albedo' if unlit else 'Blinn-Phong'} at embree hits "
                       f"on {_pct(good, keep):.2f} % of {int(keep.sum()):,} pixels (mean {mean:.2f}/255; left out: 1-px silhouette "
                       f"band and {int(minified.sum()):,} minified-texture pixels)", _pct(good, keep) >= 99.0)
    return measure


def _is_flat(mesh) -> bool:
    """All of a mesh's vertices on one plane (the receivers of planar projected shadows)."""
    v = np.asarray(mesh.vertices, np.float64)
    spread = np.linalg.svd(v - v.mean(0), compute_uv=False)
    return bool(spread[-1] <= 1e-9 * max(spread[0], 1e-30))


def _visibility(expect_wrong: bool, receivers_only: bool, meshes_of=None):
    def measure(frame, scene) -> Measure:
        meshes = meshes_of(scene) if meshes_of else None
        agree, total = 0, 0
        for light in range(len(scene.lights)):
            visible, covered, _, _, ids = sv.visibility_raycast(scene, frame.camera, frame.width, frame.height, light, meshes)
            gpu = frame.aov("visibility", light=light) > 0.5
            keep = covered & ~sv.boundary_band(visible, 2) & ~sv.boundary_band(ids, 1)
            if receivers_only:
                flat = np.array([_is_flat(o.mesh) for o in scene.objects] + [False])
                keep &= flat[ids]
            agree += int((gpu == visible)[keep].sum())
            total += int(keep.sum())
        p = 100.0 * agree / max(total, 1)
        where = "receiving (flat) " if receivers_only else ""
        what = (f"visibility of each of the {len(scene.lights)} lights equal to an embree shadow-ray cast on {p:.2f} % of "
                f"{total:,} covered {where}pixel-lights outside 2-px shadow-edge and 1-px silhouette bands")
        if expect_wrong:
            return Measure(f"{p:.2f} %", what + " — this card shows the failure the lecture predicts, so it must disagree",
                           p < 99.0)
        return Measure(f"{p:.2f} %", what, p >= 99.0)
    return measure


def _csg_meshes(scene):
    from .csg import boolean_mesh

    return {i: boolean_mesh(o.csg) for i, o in enumerate(scene.objects) if o.csg is not None}


def _csg_depth(frame, scene) -> Measure:
    from .csg import primitive_band

    meshes = _csg_meshes(scene)
    if any(m is None for m in meshes.values()):
        return Measure("—", "manifold3d could not compute this tree's Boolean, so there is nothing to compare with", False)
    items = [(meshes.get(i) or o.mesh.to_trimesh(), o.transform) for i, o in enumerate(scene.objects)]
    camera = frame.camera
    origins, dirs, forward = rc.camera_rays(camera, frame.width, frame.height)
    hit = rc.cast_meshes(items, origins, dirs, require_embree=True)
    eye = np.linalg.inv(np.asarray(camera.view, np.float64))[:3, 3]
    ref = rc.view_depth(origins, dirs, hit["t"], forward, eye)
    band = rc.silhouette_band(hit["object"], 1) | rc.silhouette_band(np.isfinite(ref), 1)
    for o in scene.objects:  # every primitive's own outline is an edge of the Boolean's pieces, as in tests/csg
        if o.csg is not None:  # (primitive_band casts with y up, as the CSG scenes' cameras are)
            band |= primitive_band(o.csg, eye, eye + forward, camera.fov_y, frame.width, frame.height,
                                   world=np.asarray(o.transform, np.float64))
    gpu = frame.depth
    both = np.isfinite(gpu) & np.isfinite(ref)
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = np.where(both, np.abs(gpu - ref) / np.where(both, ref, 1.0), 0.0)
    good = (np.isfinite(gpu) == np.isfinite(ref)) & (rel < DEPTH_REL_TOL)
    keep = ~band
    p = _pct(good, keep)
    return Measure(f"{p:.2f} %", f"depth equal (within {DEPTH_REL_TOL:g} relative) to an embree ray cast of manifold3d's exact "
                   f"Boolean on {p:.2f} % of {int(keep.sum()):,} pixels outside every primitive's 1-px outline", p >= 99.5)


#: The checks the cards use.
GEOMETRY = Check("embree ray cast of the scene's triangles (depth and object id per pixel)", _geometry)
NORMALS = Check("the mesh's vertex normals interpolated at embree hit points", _normals)
BLINN_PHONG = Check("numpy Blinn-Phong (the documented formula) at embree hit points", _shading(unlit=False))
UNLIT = Check("numpy diffuse × texture + emissive at embree hit points", _shading(unlit=True))
CSG_DEPTH = Check("manifold3d's exact Boolean of the same tree, ray cast by embree", _csg_depth)


def visibility(*, expect_wrong: bool = False, receivers_only: bool = False, csg: bool = False) -> Check:
    """Every light's visibility against embree shadow rays from the oracle's own hit points."""
    oracle = "embree shadow rays from the oracle's own primary hits" + (" (CSG solids as manifold3d Booleans)" if csg else "")
    return Check(oracle, _visibility(expect_wrong, receivers_only, _csg_meshes if csg else None))
