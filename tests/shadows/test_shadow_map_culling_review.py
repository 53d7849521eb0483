"""The light pass's culling, review finds: the box a light must be outside is swept over a motion-blur
shutter; the world boxes are asked for once per redraw; a caster the near plane cuts is not culled."""

from __future__ import annotations

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.math3d import translate
from chiaroscuro.techniques.shadows import shadow_map

W, H = 64, 48
SIZE = 256


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def map_of(renderer, scene, recipe, cull, monkeypatch, name="shadow_map0", camera=None):
    monkeypatch.setattr(shadow_map, "CULL_CLOSED_CASTERS", cull)
    scene.ambient = scene.ambient
    frame = renderer.render(scene, camera or cs.Camera.look_at((0, 5, 7), (0, 0.5, 0)), recipe)
    return frame.aov(name)


def lantern_scene(light, x):
    scene = cs.Scene(ambient=(0.1, 0.1, 0.1))
    scene.add(cs.Mesh.plane((8, 8)), name="ground")
    lantern = scene.add(cs.Mesh.box((1, 1, 1)), transform=translate((x, 2, 0)), name="lantern")
    scene.add_light(light)
    return scene, lantern


def test_motion_blur_sweeps_the_box_the_light_must_be_outside(renderer, monkeypatch):
    """The lantern lies beside the point light at time 0, but the shutter's sub-frames draw it moved by
    velocity * t_k over the light: its box swept over the shutter holds the light, so it is not culled (review
    find: the windings came from time 0 and the culled map lost the lantern)."""
    light = cs.PointLight(position=(0.1, 2.2, 0.0))
    recipe = cs.Recipe(shadows="map", shadow_map_size=SIZE, shutter=0.5, samples=8)
    maps = {}
    for cull in (False, True):
        scene, lantern = lantern_scene(light, 0.9)  # x in [0.4, 1.4]: the light 0.3 outside
        lantern.velocity = (-20.0, 0.0, 0.0)        # t_0 = 0.5 / 8 * 0.5 s: moved 0.625 left, over the light
        monkeypatch.setattr(shadow_map, "CULL_CLOSED_CASTERS", cull)
        proj = shadow_map.light_projection(scene, light, SIZE)
        if cull:
            assert shadow_map.caster_windings(scene, light, proj) == {1: "cw"}  # at rest: outside, culled
            assert shadow_map.caster_windings(scene, light, proj, shutter=0.5) == {}  # swept: holds the light
        maps[cull] = renderer.render(scene, cs.Camera.look_at((0, 5, 7), (0, 0.5, 0)), recipe).aov("shadow_map0")
    moved = (maps[True] != maps[False]).mean()
    assert moved < 0.01, f"{moved:.3f} of the cube's texels differ from the cull-none map"


def test_windings_ask_for_the_world_boxes_once_per_redraw(monkeypatch):
    """caster_windings runs at every redraw of a spot / point light's map (any scene change): the world boxes
    come from one vectorised Scene.object_boxes, not a Scene.bounds per object (review find: ~80 ms per light
    per redraw with 1000 objects, 2.7x light_projection's whole fit)."""
    scene = cs.Scene()
    sphere = cs.Mesh.icosphere(1, 0.2)
    for k in range(200):
        scene.add(sphere, transform=translate((k % 16 - 8.0, 0.3, k // 16 - 8.0)))
    light = cs.PointLight(position=(0.0, 5.0, 0.0))
    proj = shadow_map.light_projection(scene, light, 1024)
    calls = []
    boxes = cs.Scene.object_boxes
    monkeypatch.setattr(cs.Scene, "object_boxes", lambda self, *a, **k: calls.append(a) or boxes(self, *a, **k))
    assert len(shadow_map.caster_windings(scene, light, proj)) == 200
    assert len(calls) <= 1, f"world boxes asked for {len(calls)} times for one light's windings"



@pytest.mark.parametrize("light", [cs.PointLight(position=(0.0, 10.0, 0.0)),
                                   cs.SpotLight(position=(0.0, 10.0, 0.0), direction=(0.0, -1.0, 0.0), outer_angle=60)],
                         ids=["point", "spot"])
def test_a_caster_the_near_plane_cuts_is_not_culled(renderer, monkeypatch, light):
    """A small box just below the light, outside it (gap 0.01) but nearer than the near plane (far / 1000 ~ 0.03
    here, the ground's reach): the near plane clips its top, and the cull-none map shows its inside there.  Culling
    it would leave that hole.  (Review find: no test failed with the near-plane half of the check replaced by `gap <= 0`.)"""
    scene = cs.Scene()
    scene.add(cs.Mesh.plane((40, 40)), name="ground")
    scene.add(cs.Mesh.box((0.2, 0.2, 0.2)), transform=translate((0.0, 9.89, 0.0)), name="box under the light")
    scene.add_light(light)
    proj = shadow_map.light_projection(scene, light, SIZE)
    assert proj.near > 0.02
    recipe = cs.Recipe(shadows="map", shadow_map_size=SIZE, shadow_slope_bias=0.0)
    none = map_of(renderer, scene, recipe, False, monkeypatch)
    culled = map_of(renderer, scene, recipe, True, monkeypatch)
    moved = (culled != none).mean()
    assert moved == 0.0, f"{moved:.4f} of the map's texels differ from the cull-none map"
    assert 1 not in shadow_map.caster_windings(scene, light, proj)
