"""The analytic oracle scene several shading tests share: a square ground plane (y = 0, `plane` wide, 4×4
quads) and an ellipsoid (an icosphere of subdivision 5 under the affine `ellipsoid`), and each pixel's hit on
them by analytic ray casts (tests/oracles/raycast.py) — never from the GPU."""

from __future__ import annotations

import numpy as np

import chiaroscuro as cs
from oracles import raycast as rc


def scene(plane_material, ellipsoid_material, ellipsoid, lights, ambient, plane: float = 4.0) -> cs.Scene:
    """The scene: the plane (object id 0), the ellipsoid (id 1), `lights`, black background."""
    s = cs.Scene(background=(0.0, 0.0, 0.0), ambient=ambient)
    s.add(cs.Mesh.plane((plane, plane), (4, 4)), material=plane_material)
    s.add(cs.Mesh.icosphere(5, 1.0), material=ellipsoid_material, transform=ellipsoid)
    for light in lights:
        s.add_light(light)
    return s


def hits(eye, target, up, fov, width, height, ellipsoid, plane: float = 4.0):
    """(ray directions, hit points, unit normals, object ids (−1: none), plane uvs), all H×W."""
    o, d, _ = rc.perspective_rays(eye, target, up, fov, width, height)
    t_plane = rc.ray_plane(o, d, (0, 0, 0), (0, 1, 0), axes=((1, 0, 0), (0, 0, 1)), half_extents=(plane / 2, plane / 2))
    t_ell, _, n_ell = rc.ray_ellipsoid(o, d, ellipsoid)
    t, ids = rc.nearest(t_plane, t_ell)
    p = o + np.where(np.isfinite(t), t, 0)[..., None] * d
    n = np.where((ids == 1)[..., None], n_ell, np.array([0.0, 1.0, 0.0]))
    uv = np.stack([p[..., 0] / plane + 0.5, 0.5 - p[..., 2] / plane], -1)  # Mesh.plane: u along +x, v along −z
    return d, p, n, ids, uv


def compared(d, n, ids):
    """Pixels compared: covered, outside the 1-px silhouette band, N·V > 0.3 (tessellation |ΔN| < 7e-4 there,
    see test_render_oracles.py)."""
    return ~rc.silhouette_band(ids, width=1) & (ids >= 0) & (np.einsum("...i,...i", n, -d) > 0.3)
