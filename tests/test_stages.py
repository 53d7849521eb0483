"""The stage mechanism techniques plug into: depth pre-pass, visibility masks, skipped objects."""

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.render import context, registry


@pytest.fixture
def provider():
    """Register a temporary stage provider (in a record of its own); removed after the test."""
    added = []

    def register(fn):
        added.append(registry.register(registry.Technique(f"test stages {len(added)}", stages=(fn,))))

    yield register
    for record in added:
        registry.unregister(record)


def scene_two_lights():
    scene = cs.Scene(background=(0, 0, 0), ambient=(0.2, 0.2, 0.2))
    scene.add(cs.Mesh.plane((6, 6)), material=cs.Material(diffuse=(0.5, 0.5, 0.5), ambient=(0.5, 0.5, 0.5)))
    scene.add(cs.Mesh.icosphere(3, 0.8), material=cs.Material(diffuse=(0.7, 0.2, 0.1)), transform=cs.math3d.translate((0, 0.8, 0)))
    scene.add_light(cs.DirectionalLight(direction=(0, -1, 0), intensity=0.6))
    scene.add_light(cs.PointLight(position=(1, 3, 1), intensity=0.5))
    cam = cs.Camera.look_at((0, 3, 5), (0, 0.5, 0))
    return scene, cam


def test_depth_prepass_gives_the_same_image(provider):
    scene, cam = scene_two_lights()
    r = cs.Renderer(96, 64)
    recipe = cs.Recipe(color_format="rgba32float")
    plain = r.render(scene, cam, recipe).color.copy()
    provider(lambda recipe, scene: [context.Stage("probe", context.VISIBILITY, lambda ctx: None, needs_depth=True)])
    frame = r.render(scene, cam, recipe)
    assert frame.passes == ("depth", "scene")
    # Shading over the pre-pass depth (`equal`, @invariant positions) must hit every pixel exactly once.
    assert np.abs(frame.color - plain).max() < 1e-6


def test_visibility_mask_scales_one_light(provider):
    scene, cam = scene_two_lights()
    r = cs.Renderer(96, 64)
    recipe = cs.Recipe(color_format="rgba32float")
    both = r.render(scene, cam, recipe).color.copy()
    scene_amb = cs.Scene(background=(0, 0, 0), ambient=scene.ambient)
    for o in scene.objects:
        scene_amb.add(o.mesh, material=o.material, transform=o.transform)
    scene_amb.add_light(scene.lights[1])
    without_first = r.render(scene_amb, cam, recipe).color.copy()

    def half_shadow(ctx):
        # A mask pass that only clears light 0's layer to 0.25.
        att = ctx.visibility_layer(0)
        att["clear_value"] = (0.25, 0, 0, 0)
        ctx.begin_render_pass("mask", color_attachments=[att], depth=False).end()

    provider(lambda recipe, scene: [context.Stage("mask", context.VISIBILITY, half_shadow)])
    frame = r.render(scene, cam, recipe)
    expected = without_first + 0.25 * (both - without_first)
    covered = frame.coverage
    assert np.abs(frame.color - expected)[covered].max() < 1e-5
    vis = frame.aov("visibility", light=0)
    assert np.allclose(vis[covered], 0.25) and np.all(vis[~covered] == 1)
    assert np.all(frame.aov("visibility", light=1) == 1)


def test_skipped_objects_are_not_drawn(provider):
    scene, cam = scene_two_lights()

    def skip_sphere(ctx):
        ctx.skip_objects.add(1)

    renderer = cs.Renderer(64, 48)
    drawn = renderer.render(scene, cam).aov("object_id").copy()
    sphere = drawn == 1
    assert sphere.sum() > 100  # control: without the stage the sphere covers part of the image
    provider(lambda recipe, scene: [context.Stage("skip", context.LIGHT_SPACE, skip_sphere)])
    ids = renderer.render(scene, cam).aov("object_id")
    assert 1 not in set(np.unique(ids))
    # Where the sphere was, the plane behind it shows (it is not drawn over), and nothing else changes.
    assert (ids[sphere] == 0).mean() > 0.5 and np.array_equal(ids[~sphere], drawn[~sphere])
