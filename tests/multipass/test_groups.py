"""Grouped accumulation (techniques/multipass/accumulate.py): K sub-frames drawn into their own colour layers, then
one pass adds their sum × 1/N.  The accumulated colour is the float64 numpy mean of the N sub-frames rendered on
their own as plain frames (each sub-frame camera's frame: the per-pixel arithmetic the accumulation buffer
emulates), to float32 summation order, for one group, several, a short last group and one sub-frame per group;
and how many sub-frames a group holds, by memory."""

import numpy as np
import pytest

import chiaroscuro.techniques  # noqa: F401  (registers the multipass record)
from chiaroscuro import demo_scene
from chiaroscuro.render.recipe import Recipe
from chiaroscuro.render.renderer import Renderer
from chiaroscuro.techniques.multipass import accumulate

W, H = 80, 60


@pytest.fixture(scope="module")
def renderer():
    return Renderer(W, H)


def test_a_group_holds_up_to_eight_sub_frames_within_the_memory_budget():
    budget = accumulate.GROUP_BUDGET
    assert budget == 64 * 2**20  # the bound the docstrings and README state
    assert accumulate.group_size(16, 1024, 768, "rgba16float") == 8  # 8 × 6 MiB
    assert accumulate.group_size(4, 1024, 768, "rgba16float") == 4  # never more layers than sub-frames
    assert accumulate.group_size(16, 1024, 1024, "rgba16float") == 8  # 8 × 8 MiB: exactly the budget
    assert accumulate.group_size(16, 1025, 1024, "rgba16float") == 7
    assert accumulate.group_size(16, 1920, 1080, "rgba16float") == 4
    assert accumulate.group_size(16, 1024, 768, "rgba32float") == 5
    assert accumulate.group_size(16, 4096, 4096, "rgba16float") == 1  # a layer over the budget: one at a time


def _mean_of_sub_frames(renderer, scene, recipe):
    """The N sub-frame cameras' plain frames (same shading, no accumulation), averaged in float64."""
    plain = recipe.with_(samples=1, aperture=0.0, shutter=0.0, direct=False)
    frames = [renderer.render(scene, camera, plain).color.astype(np.float64)
              for camera in accumulate.sample_cameras(scene.camera, recipe, W, H)]
    return np.mean(frames, axis=0)


@pytest.mark.parametrize("recipe, budget_layers", [
    (Recipe(samples=8), None),       # one group of 8
    (Recipe(samples=16), None),      # two groups of 8
    (Recipe(samples=66), None),      # eight groups of 8 and one of 2
    (Recipe(aperture=0.25, samples=16), None),
    (Recipe(samples=8), 3),          # 3 + 3 + 2
    (Recipe(samples=5), 1),          # one sub-frame per group
])
def test_accumulated_colour_is_the_mean_of_the_sub_frames(renderer, recipe, budget_layers, monkeypatch):
    if budget_layers is not None:
        monkeypatch.setattr(accumulate, "GROUP_BUDGET", budget_layers * W * H * 16)
    scene = demo_scene("multipass")
    recipe = recipe.with_(color_format="rgba32float")
    n = accumulate.sample_count(recipe)
    frame = renderer.render(scene, scene.camera, recipe)
    colour = frame.color.astype(np.float64)
    mean = _mean_of_sub_frames(renderer, scene, recipe)
    err = np.abs(colour - mean)[..., :3] / np.maximum(np.abs(mean[..., :3]), 1e-3)
    spread = float(np.abs(_mean_of_sub_frames(renderer, scene, recipe.with_(samples=1, aperture=0.0)) - mean).max())
    groups = frame.passes.count("accumulate") + 1
    print(f"N={n} in {groups} groups: max relative |accumulated − numpy mean| {err.max():.2e}; "
          f"the mean differs from one sub-frame by up to {spread:.3f}")
    assert groups == len(range(0, n, accumulate.group_size(n, W, H, recipe.color_format)))
    assert spread > 0.05  # the sub-frames differ, so a lost or doubled sub-frame shows
    assert err.max() < 1e-6


def test_half_float_colour_is_the_mean_rounded_once(renderer):
    # rgba16float frames: the sub-frames are half floats, their sum float32; the average is rounded to half once,
    # within one half-float ulp (lavapipe's float32 -> float16 target conversion rounds toward zero, measured: all
    # 14400 channels equal a numpy float32 model of the sum so rounded; round-to-nearest halves the bound).
    scene = demo_scene("multipass")
    recipe = Recipe(samples=16, color_format="rgba16float")
    colour = renderer.render(scene, scene.camera, recipe).color.astype(np.float64)[..., :3]
    mean = _mean_of_sub_frames(renderer, scene, recipe)[..., :3]
    err = np.abs(colour - mean) / np.maximum(mean, 2.0 ** -14)
    print(f"rgba16float, N=16: max relative error {err.max():.2e} (one half-float ulp: {2.0 ** -10:.2e})")
    assert err.max() <= 2.0 ** -10 * (1 + 1e-5)  # + float32 summation
