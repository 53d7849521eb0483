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

from . import brdf as lafortune_oracle
from . import fresnel, lobe_integral
from . import raycast as rc
from . import shading as sh
from . import shadows as sv
from . import surface as sf
from ..scene.lafortune import Lafortune
from ..scene.material import BumpMap, DistanceMapped, NormalMapped, Parallax, Toon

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
    """Per-pixel barycentric interpolation of a render attribute ("normals", "uvs" or "tangents": xyz carried
    by the transform, w the handedness) at the hits."""
    width = {"normals": 3, "uvs": 2, "tangents": 4}[attribute]
    out = np.full(hit["object"].shape + (width,), np.nan)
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
        elif attribute == "tangents":
            v[:, :3] = v[:, :3] @ m[:3, :3].T  # a direction in the surface: carried by the transform itself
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


#: The per-term texture fields of a Material (each multiplies its term: reference/shading.py material_terms).
TEXTURE_FIELDS = ("texture", "specular_texture", "shininess_texture", "emissive_texture")


def _toon_of(material, toon_bands):
    """The Toon a material is shaded with (None: Blinn-Phong): its own, else the frame-wide style's `toon_bands`
    (None: no frame-wide style) — the documented rule, written here apart from the renderer's."""
    if isinstance(material.brdf, Toon):
        return material.brdf
    return Toon(bands=toon_bands) if toon_bands is not None else None


def shade_rays(scene, origins, dirs, unlit: bool = False, toon_bands: int | None = None, shade_own=None):
    """(linear RGB, object ids, left-out mask) of the first hits of rays (…×3) on the scene.

    Each material's own BRDF (Blinn-Phong, or its Toon ramp; `toon_bands`: the frame-wide toon style, which
    keeps a material's own Toon) or the albedo, from the documented formulas with the per-term textures, at
    embree hits with interpolated vertex normals; the mask marks hits on textures seen smaller than a texel,
    where the GPU's trilinear mip filtering and this level-0 bilinear lookup differ (it is only computed for
    image-shaped rays), and toon pixels near a threshold.  `shade_own(obj, points, normals, eyes, terms)`: a
    check's own model for the objects it returns a colour for (None: the documented ones above)."""

    hit = rc.cast_meshes(_render_items(scene), origins, dirs, require_embree=True)
    eye = origins
    ids = hit["object"]
    normals = _interpolate(scene, hit, "normals")
    uvs = _interpolate(scene, hit, "uvs")
    ref = np.broadcast_to(np.asarray(scene.background, np.float64), ids.shape + (3,)).copy()
    minified = np.zeros(ids.shape, bool)
    near_threshold = np.zeros(ids.shape, bool)
    for k, o in enumerate(scene.objects):
        sel = ids == k
        if not sel.any():
            continue
        mat = o.material
        for field in TEXTURE_FIELDS:
            texels = getattr(mat, field, None)
            if texels is not None and uvs.ndim == 3:  # an image of rays: texels per pixel from the uv differences
                minified |= sel & (_texture_footprint(uvs, texels.shape) > 1.0)
        terms = sh.material_terms(mat, uvs[sel])
        n = normals[sel]
        if mat.two_sided:  # a two-sided surface is shaded with the normal facing the eye
            n = np.where((np.einsum("ij,ij->i", n, dirs[sel]) > 0)[:, None], -n, n)
        brdf = _toon_of(mat, toon_bands)
        own = None if shade_own is None else shade_own(o, hit["point"][sel], n, eye[sel], terms)
        if own is not None:
            ref[sel] = own
        elif unlit:
            ref[sel] = terms.get("emissive", np.asarray(mat.emissive)) + terms.get("diffuse", np.asarray(mat.diffuse))
        elif brdf is not None:
            ref[sel], near_threshold[sel] = sh.toon(hit["point"][sel], n, eye[sel], mat, scene.lights, scene.ambient,
                                                    brdf.bands, brdf.highlight, ramp=brdf.ramp, terms=terms)
        else:
            ref[sel] = sh.blinn_phong(hit["point"][sel], n, eye[sel], mat, scene.lights, scene.ambient, terms=terms)
    return ref, ids, minified | near_threshold


def _shading(unlit: bool = False, toon: bool = False, materials: bool = False):
    def measure(frame, scene) -> Measure:
        origins, dirs, _ = rc.camera_rays(frame.camera, frame.width, frame.height)
        ref, ids, minified = shade_rays(scene, origins, dirs, unlit, frame.recipe.toon_bands if toon else None)
        gpu8 = frame.image_array()[..., :3].astype(np.int64)
        ref8 = np.round(sh.linear_to_srgb(ref) * 255.0).astype(np.int64)
        err = np.abs(gpu8 - ref8).max(-1)
        keep = ~rc.silhouette_band(ids, 1) & ~minified
        good = err <= COLOR_TOL_8BIT
        mean = float(err[keep].mean()) if keep.any() else 0.0
        model = "albedo" if unlit else ("toon bands" if toon else ("each material's BRDF" if materials else "Blinn-Phong"))
        left_out = "near-threshold" if toon else ("minified-texture or near-threshold" if materials else "minified-texture")
        return Measure(f"{_pct(good, keep):.2f} %",
                       f"8-bit colour within {COLOR_TOL_8BIT}/255 of numpy {model} at embree hits "
                       f"on {_pct(good, keep):.2f} % of {int(keep.sum()):,} pixels (mean {mean:.2f}/255; left out: 1-px silhouette "
                       f"band and {int(minified.sum()):,} {left_out} pixels)", _pct(good, keep) >= 99.0)
    return measure


#: Sub-pixel rays per axis of the antialiasing reference (a stratified grid: 8 × 8 = 64 per pixel).
AA_GRID = 8


def _antialiasing(frame, scene) -> Measure:
    """At the pixels along silhouettes, the accumulated colour against the box-filtered pixel: the mean of
    a stratified 8×8 grid of Blinn-Phong ray casts over the pixel's square. A single sample at the centre
    is the baseline; antialiasing must at least halve its error."""
    import scipy.ndimage

    camera, w, h = frame.camera, frame.width, frame.height
    origins, dirs, _ = rc.camera_rays(camera, w, h)
    centre, ids, minified = shade_rays(scene, origins, dirs)
    edge = rc.silhouette_band(ids, 1) & ~scipy.ndimage.binary_dilation(minified)
    rows, cols = np.nonzero(edge)
    eye = _camera_frame(camera)[0]
    k = np.arange(AA_GRID ** 2)
    grid = np.stack([(k % AA_GRID + 0.5) / AA_GRID, (k // AA_GRID + 0.5) / AA_GRID], -1)  # stratified sub-pixel offsets
    d = _pixel_directions(camera, w, h, rows, cols, np.broadcast_to(grid, (len(rows),) + grid.shape))
    box, _, _ = shade_rays(scene, np.broadcast_to(eye, d.shape).copy(), d)
    box = box.mean(axis=1)
    gpu = frame.color[rows, cols, :3].astype(np.float64)
    err = np.abs(gpu - box).max(-1)
    baseline = np.abs(centre[rows, cols] - box).max(-1)
    mean, base = float(err.mean()) * 255, float(baseline.mean()) * 255
    return Measure(f"{mean:.1f}/255", f"mean colour error {mean:.2f}/255 at {len(rows):,} silhouette pixels against a box filter "
                   f"of {AA_GRID * AA_GRID} ray-cast Blinn-Phong samples per pixel (one sample at the centre: {base:.2f}/255)",
                   len(rows) > 0 and mean <= 0.5 * base)


#: Pixels and samples per pixel of the thin-lens and shutter references (lens or time × pixel area).
LENS_PIXELS, LENS_SAMPLES = 1500, 256
#: Distinct shutter times of the motion-blur reference (each casts the moved scene once).
SHUTTER_TIMES = 32


def _camera_frame(camera):
    inv = np.linalg.inv(np.asarray(camera.view, np.float64))
    eye, up = inv[:3, 3], inv[:3, 1]
    forward = -inv[:3, 2]
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    return eye, forward, right, np.cross(right, forward)


def _pixel_directions(camera, w, h, rows, cols, sub):
    """Unit directions through (row, col) + sub (N×S×2 offsets in pixels from the pixel's corner)."""
    eye, forward, right, up = _camera_frame(camera)
    tan_half = np.tan(np.radians(camera.fov_y) / 2.0)
    sx = (cols[:, None] + sub[..., 0]) / w * 2.0 - 1.0
    sy = 1.0 - (rows[:, None] + sub[..., 1]) / h * 2.0
    d = forward + (sx * tan_half * w / h)[..., None] * right + (sy * tan_half)[..., None] * up
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


class _Moved:
    """The scene with every object's model matrix translated by its velocity × t (motion blur's model)."""

    def __init__(self, scene, t):
        from types import SimpleNamespace

        self.lights, self.ambient, self.background = scene.lights, scene.ambient, scene.background
        self.objects = []
        for o in scene.objects:
            m = np.array(o.transform, np.float64)
            m[:3, 3] += np.asarray(o.velocity, np.float64) * t
            self.objects.append(SimpleNamespace(mesh=o.mesh, material=o.material, transform=m))


def _lens_and_shutter(frame, scene) -> Measure:
    """Depth of field and motion blur against optics: at random covered pixels, the mean of LENS_SAMPLES
    ray-cast Blinn-Phong samples over the pixel's square, the lens disk of radius `aperture` (rays from a
    lens point through the point of the focus plane — perpendicular to the view axis at focus_distance —
    that the pinhole ray meets) and the open shutter (objects at velocity × t, t uniform in [0, shutter]).
    Independent draws (uniform, not the renderer's patterns). The pinhole sample at the pixel centre is the
    baseline: the accumulated frame must at least halve its error."""
    camera, recipe, w, h = frame.camera, frame.recipe, frame.width, frame.height
    rng = np.random.default_rng(11)
    ids = rc.cast_meshes(_render_items(scene), *rc.camera_rays(camera, w, h)[:2], require_embree=True)["object"]
    candidates = np.flatnonzero(ids >= 0)
    pick = np.sort(rng.permutation(candidates)[:LENS_PIXELS])
    rows, cols = np.unravel_index(pick, (h, w))
    n, k = len(pick), LENS_SAMPLES
    eye, forward, right, up = _camera_frame(camera)
    dirs = _pixel_directions(camera, w, h, rows, cols, rng.random((n, k, 2)))
    origins = np.broadcast_to(eye, dirs.shape).copy()
    if recipe.aperture > 0:
        from ..techniques.multipass.accumulate import focus_distance

        f = focus_distance(camera, recipe)
        r, phi = recipe.aperture * np.sqrt(rng.random((n, k))), 2 * np.pi * rng.random((n, k))
        lens = eye + (r * np.cos(phi))[..., None] * right + (r * np.sin(phi))[..., None] * up
        focal = eye + dirs * (f / (dirs @ forward))[..., None]
        origins, dirs = lens, (focal - lens) / np.linalg.norm(focal - lens, axis=-1, keepdims=True)
    reference = np.zeros((n, k, 3))
    if recipe.shutter > 0:
        # SHUTTER_TIMES uniform random times, each the time of k / SHUTTER_TIMES samples of every pixel.
        times = rng.random(SHUTTER_TIMES) * recipe.shutter
        for j, t in enumerate(times):
            share = slice(j, k, SHUTTER_TIMES)
            o, d = origins[:, share].reshape(-1, 3), dirs[:, share].reshape(-1, 3)
            reference[:, share] = shade_rays(_Moved(scene, float(t)), o, d)[0].reshape(n, -1, 3)
    else:
        reference = shade_rays(scene, origins.reshape(-1, 3), dirs.reshape(-1, 3))[0].reshape(n, k, 3)
    reference = reference.mean(axis=1)
    centre = _pixel_directions(camera, w, h, rows, cols, np.full((n, 1, 2), 0.5))[:, 0]
    pinhole = shade_rays(scene, np.broadcast_to(eye, centre.shape).copy(), centre)[0]
    gpu = frame.color[rows, cols, :3].astype(np.float64)
    err = float(np.abs(gpu - reference).max(-1).mean()) * 255
    base = float(np.abs(pinhole - reference).max(-1).mean()) * 255
    what = ("a thin lens (aperture %g, focus %g)" % (recipe.aperture, f)) if recipe.aperture > 0 else f"a {recipe.shutter:g} s shutter"
    return Measure(f"{err:.1f}/255", f"mean colour error {err:.2f}/255 at {n} pixels against {k} ray-cast samples each of {what} "
                   f"over the pixel (the pinhole image: {base:.2f}/255)", err <= 0.5 * base)


def _sobel_reference(frame, scene):
    """(line H×W bool, keep H×W bool) of the Sobel edges (TECHNIQUES.md §11) from the oracle's own view depth and
    interpolated normals at embree hits, by scipy's correlate, thresholded (strength = max(|G_depth|/depth,
    |G_normal|)) and dilated by the disk of radius width − 1; keep: pixels away from the threshold."""
    import scipy.ndimage

    camera, recipe, w, h = frame.camera, frame.recipe, frame.width, frame.height
    origins, dirs, forward = rc.camera_rays(camera, w, h)
    hit = rc.cast_meshes(_render_items(scene), origins, dirs, require_embree=True)
    eye = np.linalg.inv(np.asarray(camera.view, np.float64))[:3, 3]
    far = camera.far if camera.far is not None and np.isfinite(camera.far) else 1e4
    depth = np.where(hit["object"] >= 0, rc.view_depth(origins, dirs, hit["t"], forward, eye), far)
    normals = np.nan_to_num(_interpolate(scene, hit, "normals"))
    normals = np.where((np.einsum("...i,...i", normals, dirs) > 0)[..., None], -normals, normals)
    gx_kernel = np.array([[-1.0, 0, 1], [-2, 0, 2], [-1, 0, 1]])
    grad = lambda img, k: scipy.ndimage.correlate(img, k, mode="nearest")  # noqa: E731
    g_depth = np.hypot(grad(depth, gx_kernel), grad(depth, gx_kernel.T))
    g_normal = np.sqrt(sum(grad(normals[..., c], gx_kernel) ** 2 + grad(normals[..., c], gx_kernel.T) ** 2 for c in range(3)))
    strength = np.maximum(g_depth / np.maximum(depth, 1e-6), g_normal)
    edge = strength > recipe.edge_threshold
    near = np.abs(strength - recipe.edge_threshold) < 0.1 * recipe.edge_threshold
    radius = recipe.edge_width - 1
    yy, xx = np.mgrid[-radius:radius + 1, -radius:radius + 1]
    disk = xx * xx + yy * yy <= radius * radius
    line = scipy.ndimage.binary_dilation(edge, disk) if radius > 0 else edge
    keep = ~scipy.ndimage.binary_dilation(near, np.ones((2 * radius + 3,) * 2, bool))
    return line, keep


def _sobel_edges(frame, scene) -> Measure:
    """Sobel edges against _sobel_reference's lines, pixels near the threshold left out."""
    recipe = frame.recipe
    line, keep = _sobel_reference(frame, scene)
    gpu = frame.aov("edges")[..., 3] > 0.5
    p = _pct(gpu == line, keep)
    return Measure(f"{p:.2f} %", f"edge lines equal to scipy's Sobel of embree depth and normals (threshold "
                   f"{recipe.edge_threshold:g}, width {recipe.edge_width}) on {p:.2f} % of {int(keep.sum()):,} pixels away from "
                   f"the threshold ({int(line[keep].sum()):,} of them on a line)", p >= 99.5 and bool(line[keep].any()))


#: Silhouette samples per pixel of screen length, and the 8-bit level below which a pixel is a (black) line.
CONTOUR_SAMPLES_PER_PX, LINE_LEVEL = 2.0, 40


def _silhouette_samples(frame, scene):
    """Pixel positions (N×2, x right, y down) of points along every mesh's silhouette edges — edges between a
    face turned to the eye and one turned away (numpy, from the mesh's own topology) — that the eye sees
    (an embree ray to the point meets nothing clearly nearer)."""
    camera, w, h = frame.camera, frame.width, frame.height
    eye, forward, right, up = _camera_frame(camera)
    tan_half = np.tan(np.radians(camera.fov_y) / 2.0)
    points = []
    for o in scene.objects:
        mesh, m = o.mesh, np.asarray(o.transform, np.float64)
        v = np.asarray(mesh.vertices, np.float64) @ m[:3, :3].T + m[:3, 3]
        f = np.asarray(mesh.faces)
        n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
        facing = np.einsum("ij,ij->i", n, v[f[:, 0]] - eye) < 0
        adj = mesh.edges
        inner = adj.faces[:, 1] >= 0
        sil = inner & (facing[adj.faces[:, 0]] != facing[np.maximum(adj.faces[:, 1], 0)])
        for a, b in v[adj.vertices[sil]]:
            pa, pb = _project(a, eye, forward, right, up, tan_half, w, h), _project(b, eye, forward, right, up, tan_half, w, h)
            count = int(np.ceil(np.linalg.norm(pb - pa) * CONTOUR_SAMPLES_PER_PX)) + 1
            t = (np.arange(count) + 0.5) / count
            points.append(a + t[:, None] * (b - a))
    if not points:
        return np.zeros((0, 2))
    p = np.concatenate(points)
    to = p - eye
    dist = np.linalg.norm(to, axis=1)
    hit = rc.cast_meshes([(o.mesh.to_trimesh(), o.transform) for o in scene.objects], np.broadcast_to(eye, p.shape).copy(),
                         to / dist[:, None], require_embree=True)["t"]
    seen = hit >= dist * (1.0 - 2e-3)  # the silhouette's own faces meet the ray at the point itself
    pix = _project(p[seen], eye, forward, right, up, tan_half, w, h)
    inside = (pix[:, 0] >= 1) & (pix[:, 0] < w - 1) & (pix[:, 1] >= 1) & (pix[:, 1] < h - 1)
    return pix[inside]


def _project(p, eye, forward, right, up, tan_half, w, h):
    """Pixel coordinates (x right, y down, centres at half-integers) of world points, pinhole camera."""
    d = np.atleast_2d(p) - eye
    z = d @ forward
    x = (d @ right) / (z * tan_half * w / h)
    y = (d @ up) / (z * tan_half)
    out = np.stack([(x * 0.5 + 0.5) * w, (0.5 - 0.5 * y) * h], -1)
    return out[0] if np.ndim(p) == 1 else out


def _line_pixels(frame):
    return frame.image_array()[..., :3].max(-1) < LINE_LEVEL


def _contour_measure(frame, scene, other_lines=None) -> Measure:
    """`other_lines`: pixels other techniques draw as lines too (Sobel edges), not counted as stray contours."""
    import scipy.ndimage

    samples = _silhouette_samples(frame, scene)
    dark = _line_pixels(frame)
    near = scipy.ndimage.binary_dilation(dark, np.ones((3, 3), bool))  # a line pixel within one pixel
    cols, rows = np.floor(samples[:, 0]).astype(int), np.floor(samples[:, 1]).astype(int)
    covered = near[rows, cols]
    mask = np.zeros(dark.shape, bool)
    mask[rows, cols] = True
    reach = frame.recipe.contour_width + 2.0
    far = scipy.ndimage.distance_transform_edt(~mask) > reach
    if other_lines is not None:
        far &= ~other_lines
    stray = int((dark & far).sum())
    p = 100.0 * float(covered.mean()) if len(covered) else 0.0
    q = 100.0 * (1.0 - stray / max(int(dark.sum()), 1))
    return Measure(f"{p:.2f} %", f"{p:.2f} % of {len(samples):,} points on the visible silhouette edges (numpy facing "
                   f"test, embree visibility) have a line pixel within 1 px, and {q:.2f} % of the {int(dark.sum()):,} line "
                   f"pixels lie within width + 2 px of them", p >= 99.0 and q >= 99.0)


def _cartoon(frame, scene) -> Measure:
    """Toon bands away from the lines, a line along every visible silhouette (contours or Sobel edges: both
    draw there), the Sobel lines where scipy puts them."""
    import scipy.ndimage

    sobel = scipy.ndimage.binary_dilation(frame.aov("edges")[..., 3] > 0.5, np.ones((3, 3), bool))
    lines = _contour_measure(frame, scene, other_lines=sobel)
    edges = _sobel_edges(frame, scene)
    origins, dirs, _ = rc.camera_rays(frame.camera, frame.width, frame.height)
    ref, ids, excluded = shade_rays(scene, origins, dirs, toon_bands=frame.recipe.toon_bands)
    on_a_line = sobel | scipy.ndimage.binary_dilation(_line_pixels(frame), np.ones((3, 3), bool))
    keep = ~rc.silhouette_band(ids, 1) & ~excluded & ~on_a_line
    gpu8 = frame.image_array()[..., :3].astype(np.int64)
    ref8 = np.round(sh.linear_to_srgb(ref) * 255.0).astype(np.int64)
    toon = _pct(np.abs(gpu8 - ref8).max(-1) <= COLOR_TOL_8BIT, keep)
    ok = lines.ok and edges.ok and toon >= 99.0
    return Measure(f"{min(toon, float(lines.figure[:-2]), float(edges.figure[:-2])):.2f} %",
                   f"toon bands within {COLOR_TOL_8BIT}/255 of numpy on {toon:.2f} % of {int(keep.sum()):,} pixels off the lines; "
                   f"outlines: {lines.sentence}; Sobel: {edges.sentence}", ok)


#: Directions of the environment-lighting quadrature (a Fibonacci sphere) and pixels per chunk of it.
ENV_QUADRATURE, ENV_CHUNK = 16384, 2048


def _fibonacci_sphere(n):
    k = np.arange(n) + 0.5
    y = 1.0 - 2.0 * k / n
    r = np.sqrt(1.0 - y * y)
    phi = k * np.pi * (3.0 - np.sqrt(5.0))
    return np.stack([r * np.cos(phi), y, r * np.sin(phi)], -1)


def _lobe_integrals(radiance, axes, exponent):
    """Per axis: (1/π)·∫ L(ω) max(axis·ω, 0) dω for exponent None (irradiance), else the normalised cos^h lobe
    ∫ L max(axis·ω, 0)^h dω / ∫ max(axis·ω, 0)^h dω, by quadrature over ENV_QUADRATURE directions."""
    omega = _fibonacci_sphere(ENV_QUADRATURE)
    light = np.asarray(radiance(omega), np.float64).reshape(-1, 3)
    out = np.zeros((len(axes), 3))
    for start in range(0, len(axes), ENV_CHUNK):
        c = np.maximum(axes[start:start + ENV_CHUNK] @ omega.T, 0.0)
        if exponent is None:
            out[start:start + ENV_CHUNK] = (c @ light) * (4.0 / ENV_QUADRATURE)  # (1/π)·Σ L c · 4π/N
        else:
            wts = c ** exponent
            out[start:start + ENV_CHUNK] = (wts @ light) / np.maximum(wts.sum(1, keepdims=True), 1e-300)
    return out


def _refract(incident, n, eta):
    """GLSL's refract() (eta per ray); the mirror direction where it reflects totally."""
    eta = np.asarray(eta, np.float64).reshape(-1)
    cos_i = np.einsum("ij,ij->i", n, incident)
    k = 1.0 - eta * eta * (1.0 - cos_i * cos_i)
    t = eta[:, None] * incident - (eta * cos_i + np.sqrt(np.maximum(k, 0.0)))[:, None] * n
    mirror = incident - 2.0 * cos_i[:, None] * n
    return np.where((k < 0.0)[:, None], mirror, t)


def environment(radiance) -> Check:
    """Environment maps against the radiance function the cube map was made from: the skybox = L(view ray);
    colour = keep·(BRDF + e·(kd·E(N) + ks·G_h(R))) + w_r·L(R) + w_t·L(T) per channel (the documented
    composition, one refraction at the surface; w_r, w_t the material's weights or Fresnel's, keep = 1 − w_r − w_t;
    the BRDF Blinn-Phong or toon, frame-wide or the material's own, near-threshold toon pixels left out), E and G
    by quadrature. Surfaces that reflect
    the dynamic cube map of the scene are left out (the reference would need the scene seen from their centre)."""
    def measure(frame, scene) -> Measure:
        origins, dirs, _ = rc.camera_rays(frame.camera, frame.width, frame.height)
        hit = rc.cast_meshes(_render_items(scene), origins, dirs, require_embree=True)
        ids = hit["object"]
        normals = _interpolate(scene, hit, "normals")
        eye = np.linalg.inv(np.asarray(frame.camera.view, np.float64))[:3, 3]
        ref = np.zeros(ids.shape + (3,))
        ref[ids < 0] = np.asarray(radiance(dirs[ids < 0]), np.float64)
        left_out = np.zeros(ids.shape, bool)
        bumped = [k for k, o in enumerate(scene.objects) if isinstance(o.material.surface, BumpMap)]
        if bumped:  # bump + environment: reflect and refract about the bump map's relief normal
            uvs = _interpolate(scene, hit, "uvs")
            grad_u, grad_v = _uv_gradients(scene, hit)
        for k, o in enumerate(scene.objects):
            sel = ids == k
            mat = o.material
            if not sel.any():
                continue
            if mat.dynamic_environment or isinstance(mat.surface, (NormalMapped, Parallax, DistanceMapped)):
                left_out |= sel  # the scene seen from its centre, or detail whose relief this check does not know
                continue
            if k in bumped:
                normals[sel] = _raised_normals(normals[sel], grad_u[sel], grad_v[sel], mat.surface.height, uvs[sel],
                                               mat.surface.scale)
            incident = dirs[sel]
            n = normals[sel]
            front = np.einsum("ij,ij->i", n, incident) < 0
            n = np.where(front[:, None], n, -n)
            mirror = incident - 2.0 * np.einsum("ij,ij->i", n, incident)[:, None] * n
            brdf = _toon_of(mat, frame.recipe.toon_bands if frame.recipe.shading == "toon" else None)
            if brdf is not None:  # the BRDF slot composes with the environment slot (toon + reflection, ...)
                direct, near = sh.toon(hit["point"][sel], n, eye, mat, scene.lights, scene.ambient, brdf.bands,
                                       brdf.highlight, ramp=brdf.ramp)
                left_out[sel] |= near
            else:
                direct = sh.blinn_phong(hit["point"][sel], n, eye, mat, scene.lights, scene.ambient)
            if mat.environment_lighting > 0:
                lit = np.asarray(mat.diffuse) * _lobe_integrals(radiance, n, None)
                if np.any(np.asarray(mat.specular) > 0):
                    lit = lit + np.asarray(mat.specular) * _lobe_integrals(radiance, mirror, float(mat.shininess))
                direct = direct + mat.environment_lighting * lit
            iors = np.broadcast_to(np.asarray(mat.ior, np.float64), (3,))
            # Material's weights, or Fresnel's (Schlick or exact) per channel at the viewing angle
            w_r, w_t = fresnel.weights(mat, -np.einsum("ij,ij->i", n, incident), front)
            colour = (1.0 - w_r - w_t) * direct
            if mat.reflectivity > 0 or (mat.fresnel and mat.transmission > 0):
                colour = colour + w_r * np.asarray(radiance(mirror), np.float64)
            if mat.transmission > 0:
                seen = np.stack([np.asarray(radiance(_refract(incident, n, np.where(front, 1.0 / c, c))),
                                            np.float64)[:, j] for j, c in enumerate(iors)], -1)
                colour = colour + w_t * seen
            ref[sel] = colour
        gpu8 = frame.image_array()[..., :3].astype(np.int64)
        ref8 = np.round(sh.linear_to_srgb(ref) * 255.0).astype(np.int64)
        err = np.abs(gpu8 - ref8).max(-1)
        keep = ~rc.silhouette_band(ids, 1) & ~left_out
        good = err <= ENV_TOL_8BIT
        p = _pct(good, keep)
        return Measure(f"{p:.2f} %", f"8-bit colour within {ENV_TOL_8BIT}/255 of the sky function composed by numpy (skybox, "
                       f"refraction per channel, irradiance and glossy lobes by {ENV_QUADRATURE}-direction quadrature) on "
                       f"{p:.2f} % of {int(keep.sum()):,} pixels (mean {float(err[keep].mean()):.2f}/255; left out: 1-px silhouette "
                       f"band and {int(left_out.sum()):,} pixels of the dynamic mirror or near a toon threshold)", p >= 98.0)
    return Check("the sky's own radiance function, composed by numpy", measure)


#: The environment check's colour tolerance: the cube maps hold the sky at 128² (and coarser) texels.
ENV_TOL_8BIT = 4


def lafortune_value(brdf, diffuse, wi, wo):
    """numpy Lafortune f(wi, wo) (N×3 directions in the tangent frame, as (t, n, b)): ρd/π + Σ ρs·max(0,
    Ct·wi.t·wo.t + Cn·wi.n·wo.n + Cb·wi.b·wo.b)^n per channel — the formula of Lafortune et al. 1997."""
    return lafortune_oracle.lafortune(wi, wo, np.asarray(diffuse, np.float64), lafortune_oracle.lobes_of(brdf))


def lafortune_frame(normals, tangents):
    """(t, n, b) per point: the mesh tangent made orthogonal to the shading normal, b = n × t on the tangent's
    handedness; any frame about n where the mesh has no tangent (isotropic lobes do not see which)."""
    t = tangents[:, :3] - normals * np.einsum("ij,ij->i", normals, tangents[:, :3])[:, None]
    length = np.linalg.norm(t, axis=1, keepdims=True)
    helper = np.where(np.abs(normals[:, :1]) > 0.9, np.array([[0.0, 1.0, 0.0]]), np.array([[1.0, 0.0, 0.0]]))
    spare = np.cross(helper, normals)
    t = np.where(length > 1e-6, t / np.maximum(length, 1e-12), spare / np.linalg.norm(spare, axis=1, keepdims=True))
    b = np.cross(normals, t) * np.where(tangents[:, 3:] < 0, -1.0, 1.0)
    return t, normals, b


#: Samples per axis of lobe_quadrature's grid (LOBE_GRID² directions per lobe).
LOBE_GRID = 32


def lobe_quadrature(radiance, axes, exponent):
    """P_n(axis) = ∫ L(ω) (n + 1)/(2π) max(axis·ω, 0)^n dω per axis (N×3 unit): the midpoint rule on a LOBE_GRID²
    grid over the lobe's own variables (cos θ = q^(1/(n+1)), q and φ uniform: the lobe is their density), so a
    narrow lobe gets as many directions as a wide one."""
    q = (np.arange(LOBE_GRID) + 0.5) / LOBE_GRID
    cos_theta = q ** (1.0 / (exponent + 1.0))
    sin_theta = np.sqrt(np.maximum(1.0 - cos_theta ** 2, 0.0))
    phi = 2.0 * np.pi * q
    local = np.stack([np.outer(sin_theta, np.cos(phi)), np.outer(sin_theta, np.sin(phi)),
                      np.outer(cos_theta, np.ones_like(phi))], -1).reshape(-1, 3)
    helper = np.where(np.abs(axes[:, :1]) > 0.9, np.array([[0.0, 1.0, 0.0]]), np.array([[1.0, 0.0, 0.0]]))
    x = np.cross(helper, axes)
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = np.cross(axes, x)
    out = np.zeros((len(axes), 3))
    for start in range(0, len(axes), 256):
        end = start + 256
        omega = (local[None, :, :1] * x[start:end, None] + local[None, :, 1:2] * y[start:end, None]
                 + local[None, :, 2:] * axes[start:end, None])
        out[start:end] = np.asarray(radiance(omega.reshape(-1, 3)), np.float64).reshape(len(omega), -1, 3).mean(1)
    return out


def uses_lobe_table(brdf) -> bool:
    """Whether the documented rule (README: environment_weights) weights this BRDF's environment lobes by their
    exact hemispherical integral (the lobe table): "table", or "auto" for uniform lobes whose weights stay
    below half float's largest (|C|max^n · 2π/(n + 1) ≤ 65504)."""
    if brdf.environment_weights != "auto":
        return brdf.environment_weights == "table"
    for lobe in brdf.lobes:
        c = np.abs(np.stack([lobe.ct, lobe.cn, lobe.cb], 1)).max(1)
        with np.errstate(over="ignore"):
            if lobe.parameter_texture is not None or np.max(c ** lobe.n * 2 * np.pi / (lobe.n + 1)) > 65504.0:
                return False
    return True


def lafortune_colour(points, normals, tangents, eye, material, lights, scene_ambient, radiance=None):
    """(N×3 linear colour, N×3 its environment part) of a Lafortune material, the documented composition:
    emissive + ambient ⊙ scene ambient + Σ radiance·f·cos θi; with environment light e·(ρd·P_1(N) + Σ_j ρs·W_j·P_n(û_j)),
    W_j the lobe's integral over the upper hemisphere (reference/lobe_integral.py) where the material draws with
    the lobe table, else the analytic 2π/(n+2)·|C⊙wo|^n·max(û.n, 0); û = C⊙wo as a world direction, P_n by
    quadrature of `radiance`."""
    brdf = material.brdf
    t, n, b = lafortune_frame(normals, tangents)
    frame = np.stack([t, n, b], 1)  # N×3×3, rows t, n, b

    def local(w):
        return np.einsum("ikj,ij->ik", frame, w)

    wo_world = eye - points
    wo_world /= np.linalg.norm(wo_world, axis=1, keepdims=True)
    wo = local(wo_world)
    diffuse = np.asarray(material.diffuse, np.float64)
    colour = np.asarray(material.emissive, np.float64) + np.asarray(material.ambient, np.float64) * np.asarray(scene_ambient, np.float64)
    colour = np.broadcast_to(colour, points.shape).copy()
    for light in lights:
        to_light, light_radiance = sh.light_sample(light, points)
        wi = local(to_light)
        colour += np.where(wi[:, 1:2] > 0, light_radiance * lafortune_value(brdf, diffuse, wi, wo) * wi[:, 1:2], 0.0)
    lit = np.zeros(points.shape)
    if radiance is None or material.environment_lighting <= 0:
        return colour, lit
    lit += diffuse * lobe_quadrature(radiance, n, 1.0)
    exact_weights = uses_lobe_table(brdf)
    for lobe in brdf.lobes:
        seen = {}  # channels with the same C and n share one lobe integral
        for c in range(3):
            key = (lobe.ct[c], lobe.cn[c], lobe.cb[c], lobe.n[c])
            u = np.stack([lobe.ct[c] * wo[:, 0], lobe.cn[c] * wo[:, 1], lobe.cb[c] * wo[:, 2]], 1)
            length = np.linalg.norm(u, axis=1)
            if key not in seen:
                axis = np.einsum("ik,ikj->ij", u, frame) / np.maximum(length, 1e-30)[:, None]
                seen[key] = lobe_quadrature(radiance, axis, max(float(lobe.n[c]), 1.0))
            if exact_weights:
                weight = lobe_integral.lobe_integral((lobe.ct[c], lobe.cn[c], lobe.cb[c]), float(lobe.n[c]), wo,
                                                     nodes=32, angles=96)
            else:
                weight = np.where(length > 0, length ** lobe.n[c] * 2 * np.pi / (lobe.n[c] + 2)
                                  * np.maximum(u[:, 1] / np.maximum(length, 1e-30), 0.0), 0.0)
            lit[:, c] += lobe.albedo[c] * weight * seen[key][:, c]
    lit *= material.environment_lighting
    return colour + lit, lit


#: The environment lobes' light may differ from the quadrature by this fraction (of itself): the GPU-prefiltered
#: cos^n levels (techniques/environment/prefilter.py) are within 0.41 % of quadrature at the exponents they hold,
#: blended trilinearly between them for the fits' exponents (n = 2.4 … 201), and the lobe table is within 0.3 %.
LAFORTUNE_ENV_REL = 0.03
#: Pixels of an environment-lit object the check measures (each costs LOBE_GRID² sky lookups per lobe).
LAFORTUNE_ENV_PIXELS = 3000


def lafortune(radiance) -> Check:
    """Lafortune materials (and Blinn-Phong ones beside them) against numpy at embree hits, the frame from the
    mesh's interpolated tangents, the environment's light by quadrature of `radiance` (the sky the cube map
    was made from); over the objects' pixels (the background is the environment check's)."""
    def measure(frame, scene) -> Measure:
        origins, dirs, _ = rc.camera_rays(frame.camera, frame.width, frame.height)
        hit = rc.cast_meshes(_render_items(scene), origins, dirs, require_embree=True)
        ids = hit["object"]
        normals = _interpolate(scene, hit, "normals")
        tangents = _interpolate(scene, hit, "tangents")
        eye = np.linalg.inv(np.asarray(frame.camera.view, np.float64))[:3, 3]
        ref = np.zeros(ids.shape + (3,))
        lit = np.zeros(ids.shape + (3,))
        skipped = np.zeros(ids.shape, bool)
        for k, o in enumerate(scene.objects):
            sel = ids == k
            if not sel.any():
                continue
            mat = o.material
            if mat.environment_lighting > 0 and sel.sum() > LAFORTUNE_ENV_PIXELS:  # a regular sample of its pixels
                sample = np.zeros(sel.sum(), bool)
                sample[::int(np.ceil(sel.sum() / LAFORTUNE_ENV_PIXELS))] = True
                skipped[sel] = ~sample
                sel = sel & ~skipped
            n = normals[sel]
            n = np.where((np.einsum("ij,ij->i", n, dirs[sel]) > 0)[:, None], -n, n)
            if isinstance(mat.brdf, Lafortune):
                ref[sel], lit[sel] = lafortune_colour(hit["point"][sel], n, tangents[sel], eye, mat, scene.lights, scene.ambient, radiance)
            else:
                ref[sel] = sh.blinn_phong(hit["point"][sel], n, eye, mat, scene.lights, scene.ambient)
        gpu = frame.image_array()[..., :3].astype(np.float64)
        err = np.abs(gpu - np.round(sh.linear_to_srgb(ref) * 255.0)).max(-1)
        # The 8-bit step the environment's allowance moves the reference by.
        slack = np.abs(sh.linear_to_srgb(ref + LAFORTUNE_ENV_REL * lit) - sh.linear_to_srgb(ref - LAFORTUNE_ENV_REL * lit)).max(-1) * 127.5
        keep = ~rc.silhouette_band(ids, 1) & ~skipped & (ids >= 0)  # the objects: the sky behind them is the skybox's
        good = err <= ENV_TOL_8BIT + slack
        p = _pct(good, keep)
        return Measure(f"{p:.2f} %", f"8-bit colour within {ENV_TOL_8BIT}/255 (+ {100 * LAFORTUNE_ENV_REL:.0f} % of the environment's "
                       f"light) of numpy's Lafortune lobes at embree hits (frame from the mesh's tangents; environment lobes P_n by "
                       f"a {LOBE_GRID}² quadrature of the sky in each lobe's own variables) on {p:.2f} % of {int(keep.sum()):,} pixels "
                       f"(mean {float(err[keep].mean()):.2f}/255; left out: the background, the 1-px silhouette band, and each environment-lit object "
                       f"measured on at most {LAFORTUNE_ENV_PIXELS:,} of its pixels, evenly spread)", p >= 98.0)
    return Check("numpy's Lafortune formula at embree hits, the environment by quadrature of the sky", measure)


#: Sun directions per pixel of the soft-shadow reference, spread over the sun's angular size.
SUN_SAMPLES = 32


def _soft_visibility(frame, scene) -> Measure:
    """Occlusion intervals: V(t) of the sun's light against the mean of shadow rays to SUN_SAMPLES sun
    positions spread over [t − dt/2, t + dt/2] of the documented path, from the oracle's own hit points."""
    path, recipe = scene.sun_path, frame.recipe
    t, dt = recipe.sun_time, recipe.sun_angular_size
    items = [(o.mesh.to_trimesh(), o.transform) for o in scene.objects]
    origins, dirs, _ = rc.camera_rays(frame.camera, frame.width, frame.height)
    hit = rc.cast_meshes(items, origins, dirs, require_embree=True)
    covered = hit["object"] >= 0
    n = hit["normal"][covered]
    n = np.where((np.einsum("ij,ij->i", n, dirs[covered]) > 0)[:, None], -n, n)
    start = hit["point"][covered] + 1e-3 * n
    ts = t - dt / 2 + (np.arange(SUN_SAMPLES) + 0.5) / SUN_SAMPLES * dt
    lit = np.zeros(len(start))
    for direction in sv.sun_direction(path.elevation, path.azimuth, ts):
        lit += ~np.isfinite(rc.cast_meshes(items, start, np.broadcast_to(direction, start.shape))["t"])
    reference = np.ones(covered.shape)
    reference[covered] = lit / SUN_SAMPLES
    keep = covered & ~rc.silhouette_band(hit["object"], 1)
    delta = np.abs(frame.aov("visibility", light=path.light) - reference)[keep]
    penumbra = int(((reference > 0.05) & (reference < 0.95))[keep].sum())
    return Measure(f"{delta.mean():.3f}", f"mean |V(t) − mean of {SUN_SAMPLES} embree shadow rays over the sun's extent| = "
                   f"{delta.mean():.4f} on {int(keep.sum()):,} covered pixels ({penumbra:,} in penumbra; 95th percentile "
                   f"{np.percentile(delta, 95):.3f})", float(delta.mean()) < 0.02)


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


#: Pixels and cosine-weighted rays per pixel of the accessibility reference.
AO_PIXELS, AO_RAYS = 600, 1024


def _cosine_directions(normals, count, rng):
    """`count` cosine-weighted unit directions about each of N normals (Malley's method), N×count×3."""
    u1, u2 = rng.random((2, len(normals), count))
    r, phi = np.sqrt(u1), 2.0 * np.pi * u2
    local = np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(np.maximum(0.0, 1.0 - u1))], -1)
    helper = np.where(np.abs(normals[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    t = np.cross(normals, helper)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    b = np.cross(normals, t)
    return local[..., :1] * t[:, None] + local[..., 1:2] * b[:, None] + local[..., 2:] * normals[:, None]


def _accessibility(frame, scene) -> Measure:
    """The accessibility A the frame's ambient term carries, (colour − the direct light) / (ka · Ia), against
    a per-pixel Monte Carlo integral of cosine-weighted embree rays from the oracle's own hit points
    (the bake is per vertex, so the render interpolates: the bound allows for that)."""
    origins, dirs, _ = rc.camera_rays(frame.camera, frame.width, frame.height)
    full, ids, excluded = shade_rays(scene, origins, dirs)
    hit = rc.cast_meshes(_render_items(scene), origins, dirs, require_embree=True)
    normals = _interpolate(scene, hit, "normals")
    ambient = np.zeros(ids.shape + (3,))
    for k, o in enumerate(scene.objects):
        ambient[ids == k] = np.asarray(o.material.ambient) * np.asarray(scene.ambient)
    channel = ambient.argmax(-1)[..., None]
    ka = np.take_along_axis(ambient, channel, -1)[..., 0]
    gpu = frame.color[..., :3].astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        a_gpu = 1.0 - np.take_along_axis(full - gpu, channel, -1)[..., 0] / ka  # full has A = 1
    keep = (ids >= 0) & ~rc.silhouette_band(ids, 1) & ~excluded & (ka > 0.05)
    rng = np.random.default_rng(7)
    pick = rng.permutation(np.flatnonzero(keep))[:AO_PIXELS]
    n = normals.reshape(-1, 3)[pick]
    view = dirs.reshape(-1, 3)[pick]
    n = np.where((np.einsum("ij,ij->i", n, view) > 0)[:, None], -n, n)  # the side facing the camera
    g = hit["normal"].reshape(-1, 3)[pick]
    g = np.where((np.einsum("ij,ij->i", g, view) > 0)[:, None], -g, g)
    scale = float(np.linalg.norm(np.ptp(np.concatenate([o.mesh.bounds for o in scene.objects]), axis=0)))
    start = hit["point"].reshape(-1, 3)[pick] + 1e-5 * scale * g
    rays = _cosine_directions(n, AO_RAYS, rng)
    distance = frame.recipe.ambient_occlusion_distance
    t = rc.cast_meshes([(o.mesh.to_trimesh(), o.transform) for o in scene.objects],
                       np.repeat(start, AO_RAYS, axis=0), rays.reshape(-1, 3))["t"].reshape(len(pick), AO_RAYS)
    blocked = np.isfinite(t) if distance is None or not np.isfinite(distance) else t < distance
    a_ref = 1.0 - blocked.mean(axis=1)
    delta = np.abs(a_gpu.reshape(-1)[pick] - a_ref)
    occluded = int((a_ref < 0.8).sum())
    return Measure(f"{delta.mean():.3f}", f"mean |A − Monte Carlo A| = {delta.mean():.4f} at {len(pick)} pixels ({occluded} with "
                   f"A < 0.8; {AO_RAYS} cosine-weighted embree rays each; 90th percentile {np.percentile(delta, 90):.3f})",
                   float(delta.mean()) < 0.03 and occluded > 0)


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


def _uv_gradients(scene, hit):
    """Per pixel, the world gradients ∇u and ∇v (each H×W×3, in the plane of the hit triangle) of the mesh's
    uv map: the dual basis of ∂P/∂u, ∂P/∂v, so that ∇h = ∂h/∂u·∇u + ∂h/∂v·∇v on the surface."""
    grad_u, grad_v = (np.full(hit["object"].shape + (3,), np.nan) for _ in range(2))
    for k, o in enumerate(scene.objects):
        sel = hit["object"] == k
        if not sel.any() or not o.mesh.has_uvs:
            continue
        r = o.mesh.render
        m = np.asarray(o.transform, np.float64)
        tri = r.indices[hit["triangle"][sel]].astype(np.int64)
        p = r.positions[tri].astype(np.float64) @ m[:3, :3].T
        t = r.uvs[tri].astype(np.float64)
        edges = np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]], 1)           # n×2×3
        duv = np.stack([t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]], 1)             # n×2×2: rows (Δu, Δv) per edge
        dp_duv = np.linalg.solve(duv, edges)                                  # rows ∂P/∂u, ∂P/∂v
        gram = np.einsum("nij,nkj->nik", dp_duv, dp_duv)
        dual = np.linalg.solve(gram, dp_duv)                                  # rows ∇u, ∇v
        grad_u[sel], grad_v[sel] = dual[:, 0], dual[:, 1]
    return grad_u, grad_v


def _raised_normals(normal, grad_u, grad_v, height, uv, scale):
    """The normal of the surface P + scale·h(u, v)·N (normal and bump maps describe it; a carved surface has
    the same slope): N − scale·∇h, with h's exact bilinear gradient (reference/surface.py)."""
    g = sf.height_gradient(height, uv)
    n = normal - scale * (g[..., :1] * grad_u + g[..., 1:] * grad_v)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def _relief_turn(normal, grad_u, grad_v, height, uv, scale, reach):
    """How far (degrees) the relief's normal turns from uv to within `reach` texels (per point) in u or v: the
    detail a map cannot place more exactly (central differences one texel apart; a mip-filtered normal map
    averages the normals over the pixel's footprint)."""
    centre = _raised_normals(normal, grad_u, grad_v, height, uv, scale)
    rows, cols = height.shape
    turn = np.zeros(len(uv))
    for fraction in (0.5, 1.0):
        for du, dv in ((1.0 / cols, 0.0), (-1.0 / cols, 0.0), (0.0, 1.0 / rows), (0.0, -1.0 / rows)):
            step = fraction * reach[:, None] * np.array([du, dv])
            other = _raised_normals(normal, grad_u, grad_v, height, uv + step, scale)
            turn = np.maximum(turn, np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", centre, other), -1.0, 1.0))))
    return turn


#: Relief checks: a pixel is "sloped" where the relief's normal leans more than RELIEF_SLOPE_DEG from the mesh's;
#: it agrees where the normal AOV is within RELIEF_TOL_DEG of the oracle's, plus the relief's own turn over one
#: texel there, or over the pixel's footprint for a mip-filtered normal map (_relief_turn).
RELIEF_SLOPE_DEG, RELIEF_TOL_DEG = 8.0, 3.0
#: Fraction of sloped pixels each exact slot must get right; offset limiting (an approximation) is only reported.
RELIEF_MIN_PCT = 90.0
#: What each surface choice is called in the check's sentence, in the demo's column order.
_DETAIL_NAMES = (("vertex-normal", "plain"), ("normal-map", "normal map"), ("bump-map", "bump map"),
                 ("offset-limiting", "offset limiting"), ("parallax", "POM"), ("distance-map", "distance map"))


def _detail_kind(choice) -> str:
    if isinstance(choice, Parallax) and not choice.occlusion:
        return "offset-limiting"
    return choice.slot_name


def _relief(obj, normal_map_height):
    """(height field, its height in the mesh's units, carved?) of the relief an object's surface detail stands
    for; None for the vertex normal, or a normal map whose relief `normal_map_height` does not give."""
    choice = obj.material.surface
    if isinstance(choice, NormalMapped):
        found = normal_map_height(obj) if normal_map_height else None
        return None if found is None else (found[0], found[1], False)
    if isinstance(choice, BumpMap):
        return choice.height, choice.scale, False
    if isinstance(choice, (Parallax, DistanceMapped)):
        return choice.height, choice.depth, True
    return None


def relief_normals(normal_map_height=None) -> Check:
    """Surface detail against the relief it stands for: the normal AOV against the exact normal of the height
    field's surface at the oracle's own hits — raised on the mesh (normal map, bump map: at the mesh's hit and
    uv, with its ∇u, ∇v) or carved into it (parallax, POM, distance map: at the hit of reference/surface.py's
    embree cast of the carved plane with hull semantics; those meshes must be Mesh.plane tiles).
    `normal_map_height(obj)` gives (height field, raised height) of the relief a normal-mapped object's map
    was made from (None: that object is not checked)."""
    def measure(frame, scene) -> Measure:
        hit, _, dirs, _ = _primary_hits(frame, scene)
        ids = hit["object"]
        origins = rc.camera_rays(frame.camera, frame.width, frame.height)[0].reshape(-1, 3)
        normals = _interpolate(scene, hit, "normals").reshape(-1, 3)
        uvs = _interpolate(scene, hit, "uvs")
        grad_u, grad_v = (g.reshape(-1, 3) for g in _uv_gradients(scene, hit))
        gpu = frame.aov("normal").astype(np.float64).reshape(-1, 3)
        dirs = dirs.reshape(-1, 3)
        keep = ~rc.silhouette_band(ids, 1)
        stats = {}
        for k, o in enumerate(scene.objects):
            kind = _detail_kind(o.material.surface)
            relief = _relief(o, normal_map_height)
            pixels = np.flatnonzero(((ids == k) & keep).ravel())
            if len(pixels) == 0 or (relief is None and kind != "vertex-normal"):
                continue
            if relief is None:
                ref, turn = normals[pixels], np.zeros(len(pixels))
            else:
                height, scale, carved = relief
                uv = uvs.reshape(-1, 2)[pixels]
                reach = np.ones(len(pixels))
                if isinstance(o.material.surface, NormalMapped):  # mip-filtered: the normals over the footprint
                    reach = np.clip(np.nan_to_num(_texture_footprint(uvs, height.shape).ravel()[pixels], posinf=1.0), 1.0, None)
                if carved:  # where both see the carved surface (a distance map discards what the oracle misses)
                    size = tuple(np.ptp(np.asarray(o.mesh.vertices, np.float64), axis=0)[[0, 2]])
                    cast = sf.cast_height_field(origins[pixels], dirs[pixels], height, size, scale, "carve", o.transform)
                    found = cast["hit"] & np.isfinite(gpu[pixels]).all(-1)
                    pixels, uv, reach = pixels[found], cast["uv"][found], reach[found]
                frame_at = (normals[pixels], grad_u[pixels], grad_v[pixels], height, uv, scale)
                ref, turn = _raised_normals(*frame_at), _relief_turn(*frame_at, reach)
            front = np.einsum("ij,ij->i", normals[pixels], dirs[pixels]) < 0
            ref = np.where(front[:, None], ref, -ref)  # the AOV normal faces the viewer, as the oracle's must
            angle = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", np.nan_to_num(gpu[pixels]), ref), -1.0, 1.0)))
            tilt = np.degrees(np.arccos(np.clip(np.abs(np.einsum("ij,ij->i", ref, normals[pixels])), -1.0, 1.0)))
            sloped = tilt > RELIEF_SLOPE_DEG
            mine = stats.setdefault(kind, np.zeros(4))
            mine += (int((angle < RELIEF_TOL_DEG + turn)[sloped].sum()), int(sloped.sum()), float(angle.sum()), len(angle))
        parts, ok, worst = [], True, 100.0
        for kind, name in _DETAIL_NAMES:
            if kind not in stats:
                continue
            good, sloped, total_angle, count = stats[kind]
            mean = f"mean {total_angle / max(count, 1):.2f}° over {int(count):,} pixels"
            if kind == "vertex-normal":
                parts.append(f"{name}: {mean}")
                continue
            p = 100.0 * good / max(sloped, 1)
            parts.append(f"{name}: {p:.1f} % of {int(sloped):,} sloped ({mean})")
            if kind != "offset-limiting":
                ok &= sloped > 0 and p >= RELIEF_MIN_PCT
                worst = min(worst, p)
        return Measure(f"{worst:.1f} %", f"normal AOV within {RELIEF_TOL_DEG:g}° + the relief's own turn over a texel (over the "
                       f"pixel's footprint for a mip-filtered normal map) of the exact normal of the raised or carved height "
                       f"field at embree hits, on the pixels where that relief leans over {RELIEF_SLOPE_DEG:g}°: "
                       + "; ".join(parts) + f" (bound {RELIEF_MIN_PCT:g} % for each but offset limiting, an approximation; "
                       "left out: the 1-px silhouette band)", bool(ok))
    return Check("the exact normal of the height field's raised or carved surface at embree hits", measure)


#: Rec. 709 luminance of linear RGB: the hatching tone slot's intensity (techniques/npr/hatching.wgsl).
LUMINANCE = np.array([0.2126, 0.7152, 0.0722])
#: The hatching check: pixels are grouped by object and target darkness in bins of HATCH_BIN; a bin's mean ink
#: may lie HATCH_TOL from its mean target (the tests' flat-patch bound), and strokes, not grey, must draw it:
#: the ink's spread (std) in mid-tone bins at least HATCH_SPREAD (smooth shading's is < 0.03).
HATCH_BIN, HATCH_TOL, HATCH_SPREAD, HATCH_MIN_PIXELS = 0.1, 0.05, 0.1, 40


def _hatching_target(frame, scene):
    """(target darkness 1 − clamp(luminance) H×W, object ids, pixels left out) of numpy Blinn-Phong at embree
    hits, each light weighted by an embree shadow ray where the recipe shadows it; left out: 2-px bands at
    silhouettes, depth steps and creases (where contours and edges draw), the Sobel lines of a recipe with edges
    and a pixel around them, and 2-px bands at shadow edges."""
    camera, w, h = frame.camera, frame.width, frame.height
    origins, dirs, _ = rc.camera_rays(camera, w, h)
    hit = rc.cast_meshes(_render_items(scene), origins, dirs, require_embree=True)
    ids = hit["object"]
    normals, uvs = _interpolate(scene, hit, "normals"), _interpolate(scene, hit, "uvs")
    visible = [sv.visibility_raycast(scene, camera, w, h, i)[0] if frame.recipe.shadow_technique(i) else None
               for i in range(len(scene.lights))]
    target = np.zeros((h, w))
    for k, o in enumerate(scene.objects):
        sel = ids == k
        if not sel.any():
            continue
        mat, n, p, eye = o.material, normals[sel], hit["point"][sel], origins[sel]
        if mat.two_sided:
            n = np.where((np.einsum("ij,ij->i", n, dirs[sel]) > 0)[:, None], -n, n)
        terms = sh.material_terms(mat, uvs[sel])
        unlit = sh.blinn_phong(p, n, eye, mat, [], scene.ambient, terms=terms)
        color = unlit.copy()
        for light, lit in zip(scene.lights, visible):
            term = sh.blinn_phong(p, n, eye, mat, [light], scene.ambient, terms=terms) - unlit
            color += term if lit is None else term * lit[sel][:, None]
        target[sel] = 1.0 - np.clip(color @ LUMINANCE, 0.0, 1.0)
    t = np.where(ids >= 0, hit["t"], 0.0)
    step = np.zeros((h, w), bool)
    for axis in (0, 1):  # a depth step: the second difference a sizeable part of the depth; a crease: normals turn
        curve = np.abs(np.diff(t, 2, axis=axis)) > 0.02 * np.delete(np.delete(t, 0, axis), -1, axis)
        step |= np.pad(curve, ((1, 1), (0, 0)) if axis == 0 else ((0, 0), (1, 1)))
        crease = np.linalg.norm(np.diff(np.nan_to_num(normals), axis=axis), axis=-1) > 0.1
        step |= np.pad(crease, ((0, 1), (0, 0)) if axis == 0 else ((0, 0), (0, 1)))
    left_out = sv.boundary_band(ids, 2) | sv.boundary_band(step, 2) | step | (ids < 0)
    if frame.recipe.npr_edges:  # the Sobel lines drawn over the hatching, and a pixel around them
        line, _ = _sobel_reference(frame, scene)
        left_out |= line | sv.boundary_band(line, 1)
    for lit in visible:
        if lit is not None:
            left_out |= sv.boundary_band(lit, 2)
    return target, ids, left_out


def _hatching_tone(frame, scene) -> Measure:
    """Pen-and-ink hatching (TECHNIQUES.md §17): the frame's ink (1 − luminance: the cards' white paper and black
    ink) averaged over the pixels of one object whose target darkness falls in one bin, against their mean target."""
    target, ids, left_out = _hatching_target(frame, scene)
    ink = 1.0 - frame.color[..., :3].astype(np.float64) @ LUMINANCE
    keep = ~left_out
    bins = np.minimum((target / HATCH_BIN).astype(np.int64), int(1 / HATCH_BIN) - 1)
    errors, spreads, counted = [], [], 0
    for k in np.unique(ids[keep]):
        for b in np.unique(bins[keep & (ids == k)]):
            sel = keep & (ids == k) & (bins == b)
            if sel.sum() < HATCH_MIN_PIXELS:
                continue
            counted += int(sel.sum())
            errors.append(abs(float(ink[sel].mean() - target[sel].mean())))
            if 0.2 <= (b + 0.5) * HATCH_BIN <= 0.8:
                spreads.append(float(ink[sel].std()))
    good = sum(e <= HATCH_TOL for e in errors)
    p = 100.0 * good / max(len(errors), 1)
    spread = float(np.mean(spreads)) if spreads else 0.0
    return Measure(f"{p:.2f} %", f"mean ink within {HATCH_TOL:g} of the mean target darkness (1 − luminance of numpy "
                   f"Blinn-Phong, embree shadow rays) in {good} of {len(errors)} (object, tone ±{HATCH_BIN / 2:g}) groups of "
                   f"{counted:,} pixels (worst {max(errors, default=0):.3f}); strokes: the ink's spread in mid tones "
                   f"{spread:.2f} (≥ {HATCH_SPREAD:g}; left out: 2-px bands at silhouettes, depth steps, creases and "
                   "shadow edges)", bool(errors) and p >= 90.0 and spread >= HATCH_SPREAD)


def combined(*parts: Check) -> Check:
    """Several checks of one frame: every figure, every sentence; met when each is met."""
    def measure(frame, scene) -> Measure:
        found = [c.measure(frame, scene) for c in parts]
        return Measure(" · ".join(m.figure for m in found), "; ".join(m.sentence for m in found), all(m.ok for m in found))
    return Check(" and ".join(c.oracle for c in parts), measure)


#: The checks the cards use.
GEOMETRY = Check("embree ray cast of the scene's triangles (depth and object id per pixel)", _geometry)
NORMALS = Check("the mesh's vertex normals interpolated at embree hit points", _normals)
BLINN_PHONG = Check("numpy Blinn-Phong (the documented formula) at embree hit points", _shading())
UNLIT = Check("numpy diffuse × texture + emissive at embree hit points", _shading(unlit=True))
TOON = Check("numpy toon bands (the documented formula) at embree hit points", _shading(toon=True))
MATERIALS = Check("numpy Blinn-Phong or the material's own toon ramp, with its per-term textures, at embree hit points",
                  _shading(materials=True))
ANTIALIASING = Check("a box filter of 64 ray-cast Blinn-Phong samples per silhouette pixel", _antialiasing)
SOFT_SHADOWS = Check("embree shadow rays to the sun's positions along its documented path", _soft_visibility)
ACCESSIBILITY = Check("a Monte Carlo integral of cosine-weighted embree rays at the oracle's own hit points", _accessibility)
LENS_AND_SHUTTER = Check("ray-cast Blinn-Phong samples over the thin lens / open shutter and the pixel", _lens_and_shutter)
SOBEL_EDGES = Check("scipy's Sobel of the embree depth and normals", _sobel_edges)
CONTOURS = Check("the silhouette edges found in numpy and seen by embree", _contour_measure)
CARTOON = Check("numpy toon bands, the numpy silhouette and scipy's Sobel, each where it applies", _cartoon)
HATCHING = Check("numpy Blinn-Phong's darkness (1 − luminance) at embree hits, shadowed by embree shadow rays",
                 _hatching_tone)
CSG_DEPTH = Check("manifold3d's exact Boolean of the same tree, ray cast by embree", _csg_depth)


def visibility(*, expect_wrong: bool = False, receivers_only: bool = False, csg: bool = False) -> Check:
    """Every light's visibility against embree shadow rays from the oracle's own hit points."""
    oracle = "embree shadow rays from the oracle's own primary hits" + (" (CSG solids as manifold3d Booleans)" if csg else "")
    return Check(oracle, _visibility(expect_wrong, receivers_only, _csg_meshes if csg else None))


# -- absorption (subsurface: depth-map absorption) ------------------------------------------------------------
#: Light-map texels of thickness the transmitted colour may be off by (the tests' p99 bound), and the pixels
#: where a light grazes the surface (|N·L| below this), left out: there the entry depth changes by more than
#: six texels per texel of the map (TECHNIQUES §6b).
ABSORPTION_TEXELS, ABSORPTION_GRAZING = 2.0, 0.16


def _absorption_choices(frame, scene):
    """{object index: its Absorption} as the frame applies them: a material's own, else the frame-wide choice on a
    closed mesh without a subsurface choice of its own (absorption.py's rule, restated)."""
    style = next((o for o in frame.recipe.options if getattr(o, "slot_name", None) == "absorption"), None)
    out = {}
    for i, o in enumerate(scene.objects):
        own = o.material.subsurface
        if own is not None:
            if getattr(own, "slot_name", None) == "absorption":
                out[i] = own
        elif style is not None and getattr(o, "csg", None) is None and o.mesh.is_closed:
            out[i] = style
    return out


def _transmitted(frame, scene, both, gpu) -> Measure:
    """`both`: the card's frame rendered again on a float target, `gpu`: it less the same frame without any
    absorption (the transmitted light alone, H×W×3)."""
    from . import subsurface as ss

    ids = both.aov("object_id")
    chosen = _absorption_choices(frame, scene)
    keep = np.isin(ids, list(chosen)) & ~rc.silhouette_band(ids, 1)
    points = both.aov("position")[keep].astype(np.float64)
    grazing = ss.grazed(scene.lights, points, both.aov("normal")[keep], ABSORPTION_GRAZING)
    size = max(a.map_size for a in chosen.values())
    texel = np.max([ss.map_texel(scene, light, points, size) for light in scene.lights], axis=0)
    ids_kept = ids[keep]
    expected = ss.transmitted_light(scene, points, {i: (a, ids_kept == i) for i, a in chosen.items()})
    sigma = np.array([chosen[i].sigma for i in ids_kept])
    slack = ABSORPTION_TEXELS * texel[:, None] * sigma * expected + 2e-3
    good = (np.abs(gpu[keep] - expected) <= slack).all(axis=1)
    inside = ~grazing
    pct = _pct(good, inside)
    return Measure(f"{pct:.2f} %", f"light through the solids (the frame less the same frame without absorption) within "
                                   f"{ABSORPTION_TEXELS:g} light-map texels of thickness of numpy's Σ radiance · color · "
                                   f"exp(−σ·d), d by embree, on {pct:.2f} % of {int(inside.sum()):,} pixels of "
                                   f"{len(chosen)} absorbing objects (left out: 1-px silhouette band and "
                                   f"{int(grazing.sum()):,} pixels a light grazes)", pct >= 99.0)


def transmitted(difference) -> Check:
    """The light through the solids against embree and numpy; `difference(frame, scene)` -> (the card's frame
    again on a float target, it less the same frame without absorption): the technique renders them (this layer
    does not render)."""
    return Check("embree's path from each shaded point back to where the light enters, through numpy's "
                 "exp(−σ·d) per channel", lambda frame, scene: _transmitted(frame, scene, *difference(frame, scene)))


# -- wrap (techniques/subsurface/wrap.py: the wrap-light and tinted-wrap cards)

def _wrap_of(material, recipe):
    """The Wrap a material is shaded with: its own, else the recipe's frame-wide one (None: neither) — the
    documented rule, read from the slot name so that this module needs nothing of the technique's."""
    if getattr(material.brdf, "slot_name", None) == "wrap":
        return material.brdf
    return next((o for o in recipe.options if getattr(o, "slot_name", None) == "wrap"), None)


def _wrap_shading(frame, scene) -> Measure:
    from . import subsurface

    origins, dirs, _ = rc.camera_rays(frame.camera, frame.width, frame.height)

    def wrapped(obj, points, normals, eyes, terms):
        wrap = _wrap_of(obj.material, frame.recipe)
        return None if wrap is None else subsurface.wrap_shading(points, normals, eyes, obj.material, scene.lights,
                                                                 scene.ambient, wrap, terms=terms)

    ref, ids, minified = shade_rays(scene, origins, dirs, shade_own=wrapped)
    err = np.abs(frame.image_array()[..., :3].astype(np.int64)
                 - np.round(sh.linear_to_srgb(ref) * 255.0).astype(np.int64)).max(-1)
    keep = ~rc.silhouette_band(ids, 1) & ~minified
    pct = _pct(err <= COLOR_TOL_8BIT, keep)
    mean = float(err[keep].mean()) if keep.any() else 0.0
    return Measure(f"{pct:.2f} %", f"8-bit colour within {COLOR_TOL_8BIT}/255 of numpy wrap lighting (Blinn-Phong "
                   f"where no Wrap applies) at embree hits on {pct:.2f} % of {int(keep.sum()):,} pixels (mean "
                   f"{mean:.2f}/255; left out: 1-px silhouette band and {int(minified.sum()):,} minified-texture or near-threshold pixels)",
                   pct >= 99.0)


WRAP = Check("numpy wrap lighting (max(0, N·L + w)/(1 + w) and the scatter tint) at embree hit points", _wrap_shading)


# -- diffusion (techniques/subsurface/diffusion.py: the texture-space diffusion cards)

def _diffusion_light_maps(frame, scene) -> Measure:
    from ..errors import InputError
    from . import subsurface

    good = total = 0
    sums = []
    for i, obj in enumerate(scene.objects):
        try:
            irradiance = frame.aov(f"diffusion_irradiance{i}")
            diffused = frame.aov(f"diffusion_light_map{i}")
        except InputError:  # no light map: the object is not diffused in this frame
            continue
        mask, points, normals = subsurface.texel_surface(obj.mesh, obj.transform, irradiance.shape[0])
        want = subsurface.lambert_irradiance(points, normals, scene.lights)
        err = np.abs(irradiance[..., :3][mask] - want).max(-1)
        good += int((err <= 1e-3 * max(float(want.max()), 1e-6)).sum())
        total += int(mask.sum())
        sums.append(float(diffused[..., :3].sum()) / max(float(irradiance[..., :3][irradiance[..., 3] > 0].sum()), 1e-30))
    if total == 0:
        return Measure("n/a", "no object of this frame has a texture-space diffusion light map", False)
    pct = 100.0 * good / total
    return Measure(f"{pct:.2f} %", f"light-map irradiance within 0.1 % of numpy Σ radiance·max(N·L, 0) at {total:,} texel "
                   f"centres inside uv triangles ({pct:.2f} %); diffused / undiffused light-map total "
                   f"{', '.join(f'{s:.4f}' for s in sums)} (charts' seams and gutters move some light; 0.98–1.01 "
                   "required: the profile's weights sum to 1, so a blur that loses or adds light fails)",
                   pct >= 99.0 and all(0.98 <= s <= 1.01 for s in sums))


DIFFUSION = Check("numpy Lambert irradiance at the mesh's points under each light-map texel (barycentric in uv)",
                  _diffusion_light_maps)
