"""The surface-detail demo scenes and their gallery cards: the scenes build with every tile the records can
draw, each card meets its check, and the checks reject frames whose relief is wrong (they can fail)."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

import chiaroscuro as cs
from chiaroscuro.cli import main
from chiaroscuro.render import recipe_from_techniques, registry
from chiaroscuro.scene.material import BumpMap
from chiaroscuro.techniques.surface import demos, height_fields

#: Big enough that a tile's texels are about a pixel (the relief check is per pixel).
W, H = 480, 360


def _cards():
    from chiaroscuro import gallery

    return {c.name: c for c in gallery.CARDS}


def test_the_tiles_are_the_columns_times_the_fields():
    scene = cs.demo_scene("surface-detail")
    columns = [label for label, _ in demos.COLUMNS]
    assert columns == ["plain", "normal map", "bump map", "parallax (offset limiting)", "parallax occlusion", "distance map"]
    names = [o.name for o in scene.objects]
    assert names == [f"{f.name}, {label}" for f in demos.fields() for label in columns]
    for label, kind in (("parallax occlusion", "parallax"), ("distance map", "distance-map")):
        assert registry.material_slot("surface", kind) is not None, label


def test_the_fields_read_as_relief():
    """Each field spans most of [0, 1] (joints low, faces high) and tiles (its albedo follows it)."""
    for field in demos.fields():
        assert field.height.shape == (demos.FIELD_SIZE,) * 2
        assert field.height.max() - field.height.min() > 0.8
        albedo = field.albedo()
        low, high = field.height < 0.2, field.height > 0.7
        assert np.allclose(albedo[low].mean(0), field.low, atol=0.02) and np.allclose(albedo[high].mean(0), field.high, atol=0.02)


@pytest.fixture(scope="module")
def surface_frame():
    scene = cs.demo_scene("surface-detail")
    return cs.Renderer(W, H).render(scene, scene.camera, recipe_from_techniques(("blinn-phong",))), scene


def test_surface_detail_card_meets_its_check(surface_frame):
    frame, scene = surface_frame
    card = _cards()["surface-detail"]
    measure = card.check.measure(frame, scene)
    assert measure.ok, measure.sentence
    assert "normal map" in measure.sentence and "bump map" in measure.sentence


def test_the_relief_check_rejects_a_flipped_normal_map(surface_frame):
    """A DirectX (green-down) normal map on the normal-map tiles: the check sees the bumps lit the wrong way."""
    _, scene = surface_frame
    flipped = cs.demo_scene("surface-detail")
    for o in flipped.objects:
        if o.material.normal_map is not None:
            field = demos.normal_map_relief(o)[0]
            nm = height_fields.normal_map_from_height(field, demos.depth_over_texel())
            nm[..., 1] = 1.0 - nm[..., 1]
            o.material = cs.Material(diffuse=o.material.diffuse, texture=o.material.texture, normal_map=nm)
    frame = cs.Renderer(W, H).render(flipped, flipped.camera)
    measure = _cards()["surface-detail"].check.measure(frame, flipped)
    assert not measure.ok, measure.sentence


def test_the_relief_check_rejects_a_bump_twice_as_high():
    """A frame whose bump maps are twice the scene's: measured against the scene, the tilted normals disagree."""
    scene = cs.demo_scene("surface-detail")
    doubled = cs.demo_scene("surface-detail")
    for o in doubled.objects:
        if isinstance(o.material.surface, BumpMap):
            o.material = cs.Material(diffuse=o.material.diffuse, texture=o.material.texture,
                                     surface=BumpMap(o.material.surface.height, scale=2 * demos.DEPTH))
    frame = cs.Renderer(W, H).render(doubled, doubled.camera)
    assert not _cards()["surface-detail"].check.measure(frame, scene).ok


def test_bump_environment_reflects_about_the_tilted_normal():
    """The bump map and the environment slot compose (their WGSL once both declared `map_sampler`), and the
    mirror's colour follows the bumped normal: the card's check holds, and fails against plain spheres."""
    scene = cs.demo_scene("bump-environment")
    recipe = recipe_from_techniques(("blinn-phong", "environment"))
    frame = cs.Renderer(240, 180).render(scene, scene.camera, recipe)
    check = _cards()["bump-environment"].check
    measure = check.measure(frame, scene)
    assert measure.ok, measure.sentence
    plain = cs.demo_scene("bump-environment")
    for o in plain.objects:
        if isinstance(o.material.surface, BumpMap):
            m = o.material
            o.material = cs.Material(diffuse=m.diffuse, reflectivity=m.reflectivity, transmission=m.transmission, ior=m.ior)
    flat = cs.Renderer(240, 180).render(plain, plain.camera, recipe)
    assert not check.measure(flat, scene).ok


def test_cli_renders_the_demos(tmp_path):
    out = tmp_path / "surface.png"
    assert main(["render", "surface-detail", "--size", "96x72", "-o", str(out)]) == 0
    image = np.asarray(Image.open(out))
    assert image.shape[:2] == (72, 96) and image.std() > 5  # tiles on the background, not an empty frame


def test_uv_gradients_of_a_placed_plane():
    """The relief check's ∇u, ∇v on a scaled, turned plane: +x/(2·sx) and −z/(2·sz) turned (u along +x, v along −z)."""
    from chiaroscuro import math3d
    from chiaroscuro.reference import checks, raycast as rc

    scene = cs.Scene()
    turn = math3d.rotate((0, 0, 1), 30)
    scene.add(cs.Mesh.plane((2.0, 4.0)), transform=math3d.compose(turn, math3d.scale((2.0, 2.0, 2.0))))
    camera = cs.Camera.look_at(eye=(-2.0, 4.0, 1.0), target=(0, 0, 0), fov_y=60, near=0.1, far=20)
    origins, dirs, _ = rc.camera_rays(camera, 16, 12)
    hit = rc.cast_meshes(checks._render_items(scene), origins, dirs, require_embree=True)
    grad_u, grad_v = checks._uv_gradients(scene, hit)
    on = hit["object"] == 0
    assert on.sum() > 50
    r = np.asarray(turn, np.float64)[:3, :3]
    assert np.allclose(grad_u[on], r @ np.array([1.0, 0, 0]) / 4.0, atol=1e-9)
    assert np.allclose(grad_v[on], r @ np.array([0, 0, -1.0]) / 8.0, atol=1e-9)
