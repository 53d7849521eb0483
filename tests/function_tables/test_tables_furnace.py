"""White furnace of every published Lafortune preset with the lobe table (issue 11's oracle "white-furnace
albedo of a preset vs numpy quadrature (≤ 1 %)"): under Environment.constant(1), no lights and no ambient,
the GPU frame is the directional albedo ρd + Σ ρs·W(wo) at each pixel; the oracle integrates the BRDF
over the hemisphere in numpy (reference/lobe_integral.py) at each pixel's analytic wo (ray–sphere hits)."""

import numpy as np
import pytest
from scipy import ndimage

import chiaroscuro as cs
from chiaroscuro.reference.lobe_integral import directional_albedo
from chiaroscuro.techniques.function_tables.scenes import furnace_sphere, sphere_local_directions

SIZE = 96
#: Pixels the oracle integrates per preset (chosen at random among the sphere's inner pixels).
SAMPLES = 120
F32 = cs.Recipe(color_format="rgba32float")


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(SIZE, SIZE)


def furnace_errors(renderer, brdf, samples=SAMPLES, seed=0):
    """(relative errors |frame / oracle − 1| at `samples` inner pixels, their wo.n)."""
    scene = furnace_sphere(brdf)
    frame = renderer.render(scene, scene.camera, F32)
    hit, wo = sphere_local_directions(scene.camera, SIZE, SIZE)
    drawn = frame.aov("object_id") >= 0
    # The one-pixel silhouette band is left out (the mesh's outline is not the analytic sphere's).
    inner = ndimage.binary_erosion(hit & drawn, iterations=1)
    rows, cols = np.nonzero(inner)
    pick = np.random.default_rng(seed).choice(len(rows), size=min(samples, len(rows)), replace=False)
    rows, cols = rows[pick], cols[pick]
    oracle = directional_albedo(brdf, wo[rows, cols])
    got = frame.color[rows, cols, :3]
    return np.abs(got / oracle - 1), wo[rows, cols, 1]


@pytest.mark.parametrize("name", list(cs.LAFORTUNE_PRESETS))
def test_white_furnace_of_every_preset_with_the_table(renderer, name):
    rel, cos_o = furnace_errors(renderer, cs.Lafortune.preset(name, environment_weights="table"))
    print(f"{name}: table furnace error max {rel.max():.4f}, mean {rel.mean():.5f} over {len(rel)} px "
          f"(wo.n {cos_o.min():.2f}..{cos_o.max():.2f})")
    assert rel.max() <= 0.01


def test_analytic_weights_furnace_error_is_reported(renderer):
    """The analytic weights are exact only while the lobe stays above the horizon: their error is printed
    (the bench reports it too), bounded loosely; the table's is below it for the fits with wide lobes."""
    for name in ("blue-paint", "clay", "primer", "off-specular"):
        analytic, cos_o = furnace_errors(renderer, cs.Lafortune.preset(name, environment_weights="analytic"), samples=60)
        table, _ = furnace_errors(renderer, cs.Lafortune.preset(name, environment_weights="table"), samples=60)
        print(f"{name}: analytic furnace error max {analytic.max():.4f} mean {analytic.mean():.4f}; "
              f"table max {table.max():.4f} mean {table.mean():.5f}")
        assert analytic.max() < 2.0
        assert table.mean() <= analytic.mean()
