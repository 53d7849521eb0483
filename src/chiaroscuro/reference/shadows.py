"""Shadow oracle: which visible points see a light, by embree ray casting (TECHNIQUES.md §0.3).

The oracle finds its OWN primary hit points (rays through pixel centres from
the camera's eye, built from the view matrix by hand — not from
chiaroscuro's projection code), then casts one visibility ray from each hit
point, offset by 1e-4 along the normal facing the camera, to the light:

- point and spot lights: the segment to the light position (occluded iff a
  surface is hit before the light);
- directional lights: the ray against the light's direction (occluded iff
  anything is hit).

    visible, covered, points, normals, ids = visibility_raycast(scene, camera, w, h, light_index)
    band = boundary_band(mask, width)        # pixels within `width` px of a change of `mask`

`meshes` ({object index: trimesh in that object's model space}) replaces some objects' meshes, e.g.
a CSG object's stand-in box by the exact Boolean mesh of its tree (tests/csg/oracle.boolean_mesh).

`texel_band` is for shadow maps: pixels whose visibility changes when the
hit point moves by a given world distance across the light's rays (the
resolution of the light's depth image).
"""

from __future__ import annotations

import numpy as np

from . import raycast as rc

#: Visibility rays start this far off the surface, along the normal that faces the camera.
SURFACE_OFFSET = 1e-4


def _items(scene, meshes=None):
    meshes = meshes or {}
    return [(meshes[i] if i in meshes else o.mesh.to_trimesh(), o.transform) for i, o in enumerate(scene.objects)]


def sun_direction(elevation, azimuth, t):
    """Unit vectors towards the sun at path times t (occlusion intervals' SunPath, from its documented
    definition: at t = 0 due east, at t = 1/2 the noon direction at `elevation`, the path turned by
    `azimuth` about y), numpy only."""
    e, a = np.radians(elevation), np.radians(azimuth)
    east = np.array([np.cos(a), 0.0, -np.sin(a)])
    noon = np.array([np.sin(a) * np.cos(e), np.sin(e), np.cos(a) * np.cos(e)])
    t = np.asarray(t, np.float64)[..., None]
    return np.cos(np.pi * t) * east + np.sin(np.pi * t) * noon


def _light_rays(light, points):
    """(directions towards the light — for positional lights unnormalised, reaching it at t = 1 —, positional)."""
    if type(light).__name__ == "DirectionalLight":
        d = -np.asarray(light.direction, np.float64)
        return np.broadcast_to(d / np.linalg.norm(d), points.shape), False
    return np.asarray(light.position, np.float64) - points, True


def _lit(items, origins, light):
    """Bool per origin (N×3): nothing between it and the light."""
    dirs, positional = _light_rays(light, origins)
    t = rc.cast_meshes(items, origins, dirs, require_embree=True)["t"]
    return t >= 1.0 if positional else ~np.isfinite(t)


def visibility_raycast(scene, camera, width, height, light_index, meshes=None):
    """(visible H×W bool — True also where nothing is hit —, covered H×W bool,
    hit points H×W×3 and camera-facing unit normals H×W×3 (NaN on misses),
    object ids H×W int (−1 on misses)); `meshes` as in the module docstring."""
    items = _items(scene, meshes)
    origins, dirs = rc.camera_rays(camera, width, height)[:2]
    hit = rc.cast_meshes(items, origins, dirs, require_embree=True)
    covered = hit["object"] >= 0
    normals = hit["normal"].copy()
    flip = np.einsum("...i,...i", normals, dirs) > 0
    normals[flip] *= -1.0
    visible = np.ones((height, width), bool)
    start = hit["point"][covered] + SURFACE_OFFSET * normals[covered]
    visible[covered] = _lit(items, start, scene.lights[light_index])
    return visible, covered, hit["point"], normals, hit["object"]


def boundary_band(mask, width: int = 1) -> np.ndarray:
    """H×W bool: pixels within `width` px (8-neighbourhood) of a change of `mask` (bool or integer labels)."""
    return rc.silhouette_band(mask, width) if int(width) > 0 else np.zeros(np.shape(mask), bool)


def texel_band(scene, points, normals, visible, covered, light_index, radius, meshes=None) -> np.ndarray:
    """H×W bool: covered pixels whose visibility changes when the hit point moves by up to `radius`
    (world units, scalar or H×W) across the light's rays, in 8 directions.

    The moved point stays on the surface's tangent plane (it slides along the light's ray back onto
    it), so a shadow map's texel seen at a grazing angle covers the longer stretch of surface it
    really covers.  Points lit at grazing angles (|N·L| < 1e-3) are always in the band."""
    light = scene.lights[light_index]
    items = _items(scene, meshes)
    n = normals[covered]
    p = points[covered] + SURFACE_OFFSET * n
    r = np.broadcast_to(np.asarray(radius, np.float64), covered.shape)[covered]
    to_light, _ = _light_rays(light, p)
    axis = to_light / np.linalg.norm(to_light, axis=1, keepdims=True)
    helper = np.where(np.abs(axis[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(axis, u)
    cos_light = np.einsum("ij,ij->i", axis, n)
    grazing = np.abs(cos_light) < 1e-3
    safe_cos = np.where(grazing, 1.0, cos_light)
    centre = visible[covered]
    changed = grazing.copy()
    for angle in np.arange(8) * np.pi / 4:
        offset = (np.cos(angle) * u + np.sin(angle) * v) * r[:, None]
        offset -= (np.einsum("ij,ij->i", offset, n) / safe_cos)[:, None] * axis  # back onto the tangent plane
        changed |= _lit(items, p + offset, light) != centre
    band = np.zeros(covered.shape, bool)
    band[covered] = changed
    return band



def accessibility_raycast(scene, points, normals, rays: int = 64, seed: int = 0, meshes=None) -> np.ndarray:
    """Accessibility A (cosine-weighted, TECHNIQUES.md §5: 1 when fully open) at N world `points` with unit
    `normals`, by `rays` cosine-distributed embree rays each (Malley's method, own random numbers), offset
    SURFACE_OFFSET along the normal; `meshes` as in the module docstring."""
    points, normals = np.asarray(points, np.float64), np.asarray(normals, np.float64)
    rng = np.random.default_rng(seed)
    u1, u2 = rng.random((2, len(points), rays))
    radius, phi = np.sqrt(u1), 2 * np.pi * u2
    helper = np.where(np.abs(normals[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    tangent = np.cross(normals, helper)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    bitangent = np.cross(normals, tangent)
    dirs = ((radius * np.cos(phi))[..., None] * tangent[:, None] + (radius * np.sin(phi))[..., None] * bitangent[:, None]
            + np.sqrt(1 - u1)[..., None] * normals[:, None])
    origins = np.broadcast_to((points + SURFACE_OFFSET * normals)[:, None], dirs.shape)
    t = rc.cast_meshes(_items(scene, meshes), origins.reshape(-1, 3), dirs.reshape(-1, 3), require_embree=True)["t"]
    return (~np.isfinite(t)).reshape(len(points), rays).mean(axis=1)
