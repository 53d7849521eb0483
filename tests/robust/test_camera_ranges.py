"""Cameras refuse numbers the GPU's 32-bit floats cannot render (issue #8): fov_y=1e-300 drew nothing and
far=1e300 gave NaN depth.  Limits in scene/camera.py; each case checks the sentence."""

import math
import re

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro import math3d

EYE, TARGET = (0, 5, 0.0001), (0, 0, 0)


def _m(text):
    return re.escape(text)


@pytest.mark.parametrize("fov", [1e-300, 1e-4, 179.95, 180.0, math.nan, math.inf, "45", True])
def test_fov_outside_the_renderable_range(fov):
    with pytest.raises(cs.InputError, match=_m(f"fov_y must be between 0.001 and 179.9 degrees (the full vertical field of view), got {fov!r}")):
        cs.Camera.look_at(EYE, TARGET, fov_y=fov)


@pytest.mark.parametrize("near, far, message", [
    (1e-300, 10.0, "the near plane must be at a distance between 1e-15 and 1e+15, got 1e-300"),
    (1e16, None, "the near plane must be at a distance between 1e-15 and 1e+15, got 1e+16"),
    (math.nan, 10.0, "the near plane must be at a positive distance, got nan"),
    (0.1, 1e300, "the far plane must be at most 1e+15 away (32-bit floats on the GPU), got 1e+300; use far=None"),
    (1e-6, 1e7, "far / near must be at most 1e+12, got 1e+13; bring the near plane closer to the scene or use far=None"),
    (0.1, "far", "the far plane must be a distance or None/inf for an infinite far plane, got 'far'"),
])
def test_near_and_far_outside_the_renderable_range(near, far, message):
    with pytest.raises(cs.InputError, match=_m(message)):
        cs.Camera.look_at(EYE, TARGET, near=near, far=far)


@pytest.mark.parametrize("kwargs, message", [
    ({"orthographic": True, "ortho_height": 1e300}, "an orthographic camera needs a positive ortho_height between 1e-15 and 1e+15, got 1e+300"),
    ({"jitter": (math.nan, 0.0)}, "a camera's jitter must be two finite numbers of pixels (dx, dy), got (nan, 0.0)"),
    ({"far_epsilon": -1.0}, "a camera's far_epsilon must be a number in [0, 1), got -1.0"),
])
def test_other_camera_numbers(kwargs, message):
    with pytest.raises(cs.InputError, match=_m(message)):
        cs.Camera.look_at(EYE, TARGET, **kwargs)


@pytest.mark.parametrize("view, message", [
    (np.diag([1e300, 1.0, 1.0, 1.0]), "a camera's view matrix must be invertible with entries within ±1e+15"),
    (np.diag([0.0, 1.0, 1.0, 1.0]), "a camera's view matrix must be invertible with entries within ±1e+15"),
    (np.eye(3), "a camera's view matrix must be a finite 4x4 matrix"),
])
def test_view_matrix(view, message):
    with pytest.raises(cs.InputError, match=_m(message)):
        cs.Camera(view=view)


@pytest.mark.parametrize("near, far, scale", [(1e-6, 1e6, 1.0), (1e-3, None, 1.0), (1e-15, 1e-3, 1e-4), (1e3, 1e15, 1e4)])
def test_the_extremes_allowed_still_render_the_right_depth(near, far, scale):
    """Positive control at the limits: a plane 5·scale below the eye: each drawn pixel's depth is where its ray meets y = 0, along the view axis."""
    scene = cs.Scene()
    scene.add(cs.Mesh.plane((4 * scale, 4 * scale)), material=cs.Material(two_sided=True))
    camera = cs.Camera.look_at(tuple(scale * np.array(EYE)), TARGET, near=near, far=far)
    frame = cs.Renderer(32, 32).render(scene, camera)
    depth = frame.depth[frame.coverage]
    assert frame.coverage.mean() > 0.8
    expected = camera.pixel_rays(32, 32)[1][frame.coverage] @ camera.forward  # depth along the axis of rays hitting y=0
    hit = 5 * scale / -camera.pixel_rays(32, 32)[1][frame.coverage][:, 1]
    assert np.allclose(depth, hit * expected, rtol=1e-4)
