"""White furnace of every published Lafortune preset with the lobe table (issue 11's oracle "white-furnace
albedo of a preset vs numpy quadrature (≤ 1 %)"): under Environment.constant(1), no lights and no ambient,
the GPU frame is the directional albedo ρd + Σ ρs·W(wo) at each pixel; the oracle integrates the BRDF
over the hemisphere in numpy (reference/lobe_integral.py) at each pixel's analytic wo (ray–sphere hits)."""

import pytest

import chiaroscuro as cs
from chiaroscuro.techniques.brdf.lobe_table_scenes import furnace_errors

SIZE = 96
#: Pixels the oracle integrates per preset (chosen at random among the sphere's inner pixels).
SAMPLES = 120


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(SIZE, SIZE)


@pytest.mark.parametrize("name", list(cs.LAFORTUNE_PRESETS))
def test_white_furnace_of_every_preset_with_the_table(renderer, name):
    rel = furnace_errors(cs.Lafortune.preset(name, environment_weights="table"), SIZE, SAMPLES, renderer=renderer)
    print(f"{name}: table furnace error max {rel.max():.4f}, mean {rel.mean():.5f} over {len(rel)} px")
    assert rel.max() <= 0.01


def test_analytic_weights_furnace_error_is_reported(renderer):
    """The analytic weights are exact only while the lobe stays above the horizon: their error is printed
    (the bench reports it too), bounded loosely; the table's is below it for the fits with wide lobes."""
    for name in ("blue-paint", "clay", "primer", "off-specular"):
        analytic = furnace_errors(cs.Lafortune.preset(name, environment_weights="analytic"), SIZE, 60, renderer=renderer)
        table = furnace_errors(cs.Lafortune.preset(name, environment_weights="table"), SIZE, 60, renderer=renderer)
        print(f"{name}: analytic furnace error max {analytic.max():.4f} mean {analytic.mean():.4f}; "
              f"table max {table.max():.4f} mean {table.mean():.5f}")
        assert analytic.max() < 2.0
        assert table.mean() <= analytic.mean()


def test_the_default_weights_are_the_table_where_it_holds_the_lobes(renderer):
    """environment_weights="auto" (the default) draws an environment-lit preset with its lobe table: the white
    furnace within 1 % (the analytic weights err by tens of per cent on primer's wide lobes at the rim)."""
    primer = cs.Lafortune.preset("primer")
    assert primer.environment_weights == "auto"
    rel = furnace_errors(primer, SIZE, SAMPLES, renderer=renderer)
    print(f"primer, default weights: furnace error max {rel.max():.4f}")
    assert rel.max() <= 0.01


def test_no_table_is_built_for_a_material_without_environment_light():
    from chiaroscuro.gpu.device import get_gpu
    from chiaroscuro.techniques.brdf import lafortune

    gpu = get_gpu()
    lobes = (cs.LafortuneLobe(-0.9, 1.0, -0.9, 33.0, (0.7, 0.6, 0.5)),)  # values no other test tabulates
    before = len(gpu.cache("function_tables"))
    fill = lafortune.lafortune_fill(gpu, cs.Lafortune(lobes=lobes), environment_lit=False)
    assert dict(fill.constants)["LAFORTUNE_TABLE"] == 0 and len(gpu.cache("function_tables")) == before
    lit = lafortune.lafortune_fill(gpu, cs.Lafortune(lobes=lobes), environment_lit=True)
    assert dict(lit.constants)["LAFORTUNE_TABLE"] == 1
    analytic = lafortune.lafortune_fill(gpu, cs.Lafortune(lobes=lobes, environment_weights="analytic"), environment_lit=True)
    assert dict(analytic.constants)["LAFORTUNE_TABLE"] == 0
