"""The light pass culls the back faces of closed casters seen from outside (shadow_map.caster_windings): the maps
against the maps with nothing culled, and the shadows against embree ray casts."""

from __future__ import annotations

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.math3d import compose, rotate, scale, translate
from chiaroscuro.techniques.shadows import shadow_map

from .test_shadow_map import map_agreement

W, H = 64, 48
SIZE = 256


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def inside_out(mesh):
    """The same closed surface wound the other way round (every shell of negative volume)."""
    return cs.Mesh(mesh.vertices, mesh.faces[:, ::-1].copy(), name="inside-out sphere")


LIGHTS = {
    "directional": cs.DirectionalLight(direction=(-0.5, -1.0, -0.4)),
    "spot": cs.SpotLight(position=(2.5, 5.0, 3.0), direction=(-0.45, -1.0, -0.55), inner_angle=35, outer_angle=45),
    "point": cs.PointLight(position=(0.4, 3.5, 0.6)),
}


def mixed_scene(light):
    """An open ground, closed casters wound outward, a mirrored instance, an inside-out mesh; `light` outside
    every caster's box."""
    scene = cs.Scene(ambient=(0.1, 0.1, 0.1))
    scene.add(cs.Mesh.plane((8, 8), (4, 4)), name="ground")
    scene.add(cs.Mesh.icosphere(3, 0.7), transform=translate((-1.5, 0.7, 0.0)), name="sphere")
    scene.add(cs.Mesh.box((1.0, 0.6, 0.8)), transform=compose(translate((1.4, 0.5, -0.3)), rotate((0, 1, 0), 30)),
              name="box")
    scene.add(cs.Mesh.torus_knot(), transform=compose(translate((0.3, 1.0, -1.8)), scale((-0.4, 0.4, 0.4))),
              name="mirrored knot")
    scene.add(inside_out(cs.Mesh.icosphere(2, 0.5)), transform=translate((0.0, 0.5, 1.6)), name="inside-out sphere")
    scene.add_light(light)
    return scene


def maps(renderer, scene, recipe, cull: bool, monkeypatch) -> np.ndarray:
    """Light 0's map (raw reversed-Z depth), drawn with or without culling closed casters."""
    monkeypatch.setattr(shadow_map, "CULL_CLOSED_CASTERS", cull)
    scene.ambient = scene.ambient  # a new scene version: the map is drawn again
    frame = renderer.render(scene, cs.Camera.look_at((0, 5, 7), (0, 0.5, 0)), recipe)
    assert any(p.startswith("shadow map 0") for p in frame.passes)
    return frame.aov("shadow_map0")


@pytest.mark.parametrize("kind", sorted(LIGHTS))
def test_which_casters_are_culled(kind):
    """Closed meshes from outside; the open ground never; mirrored and inside-out meshes with the winding turned,
    and turned again in a cube map's faces."""
    scene = mixed_scene(LIGHTS[kind])
    proj = shadow_map.light_projection(scene, scene.lights[0], SIZE)
    windings = shadow_map.caster_windings(scene, scene.lights[0], proj)
    expected = {1: "ccw", 2: "ccw", 3: "cw", 4: "cw"}
    if kind == "point":
        expected = {i: {"ccw": "cw", "cw": "ccw"}[w] for i, w in expected.items()}
    assert windings == expected


@pytest.mark.parametrize("kind", sorted(LIGHTS))
def test_culled_maps_are_the_cull_none_maps_bit_for_bit_without_slope_bias(renderer, monkeypatch, kind):
    """The nearest surface from outside a closed mesh is a front face: with a bias that depends on the depth
    alone (the constant one) the map is the same texel for texel.  A wrong winding (a mirrored instance, the
    inside-out mesh, a cube face) would keep the back faces instead and move hundreds of texels."""
    scene = mixed_scene(LIGHTS[kind])
    recipe = cs.Recipe(shadows="map", shadow_map_size=SIZE, shadow_slope_bias=0.0)
    none = maps(renderer, scene, recipe, False, monkeypatch)
    culled = maps(renderer, scene, recipe, True, monkeypatch)
    covered = none > 0.0
    assert covered.mean() > 0.05  # the casters fill part of the map
    np.testing.assert_array_equal(culled, none)

    # The culling is in the pipelines: every winding turned round keeps the back faces, another map.
    right = shadow_map.caster_windings
    flip = {"ccw": "cw", "cw": "ccw"}
    monkeypatch.setattr(shadow_map, "caster_windings",
                        lambda *args, **kw: {i: flip[w] for i, w in right(*args, **kw).items()})
    assert (maps(renderer, scene, recipe, True, monkeypatch) != none).sum() > 100


def lantern_scene(light):
    scene = cs.Scene(ambient=(0.1, 0.1, 0.1))
    scene.add(cs.Mesh.plane((8, 8)), name="ground")
    scene.add(cs.Mesh.box((1, 1, 1)), transform=translate((0, 2, 0)), name="lantern")
    scene.add_light(light)
    return scene


@pytest.mark.parametrize("light", [cs.PointLight(position=(0.1, 2.2, 0.0)),
                                   cs.SpotLight(position=(0.1, 2.2, 0.0), direction=(0.2, -1.0, 0.1), outer_angle=50)],
                         ids=["point", "spot"])
def test_a_light_inside_a_closed_caster_culls_nothing_of_it(renderer, monkeypatch, light):
    """A light inside the lantern sees only the lantern's back faces: it is not culled, so the map (default
    biases) is the cull-none map; culling it anyway would leave the map empty where the lantern's walls are."""
    scene = lantern_scene(light)
    proj = shadow_map.light_projection(scene, light, SIZE)
    assert shadow_map.caster_windings(scene, light, proj) == {}
    recipe = cs.Recipe(shadows="map", shadow_map_size=SIZE)
    none = maps(renderer, scene, recipe, False, monkeypatch)
    np.testing.assert_array_equal(maps(renderer, scene, recipe, True, monkeypatch), none)
    assert (none > 0.0).all()  # every direction meets the lantern

    # What the test guards against: the lantern's back faces culled although the light is inside.
    winding = "cw" if proj.cube else "ccw"
    monkeypatch.setattr(shadow_map, "caster_windings", lambda scene, light, projection, **kw: {1: winding})
    wrong = maps(renderer, scene, recipe, True, monkeypatch)
    assert (wrong != none).mean() > 0.5


def test_a_light_moving_into_a_closed_caster_stops_culling_it(renderer, monkeypatch):
    """The light pass's recorded draws follow the culling: the lantern beside a point light (culled), then moved
    round it (not culled: a move, not a change of the scene's structure) draws the cull-none map, not the
    culled draws recorded before."""
    scene = lantern_scene(cs.PointLight(position=(0.1, 2.2, 0.0)))
    scene.objects[1].transform = translate((2.5, 2.0, 0.0))
    recipe = cs.Recipe(shadows="map", shadow_map_size=SIZE)
    maps(renderer, scene, recipe, True, monkeypatch)
    scene.objects[1].transform = translate((0.0, 2.0, 0.0))
    culled = maps(renderer, scene, recipe, True, monkeypatch)
    assert (culled > 0.0).all()  # every direction from inside meets the lantern
    fresh = lantern_scene(cs.PointLight(position=(0.1, 2.2, 0.0)))  # no draws recorded before
    np.testing.assert_array_equal(culled, maps(renderer, fresh, recipe, False, monkeypatch))


def test_a_light_just_outside_a_caster_but_inside_its_box_culls_nothing_of_it():
    """Outside the mesh but inside its box (the hole of a torus): not culled, the box decides."""
    scene = cs.Scene()
    scene.add(cs.Mesh.torus(), name="ring")
    scene.add_light(cs.PointLight(position=(0.0, 0.0, 0.0)))
    proj = shadow_map.light_projection(scene, scene.lights[0], SIZE)
    assert shadow_map.caster_windings(scene, scene.lights[0], proj) == {}


def test_culled_maps_with_the_default_bias_shadow_as_the_ray_casts_do(renderer, monkeypatch):
    """With the slope-scaled bias, a grazing front face next to a silhouette is pushed further from the light
    than the back face behind it (which the cull-none map keeps there): the culled map may only be farther,
    at few texels, and the shadows still agree with embree as the cull-none ones do."""
    scene = cs.demo_scene("shadows")
    recipe = cs.Recipe(shadows="map", shadow_map_size=1024)
    results = {}
    for cull in (False, True):
        monkeypatch.setattr(shadow_map, "CULL_CLOSED_CASTERS", cull)
        scene.ambient = scene.ambient
        r = cs.Renderer(160, 120)
        frame = r.render(scene, scene.camera, recipe)
        depth = [frame.aov(f"shadow_map{light}") for light in (0, 1)]
        results[cull] = depth, [map_agreement(frame, scene, scene.camera, light, 1024)[0] for light in (0, 1)]
    for light in (0, 1):
        none, culled = results[False][0][light], results[True][0][light]
        assert np.all(culled <= none)  # culling only removes surfaces: never nearer (reversed-Z)
        assert (culled != none).mean() < 1e-3
        assert results[True][1][light] >= 0.995
        assert results[True][1][light] >= results[False][1][light] - 5e-4


def test_turning_the_culling_switch_redraws_the_map(renderer, monkeypatch):
    """A still scene keeps its map, unless CULL_CLOSED_CASTERS changes: the map drawn the other way is not reused."""
    scene = mixed_scene(LIGHTS["directional"])
    recipe = cs.Recipe(shadows="map", shadow_map_size=SIZE)
    camera = cs.Camera.look_at((0, 5, 7), (0, 0.5, 0))
    drawn = []
    for cull in (True, True, False, False, True):
        monkeypatch.setattr(shadow_map, "CULL_CLOSED_CASTERS", cull)
        drawn.append("shadow map 0" in renderer.render(scene, camera, recipe).passes)
    assert drawn == [True, False, True, False, True]
