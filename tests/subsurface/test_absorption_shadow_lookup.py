"""Absorbing objects beside shadow maps (issue 12's speed): the absorbers' shading reads its shadow-map visibility
from the masks, written for every 2D-mapped light at once by one lookup pass over the screen rectangles holding
the absorbers; every other object keeps the lookup inside the shading pass.

References that share nothing with the new pass: the shading-pass lookup of the same frame without absorption
(the ground must not change by a bit), the full-screen lookup pass per light (shadow_map.LOOKUP_IN_SHADING off:
the absorbers' masks must hold what it writes, bit for bit), and the rasteriser's object ids (every pixel of an
absorber lies inside the rectangles).
"""

from __future__ import annotations

import types

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro import math3d
from chiaroscuro.techniques.shadows import shadow_map

W, H = 160, 120
ABSORBERS = (1, 2)


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def scene_of(absorb: bool, eye=(0.3, 1.4, 5.0), target=(0.3, -0.2, 0.0), **camera):
    """Two solids (absorbing or not) over an open ground, lit by a directional, a spot and a point light (the
    point light's cube map always takes the full-screen lookup pass)."""
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.05, 0.05, 0.05))
    scene.add(cs.Mesh.plane((8, 8), (1, 1), name="ground"), material=cs.Material(diffuse=(0.6, 0.6, 0.6)),
              transform=math3d.translate((0.0, -0.75, 0.0)))
    extra = {"subsurface": cs.Absorption(sigma=(0.5, 1.3, 3.0), color=(1.0, 0.8, 0.6))} if absorb else {}
    scene.add(cs.Mesh.icosphere(4, 0.7, name="sphere"), material=cs.Material(diffuse=(0.5, 0.3, 0.2), **extra))
    scene.add(cs.Mesh.box((0.8, 1.2, 0.8), name="box"), material=cs.Material(diffuse=(0.2, 0.4, 0.5), **extra),
              transform=math3d.compose(math3d.translate((1.4, -0.15, -0.6)), math3d.rotate((0, 1, 0), 30)))
    scene.add_light(cs.DirectionalLight(direction=(0.3, -0.6, 1.0), color=(1.0, 0.9, 0.8), intensity=1.0))
    scene.add_light(cs.SpotLight(position=(-2.0, 3.0, 1.5), direction=(0.6, -1.0, -0.4), color=(0.9, 0.8, 1.0),
                                 intensity=2.0, inner_angle=25, outer_angle=35))
    scene.add_light(cs.PointLight(position=(-1.5, 2.5, 3.0), color=(0.8, 0.9, 1.0), intensity=0.6))
    scene.camera = cs.Camera.look_at(eye=eye, target=target, fov_y=45.0, near=0.1, far=30.0, **camera)
    return scene


def frame_of(renderer, scene):
    return renderer.render(scene, scene.camera, cs.Recipe(shadows="map", color_format="rgba32float"))


# The default view; one with the sphere half off the left edge; one so close that the box's bounding box reaches
# behind the camera's near plane (the pass then covers the whole screen); an orthographic one.
VIEWS = {"whole": {}, "off the edge": {"eye": (2.6, 0.8, 3.0), "target": (2.2, -0.2, -0.6)},
         "behind the near plane": {"eye": (1.9, 0.1, 0.1), "target": (0.0, -0.2, 0.0)},
         "orthographic": {"orthographic": True, "ortho_height": 3.0}}


@pytest.mark.parametrize("view", list(VIEWS))
def test_absorbers_read_one_lookup_pass_the_rest_look_up_in_the_shading_pass(renderer, monkeypatch, view):
    both = frame_of(renderer, scene_of(True, **VIEWS[view]))
    assert "shadow lookup masked objects" in both.passes and "shadow lookup 2" in both.passes  # the point light's cube
    assert not {"shadow lookup 0", "shadow lookup 1"} & set(both.passes)
    assert {"shadow lookup 0", "shadow lookup 1"} <= set(both.steps)  # inside the shading pass
    ids = both.aov("object_id")
    absorbers = np.isin(ids, ABSORBERS)
    assert absorbers.mean() > 0.03 and (ids == 0).mean() > 0.1
    # The ground is shaded exactly as in the frame without absorption (its in-pass lookups).
    plain = frame_of(renderer, scene_of(False, **VIEWS[view]))
    np.testing.assert_array_equal(both.color[ids == 0], plain.color[ids == 0])
    for i in range(3):  # the masks read back whole (Frame.aov): the full-screen lookups, as without absorption
        np.testing.assert_array_equal(both.aov("visibility", light=i), plain.aov("visibility", light=i))
    # The absorbers are shaded exactly as when every light takes its full-screen lookup pass.
    monkeypatch.setattr(shadow_map, "LOOKUP_IN_SHADING", False)
    apart = frame_of(renderer, scene_of(True, **VIEWS[view]))
    assert {"shadow lookup 0", "shadow lookup 1"} <= set(apart.passes)
    np.testing.assert_array_equal(both.color[absorbers], apart.color[absorbers])
    shadowed = np.stack([apart.aov("visibility", light=i)[absorbers] for i in range(2)])
    assert (shadowed < 0.5).mean() > 0.05  # the absorbers are partly in shadow: the masks do matter


@pytest.mark.parametrize("view", list(VIEWS))
def test_rectangles_hold_every_pixel_of_the_objects(renderer, view):
    scene = scene_of(False, **VIEWS[view])
    ids = renderer.render(scene, scene.camera, cs.Recipe()).aov("object_id")
    ctx = types.SimpleNamespace(camera=scene.camera, width=W, height=H, scene=scene)
    rects = shadow_map.screen_rects(ctx, ABSORBERS)
    inside = np.zeros((H, W), bool)
    for x, y, w, h in rects:
        assert 0 <= x and 0 <= y and x + w <= W and y + h <= H and w > 0 and h > 0
        inside[y:y + h, x:x + w] = True
    held = np.isin(ids, ABSORBERS)
    assert held.any() and inside[held].all()
    assert inside.mean() <= (1.0 if view == "behind the near plane" else 0.6)  # rectangles, not the screen


def roofed_scene(velocity=(0.0, 0.0, 0.0)):
    """An absorbing box under a roof that shadows it from a directional light overhead: its top face (lit side,
    N.L > 0) has visibility 0, so a mask wrongly left at 1 shows at once."""
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.05, 0.05, 0.05))
    scene.add(cs.Mesh.plane((8, 8), (1, 1), name="ground"), material=cs.Material(diffuse=(0.6, 0.6, 0.6)),
              transform=math3d.translate((0.0, -0.75, 0.0)))
    scene.add(cs.Mesh.plane((8, 8), (1, 1), name="roof"), material=cs.Material(diffuse=(0.6, 0.6, 0.6)),
              transform=math3d.translate((0.0, 3.0, 0.0)))
    box = scene.add(cs.Mesh.box((1.0, 1.0, 1.0), name="box"),
                    material=cs.Material(diffuse=(0.2, 0.4, 0.5), subsurface=cs.Absorption(sigma=(0.5, 1.3, 3.0))))
    box.velocity = velocity
    scene.add_light(cs.DirectionalLight(direction=(0.1, -1.0, 0.2), color=(1.0, 1.0, 1.0), intensity=1.0))
    scene.camera = cs.Camera.look_at(eye=(0.0, 1.6, 4.5), target=(0.3, -0.2, 0.0), fov_y=45.0, near=0.1, far=30.0)
    return scene


def test_motion_blurred_absorber_keeps_its_shadows(renderer, monkeypatch):
    """Motion blur's sub-frames draw the absorber moved by velocity · t_k: its rectangle must hold the box swept
    over the shutter (the time-0 box alone left the moved pixels reading the masks' 1: lit under the roof)."""
    recipe = cs.Recipe(shadows="map", color_format="rgba32float", shutter=0.5, samples=8)
    both = renderer.render(roofed_scene(velocity=(2.0, 0.0, 0.0)), roofed_scene().camera, recipe)
    monkeypatch.setattr(shadow_map, "LOOKUP_IN_SHADING", False)  # every light's full-screen lookup
    apart = renderer.render(roofed_scene(velocity=(2.0, 0.0, 0.0)), roofed_scene().camera, recipe)
    np.testing.assert_allclose(both.color[..., :3], apart.color[..., :3], atol=1e-3)


def test_an_absorber_wholly_behind_the_camera_does_not_widen_the_pass_to_the_screen(renderer):
    """A box wholly behind the camera draws nothing: it adds no rectangle (it used to turn the pass full-screen
    for every absorber)."""
    scene = scene_of(False)
    scene.add(cs.Mesh.icosphere(2, 0.5, name="behind"), material=cs.Material(diffuse=(0.5, 0.5, 0.5)),
              transform=math3d.translate((0.3, 1.4, 8.0)))  # 3 units behind the eye (0.3, 1.4, 5.0)
    ids = renderer.render(scene, scene.camera, cs.Recipe()).aov("object_id")
    assert not (ids == 3).any()
    ctx = types.SimpleNamespace(camera=scene.camera, width=W, height=H, scene=scene)
    assert shadow_map.screen_rects(ctx, (1, 2, 3)) == shadow_map.screen_rects(ctx, (1, 2))
