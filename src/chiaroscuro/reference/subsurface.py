"""Subsurface oracles (TECHNIQUES.md §6), numpy and embree only — no chiaroscuro rendering code.

One section per part of the subsurface technique: wrap lighting, depth-map absorption, texture-space diffusion.
"""

from __future__ import annotations

import numpy as np

from . import raycast as rc
from .shading import light_sample

# -- wrap

# -- absorption
#: Rays towards the light restart this far past each surface they cross (and past the shaded point).
CROSSING_OFFSET = 1e-4
#: At most this many surface crossings are followed along one ray (a torus knot's tube: a handful).
MAX_CROSSINGS = 32


def sphere_thickness(radius, b):
    """The chord of a sphere of `radius` along a ray passing `b` from its centre: 2·√(R² − b²) (0 outside)."""
    b = np.asarray(b, np.float64)
    return 2.0 * np.sqrt(np.maximum(radius * radius - b * b, 0.0))


def absorbing_items(scene, indices):
    """[(trimesh, transform)] of the scene objects `indices` (the solids that absorb)."""
    return [(scene.objects[i].mesh.to_trimesh(), scene.objects[i].transform) for i in indices]


def entry_distance(items, points, light):
    """N: the distance from each point (N×3, world) back along the light's ray to where the light first enters
    the solids `items` — the farthest surface crossed on the way from the point to the light (directional:
    unbounded; point and spot lights: up to the light) —, 0 where the ray crosses none.  This is the thickness
    depth-map absorption measures (first entry to this point); for a convex solid, the path inside it."""
    points = np.asarray(points, np.float64).reshape(-1, 3)
    if type(light).__name__ == "DirectionalLight":
        d = -np.asarray(light.direction, np.float64)
        dirs = np.broadcast_to(d / np.linalg.norm(d), points.shape).copy()
        reach = np.full(len(points), np.inf)
    else:
        delta = np.asarray(light.position, np.float64) - points
        reach = np.linalg.norm(delta, axis=1)
        dirs = delta / reach[:, None]
    travelled = np.full(len(points), CROSSING_OFFSET)
    last = np.zeros(len(points))
    active = np.ones(len(points), bool)
    for _ in range(MAX_CROSSINGS):
        if not active.any():
            break
        idx = np.flatnonzero(active)
        t = rc.cast_meshes(items, points[idx] + travelled[idx, None] * dirs[idx], dirs[idx], require_embree=True)["t"]
        hit = np.isfinite(t) & (travelled[idx] + t < reach[idx])
        last[idx[hit]] = travelled[idx[hit]] + t[hit]
        travelled[idx[hit]] += t[hit] + CROSSING_OFFSET
        active[idx[~hit]] = False
    return last


def map_texel(scene, light, points, size: int):
    """N: the world size of one light-map texel (`size`² texels) at each point (N×3): an orthographic map spans at
    most the scene's diagonal; a spot map 2·tan(fov/2) per unit of distance along its axis (fov = 2·outer + 2°,
    at most 170°); a cube face 2 per unit of its major axis."""
    points = np.asarray(points, np.float64).reshape(-1, 3)
    kind = type(light).__name__
    if kind == "DirectionalLight":
        return np.full(len(points), float(np.linalg.norm(np.subtract(*scene.bounds()))) / size)
    offset = points - np.asarray(light.position, np.float64)
    if kind == "SpotLight":
        axis = offset @ np.asarray(light.direction, np.float64)
        return 2.0 * np.tan(np.radians(min(light.outer_angle + 1.0, 85.0))) * np.abs(axis) / size
    return 2.0 * np.abs(offset).max(axis=1) / size


def grazed(lights, points, normals, limit: float):
    """N bool: the points (N×3, unit normals N×3) where some light meets the surface at |N·L| < `limit`: the
    light's silhouette of the solid, where the entry depth changes by more than √(1 − limit²)/limit texels per
    texel of the map, so a texel's offset is a large thickness (TECHNIQUES §6b)."""
    points, normals = np.asarray(points, np.float64).reshape(-1, 3), np.asarray(normals, np.float64).reshape(-1, 3)
    out = np.zeros(len(points), bool)
    for light in lights:
        out |= np.abs(np.einsum("ij,ij->i", normals, light_sample(light, points)[0])) < limit
    return out


def transmitted_light(scene, points, choices, lights=None):
    """N×3 linear RGB: Σ_i radiance_i(p) · color · exp(−σ · d_i(p)) at each point (N×3, world) of an absorbing
    object, `choices` {object index: (Absorption, N bool: the points on it)}; d_i the embree entry distance
    through every absorbing object (they are the light maps' casters); color the Absorption's, or (None) the
    object's diffuse colour (untextured materials)."""
    points = np.asarray(points, np.float64).reshape(-1, 3)
    out = np.zeros((len(points), 3))
    items = absorbing_items(scene, sorted(choices))
    for i in (range(len(scene.lights)) if lights is None else lights):
        light = scene.lights[i]
        _, radiance = light_sample(light, points)
        d = entry_distance(items, points, light)
        for k, (absorption, on) in choices.items():
            t = np.exp(-np.outer(d[on], np.asarray(absorption.sigma, np.float64)))
            color = absorption.color if absorption.color is not None else scene.objects[k].material.diffuse
            out[on] += np.asarray(radiance, np.float64)[on] * np.asarray(color, np.float64) * t
    return out

# -- diffusion
