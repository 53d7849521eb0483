"""The Lafortune gallery cards and bench scenes (techniques/brdf/demos.py, scenes.py): a card per preset, each
checked by checks.lafortune — which must fail a frame whose lobes or environment light are not the scene's —
and bench scenes that differ only in their materials."""

from __future__ import annotations

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.reference import checks
from chiaroscuro.render import recipe_from_techniques, registry
from chiaroscuro.techniques.brdf import demos, scenes
from chiaroscuro.techniques.environment.scenes import sky

W, H = 120, 60


def test_every_preset_has_its_card_showing_it():
    cards = {c.name: c for c in registry.cards()}
    assert set(demos.MEASURED + demos.ORIENTATIONS) == set(cs.LAFORTUNE_PRESETS)
    for preset in cs.LAFORTUNE_PRESETS:
        card = cards[demos.scene_name(preset)]
        scene = registry.demo_scene(card.scene)
        brdfs = [o.material.brdf for o in scene.objects]
        assert brdfs[0].name == preset and brdfs[1].name == preset
        assert scene.objects[0].material.environment_lighting == 0 and scene.objects[1].material.environment_lighting == 1
        assert scene.environment is not None and "environment" in card.techniques and card.check is not None
        assert all(o.mesh.has_uvs for o in scene.objects)  # the anisotropic lobes' tangent frame


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def _frame(renderer, scene, name):
    return renderer.render(scene, scene.camera, recipe_from_techniques(("blinn-phong", "environment")))


@pytest.mark.parametrize("preset", ["anisotropic", "blue-paint"])
def test_the_lafortune_check_meets_the_card_and_fails_a_wrong_frame(renderer, preset):
    """The card's frame meets checks.lafortune; the same check fails frames drawn with other lobes (the Phong lobe
    in place of the preset) or without the environment's light on the middle sphere."""
    check = checks.lafortune(sky)
    scene = registry.demo_scene(demos.scene_name(preset))
    right = check.measure(_frame(renderer, scene, preset), scene)
    assert right.ok, right.sentence
    other_lobes = registry.demo_scene(demos.scene_name(preset))
    for obj in other_lobes.objects[:2]:
        obj.material = cs.Material(diffuse=obj.material.diffuse, brdf=cs.Lafortune.preset("phong-lobe"),
                                   environment_lighting=obj.material.environment_lighting)
    no_environment = registry.demo_scene(demos.scene_name(preset))
    no_environment.objects[1].material = cs.Material(diffuse=None, brdf=cs.Lafortune.preset(preset))
    for wrong_scene in (other_lobes, no_environment):
        wrong = check.measure(_frame(renderer, wrong_scene, preset), scene)
        print(preset, right.figure, "vs", wrong.figure)
        assert not wrong.ok, wrong.sentence


def test_lobe_quadrature_of_a_linear_sky_is_exact():
    """P_n of L(ω) = a + b·ω is a + b·axis·(n + 1)/(n + 2) (the mean of cos θ under the normalised cos^n lobe)."""
    a, b = np.array([0.3, 0.5, 0.7]), np.array([[0.2, -0.1, 0.05], [0.4, 0.3, -0.2], [-0.1, 0.2, 0.1]])
    axes = np.array([[0.0, 1.0, 0.0], [0.6, 0.0, 0.8], [-0.48, 0.6, 0.64]])
    for n in (1.0, 8.0, 64.0):
        got = checks.lobe_quadrature(lambda w: a + w @ b, axes, n)
        np.testing.assert_allclose(got, a + (axes @ b) * (n + 1) / (n + 2), atol=1e-3)  # the midpoint rule on √q (n = 1): 3e-4


def test_bench_scenes_differ_only_in_their_materials():
    for lighting in scenes.LIGHTING:
        pair = [registry.demo_scene(scenes.scene_name(m, lighting)) for m in scenes.MODELS]
        assert [o.mesh.vertices.shape for o in pair[0].objects] == [o.mesh.vertices.shape for o in pair[1].objects]
        assert np.array_equal(pair[0].camera.view, pair[1].camera.view) and pair[0].lights == pair[1].lights
        assert (pair[0].environment is None) == (pair[1].environment is None) == (lighting == "lights")
        assert isinstance(pair[1].objects[0].material.brdf, cs.Lafortune) and len(pair[1].objects[0].material.brdf.lobes) == 3
        assert not isinstance(pair[0].objects[0].material.brdf, cs.Lafortune)
    assert len(scenes.BENCH_FIGURES) == len(scenes.TIMED_PRESETS) + 1 and set(scenes.BENCH_FIGURES) <= set(registry.bench_figures())
    assert all(len(cs.Lafortune.preset(p).lobes) == 3 for p in scenes.TIMED_PRESETS)
