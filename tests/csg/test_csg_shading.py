"""CSG pixels shade through the same assembled forward fragment as every other object (issue 9 item 3).

Oracle: the exact Boolean mesh of the tree (manifold3d) ray cast with embree (tests/csg/oracle.py) gives each
pixel's hit point; its surface is classified analytically (a face of the box, the spherical dent the
subtracted sphere leaves), so the normal is the exact one, not the GPU's interpolated vertex normal.  The
formulas are written out here (numpy), sharing nothing with the shaders.

Exclusions: the one-pixel silhouette bands of every primitive and of the result, N·V ≤ 0.25 (tessellation
of the grazing dent), pixels on neither analytic surface (the dent's rim), and — for toon — pixels within
0.015 of a band boundary of N·L or within 0.06 of the highlight threshold, where the 64-gon sphere's
interpolated normal (angle error < 1e-3) could flip the band.
"""

from __future__ import annotations

import numpy as np
import pytest

import chiaroscuro as cs
from oracles import raycast as rc

from .oracle import boolean_mesh, exact_depth

W, H = 112, 96
FOV = 40.0
EYE, TARGET, UP = (2.6, 2.2, 3.4), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0)
HALF = 0.8  # the box's half size
DENT_CENTRE, DENT_RADIUS = np.array([0.8, 0.8, 0.8]), 0.95
LIGHT_DIR = np.array([-0.5, -1.0, -0.7])
RADIANCE = 0.9 * np.array([1.0, 0.95, 0.9])
AMBIENT = np.array([0.1, 0.09, 0.08])
MATERIAL = cs.Material(diffuse=(0.8, 0.45, 0.25), specular=(0.5, 0.5, 0.5), shininess=24.0, emissive=(0.02, 0.0, 0.03))
TOL = 2.5 / 255.0


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def _tree(material=None, dent_material=None):
    box = cs.csg.box(2 * HALF, material=material)
    dent = cs.csg.sphere(DENT_RADIUS, 64, material=dent_material).transformed(cs.math3d.translate(tuple(DENT_CENTRE)))
    return box - dent


def _scene(tree, material=MATERIAL):
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=tuple(AMBIENT))
    scene.add(tree, material=material)
    scene.add_light(cs.DirectionalLight(direction=tuple(LIGHT_DIR), color=(1.0, 0.95, 0.9), intensity=0.9))
    return scene


def _camera():
    return cs.Camera.look_at(EYE, TARGET, UP, fov_y=FOV, near=0.5, far=None)


def _geometry(tree):
    """Per pixel: the oracle's hit point, the analytic unit normal (facing the viewer), the view direction
    towards the eye, which surface (0 box, 1 dent, −1 none) and the pixels kept for comparison."""
    ref, band = exact_depth(tree, EYE, TARGET, FOV, W, H, near=0.5)
    o, d, fwd = rc.perspective_rays(EYE, TARGET, UP, FOV, W, H)
    t = ref / (d @ fwd)
    p = o + np.where(np.isfinite(t), t, 0.0)[..., None] * d
    on_box = np.isclose(np.abs(p).max(axis=-1), HALF, atol=2e-3) & np.isfinite(ref)
    to_centre = DENT_CENTRE - p
    dist = np.linalg.norm(to_centre, axis=-1)
    on_dent = np.isclose(dist, DENT_RADIUS, atol=4e-3) & np.isfinite(ref) & ~on_box
    axis = np.argmax(np.abs(p), axis=-1)
    box_n = np.zeros_like(p)
    np.put_along_axis(box_n, axis[..., None], np.sign(np.take_along_axis(p, axis[..., None], -1)), -1)
    n = np.where(on_dent[..., None], to_centre / np.maximum(dist, 1e-12)[..., None], box_n)
    v = np.asarray(EYE) - p
    v /= np.linalg.norm(v, axis=-1, keepdims=True) + 1e-30
    surface = np.where(on_box, 0, np.where(on_dent, 1, -1))
    keep = ~band & (surface >= 0) & (np.einsum("...i,...i", n, v) > 0.25)
    return p, n, v, surface, keep


def _light_terms(n, v):
    l = -LIGHT_DIR / np.linalg.norm(LIGHT_DIR)
    h = (l + v) / np.linalg.norm(l + v, axis=-1, keepdims=True)
    return np.einsum("...i,i->...", n, l), np.maximum(np.einsum("...i,...i", n, h), 0.0)


def _toon_oracle(n, v, material, bands):
    """emissive + ambient·scene ambient + radiance·(kd·q(N·L) + ks·[(N·H)^s > 0.5]) where N·L > 0,
    q(t) = min(floor(t·B), B − 1)/(B − 1); and the pixels too near a threshold to judge."""
    n_dot_l, n_dot_h = _light_terms(n, v)
    t = np.maximum(n_dot_l, 0.0)
    q = np.minimum(np.floor(t * bands), bands - 1) / (bands - 1)
    spec = n_dot_h ** material.shininess
    term = np.asarray(material.diffuse) * q[..., None] + np.asarray(material.specular) * (spec > 0.5)[..., None]
    colour = np.asarray(material.emissive) + np.asarray(material.ambient) * AMBIENT \
        + np.where((n_dot_l > 0)[..., None], RADIANCE * term, 0.0)
    x = t * bands
    near = (np.abs(x - np.round(x)) < 0.015 * bands) | (np.abs(spec - 0.5) < 0.06)
    return colour, near


def _compare(frame, oracle, mask, label):
    gpu = frame.color[..., :3].astype(np.float64)
    diff = np.abs(gpu - oracle)[mask].max(axis=-1)
    share = float((diff <= TOL).mean())
    print(f"{label}: {int(mask.sum())} px, max |Δ| {diff.max() * 255:.2f}/255, within {TOL * 255:.1f}/255 on {share:.2%}")
    return share


@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
def test_frame_wide_toon_shades_csg_pixels(renderer, algo):
    """Recipe(shading="toon") on a box with a spherical dent: the numpy toon formula at the oracle's normals
    (this test failed before the port: the CSG shading pass drew Blinn-Phong whatever the recipe)."""
    tree = _tree()
    p, n, v, surface, keep = _geometry(tree)
    oracle, near = _toon_oracle(n, v, MATERIAL, 4)
    frame = renderer.render(_scene(tree), _camera(), cs.Recipe(csg=algo, shading="toon", toon_bands=4, color_format="rgba32float"))
    mask = keep & ~near
    assert (mask & (surface == 1)).sum() > 300 and (mask & (surface == 0)).sum() > 300
    assert _compare(frame, oracle, mask, f"toon {algo}") >= 0.995


def test_material_toon_on_one_primitive(renderer):
    """A toon material on the subtracted sphere only: the dent is toon (3 bands), the box's faces Blinn-Phong."""
    toon = cs.Material(diffuse=(0.3, 0.6, 0.8), specular=(0.4, 0.4, 0.4), shininess=16.0, brdf=cs.Toon(bands=3))
    tree = _tree(dent_material=toon)
    p, n, v, surface, keep = _geometry(tree)
    toon_colour, near = _toon_oracle(n, v, toon, 3)
    n_dot_l, n_dot_h = _light_terms(n, v)
    lit = (n_dot_l > 0)[..., None]
    phong = np.asarray(MATERIAL.emissive) + np.asarray(MATERIAL.ambient) * AMBIENT + np.where(
        lit, RADIANCE * (np.asarray(MATERIAL.diffuse) * np.maximum(n_dot_l, 0)[..., None]
                         + np.asarray(MATERIAL.specular) * (n_dot_h ** MATERIAL.shininess)[..., None]), 0.0)
    oracle = np.where((surface == 1)[..., None], toon_colour, phong)
    mask = keep & ~((surface == 1) & near)
    frame = renderer.render(_scene(tree), _camera(), cs.Recipe(csg="auto", color_format="rgba32float"))
    assert (mask & (surface == 1)).sum() > 300
    assert _compare(frame, oracle, mask, "material toon") >= 0.995


def _angles_deg(a, b):
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(a * b, -1), -1, 1)))


@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
def test_mirror_reflection_on_csg_pixels(renderer, algo):
    """Mirror primitives (their own material) in a direction-encoding environment: each pixel reads back the
    direction numpy's reflect(I, N) gives at the oracle's normal.  The CSG object's own material is matte, so
    the primitives' rows of the environment table (ObjectData.ids.y) are what makes them mirrors; an ordinary
    matte object before it in the scene shifts every row."""
    from chiaroscuro.techniques.environment.cubemap import Environment

    mirror = cs.Material(diffuse=(0, 0, 0), specular=(0, 0, 0), reflectivity=1.0)
    tree = _tree(material=mirror, dent_material=mirror)
    p, n, v, surface, keep = _geometry(tree)
    scene = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    scene.environment = Environment.direction_encoding(64)
    scene.add(cs.Mesh.icosphere(2, 0.2), material=cs.Material(diffuse=(0.5, 0.5, 0.5)), transform=cs.math3d.translate((0, -3, 0)))
    scene.add(tree, material=cs.Material(diffuse=(0.3, 0.3, 0.3)))
    frame = renderer.render(scene, _camera(), cs.Recipe(csg=algo, color_format="rgba32float"))
    d = -v
    reflected = d - 2 * np.sum(d * n, -1, keepdims=True) * n
    err = np.nan_to_num(_angles_deg(frame.color[..., :3][keep], reflected[keep]), nan=180.0)  # black: no direction
    texel = 90.0 / 64
    print(f"mirror {algo}: {int(keep.sum())} px, reflect() median {np.median(err):.3f}°, 99.5% {np.quantile(err, 0.995):.3f}°, "
          f"max {err.max():.2f}° (one texel {texel:.2f}°)")
    assert (keep & (surface == 1)).sum() > 300
    assert np.quantile(err, 0.995) < texel and np.median(err) < 0.3


def _cosine_accessibility(mesh, points, normals, rays, rng):
    """Monte Carlo A = (1/π)∫ V cos: `rays` cosine-distributed rays per point against `mesh` (embree)."""
    u1, u2 = rng.random((len(points), rays)), rng.random((len(points), rays))
    local = np.stack([np.sqrt(u1) * np.cos(2 * np.pi * u2), np.sqrt(u1) * np.sin(2 * np.pi * u2), np.sqrt(1 - u1)], -1)
    helper = np.where(np.abs(normals[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    t1 = np.cross(normals, helper)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(normals, t1)
    dirs = local[..., :1] * t1[:, None] + local[..., 1:2] * t2[:, None] + local[..., 2:] * normals[:, None]
    origins = np.repeat(points + 1e-4 * normals, rays, axis=0).reshape(len(points), rays, 3)
    hit = rc.cast_meshes([(mesh, np.eye(4))], origins, dirs)["t"]
    return np.isinf(hit).mean(axis=1)


@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
def test_ambient_occlusion_on_csg_pixels(renderer, algo):
    """Recipe(ambient_occlusion=True): CSG pixels' ambient term × A.  Unlit but for the ambient term
    (colour = ambient · A), A read back per pixel against (a) 1 on the box's open faces (nothing above them)
    and (b) an independent Monte Carlo A (2048 cosine rays against the manifold3d solid) at the oracle's hit
    points in the dent, away from its rim (where the sphere's triangles reach past the cut)."""
    matte = cs.Material(diffuse=(0, 0, 0), specular=(0, 0, 0), ambient=(0.6, 0.6, 0.6))
    tree = _tree()
    p, n, v, surface, keep = _geometry(tree)
    scene = cs.Scene(background=(0, 0, 0), ambient=(1.0, 1.0, 1.0))
    scene.add(tree, material=matte)
    frame = renderer.render(scene, _camera(), cs.Recipe(csg=algo, ambient_occlusion=True, ambient_occlusion_rays=512,
                                                        color_format="rgba32float"))
    assert "ambient occlusion" in frame.steps
    a_gpu = frame.color[..., 0].astype(np.float64) / 0.6
    far_from_dent = np.linalg.norm(p - DENT_CENTRE, axis=-1) > DENT_RADIUS + 0.1
    open_faces = keep & (surface == 0) & far_from_dent
    inner = keep & (surface == 1) & (np.abs(p).max(axis=-1) < HALF - 0.1)
    assert open_faces.sum() > 300 and inner.sum() > 200
    rows = np.argwhere(inner)[::3]
    rng = np.random.default_rng(7)
    a_ref = _cosine_accessibility(boolean_mesh(tree), p[tuple(rows.T)], n[tuple(rows.T)], 2048, rng)
    err = np.abs(a_gpu[tuple(rows.T)] - a_ref)
    print(f"AO {algo}: open faces A {a_gpu[open_faces].min():.3f}..{a_gpu[open_faces].max():.3f}; dent A_ref "
          f"{a_ref.min():.3f}..{a_ref.max():.3f} (mean {a_ref.mean():.3f}), |A_gpu − A_ref| mean {err.mean():.4f}, "
          f"95% {np.quantile(err, 0.95):.4f}, max {err.max():.4f} over {len(rows)} px")
    assert np.abs(a_gpu[open_faces] - 1.0).max() < 0.02
    assert (1.0 - a_ref).mean() > 0.1  # the dent is occluded: ignoring AO (A = 1) would fail the next line
    assert err.mean() < 0.03 and np.quantile(err, 0.95) < 0.08


@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
def test_every_csg_depth_pixel_is_shaded(renderer, algo):
    """Depth `equal` holds bit-exactly between the CSG depth passes and the shading pass's vs_csg_forward:
    every pixel whose depth the CSG passes wrote gets the primitive's colour, none keeps the background."""
    lit = cs.Material(diffuse=(0.0, 0.0, 0.0), emissive=(0.25, 0.5, 1.0))
    tree = _tree(material=lit, dent_material=lit) - cs.csg.cylinder(3.0, 0.3, segments=24).transformed(
        cs.math3d.rotate((1, 0, 0), 90))
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.0, 0.0, 0.0))
    scene.add(tree, material=lit)
    frame = renderer.render(scene, _camera(), cs.Recipe(csg=algo, color_format="rgba32float"))
    covered = np.isfinite(frame.depth)
    shaded = np.all(frame.color[..., :3] == np.float32([0.25, 0.5, 1.0]), axis=-1)
    print(f"{algo}: {int(covered.sum())} px with CSG depth, {int((covered & ~shaded).sum())} of them unshaded")
    assert covered.sum() > 2000 and np.array_equal(covered, shaded)


def _srgb_decode(byte):
    c = byte / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def test_per_term_textures_on_csg_primitives(renderer):
    """Each primitive binds its own material's per-term textures (its group 1): a uniform diffuse texture on the
    box, a uniform emissive texture on the dent; unlit colour = kd·decode(texel) + ke·decode(texel)."""
    box_texel, dent_texel = np.array([200, 120, 40]), np.array([30, 160, 220])
    box_m = cs.Material(diffuse=(0.9, 0.8, 0.7), texture=np.broadcast_to(box_texel.astype(np.uint8), (4, 4, 3)))
    dent_m = cs.Material(diffuse=(0.0, 0.0, 0.0), emissive=(0.5, 0.6, 0.7),
                         emissive_texture=np.broadcast_to(dent_texel.astype(np.uint8), (4, 4, 3)))
    tree = _tree(material=box_m, dent_material=dent_m)
    p, n, v, surface, keep = _geometry(tree)
    frame = renderer.render(_scene(tree, cs.Material()), _camera(), cs.Recipe(csg="auto", shading="unlit", color_format="rgba32float"))
    want = np.where((surface == 1)[..., None], np.asarray(dent_m.emissive) * _srgb_decode(dent_texel),
                    np.asarray(box_m.diffuse) * _srgb_decode(box_texel))
    err = np.abs(frame.color[..., :3] - want)[keep].max(axis=-1)
    print(f"per-term textures: {int(keep.sum())} px, max |Δ| {err.max():.2e}, 99.5% {np.quantile(err, 0.995):.2e}")
    assert (keep & (surface == 1)).sum() > 300 and np.quantile(err, 0.995) < 2e-3
