"""The lecture's tangent-space variant of normal mapping (debug view "tangent-space-lighting",
techniques/surface/tangent_space.py): L and V moved into tangent space per vertex, the texel used as it is.

On a flat mesh the tangent frame is the same at every vertex, so interpolating the tangent-space L and V is
interpolating the world ones through one fixed rotation: the view must equal the world-space slot's float
colour to rounding (≤ 1e-5).  On a curved mesh the per-vertex frames differ and the interpolated vectors are
not the per-fragment frame's: the two differ slightly (the lecture's warning about interpolated frames)."""

from __future__ import annotations

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.gallery import debug_image
from chiaroscuro.reference.shading import linear_to_srgb

from . import displaced_plane as dp

W = H = 96
FLOAT = cs.Recipe(color_format="rgba32float")
MATERIAL = dict(diffuse=(0.7, 0.6, 0.5), specular=(0.4, 0.4, 0.4), shininess=20.0, emissive=(0.02, 0.01, 0.0))
SUN = cs.DirectionalLight(direction=(-0.5, -1.0, -0.3), intensity=1.0)
LAMP = cs.PointLight(position=(0.6, 1.2, 0.8), intensity=1.5, attenuation=(1.0, 0.0, 0.2))
CAMERA = cs.Camera.look_at((0.4, 2.2, 2.4), (0.0, 0.0, 0.0), fov_y=50.0, near=0.5, far=20.0)


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def _frame(renderer, mesh, light, material=None, transform=None):
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.05, 0.05, 0.05))
    scene.add(mesh, material or cs.Material(**MATERIAL, normal_map=dp.tangent_normal_map()), transform=transform)
    scene.add_light(light)
    return renderer.render(scene, CAMERA, FLOAT)


def _difference(frame):
    covered = frame.aov("object_id") >= 0
    diff = np.abs(frame.aov("tangent_space_lighting") - frame.color[..., :3])
    return diff, covered


@pytest.mark.parametrize("light", [SUN, LAMP], ids=["directional", "point"])
def test_tangent_space_lighting_equals_world_space_on_a_plane(renderer, light):
    """A rotated flat chart with the bumps' normal map: equal within 1e-5 on every covered pixel (the point
    light too: light − P is linear in P, so interpolating it in the constant frame is exact)."""
    frame = _frame(renderer, dp.chart_mesh(), light, transform=dp.rotation((1.0, 0.2, 0.4), 25.0))
    diff, covered = _difference(frame)
    print(f"plane, {type(light).__name__}: max |tangent-space − world-space| {diff[covered].max():.2e} over "
          f"{covered.sum()} px; background {diff[~covered].max():.1e}")
    assert covered.sum() > 2000 and frame.color[..., :3][covered].std() > 0.02
    assert diff[covered].max() <= 1e-5
    assert diff[~covered].max() == 0.0


def test_curved_mesh_differs_slightly(renderer):
    """A uv sphere with the same map: the interpolated tangent-space L and V drift from the per-fragment
    frame's; the difference is small (a few 1/255 at most at 48×24 segments) but not zero."""
    frame = _frame(renderer, cs.Mesh.uv_sphere(0.9, 48, 24), SUN)
    diff, covered = _difference(frame)
    worst = diff[covered].max(-1)
    print(f"uv sphere 48×24: |tangent-space − world-space| mean {worst.mean():.2e}, p99 {np.percentile(worst, 99):.2e}, "
          f"max {worst.max():.2e} (×255: {worst.max() * 255:.2f}) over {covered.sum()} px")
    assert covered.sum() > 2000
    assert worst.max() > 1e-5
    assert worst.mean() < 1.0 / 255.0 and worst.max() < 8.0 / 255.0


def test_objects_without_a_map_are_lit_with_the_unperturbed_normal(renderer):
    """No normal map (or a bump map, whose normal the view does not know): (0, 0, 1), the vertex normal: on a
    plane, equal to the plain frame."""
    frame = _frame(renderer, dp.chart_mesh(), SUN, cs.Material(**MATERIAL))
    diff, covered = _difference(frame)
    assert covered.sum() > 2000 and diff[covered].max() <= 1e-5


def test_debug_view_is_the_aov_srgb_encoded(renderer):
    frame = _frame(renderer, dp.chart_mesh(), SUN)
    picture = debug_image(frame, "tangent-space-lighting")
    expected = np.round(np.clip(linear_to_srgb(np.clip(frame.aov("tangent_space_lighting"), 0, 1)), 0, 1) * 255)
    assert picture.shape == (H, W, 3) and np.abs(picture.astype(int) - expected).max() <= 1
    assert "tangent-space lighting" not in frame.passes  # rendered when asked, not every frame
