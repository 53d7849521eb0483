"""The real geometry surface detail describes: height-mapped planes, their ray hits, analytic height fields.

Conventions (the renderer's, read from scene/mesh.py's ``Mesh.plane`` and the issue-10 brief, not from any
surface slot's code):

- the base plane is ``Mesh.plane((sx, sz))``: y = 0, normal +y, u along +x and v along −z, uv in [0, 1]²;
- a height field is an H×W array in [0, 1]; row 0 is the TOP of the image (v near 1): texel (j, i) has its
  centre at u = (i + 0.5)/W, v = 1 − (j + 0.5)/H; between centres h is bilinear, wrapping (tiling) in u and v;
- ``mode="raise"``: the surface is at y = h·depth (the geometry a normal or bump map describes);
  ``mode="carve"``: at y = −(1 − h)·depth (parallax occlusion and distance maps trace *into* the plane,
  which is the top of the volume: h = 1 touches it, h = 0 is ``depth`` below).

Both modes share one tangent space (u, v, z) in which the surface is z = h(u, v) and the hull top is z = 1
(raise: y = depth; carve: the base plane).  It is an affine image of the plane's model space, so a ray's
parameter t is the same in world, model and tangent space, and every hit is found there.

Hits are exact on the bilinear surface: embree picks the first hit on a triangulated copy of it
(``displaced_plane``) and the hit is then refined on the bilinear surface itself by dense search and bisection
(``exact_height_field_hit``) in a bracket around the triangle hit as wide as the triangulation's error bound.
"""

from __future__ import annotations

import math

import numpy as np
import trimesh

from . import raycast as rc
from ..errors import InputError
from ..gpu.state import FAR_DEPTH, NEAR_DEPTH

MODES = ("raise", "carve")
#: Triangles a displaced plane may have (the scene meshes' own budget, scene/mesh.py MAX_PRIMITIVE_TRIANGLES).
MAX_TRIANGLES = 1 << 24
#: Grid subdivisions per texel and axis of ``displaced_plane`` by default (texel centres and texel edges).
DEFAULT_RESOLUTION = 2


# --------------------------------------------------------------------------- the height field


def _height_field(height) -> np.ndarray:
    """The H×W float64 copy of a height field, or one sentence saying what is wrong with it."""
    try:
        h = np.asarray(height, np.float64)
    except (TypeError, ValueError):
        raise InputError(f"a height field must be an H×W array of numbers in [0, 1], got {type(height).__name__}") from None
    if h.ndim != 2 or min(h.shape) < 1:
        raise InputError(f"a height field must be an H×W array (two dimensions), got shape {h.shape}")
    if not np.isfinite(h).all():
        raise InputError(f"a height field must be finite; this one has {int((~np.isfinite(h)).sum())} NaN or infinite texels")
    if h.min() < 0.0 or h.max() > 1.0:
        raise InputError(f"a height field's values must lie in [0, 1], got {h.min():g} .. {h.max():g}; divide by its maximum")
    return h


def texel_centres(shape) -> np.ndarray:
    """H×W×2: the uv of every texel centre of an H×W image (row 0 at the top, v = 1 − (j + 0.5)/H)."""
    rows, cols = int(shape[0]), int(shape[1])
    u = (np.arange(cols) + 0.5) / cols
    v = 1.0 - (np.arange(rows) + 0.5) / rows
    return np.stack(np.meshgrid(u, v), -1)


def _cells(h, uv):
    """Continuous texel coordinates (x along columns, y along rows) of uv: texel centres at integers."""
    rows, cols = h.shape
    uv = np.asarray(uv, np.float64)
    return uv[..., 0] * cols - 0.5, (1.0 - uv[..., 1]) * rows - 0.5


def _corners(h, x0, y0):
    """The four texels (h00, h01, h10, h11) of the cell whose top-left centre is (x0, y0), wrapped."""
    rows, cols = h.shape
    i0, j0 = np.mod(x0, cols).astype(np.int64), np.mod(y0, rows).astype(np.int64)
    i1, j1 = np.mod(i0 + 1, cols), np.mod(j0 + 1, rows)
    return h[j0, i0], h[j0, i1], h[j1, i0], h[j1, i1]


def height_at(height, uv) -> np.ndarray:
    """h at uv (…×2 -> …): bilinear between texel centres, wrapping in u and v."""
    h = _height_field(height)
    x, y = _cells(h, uv)
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = x - x0, y - y0
    h00, h01, h10, h11 = _corners(h, x0, y0)
    return (1 - fx) * (1 - fy) * h00 + fx * (1 - fy) * h01 + (1 - fx) * fy * h10 + fx * fy * h11


def height_gradient(height, uv) -> np.ndarray:
    """(∂h/∂u, ∂h/∂v) at uv (…×2 -> …×2) of the bilinear surface; on the creases through texel centres, where
    it is undefined, the mean of the two one-sided derivatives."""
    h = _height_field(height)
    rows, cols = h.shape
    x, y = _cells(h, uv)
    xf, yf = np.floor(x), np.floor(y)

    def along_x(x0):  # ∂h/∂x in the cell starting at column x0 (continuous across rows, so floor(y) serves)
        fy = y - yf
        h00, h01, h10, h11 = _corners(h, x0, yf)
        return (1 - fy) * (h01 - h00) + fy * (h11 - h10)

    def along_y(y0):
        fx = x - xf
        h00, h01, h10, h11 = _corners(h, xf, y0)
        return (1 - fx) * (h10 - h00) + fx * (h11 - h01)

    # floor(x) and ceil(x) − 1 are the same cell except on a crease, where they are its two sides.
    dx = 0.5 * (along_x(xf) + along_x(np.ceil(x) - 1))
    dy = 0.5 * (along_y(yf) + along_y(np.ceil(y) - 1))
    return np.stack([dx * cols, -dy * rows], -1)  # y (rows) runs against v


def height_function(height):
    """h(u, v) of a height field as a callable (the form ``exact_height_field_hit`` takes)."""
    h = _height_field(height)
    return lambda u, v: height_at(h, np.stack(np.broadcast_arrays(u, v), -1))


# --------------------------------------------------------------------------- analytic height fields


def analytic_sines(waves, offset: float = 0.5):
    """A sum-of-sines height field and its exact gradient: h(u, v) = offset + Σ a·sin(2π(ku·u + kv·v) + φ).

    ``waves`` is a list of (a, ku, kv, φ); integer ku, kv make it tile like a texture.  Returns the callables
    (h(u, v) -> …, grad(u, v) -> …×2 of (∂h/∂u, ∂h/∂v)); h stays in [0, 1] (offset ± Σ|a| is checked)."""
    try:
        table = np.asarray(waves, np.float64).reshape(-1, 4)
    except (TypeError, ValueError):
        raise InputError("analytic_sines takes a list of waves (amplitude, ku, kv, phase), four numbers each") from None
    if not np.isfinite(table).all() or not math.isfinite(offset):
        raise InputError("analytic_sines: every amplitude, frequency, phase and the offset must be finite")
    reach = float(np.abs(table[:, 0]).sum())
    if offset - reach < 0.0 or offset + reach > 1.0:
        raise InputError(f"analytic_sines: offset {offset:g} ± Σ|amplitude| {reach:g} leaves [0, 1]; use smaller amplitudes")
    a, ku, kv, phase = table.T

    def argument(u, v):
        u, v = np.broadcast_arrays(np.asarray(u, np.float64), np.asarray(v, np.float64))
        return 2.0 * np.pi * (u[..., None] * ku + v[..., None] * kv) + phase

    def h(u, v):
        return offset + (a * np.sin(argument(u, v))).sum(-1)

    def grad(u, v):
        c = a * np.cos(argument(u, v)) * 2.0 * np.pi
        return np.stack([(c * ku).sum(-1), (c * kv).sum(-1)], -1)

    return h, grad


# --------------------------------------------------------------------------- the plane's tangent space


def _size(size):
    try:
        s = np.asarray(size, np.float64).reshape(-1)
    except (TypeError, ValueError):
        s = np.zeros(0)
    if s.shape != (2,) or not np.isfinite(s).all() or (s <= 0).any():
        raise InputError(f"a plane size must be two positive numbers (sx, sz), got {size!r}")
    return s


def _depth(depth):
    if isinstance(depth, bool) or not isinstance(depth, (int, float, np.integer, np.floating)) \
            or not math.isfinite(depth) or depth <= 0:
        raise InputError(f"a displacement depth must be a positive number of world units, got {depth!r}")
    return float(depth)


def _mode(mode):
    if mode not in MODES:
        raise InputError(f"a height field's mode must be one of {', '.join(MODES)}, got {mode!r}")
    return mode


def _transform(transform):
    m = np.asarray(transform, np.float64)
    if m.shape != (4, 4) or not np.isfinite(m).all() or abs(np.linalg.det(m[:3, :3])) < 1e-12:
        raise InputError("a plane's transform must be an invertible 4×4 matrix")
    return m


def tangent_from_model(size, depth, mode) -> np.ndarray:
    """4×4 affine map of the plane's model space (x, y, z) to tangent space (u, v, z), where the surface is
    z = h(u, v) and the hull top is z = 1: u = x/sx + ½, v = ½ − z/sz, z = y/depth (+ 1 when carving)."""
    sx, sz = _size(size)
    depth = _depth(depth)
    m = np.zeros((4, 4))
    m[0, 0], m[0, 3] = 1.0 / sx, 0.5
    m[1, 2], m[1, 3] = -1.0 / sz, 0.5
    m[2, 1], m[2, 3] = 1.0 / depth, (1.0 if _mode(mode) == "carve" else 0.0)
    m[3, 3] = 1.0
    return m


def _normals(height, uv, world_to_tangent):
    """World unit normals of the surface z = h(u, v) at uv: the tangent-space gradient of z − h carried back."""
    g = height_gradient(height, uv)
    grad = np.concatenate([-g, np.ones(g.shape[:-1] + (1,))], -1)
    n = grad @ world_to_tangent[:3, :3]  # ∇_world = Jᵀ ∇_tangent, J = ∂(tangent)/∂(world)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def _resolution(resolution):
    if resolution is None:
        return DEFAULT_RESOLUTION
    if isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer)) or resolution < 2 or resolution % 2:
        raise InputError(f"a displaced plane's resolution must be an even number of vertices per texel (2, 4, …) so that "
                         f"texel centres, the creases of the bilinear surface, lie on mesh edges; got {resolution!r}")
    return int(resolution)


def displaced_plane(height, size=(1.0, 1.0), depth: float = 0.1, mode: str = "raise", resolution=None,
                    transform=np.eye(4)) -> trimesh.Trimesh:
    """The height field's surface as a dense triangle grid, placed by ``transform`` (model -> world).

    ``resolution`` (even, default 2): grid vertices per texel and axis, on texel centres and texel edges and
    the plane's border.  Vertex normals are the exact normals of the bilinear surface (the mean of the two
    sides on a crease); ``vertex_attributes["uv"]`` holds each vertex's uv.  Triangles wind counter-clockwise
    seen from +y, split like ``Mesh.plane``'s; between vertices the grid departs from the bilinear surface by
    at most ``triangulation_error`` (in units of depth)."""
    h = _height_field(height)
    res = _resolution(resolution)
    rows, cols = h.shape
    nu, nv = res * cols, res * rows
    if 2 * nu * nv > MAX_TRIANGLES:
        raise InputError(f"a displaced plane of {nu} × {nv} quads is over the {MAX_TRIANGLES:,}-triangle budget; "
                         "use a smaller height field or resolution")
    model = _transform(transform)
    to_tangent = tangent_from_model(size, depth, mode)
    i, j = np.meshgrid(np.arange(nv + 1), np.arange(nu + 1), indexing="ij")  # i along v, j along u
    uv = np.stack([j / nu, i / nv], -1).reshape(-1, 2)
    uvz = np.concatenate([uv, height_at(h, uv)[:, None], np.ones((len(uv), 1))], 1)
    local = uvz @ np.linalg.inv(to_tangent).T
    world = local[:, :3] @ model[:3, :3].T + model[:3, 3]
    normals = _normals(h, uv, to_tangent @ np.linalg.inv(model))
    row = nu + 1
    a = (i[:-1, :-1] * row + j[:-1, :-1]).ravel()  # (u0, v0), as Mesh.plane
    b, c, d = a + 1, a + row + 1, a + row
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    mesh = trimesh.Trimesh(world, faces, vertex_normals=normals, process=False)
    mesh.vertex_attributes["uv"] = uv
    return mesh


def triangulation_error(height, resolution=None) -> float:
    """Largest height difference (units of depth: tangent z) between ``displaced_plane``'s grid and the
    bilinear surface: linear on each triangle, the surface deviates only by its twist term c·fx·fy, at most
    |c|/(4·res²) over a sub-square's diagonal, c = h00 − h01 − h10 + h11 (even res: creases lie on edges)."""
    h = _height_field(height)
    twist = h - np.roll(h, -1, 1) - np.roll(h, -1, 0) + np.roll(np.roll(h, -1, 0), -1, 1)
    return float(np.abs(twist).max()) / (4.0 * _resolution(resolution) ** 2)


def scene_mesh(displaced: trimesh.Trimesh, name: str = "displaced plane"):
    """A ``displaced_plane`` as a chiaroscuro Mesh (its positions, exact normals and uvs) to render plainly."""
    from ..scene.mesh import Mesh

    return Mesh(displaced.vertices, displaced.faces, displaced.vertex_normals, displaced.vertex_attributes["uv"], name=name)


# --------------------------------------------------------------------------- exact hits in tangent space


#: Samples × rays evaluated at once by the dense search (bounds its memory to a few hundred MB).
_CHUNK = 1 << 21


def exact_height_field_hit(origin_uvz, dir_uvz, height_fn, t_min=0.0, t_max=None, samples: int = 2048,
                           iterations: int = 60) -> np.ndarray:
    """First t ≥ t_min with z(t) ≤ h(u(t), v(t)) of the rays origin + t·dir in tangent space (…×3 each; inf
    where there is none before t_max), by a dense search of ``samples`` steps and bisection of the first step
    that crosses (TECHNIQUES §12's oracle; features thinner than a step can be stepped over).

    ``height_fn(u, v)`` must stay in [0, 1]; t_max defaults to where the ray leaves the slab 0 ≤ z ≤ 1
    (below z = 0 every ray has hit), and must be given for rays parallel to it."""
    o = np.asarray(origin_uvz, np.float64)
    d = np.asarray(dir_uvz, np.float64)
    shape = np.broadcast_shapes(o.shape, d.shape)[:-1]
    o = np.broadcast_to(o, shape + (3,)).reshape(-1, 3)
    d = np.broadcast_to(d, shape + (3,)).reshape(-1, 3)
    lo = np.broadcast_to(np.asarray(t_min, np.float64), shape).reshape(-1).copy()
    with np.errstate(divide="ignore", invalid="ignore"):
        to_top, to_floor = (1.0 - o[:, 2]) / d[:, 2], -o[:, 2] / d[:, 2]
    if t_max is None:
        if ((d[:, 2] == 0) & (o[:, 2] < 1.0)).any():
            raise InputError("exact_height_field_hit: give t_max for rays parallel to the base plane")
        # hi ≥ lo: a ray that starts below the surface is still looked at (its hit is t_min).
        hi = np.maximum(np.where(d[:, 2] < 0, to_floor, np.where(d[:, 2] > 0, to_top, -np.inf)), lo)
    else:
        hi = np.broadcast_to(np.asarray(t_max, np.float64), shape).reshape(-1).copy()
    # Above the hull top (z > 1) nothing can be hit: start where the ray comes down to it.
    lo = np.where((o[:, 2] > 1.0) & (d[:, 2] < 0), np.maximum(lo, to_top), lo)

    def below(t, rows):  # z(t) ≤ h at the points of rays `rows` (n) at parameters t (n×k)
        p = o[rows, None] + t[..., None] * d[rows, None]
        return p[..., 2] <= height_fn(p[..., 0], p[..., 1])

    t_hit = np.full(len(o), np.inf)
    todo = np.flatnonzero(hi >= lo)
    step = max(1, _CHUNK // (samples + 1))
    for start in range(0, len(todo), step):
        rows = todo[start:start + step]
        ts = lo[rows, None] + (hi[rows] - lo[rows])[:, None] * np.linspace(0.0, 1.0, samples + 1)
        inside = below(ts, rows)
        found = inside.any(1)
        first = inside.argmax(1)
        at_start = found & (first == 0)
        t_hit[rows[at_start]] = lo[rows[at_start]]
        sel = found & (first > 0)
        a = ts[sel, first[sel] - 1]
        b = ts[sel, first[sel]]
        r = rows[sel]
        for _ in range(iterations):
            mid = 0.5 * (a + b)
            inside_mid = below(mid[:, None], r)[:, 0]
            b = np.where(inside_mid, mid, b)
            a = np.where(inside_mid, a, mid)
        t_hit[r] = b
    return t_hit.reshape(shape)


# --------------------------------------------------------------------------- ray casts against the displaced plane


def _extent(uv):
    """Where uv (…×2) lies on the plane, borders included."""
    return np.all((uv >= 0.0) & (uv <= 1.0), -1)


def cast_height_field(origins, dirs, height, plane_size, depth, mode="carve", transform=np.eye(4), hull=None,
                      resolution=None, refine: bool = True) -> dict:
    """First hits of world rays (…×3 origins and directions) on the height-mapped plane.

    Returns per-ray arrays: "hit" (bool), "t" (inf on a miss), "position" (world), "uv" (of the hit's foot point
    on the base plane), "height" (h there), "normal" (world unit normal of the bilinear surface), "entry_uv"
    (uv where the ray comes down through the hull top z = 1 inside the plane: the base plane when carving,
    y = depth when raising; NaN elsewhere), "refined" (the exact refinement found the crossing; False: the
    triangle hit is kept).  Where a ray misses: NaN, t = inf, hit and refined False.

    ``hull`` (default: True when carving) gives the GPU's semantics for traced detail: a hit counts only when the
    ray first came down through the hull top inside the plane (the base plane's fragments are the only ones
    drawn; the carved volume has open sides).  Without it (raise: the displaced mesh drawn plainly) a ray may
    also reach the surface from the side.  ``resolution``: of the triangle grid embree casts against."""
    h = _height_field(height)
    model = _transform(transform)
    to_tangent = tangent_from_model(plane_size, depth, mode) @ np.linalg.inv(model)  # world -> tangent
    hull = (mode == "carve") if hull is None else bool(hull)
    origins = np.asarray(origins, np.float64)
    dirs = np.asarray(dirs, np.float64)
    o = origins @ to_tangent[:3, :3].T + to_tangent[:3, 3]
    d = dirs @ to_tangent[:3, :3].T

    with np.errstate(divide="ignore", invalid="ignore"):
        t_entry = np.where((d[..., 2] < 0) & (o[..., 2] >= 1.0), (1.0 - o[..., 2]) / d[..., 2], np.nan)
    entry_uv = o[..., :2] + t_entry[..., None] * d[..., :2]
    entry_uv[~_extent(np.nan_to_num(entry_uv, nan=-1.0))] = np.nan

    mesh = displaced_plane(h, plane_size, depth, mode, resolution)
    t = rc.cast_meshes([(mesh, model)], origins, dirs, require_embree=True)["t"]
    refined = np.zeros(t.shape, bool)
    if refine:
        t, refined = _refine(h, o, d, t, triangulation_error(h, resolution))
    foot = o[..., :2] + np.where(np.isfinite(t), t, 0.0)[..., None] * d[..., :2]
    hit = np.isfinite(t) & _extent(foot)
    if hull:
        hit &= np.isfinite(entry_uv[..., 0])

    nan3 = np.full(origins.shape, np.nan)
    uv = np.where(hit[..., None], foot, np.nan)
    safe_uv = np.nan_to_num(uv)
    return {
        "hit": hit,
        "t": np.where(hit, t, np.inf),
        "position": np.where(hit[..., None], origins + np.where(hit, t, 0.0)[..., None] * dirs, nan3),
        "uv": uv,
        "height": np.where(hit, height_at(h, safe_uv), np.nan),
        "normal": np.where(hit[..., None], _normals(h, safe_uv, to_tangent), nan3),
        "entry_uv": entry_uv,
        "refined": refined & hit,
    }


def _refine(h, o, d, t_mesh, error, widenings: int = 3, samples: int = 16):
    """Triangle-grid hits (parameter t_mesh) moved onto the bilinear surface: the first crossing of z = h in
    a bracket around t_mesh as wide as the grid's height error allows (widened ×4 up to ``widenings`` times
    where it holds none; such rays keep t_mesh).  Returns (t, refined)."""
    height_fn = height_function(h)
    shape = t_mesh.shape
    o, d, t_mesh = o.reshape(-1, 3), d.reshape(-1, 3), t_mesh.reshape(-1)
    t = t_mesh.copy()
    refined = np.zeros(t.shape, bool)
    # The ray moves |dz| in z per unit t: the grid's error, in z, is crossed within error/|dz| of t_mesh; the
    # slope of h can stretch that, which the widenings cover.  1e-9: room for float round-off of embree's t.
    with np.errstate(divide="ignore"):
        half = (4.0 * error + 1e-9) / np.abs(d[:, 2])
    for _ in range(widenings + 1):
        rows = np.flatnonzero(np.isfinite(t_mesh) & ~refined)
        if len(rows) == 0:
            break
        lo = np.maximum(t_mesh[rows] - half[rows], 0.0)
        hi = t_mesh[rows] + half[rows]
        p_lo = o[rows] + lo[:, None] * d[rows]
        above = p_lo[:, 2] > height_fn(p_lo[:, 0], p_lo[:, 1])  # the bracket starts on the near side
        found = exact_height_field_hit(o[rows], d[rows], height_fn, lo, hi, samples=samples)
        ok = above & np.isfinite(found)
        t[rows[ok]] = found[ok]
        refined[rows[ok]] = True
        half = half * 4.0
    return t.reshape(shape), refined.reshape(shape)


# --------------------------------------------------------------------------- per-pixel hits of a camera


def depth_buffer_value(camera, distance) -> np.ndarray:
    """The renderer's depth-buffer value of points at view-axis ``distance``: the documented projections
    (TECHNIQUES §3: z_ndc = f/(f − n)·(1 − n/d), P-infinity 1 − n/d, orthographic (d − n)/(f − n), each scaled
    by 1 − far_epsilon in perspective) laid onto reversed-Z, NEAR_DEPTH at the near plane and FAR_DEPTH at the
    far one or infinity (gpu/state.py).  FAR_DEPTH where distance is inf.  The camera's near/far are used as
    they are: give a ``fit_to_scene`` camera already fitted (``camera.fitted_to(bounds, aspect)``)."""
    d = np.asarray(distance, np.float64)
    near = float(camera.near)
    far = camera.far if camera.far is not None else math.inf
    with np.errstate(divide="ignore", invalid="ignore"):
        if camera.orthographic:
            far = far if math.isfinite(far) else 1e4  # scene/camera.py: an orthographic camera's far default
            z = (d - near) / (far - near)
        elif math.isinf(far):
            z = (1.0 - camera.far_epsilon) * (1.0 - near / d)
        else:
            z = (1.0 - camera.far_epsilon) * far / (far - near) * (1.0 - near / d)
    z = np.where(np.isfinite(d), z, 1.0)
    return NEAR_DEPTH + (FAR_DEPTH - NEAR_DEPTH) * z


def height_field_hits(camera, width: int, height: int, plane_size, height_map, depth, mode="carve",
                      transform=np.eye(4), **options) -> dict:
    """Per-pixel (H×W) first hits on the height-mapped plane of rays through the pixel centres of ``camera``
    (reference/raycast.camera_rays): the arrays of ``cast_height_field`` (``options``: hull, resolution,
    refine), plus "distance" (view-axis distance, as Frame.depth; inf on a miss) and "depth" (the
    depth-buffer value, as Frame.depth_ndc; FAR_DEPTH on a miss)."""
    origins, dirs, forward = rc.camera_rays(camera, width, height)
    hits = cast_height_field(origins, dirs, height_map, plane_size, depth, mode, transform, **options)
    eye = np.linalg.inv(np.asarray(camera.view, np.float64))[:3, 3]
    if camera.orthographic:  # parallel rays start on the image plane through the eye
        eye = origins
    with np.errstate(invalid="ignore"):
        distance = np.where(hits["hit"], (np.nan_to_num(hits["position"]) - eye) @ forward, np.inf)
    hits["distance"] = distance
    hits["depth"] = depth_buffer_value(camera, distance)
    return hits
