"""Surface slot "distance-map" (techniques/surface/distance_map.py): sphere tracing the distance volume.

References that share no code with the slot: embree ray casts against the carved bilinear surface
(reference/surface.height_field_hits, mode="carve"), analytic ray-plane intersections for a flat carved
floor, and a numpy replica of the fixed march (scipy.ndimage.map_coordinates, order=1) on the same volume
(it checks the GPU's march, not the bake).  The renderer's pixel-centre convention is reference/raycast's.
Measured errors print with ``pytest -s``.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import map_coordinates

import chiaroscuro as cs
from chiaroscuro.errors import InputError
from chiaroscuro.reference import raycast as rc
from chiaroscuro.reference import surface as su
from chiaroscuro.techniques.surface import height_fields as hf
from chiaroscuro.techniques.surface.distance_map import material_volume, volume_texels

SIZE = (2.0, 1.5)  # Mesh.plane: x across sx (+u), z across sz (v along −z)
W, H = 96, 72      # pixels
#: Looking down at the plane 35° off its normal (the 1-texel oracle holds for views < 60° off the normal).
OBLIQUE = cs.Camera.look_at((0.0, 1.9, 1.35), (0.0, -0.1, 0.0), fov_y=50.0, near=0.1, far=20.0)
#: Grazing: 78° off the normal at the centre; rays entering near the far edge leave through the open side.
GRAZING = cs.Camera.look_at((0.0, 0.42, 2.2), (0.0, -0.05, 0.0), fov_y=22.0, near=0.1, far=20.0)


def _field():
    return hf.sines(32)


def _scene(height, depth, iterations=16, slices=16, two_sided=False):
    scene = cs.Scene()
    material = cs.Material(diffuse=(0.7, 0.6, 0.5), two_sided=two_sided,
                           surface=cs.DistanceMapped(height, depth=depth, iterations=iterations, slices=slices))
    scene.add(cs.Mesh.plane(SIZE), material, name="carved")
    scene.add_light(cs.DirectionalLight(direction=(-0.3, -1.0, -0.4)))
    return scene


def _render(scene, camera, w=W, h=H):
    frame = cs.Renderer(w, h).render(scene, camera)
    return frame, frame.aov("position"), frame.depth


def _uv_of_world(p):
    """The plane's foot-point uv of world points (Mesh.plane's layout: u = x/sx + ½, v = ½ − z/sz)."""
    return np.stack([p[..., 0] / SIZE[0] + 0.5, 0.5 - p[..., 2] / SIZE[1]], -1)


def _texel_error(uv_a, uv_b, shape):
    """|Δuv| in height-map texels (u scaled by W, v by H of the map)."""
    d = (uv_a - uv_b) * np.array([shape[1], shape[0]])
    return np.linalg.norm(d, axis=-1)


# --------------------------------------------------------------------------- a flat carved floor, analytic


@pytest.mark.parametrize("camera, iterations", [(OBLIQUE, 16), (GRAZING, 64)], ids=["oblique", "grazing"])
def test_flat_floor_is_hit_where_the_ray_meets_the_plane_depth_below(camera, iterations):
    """h ≡ 0: the carved surface is the plane y = −depth; the march must converge onto it, never pass it
    (below the lowest slice's centre the volume's value is clamped, not the floor's distance).  Over a
    flat floor each step leaves (1 − cos θ) of the way: 64 steps converge at 78° off the normal."""
    depth = 0.3
    frame, position, distance = _render(_scene(np.zeros((16, 16), np.float32), depth, iterations), camera)
    origins, dirs, forward = rc.camera_rays(camera, W, H)
    t = rc.ray_plane(origins, dirs, (0.0, -depth, 0.0), (0.0, 1.0, 0.0))
    # Hull semantics: the ray must come down through the base plane inside its extent, and meet the floor
    # below the extent too (the volume's sides are open).
    t_top = rc.ray_plane(origins, dirs, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), axes=((1, 0, 0), (0, 0, 1)),
                         half_extents=(SIZE[0] / 2, SIZE[1] / 2))
    foot = origins + np.where(np.isfinite(t), t, 0.0)[..., None] * dirs
    inside = np.all(np.abs(foot[..., [0, 2]]) <= np.array(SIZE) / 2, -1)
    hit = np.isfinite(t_top) & np.isfinite(t) & inside
    drawn = np.isfinite(distance)
    both = hit & drawn
    err = np.abs(position[both] - foot[both]).max()
    eye = np.linalg.inv(np.asarray(camera.view, np.float64))[:3, 3]
    d_err = np.abs(distance[both] - (foot[both] - eye) @ forward).max()
    mismatch = (hit != drawn).mean()
    print(f"\nflat floor: {both.sum()} px, max |Δposition| {err:.2e}, max |Δdepth| {d_err:.2e}, coverage mismatch {mismatch:.4f}")
    assert both.sum() > 0.1 * W * H
    assert err < 2e-3 and d_err < 2e-3
    assert mismatch < 0.01  # only pixels whose centre lies within float error of an edge
