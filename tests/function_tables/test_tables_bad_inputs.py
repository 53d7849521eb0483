"""Bad inputs to the function tables: each a ChiaroscuroError (InputError) with a sentence to act on."""

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.gpu.device import get_gpu
from chiaroscuro.techniques.brdf import lobe_table
from chiaroscuro.techniques.brdf.lobe_table_scenes import furnace_sphere


def _too_bright():
    # |C|^n·2π/(n + 1) = 2^30·0.2: more than a rgba16float texel holds.
    return cs.Lafortune(lobes=(cs.LafortuneLobe(-2.0, 2.0, -2.0, 30.0),), environment_weights="table", name="too-bright")


def test_a_lobe_too_bright_for_the_table_is_refused():
    with pytest.raises(cs.InputError, match="more than the lobe table holds .* environment_weights='analytic'"):
        lobe_table.lobe_table(get_gpu(), _too_bright())


def test_rendering_it_raises_before_drawing(tmp_path):
    scene = furnace_sphere(_too_bright())
    with pytest.raises(cs.InputError, match="lobe 0 of 'too-bright'"):
        cs.Renderer(32, 32).render(scene, scene.camera)
    # The same lobes weighted analytically render.
    analytic = furnace_sphere(cs.Lafortune(lobes=_too_bright().lobes, environment_weights="analytic"))
    frame = cs.Renderer(32, 32).render(analytic, analytic.camera)
    assert np.isfinite(frame.color).all()


def test_bad_environment_weights():
    with pytest.raises(cs.InputError, match="environment_weights must be one of auto, analytic, table"):
        cs.Lafortune.preset("clay", environment_weights="tables")
