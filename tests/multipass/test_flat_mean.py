"""Review finding: a pixel that is the same colour c in every sub-frame must come out c.  The driver scaled each
sum by fl(1/N), and (N·c)·fl(1/N) can fall a float32 ulp short of c, which the rgba16float store (lavapipe
truncates) turns into one half-float step dark: the whole background, and alpha 0.9995, for N = 41, 47, 50
(and 10–13, 24 before grouping).  The sum is now divided by N once."""

from __future__ import annotations

import numpy as np
import pytest

import chiaroscuro as cs


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(96, 72)


@pytest.mark.parametrize("n", [12, 41, 47, 50])
def test_a_flat_background_keeps_its_colour_and_alpha_through_accumulation(renderer, n):
    scene = cs.demo_scene("peer")
    plain = renderer.render(scene, scene.camera, cs.Recipe(direct=False))
    background = np.isnan(plain.aov("position")[..., 0])
    inner = background.copy()  # away from any edge, where a jittered sub-frame could see geometry
    for dy in (-2, 0, 2):
        for dx in (-2, 0, 2):
            inner &= np.roll(np.roll(background, dy, 0), dx, 1)
    assert inner.sum() > 100
    acc = renderer.render(scene, scene.camera, cs.Recipe(samples=n, color_format="rgba16float")).color
    assert (acc[inner][:, 3] == 1.0).all(), np.unique(acc[inner][:, 3])
    assert (acc[inner] == plain.color[inner]).all()
