"""A light that changes kind between frames (spot → point → spot) is shadowed as a fresh renderer shadows it."""

import numpy as np

import chiaroscuro as cs
from chiaroscuro import math3d


def _scene(light):
    s = cs.Scene(background=(0, 0, 0), ambient=(0.0, 0.0, 0.0))
    s.add(cs.Mesh.plane((8, 8), (4, 4)), material=cs.Material(diffuse=(0.6, 0.6, 0.6)))
    s.add(cs.Mesh.box((0.8, 0.8, 0.8)), material=cs.Material(diffuse=(0.2, 0.6, 0.3)), transform=math3d.translate((0, 0.4, 0)))
    s.add_light(light)
    s.camera = cs.Camera.look_at(eye=(0, 5, 5), target=(0, 0, 0), fov_y=50, near=0.1, far=30)
    return s


def test_spot_to_point_to_spot_draws_the_new_spot_map():
    """Review finding: with every light a point light the 2D maps' key kept its old value, so the spot that came
    back was drawn into the cube's layer while the lookup read the old array (163 pixels off by up to 2.8)."""
    spot_a = cs.SpotLight(position=(2, 3, 0), direction=(-0.6, -1, 0), intensity=6.0, inner_angle=40, outer_angle=50)
    spot_b = cs.SpotLight(position=(-2, 3, 0), direction=(0.6, -1, 0), intensity=6.0, inner_angle=40, outer_angle=50)
    point = cs.PointLight(position=(0, 3, 2), intensity=6.0)
    recipe = cs.Recipe(color_format="rgba32float", shadows="map", shadow_map_size=128)
    r = cs.Renderer(64, 64)
    s = _scene(spot_a)
    r.render(s, s.camera, recipe)
    s.set_light(0, point)
    r.render(s, s.camera, recipe)
    s.set_light(0, spot_b)
    got = r.render(s, s.camera, recipe).color[..., :3]
    fresh = _scene(spot_b)
    want = cs.Renderer(64, 64).render(fresh, fresh.camera, recipe).color[..., :3]
    assert float(np.abs(got - want).max()) < 1e-5
