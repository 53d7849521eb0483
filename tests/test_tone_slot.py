"""The tone slot (render/shading.py, forward.wgsl's shade()): the last step of the composition, seeing the
finished colour (every light, shadow, ambient and environment term) and the fragment's pixel.  A test-only
tone choice that inverts the colour left of a pixel column must give 1 − the plain frame there and the plain
frame elsewhere; a material without a tone choice is drawn as it is."""

from __future__ import annotations

import numpy as np

import chiaroscuro as cs
from chiaroscuro.gpu.layout import register_generated
from chiaroscuro.render.registry import Technique, registered
from chiaroscuro.render.shading import MaterialSlot, Slot, SlotFill
from chiaroscuro.scene.material import Tone

register_generated("tests/invert_tone.wgsl", """
#include "forward_shading.wgsl"
override INVERT_LEFT_OF: f32 = 0.0;
fn tone(s: Surface, p: Params, pixel: vec2<f32>, color: vec3<f32>) -> vec3<f32> {
    if (pixel.x < INVERT_LEFT_OF) {
        return vec3<f32>(1.0) - color;
    }
    return color;
}
""")
INVERT_SLOT = Slot("tone", "invert-test", "tests/invert_tone.wgsl")


class Invert(Tone):
    slot_name = "invert-test"

    def __init__(self, column):
        self.column = column


INVERT = Technique("invert-tone-test", slots=(MaterialSlot(
    "tone", "invert-test", lambda ctx, obj, choice: SlotFill(INVERT_SLOT, (("INVERT_LEFT_OF", float(choice.column)),))),))
W, H = 96, 64


def _scene(tone=None):
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.1, 0.1, 0.1))
    scene.add(cs.Mesh.icosphere(3, 1.0), material=cs.Material(diffuse=(0.7, 0.4, 0.2), specular=(0.3, 0.3, 0.3), tone=tone))
    scene.add_light(cs.DirectionalLight(direction=(-0.3, -0.5, -1.0), intensity=0.9))
    return scene


def test_tone_slot_sees_the_finished_colour_and_the_pixel():
    camera = cs.Camera.look_at((0, 0, 3.2), (0, 0, 0), fov_y=50)
    renderer = cs.Renderer(W, H)
    recipe = cs.Recipe(color_format="rgba32float")
    plain = renderer.render(_scene(), camera, recipe).color[..., :3]
    with registered(INVERT):
        toned = renderer.render(_scene(Invert(40)), camera, recipe).color[..., :3]
    covered = plain.sum(-1) > 0
    left = np.zeros_like(covered)
    left[:, :40] = True
    assert covered[:, :40].any() and covered[:, 40:].any()
    np.testing.assert_allclose(toned[covered & left], 1.0 - plain[covered & left], atol=1e-6)
    np.testing.assert_allclose(toned[covered & ~left], plain[covered & ~left], atol=1e-6)


def test_a_tone_must_be_a_tone_choice():
    import pytest

    with pytest.raises(cs.InputError, match="tone"):
        cs.Material(tone="hatching")
