"""The forward pass's plain vertex outputs (render/varyings.PLAIN_ENTRIES): draws that read neither uv nor vertex
colours carry only world position and normal.  Trimming must not change a pixel: every frame here is rendered
twice, trimmed and with every draw on the full outputs (shading.TRIM_VARYINGS = False), and compared — colour
(≤ 1 LSB of the 8-bit image, ≤ 1e-6 in linear float), depth and AOVs — on a scene that exercises every slot
default and every reason not to trim: the demo scene's three light kinds and textured ground, a mesh with vertex
colours, a material with specular, shininess and emissive textures, and a two-sided sheet seen from behind; and
through the depth pre-pass (planar shadows), drawn with the plain outputs whatever the material."""

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro import math3d
from chiaroscuro.render import shading
from chiaroscuro.render.recipe import recipe_from_techniques
from chiaroscuro.render.varyings import PLAIN_ENTRIES

SIZE = (160, 120)


def _checker(n=8):
    ij = np.add.outer(np.arange(n), np.arange(n)) % 2
    texels = np.zeros((n, n, 4), np.uint8)
    texels[..., :3] = np.where(ij[..., None] == 1, 230, 40)
    texels[..., 3] = 255
    return texels


def _scene():
    scene = cs.demo_scene("demo")  # directional, point and spot light; a diffuse texture on the ground
    quad = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    uvs = quad[:, :2]
    coloured = cs.Mesh(quad, faces, colors=[[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]])
    scene.add(coloured, material=cs.Material(diffuse=(0.9, 0.9, 0.9), two_sided=True),
              transform=math3d.translate((-1.5, 0.3, 1.0)))
    textured = cs.Mesh(quad, faces, uvs=uvs)
    scene.add(textured, material=cs.Material(diffuse=(0.6, 0.5, 0.4), specular=(0.5, 0.5, 0.5), specular_texture=_checker(),
                                             shininess_texture=_checker(4), emissive=(0.2, 0.1, 0.0),
                                             emissive_texture=_checker(2), two_sided=True),
              transform=math3d.translate((0.5, 0.3, 1.0)))
    # Wound clockwise seen from the camera (on +z): its back face is the one drawn, the normal turned towards it.
    sheet = cs.Mesh(quad, faces[:, ::-1])
    scene.add(sheet, material=cs.Material(diffuse=(0.3, 0.8, 0.4), specular=(0.4, 0.4, 0.4), two_sided=True),
              transform=math3d.translate((-0.5, 1.6, 1.0)))
    return scene


def _frames(monkeypatch, trim, recipe):
    monkeypatch.setattr(shading, "TRIM_VARYINGS", trim)
    scene = _scene()  # a fresh scene and renderer: no bundle recorded by the other setting is reused
    frame = cs.Renderer(*SIZE).render(scene, scene.camera, recipe)
    return frame.image_array().astype(int), frame.color, frame.depth, {a: frame.aov(a) for a in ("normal", "position", "object_id")}


@pytest.mark.parametrize("techniques", [("blinn-phong",), ("shadow-map",), ("planar",), ("unlit",)])
def test_trimmed_outputs_draw_the_same_image(monkeypatch, techniques):
    recipe = recipe_from_techniques(list(techniques)).with_(color_format="rgba32float")
    full = _frames(monkeypatch, False, recipe)
    trimmed = _frames(monkeypatch, True, recipe)
    assert np.abs(full[0] - trimmed[0]).max() <= 1
    assert np.nanmax(np.abs(full[1] - trimmed[1])) <= 1e-6
    assert np.array_equal(np.isnan(full[2]), np.isnan(trimmed[2]))
    assert np.nanmax(np.abs(np.nan_to_num(full[2]) - np.nan_to_num(trimmed[2]))) <= 1e-7
    for name in ("normal", "position"):
        assert np.array_equal(np.isnan(full[3][name]), np.isnan(trimmed[3][name])), name
        assert np.nanmax(np.abs(full[3][name] - trimmed[3][name])) <= 1e-6, name
    assert np.array_equal(full[3]["object_id"], trimmed[3]["object_id"])
    assert (trimmed[3]["object_id"] >= 0).mean() > 0.3  # the comparison covers the objects, not the background


def test_only_draws_that_read_neither_uv_nor_colour_are_trimmed():
    scene = _scene()
    renderer = cs.Renderer(*SIZE)
    renderer.render(scene, scene.camera)
    from chiaroscuro.render.shading import SlotContext, shading_spec, trimmed_entries

    ctx = SlotContext(renderer.gpu, renderer.scene_gpu(scene))
    entries = [trimmed_entries(shading_spec(ctx, i, o), o)[4] for i, o in enumerate(scene.objects)]
    plain, full = (PLAIN_ENTRIES["vs_forward"], PLAIN_ENTRIES["fs_forward"]), ("vs_forward", "fs_forward")
    assert scene.objects[0].material.texture is not None and entries[0] == full  # the demo's textured ground
    assert entries[-3] == full  # vertex colours
    assert entries[-2] == full  # specular, shininess and emissive textures
    assert entries[-1] == plain  # the sheet
    assert sum(e == plain for e in entries) >= 3  # the demo's untextured solids too


def test_unlit_draws_that_read_neither_uv_nor_colour_carry_only_the_position(monkeypatch):
    # fs_unlit reads uv and vertex colour only: an unlit draw with no texture and no vertex colours takes
    # UNLIT_PLAIN_ENTRIES (clip position alone), the others the full outputs; the image is the same to the bit.
    from chiaroscuro.render import scene_gpu
    from chiaroscuro.render.varyings import UNLIT_ENTRIES, UNLIT_PLAIN_ENTRIES

    drawn = []
    original = scene_gpu.render_pipeline

    def spy(*args, **kwargs):
        drawn.append((kwargs.get("vertex_entry"), kwargs.get("fragment_entry")))
        return original(*args, **kwargs)

    monkeypatch.setattr(scene_gpu, "render_pipeline", spy)
    recipe = recipe_from_techniques(["unlit"]).with_(color_format="rgba32float")
    trimmed = _frames(monkeypatch, True, recipe)
    unlit_draws = [e for e in drawn if e[1] in (UNLIT_ENTRIES[1], UNLIT_PLAIN_ENTRIES[1])]
    scene = _scene()
    expected = [shading.unlit_entries(o) for o in scene.objects]
    assert expected[0] == UNLIT_ENTRIES and expected[-3] == UNLIT_ENTRIES and expected[-2] == UNLIT_ENTRIES
    assert expected[-1] == UNLIT_PLAIN_ENTRIES and expected.count(UNLIT_PLAIN_ENTRIES) >= 3
    assert UNLIT_PLAIN_ENTRIES in unlit_draws and UNLIT_ENTRIES in unlit_draws  # the frame drew both kinds
    drawn.clear()
    full = _frames(monkeypatch, False, recipe)
    assert UNLIT_PLAIN_ENTRIES not in drawn
    assert np.array_equal(full[0], trimmed[0]) and np.array_equal(full[1], trimmed[1])
