"""Two-sided surfaces (issue #7): an open plate over a ground disk.  Its top sees the open sky (A = 1), its
underside sees the ground: A = 1 − the parallel-disk form factor (≈ 0.075 under the plate's centre)."""

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.bake.ambient import bake_ambient_occlusion

from .oracles import parallel_disk_form_factor, within_4_sigma

R, H = 1.4, 0.4  # the ground disk's radius, the plate's height above it
RAYS = 4096
AMBIENT = np.array([0.8, 0.6, 0.4]) * 0.5  # material ambient × scene ambient


def _disk(radius, segments=256):
    a = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    v = np.concatenate([[(0, 0, 0)], np.stack([radius * np.cos(a), np.zeros_like(a), radius * np.sin(a)], 1)])
    return cs.Mesh.from_arrays(v, [(0, 1 + (k + 1) % segments, 1 + k) for k in range(segments)], name="ground")


def _plate_scene():
    scene = cs.Scene(background=(0, 0, 0), ambient=(0.5, 0.5, 0.5))
    black = cs.Material(diffuse=(0, 0, 0), ambient=(0, 0, 0))
    scene.add(_disk(R), material=black)
    scene.add(cs.Mesh.plane((1, 1), (8, 8), name="plate"),
              material=cs.Material(diffuse=(0, 0, 0), ambient=(0.8, 0.6, 0.4)), transform=cs.math3d.translate((0, H, 0)))
    return scene


def _exact_underside(points):
    return 1 - parallel_disk_form_factor(H, np.hypot(points[:, 0], points[:, 2]), R)


def test_oracle_under_the_plate_centre():
    assert abs(_exact_underside(np.zeros((1, 3)))[0] - H * H / (H * H + R * R)) < 1e-12
    assert abs(H * H / (H * H + R * R) - 0.0755) < 1e-4


def test_the_underside_of_an_open_plate_has_its_own_accessibility():
    scene = _plate_scene()
    assert not scene.objects[1].mesh.is_closed
    bake = bake_ambient_occlusion(scene, rays=RAYS)
    plate = bake.objects[1]
    assert plate.two_sided
    assert np.all(plate.accessibility == 1.0)  # the top: nothing above
    points = np.asarray(scene.objects[1].mesh.render.positions, np.float64)
    assert within_4_sigma(plate.back_accessibility, _exact_underside(points), RAYS, "plate underside")
    # the underside's bent normal leans outwards, away from the ground's centre, and stays below the plate
    assert np.all(plate.back_bent_normals[:, 1] < 0)
    rim = np.hypot(points[:, 0], points[:, 2]) > 0.4
    radial = np.einsum("vd,vd->v", plate.back_bent_normals[rim][:, [0, 2]], points[rim][:, [0, 2]])
    assert np.all(radial > 0)
    # the ground's top is shaded by the plate; its underside sees nothing
    ground = bake.objects[0]
    assert ground.accessibility[0] < 0.5 and np.all(ground.back_accessibility == 1.0)


@pytest.mark.parametrize("side", ["below", "above"])
def test_the_render_picks_the_side_facing_the_camera(side):
    scene = _plate_scene()
    bake_ambient_occlusion(scene, rays=RAYS)
    w = h = 64
    if side == "below":  # between the ground and the plate, looking up at the underside
        cam = cs.Camera.look_at((0, H / 2, 0), (0, H, 0), up=(0, 0, -1), orthographic=True, ortho_height=1.25,
                                near=0.01, far=1.0)
    else:
        cam = cs.Camera.look_at((0, 2, 0), (0, 0, 0), up=(0, 0, -1), orthographic=True, ortho_height=1.25,
                                near=0.1, far=5.0)
    frame = cs.Renderer(w, h).render(scene, cam, cs.Recipe(ambient_occlusion=True, color_format="rgba32float"))
    sel = frame.aov("object_id") == 1
    points = frame.aov("position")[sel]
    got = frame.color[..., :3][sel] / AMBIENT
    exact = _exact_underside(points) if side == "below" else np.ones(len(points))
    err = np.abs(got - exact[:, None])
    print(f"plate seen from {side}: rendered A mean {got.mean():.4f} vs exact {exact.mean():.4f}, max |dA| {err.max():.4f} "
          f"over {int(sel.sum())} px")
    # per-vertex Monte Carlo noise (4 sigma ≈ 0.017 at A ≈ 0.08) plus linear interpolation between vertices
    assert sel.sum() > 1500 and err.max() < 0.025 and abs(got.mean() - exact.mean()) < 0.005
