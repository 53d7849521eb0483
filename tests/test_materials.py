"""Material colours given as strings, and a Frame shown inline in Jupyter."""

import io

import numpy as np
import pytest
from PIL import Image

import chiaroscuro as cs


def srgb_decoded(byte):
    """IEC 61966-2-1 decoding of one 8-bit sRGB value, written out independently of the library."""
    c = byte / 255.0
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


@pytest.mark.parametrize("text, srgb", [
    ("red", (255, 0, 0)), ("Red", (255, 0, 0)), ("steelblue", (70, 130, 180)), ("#ff8000", (255, 128, 0)),
    ("#f80", (255, 136, 0)), ("white", (255, 255, 255)), ("  black ", (0, 0, 0)),
])
def test_colour_strings_are_srgb_decoded_to_linear(text, srgb):
    m = cs.Material(diffuse=text, specular=text, emissive=text, ambient=text)
    expected = tuple(srgb_decoded(c) for c in srgb)
    for value in (m.diffuse, m.specular, m.emissive, m.ambient):
        assert np.allclose(value, expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("bad", ["redd", "#12345", "", "rgb(1,2)"])
def test_bad_colour_string_names_the_value(bad):
    with pytest.raises(cs.InputError) as info:
        cs.Material(diffuse=bad)
    assert repr(bad) in str(info.value)


@pytest.mark.parametrize("bad", [object(), (1, 2), ("a", "b", "c"), (1, -1, 0)])
def test_bad_colour_values_are_the_librarys_error(bad):
    with pytest.raises(cs.InputError, match="colour"):
        cs.Material(diffuse=bad)


def test_a_named_colour_renders_as_its_linear_value():
    scene = cs.Scene(background=(0, 0, 0))
    scene.add(cs.Mesh.icosphere(2), material=cs.Material(diffuse="#808080"))
    cam = cs.Camera.look_at((0, 0, 4), (0, 0, 0))
    frame = cs.Renderer(32, 32).render(scene, cam, cs.Recipe(shading="unlit", color_format="rgba32float"))
    assert np.allclose(frame.color[16, 16, :3], srgb_decoded(128), atol=1e-6)
    # ... and written back as the same 8-bit sRGB value.
    assert np.abs(frame.image_array()[16, 16, :3].astype(int) - 128).max() <= 1


def test_frame_repr_png_is_the_image():
    scene = cs.demo_scene("spheres")
    frame = cs.Renderer(40, 30).render(scene, scene.camera)
    png = frame._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    shown = np.asarray(Image.open(io.BytesIO(png)))
    assert np.array_equal(shown, frame.image_array())



@pytest.mark.parametrize("term", ["specular_texture", "shininess_texture", "emissive_texture", "texture"])
def test_a_material_swapped_for_one_with_another_texture_is_drawn_with_it(term):
    """Replacing an object's material by one with a texture for another term redraws with that texture, as a
    fresh renderer draws it (the recorded draws and bind groups were kept when only the diffuse texture was
    compared: the new texture went unseen)."""
    quad = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    scene = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    terms = dict(diffuse=(0.3, 0.3, 0.3), specular=(0.5, 0.5, 0.5), shininess=64.0, emissive=(0.2, 0.2, 0.2))
    obj = scene.add(cs.Mesh(quad, [[0, 1, 2], [0, 2, 3]], uvs=quad[:, :2]), material=cs.Material(**terms))
    scene.add_light(cs.DirectionalLight(direction=(0.2, -0.1, -1.0)))
    camera = cs.Camera.look_at((0.5, 0.5, 2), (0.5, 0.5, 0), orthographic=True, ortho_height=1.0, near=0.5, far=5)
    recipe = cs.Recipe(color_format="rgba32float")
    renderer = cs.Renderer(16, 16)
    texels = np.zeros((2, 2, 4), np.uint8)
    texels[..., 3] = 255
    texels[0, 0, :3] = 255
    before = renderer.render(scene, camera, recipe).color[..., :3]
    obj.material = cs.Material(**terms, **{term: texels})
    after = renderer.render(scene, camera, recipe).color[..., :3]
    fresh = cs.Renderer(16, 16).render(scene, camera, recipe).color[..., :3]
    assert np.abs(fresh - before).max() > 0.05  # the texture shows
    assert np.abs(after - fresh).max() <= 1e-6
