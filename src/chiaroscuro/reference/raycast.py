"""CPU ray casting oracles: primary rays, analytic intersections, embree mesh casts, silhouette bands.

Conventions (chosen to match the renderer's documented ones, derived here
independently of ``chiaroscuro.math3d`` / ``Camera.pixel_rays``):

- pixel (row i, column j) has its centre at (j + 0.5, i + 0.5); row 0 is the top;
- ``fov_y`` is the full vertical field of view in degrees, aspect = width / height;
- the camera looks from ``eye`` towards ``target``; "up" on screen is the part
  of ``up`` perpendicular to the view direction.

All arrays are float64; per-pixel results are H×W(×3).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.ndimage
import trimesh

MISS = np.inf


# --------------------------------------------------------------------------- camera rays


def camera_basis(eye, target, up):
    """(forward, right, true_up) unit vectors of a look-at camera."""
    eye = np.asarray(eye, np.float64)
    forward = np.asarray(target, np.float64) - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, np.asarray(up, np.float64))
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    return forward, right, true_up


def _screen(width, height):
    """Pixel-centre screen coordinates in [-1, 1]: x right, y up (row 0 at the top)."""
    x = (np.arange(width) + 0.5) / width * 2.0 - 1.0
    y = 1.0 - (np.arange(height) + 0.5) / height * 2.0
    return np.meshgrid(x, y)  # each H×W


def perspective_rays(eye, target, up, fov_y, width, height):
    """Origins (H×W×3, all ``eye``), unit directions (H×W×3) and the view axis (3,)."""
    forward, right, true_up = camera_basis(eye, target, up)
    sx, sy = _screen(width, height)
    tan_half = math.tan(math.radians(fov_y) / 2.0)
    aspect = width / height
    d = forward + (sx * tan_half * aspect)[..., None] * right + (sy * tan_half)[..., None] * true_up
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    origins = np.broadcast_to(np.asarray(eye, np.float64), d.shape).copy()
    return origins, d, forward


def orthographic_rays(eye, target, up, ortho_height, width, height):
    """Parallel rays: origins on the image plane through ``eye``, every direction = the view axis."""
    forward, right, true_up = camera_basis(eye, target, up)
    sx, sy = _screen(width, height)
    half_h = ortho_height / 2.0
    half_w = half_h * width / height
    origins = np.asarray(eye, np.float64) + (sx * half_w)[..., None] * right + (sy * half_h)[..., None] * true_up
    d = np.broadcast_to(forward, origins.shape).copy()
    return origins, d, forward


def camera_rays(camera, width, height):
    """(origins, unit directions, view axis) through the pixel centres of a chiaroscuro Camera.

    Only the camera's plain data is read (its view matrix: rows = camera axes in world, fov_y or
    ortho_height), never its projection code."""
    if tuple(camera.jitter) != (0.0, 0.0):
        raise ValueError("the oracle casts through pixel centres; give it an unjittered camera")
    inv = np.linalg.inv(np.asarray(camera.view, np.float64))
    eye, up, back = inv[:3, 3], inv[:3, 1], inv[:3, 2]
    target = eye - back
    if camera.orthographic:
        return orthographic_rays(eye, target, up, camera.ortho_height, width, height)
    return perspective_rays(eye, target, up, camera.fov_y, width, height)


def view_depth(origins, dirs, t, forward, eye):
    """Distance along the view axis of the points origins + t·dirs (inf where t is inf)."""
    with np.errstate(invalid="ignore"):
        p = origins + np.where(np.isfinite(t), t, 0.0)[..., None] * dirs
        depth = (p - np.asarray(eye, np.float64)) @ forward
    return np.where(np.isfinite(t), depth, np.inf)


# --------------------------------------------------------------------------- analytic intersections


def ray_sphere(origins, dirs, center, radius):
    """Nearest positive t of origins + t·dirs on a sphere (inf on a miss); dirs need not be unit."""
    oc = origins - np.asarray(center, np.float64)
    a = np.einsum("...i,...i", dirs, dirs)
    b = np.einsum("...i,...i", oc, dirs)
    c = np.einsum("...i,...i", oc, oc) - radius * radius
    disc = b * b - a * c
    hit = disc >= 0.0
    root = np.sqrt(np.where(hit, disc, 0.0))
    # Numerically stable pair of roots (Numerical Recipes): q = -(b + sign(b)·root).
    q = -(b + np.copysign(root, b))
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1 = q / a, c / q
    lo, hi = np.minimum(t0, t1), np.maximum(t0, t1)
    t = np.where(lo > 0.0, lo, np.where(hi > 0.0, hi, np.inf))
    return np.where(hit, t, np.inf)


def ray_ellipsoid(origins, dirs, model):
    """A unit sphere placed by the 4×4 ``model`` matrix (any affine transform).

    Returns (t, world point, world unit normal); the normal is the object-space
    radial direction carried by the inverse transpose of the 3×3 part.
    """
    model = np.asarray(model, np.float64)
    inv = np.linalg.inv(model)
    o_obj = origins @ inv[:3, :3].T + inv[:3, 3]
    d_obj = dirs @ inv[:3, :3].T
    t = ray_sphere(o_obj, d_obj, (0.0, 0.0, 0.0), 1.0)  # the same t parametrises the world ray
    finite = np.isfinite(t)
    tt = np.where(finite, t, 0.0)[..., None]
    p_obj = o_obj + tt * d_obj
    point = origins + tt * dirs
    normal = p_obj @ inv[:3, :3]  # (M^-T · n)ᵀ = nᵀ · M^-1 for row vectors
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    point[~finite] = np.nan
    normal[~finite] = np.nan
    return t, point, normal


def ray_plane(origins, dirs, point, normal, axes=None, half_extents=None):
    """t of the ray on the plane through ``point`` with ``normal`` (inf when parallel or behind).

    With ``axes`` (two in-plane unit vectors) and ``half_extents`` the plane is
    the rectangle |(p − point)·axes[k]| ≤ half_extents[k].
    """
    point = np.asarray(point, np.float64)
    normal = np.asarray(normal, np.float64)
    denom = dirs @ normal
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((point - origins) @ normal) / denom
    t = np.where(np.isfinite(t) & (t > 0.0), t, np.inf)
    if axes is not None:
        p = origins + np.where(np.isfinite(t), t, 0.0)[..., None] * dirs - point
        for axis, half in zip(axes, half_extents):
            t = np.where(np.abs(p @ np.asarray(axis, np.float64)) <= half, t, np.inf)
    return t


def nearest(*ts):
    """(t, index) of the nearest of several H×W hit-distance arrays; index −1 where all miss."""
    stack = np.stack(ts)
    index = np.argmin(stack, axis=0)
    t = np.take_along_axis(stack, index[None], 0)[0]
    return t, np.where(np.isfinite(t), index, -1)


# --------------------------------------------------------------------------- mesh ray casting (embree)


def have_embree() -> bool:
    return bool(trimesh.ray.has_embree)


def cast_meshes(items, origins, dirs, require_embree=False):
    """First hit of each ray on a list of (trimesh.Trimesh, 4×4 transform).

    Returns a dict of per-ray arrays shaped like ``origins[..., 0]``:
    ``t`` (distance in units of |dir|, inf on a miss), ``object`` (index into
    ``items``, −1 on a miss), ``point`` (world, NaN on a miss), ``normal``
    (geometric unit normal of the hit triangle, world, NaN on a miss) and
    ``triangle`` (face index within its object, −1 on a miss).

    Embree (float32) picks the triangle; the distance is then recomputed in
    float64 from that triangle's plane, so ``t`` is exact for the chosen face.
    """
    if require_embree and not have_embree():
        raise RuntimeError("embree (embreex) is not importable; it is a chiaroscuro dependency")
    shape = origins.shape[:-1]
    o = np.asarray(origins, np.float64).reshape(-1, 3)
    d = np.asarray(dirs, np.float64).reshape(-1, 3)

    vertices, faces, owner, local = [], [], [], []
    offset = 0
    for k, (mesh, transform) in enumerate(items):
        m = np.asarray(transform, np.float64)
        v = np.asarray(mesh.vertices, np.float64) @ m[:3, :3].T + m[:3, 3]
        f = np.asarray(mesh.faces, np.int64)
        vertices.append(v)
        faces.append(f + offset)
        owner.append(np.full(len(f), k))
        local.append(np.arange(len(f)))
        offset += len(v)
    vertices = np.concatenate(vertices)
    faces = np.concatenate(faces)
    owner = np.concatenate(owner)
    local = np.concatenate(local)
    combined = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)

    if have_embree():
        from trimesh.ray.ray_pyembree import RayMeshIntersector
    else:
        from trimesh.ray.ray_triangle import RayMeshIntersector
    tri = np.asarray(RayMeshIntersector(combined).intersects_first(o, d), np.int64)

    hit = tri >= 0
    n = len(o)
    t = np.full(n, np.inf)
    obj = np.full(n, -1, np.int64)
    point = np.full((n, 3), np.nan)
    normal = np.full((n, 3), np.nan)
    local_tri = np.full(n, -1, np.int64)
    if hit.any():
        corners = vertices[faces[tri[hit]]]
        fn = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        fn /= np.linalg.norm(fn, axis=1, keepdims=True)
        th = np.einsum("ij,ij->i", corners[:, 0] - o[hit], fn) / np.einsum("ij,ij->i", d[hit], fn)
        t[hit] = th
        obj[hit] = owner[tri[hit]]
        local_tri[hit] = local[tri[hit]]
        point[hit] = o[hit] + th[:, None] * d[hit]
        normal[hit] = fn
    return {
        "t": t.reshape(shape), "object": obj.reshape(shape), "point": point.reshape(shape + (3,)),
        "normal": normal.reshape(shape + (3,)), "triangle": local_tri.reshape(shape),
    }


# --------------------------------------------------------------------------- silhouette band


def silhouette_band(mask_or_ids, width: int = 1) -> np.ndarray:
    """H×W bool: pixels within ``width`` px (8-neighbourhood) of a change of object id / coverage.

    Accepts a bool coverage mask or an integer id image (−1 = empty); both
    pixels on either side of a change are in the band.
    """
    labels = np.asarray(mask_or_ids)
    if labels.dtype == bool:
        labels = labels.astype(np.int64)
    size = 2 * int(width) + 1
    hi = scipy.ndimage.maximum_filter(labels, size=size, mode="nearest")
    lo = scipy.ndimage.minimum_filter(labels, size=size, mode="nearest")
    return hi != lo


def interpolate_at_hits(positions, indices, transform, origins, dirs, values):
    """Per-vertex `values` (V×k) of one triangle mesh (model-space `positions` V×3, `indices` flat or F×3,
    placed by `transform`), interpolated barycentrically at the first hit of each ray (N×3 origins and
    directions) on it, as a rasteriser interpolates vertex attributes; NaN rows where a ray misses."""
    faces = np.asarray(indices, np.int64).reshape(-1, 3)
    mesh = trimesh.Trimesh(np.asarray(positions, np.float64), faces, process=False)
    hit = cast_meshes([(mesh, transform)], origins, dirs)
    m = np.asarray(transform, np.float64)
    world = np.asarray(positions, np.float64) @ m[:3, :3].T + m[:3, 3]
    values = np.asarray(values, np.float64).reshape(len(world), -1)
    out = np.full((len(origins), values.shape[1]), np.nan)
    ok = hit["triangle"] >= 0
    tri = faces[hit["triangle"][ok]]
    a, b, c = world[tri[:, 0]], world[tri[:, 1]], world[tri[:, 2]]
    p = hit["point"][ok]
    n = np.cross(b - a, c - a)
    area = np.einsum("ij,ij->i", n, n)
    wa = np.einsum("ij,ij->i", np.cross(c - b, p - b), n) / area
    wb = np.einsum("ij,ij->i", np.cross(a - c, p - c), n) / area
    out[ok] = wa[:, None] * values[tri[:, 0]] + wb[:, None] * values[tri[:, 1]] + (1 - wa - wb)[:, None] * values[tri[:, 2]]
    return out
