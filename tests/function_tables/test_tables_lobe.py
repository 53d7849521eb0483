"""The Lafortune lobe table (techniques/brdf/lobe_table.py) against numpy quadrature of the lobe's
hemispherical integral (reference/lobe_integral.py: a 2-D rule over the sphere, the BRDF as written), read
on the GPU exactly as the Lafortune slot reads it (linear filtering, seamless cube edges), at random
directions above the horizon."""

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.gpu.device import get_gpu
from chiaroscuro.reference.lobe_integral import lobe_integral
from chiaroscuro.techniques.environment.cubemap import direction_to_face
from chiaroscuro.render import cube_tables as cube_table
from chiaroscuro.techniques.brdf import lobe_table

#: "Not tiny": W at least this fraction of its largest value over the directions probed.
NOT_TINY = 0.1


def random_directions(count, seed):
    """Unit cube-table directions d with d.z = wo.n > 0, and wo = (d.x, d.z, d.y) (the slot's lookup)."""
    d = np.random.default_rng(seed).normal(size=(count, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d[:, 2] = np.abs(d[:, 2])
    return d, np.stack([d[:, 0], d[:, 2], d[:, 1]], -1)


def near_seam(d, size):
    """Directions within one texel of a cube face's edge: there seamless filtering's 2×2 footprint takes a
    texel of the next face as if it lay on this face's plane, a first-order error (reported apart)."""
    _, s, t = direction_to_face(d)
    return np.maximum(np.abs(s), np.abs(t)) > 1 - 2.0 / size


@pytest.mark.parametrize("name", list(cs.LAFORTUNE_PRESETS))
def test_lobe_table_matches_numpy_quadrature(name):
    gpu = get_gpu()
    brdf = cs.Lafortune.preset(name, environment_weights="table")
    table = lobe_table.lobe_table(gpu, brdf)
    d, wo = random_directions(160, seed=7)
    seam = near_seam(d, lobe_table.TABLE_SIZE)
    worst, worst_seam = 0.0, 0.0
    for j, lobe in enumerate(brdf.lobes):
        got = cube_table.sample_cube_table(gpu, table, d, j)
        for c in range(1 if lobe.grey else 3):
            exact = lobe_integral(lobe.coefficients()[c], float(lobe.n[c]), wo)
            big = exact >= NOT_TINY * exact.max()
            rel = np.abs(got[:, c] - exact) / np.maximum(exact, 1e-30)
            worst = max(worst, rel[big & ~seam].max())
            if np.any(big & seam):
                worst_seam = max(worst_seam, rel[big & seam].max())
    print(f"{name}: lobe table vs quadrature, max relative error {worst:.4f} (W ≥ {NOT_TINY} of its max, "
          f"{np.sum(~seam)} directions), {worst_seam:.4f} within a texel of a seam ({np.sum(seam)})")
    assert worst <= 0.01
    assert worst_seam <= 0.05


def test_texel_centres_hold_the_integral():
    """Read back at the texel centres (no interpolation): what the compute shader's rule gives, ≤ 0.3 %
    wherever W is not tiny (0.1 % is rgba16float's rounding)."""
    gpu = get_gpu()
    brdf = cs.Lafortune.preset("clay", environment_weights="table")
    size = 16
    table = lobe_table.lobe_table(gpu, brdf, size)
    from chiaroscuro.techniques.environment.cubemap import face_directions

    d = face_directions(size).reshape(-1, 3)
    d = d[d[:, 2] > 0]
    wo = np.stack([d[:, 0], d[:, 2], d[:, 1]], -1)
    for j, lobe in enumerate(brdf.lobes):
        got = cube_table.sample_cube_table(gpu, table, d, j)
        for c in range(3):
            exact = lobe_integral(lobe.coefficients()[c], float(lobe.n[c]), wo)
            big = exact >= 1e-3 * exact.max()
            rel = np.abs(got[:, c] - exact)[big] / exact[big]
            assert rel.max() <= 0.003, (j, c, rel.max())


def test_tables_are_cached_by_lobe_values():
    gpu = get_gpu()
    a = lobe_table.lobe_table(gpu, cs.Lafortune.preset("felt", environment_weights="table"))
    b = lobe_table.lobe_table(gpu, cs.Lafortune.preset("felt", environment_weights="table"))
    c = lobe_table.lobe_table(gpu, cs.Lafortune.preset("felt", environment_weights="table",
                                                       lobes=(cs.LafortuneLobe(-1.0, 1.0, -1.0, 12.0),)))
    assert a is b and c is not a
    assert lobe_table.lobe_table(gpu, cs.Lafortune.preset("felt", environment_weights="analytic")) is None
    assert lobe_table.lobe_table(gpu, cs.Lafortune.preset("felt")) is a  # "auto": the table, where it holds the lobes
