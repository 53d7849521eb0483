"""Procedural height fields and the normal map of a height field (techniques/surface/height_fields.py).

The normal-map oracles are analytic: a linear ramp's plane normal, and a sum of sines' exact gradient
with the known error of central differences on a sine (a factor sin(κ)/κ, κ the phase step per texel).
Texel centres are written out here from the convention (u = (i + 0.5)/W, v = 1 − (j + 0.5)/H).
"""

from __future__ import annotations

import numpy as np
import pytest

from chiaroscuro.errors import InputError
from chiaroscuro.techniques.surface import height_fields as hf

FIELDS = {
    "bricks": (hf.bricks, hf.bricks_function, dict(rows=6, columns=3, mortar=0.08, bevel=0.05)),
    "stones": (hf.stones, hf.stones_function, dict(cells=12)),
    "rivets": (hf.rivets, hf.rivets_function, dict(grid=4, radius=0.2)),
    "sines": (hf.sines, hf.sines_function, dict(waves=((1, 2, 0.2), (3, -1, 0.1, 0.7)))),
}
SEEDED = ("bricks", "stones", "rivets")


@pytest.mark.parametrize("name", sorted(FIELDS))
@pytest.mark.parametrize("options", ["defaults", "others"])
def test_shape_range_and_determinism(name, options):
    make, _, others = FIELDS[name]
    kw = {} if options == "defaults" else others
    size = 128 if options == "defaults" else 96
    field = make(size, **kw)
    assert field.shape == (size, size) and field.dtype == np.float32
    assert 0.0 <= field.min() and field.max() <= 1.0
    assert field.max() - field.min() > 0.5  # real relief, not a flat plate
    np.testing.assert_array_equal(make(size, **kw), field)
    if name in SEEDED:
        assert not np.array_equal(make(size, **kw, seed=1), field)


@pytest.mark.parametrize("name", sorted(FIELDS))
def test_the_edge_rows_and_columns_continue_each_other(name):
    """Across the tile's edge a step is no larger than the largest step between neighbours inside it."""
    field = FIELDS[name][0](128).astype(np.float64)
    for axis in (0, 1):
        inside = np.abs(np.diff(field, axis=axis)).max()
        seam = np.abs(field.take(0, axis=axis) - field.take(-1, axis=axis)).max()
        assert seam <= inside + 1e-6, (axis, seam, inside)


@pytest.mark.parametrize("name", sorted(FIELDS))
def test_the_continuous_field_has_no_jump_at_the_wrap(name):
    """h(u, v) evaluated a hair's breadth either side of u = 0 ≡ 1 and of v = 0 ≡ 1 agrees, as it does
    either side of any interior point: a field that does not tile jumps there (a brick, a stone or a panel
    cut off)."""
    _, function, others = FIELDS[name]
    h = function(**others)
    rng = np.random.default_rng(0)
    along, hair = rng.random(4000), 1e-10
    for u_minus, u_plus, v_minus, v_plus in (
            (1.0 - hair, hair, along, along),  # the seam u = 0
            (along, along, 1.0 - hair, hair)):  # the seam v = 0
        seam = np.abs(h(u_minus, v_minus) - h(u_plus, v_plus)).max()
        assert seam < 1e-3, seam
    inside = rng.random(4000)
    assert np.abs(h(inside - hair, along) - h(inside + hair, along)).max() < 1e-3  # the same test passes inside


def _normals(rgb):
    return 2.0 * rgb.astype(np.float64) - 1.0


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_normal_map_of_a_ramp_in_u_is_its_plane_normal():
    rows, columns, depth = 12, 16, 6.0
    height = np.tile(np.arange(columns) / columns, (rows, 1))  # h = x / W, rising towards +u
    n = _normals(hf.normal_map_from_height(height, depth))
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=2e-6)
    slope = depth / columns  # texels of height per texel along u
    np.testing.assert_allclose(n[:, 1:-1], np.broadcast_to(_unit(np.array([-slope, 0.0, 1.0])), (rows, columns - 2, 3)), atol=1e-6)
    # Column 0 differences across the wrap: (h[1] − h[W−1]) / 2 = (2 − W) / (2W) heights per texel.
    wrap = (2 - columns) / (2 * columns) * depth
    np.testing.assert_allclose(n[:, 0], np.broadcast_to(_unit(np.array([-wrap, 0.0, 1.0])), (rows, 3)), atol=1e-6)


def test_normal_map_of_a_ramp_up_the_image_tilts_towards_minus_v():
    """h rising towards row 0 rises towards +v (v grows up the image), so the normal leans to −y."""
    rows, columns, depth = 16, 10, 4.0
    height = np.tile(((rows - 1 - np.arange(rows)) / rows)[:, None], (1, columns))
    n = _normals(hf.normal_map_from_height(height, depth))
    slope = depth / rows
    np.testing.assert_allclose(n[1:-1], np.broadcast_to(_unit(np.array([0.0, -slope, 1.0])), (rows - 2, columns, 3)), atol=1e-6)


def test_normal_map_of_sines_is_within_the_central_difference_error():
    size, depth = 64, 20.0
    waves = ((2, 1, 0.2), (0, 3, 0.15), (5, -2, 0.1, 0.4))
    height = hf.sines(size, waves)
    centres = (np.arange(size) + 0.5) / size
    u, v = centres[None, :], 1.0 - centres[:, None]
    dz_dx = np.zeros((size, size))
    dz_dy = np.zeros((size, size))
    error = np.zeros(2)  # per axis, the largest error of the central difference, summed over the waves
    for ku, kv, a, *phase in waves:
        angle = 2.0 * np.pi * (ku * u + kv * v) + (phase[0] if phase else 0.0)
        # texels of height per texel: h·depth, and one texel is 1/size of u (and of v)
        dz_dx = dz_dx + a * depth * 2.0 * np.pi * ku / size * np.cos(angle)
        dz_dy = dz_dy + a * depth * 2.0 * np.pi * kv / size * np.cos(angle)
        for axis, k in ((0, ku), (1, kv)):
            kappa = 2.0 * np.pi * k / size
            if k:
                error[axis] += abs(a * depth * kappa) * (1.0 - np.sin(kappa) / kappa)
    expected = _unit(np.stack([-dz_dx, -dz_dy, np.ones_like(dz_dx)], -1))
    n = _normals(hf.normal_map_from_height(height, depth))
    # normalize(−g, 1) moves no more than g does (|g| changes by at most `error` per axis); plus float32.
    bound = np.linalg.norm(error) + 2e-6 * (1 + depth)
    deviation = np.linalg.norm(n - expected, axis=-1).max()
    assert deviation <= bound, (deviation, bound)
    assert deviation > 0.1 * bound  # the bound is the real error's size, not a loose cap


def _sentence(call, words):
    with pytest.raises(InputError) as caught:
        call()
    message = str(caught.value)
    assert words in message and "\n" not in message and message.count(". ") == 0, message


BAD = [
    (lambda: hf.bricks(size=1), "a height field's size must be a whole number from 2 to 4096, got 1"),
    (lambda: hf.stones(size=4097), "a height field's size must be a whole number from 2 to 4096, got 4097"),
    (lambda: hf.rivets(size=64.0), "a height field's size must be a whole number from 2 to 4096, got 64.0"),
    (lambda: hf.bricks(rows=7), "the number of brick rows must be even"),
    (lambda: hf.bricks(columns=0), "the number of bricks per row must be a whole number from 1 to 1024, got 0"),
    (lambda: hf.bricks(mortar=0.7), "the mortar width (a fraction of a brick's height) must be a number from 0 to 0.5"),
    (lambda: hf.bricks(bevel=float("nan")), "the brick bevel (a fraction of a brick's height) must be a number"),
    (lambda: hf.bricks(seed=-1), "a height field's seed must be a whole number from 0"),
    (lambda: hf.stones(cells=1), "the number of stones must be a whole number from 2 to 4096, got 1"),
    (lambda: hf.rivets(radius=0), "the rivet radius (a fraction of the grid spacing) must be a number from 0 to 0.4 (excluded)"),
    (lambda: hf.rivets(grid=True), "the rivet grid must be a whole number from 1 to 256, got True"),
    (lambda: hf.sines(waves=((1, 1, 0.4), (2, 0, 0.2))), "sines' amplitudes add up to 0.6, more than 0.5"),
    (lambda: hf.sines(waves=((1.5, 1, 0.2),)), "a wave's frequency (whole periods per tile, so it tiles) must be a whole number"),
    (lambda: hf.sines(waves=((1, 1),)), "sines' waves must be (ku, kv, amplitude) or (ku, kv, amplitude, phase) tuples"),
    (lambda: hf.sines(waves=3), "sines' waves must be (ku, kv, amplitude) or (ku, kv, amplitude, phase) tuples"),
    (lambda: hf.normal_map_from_height(np.zeros((4, 4)), 0.0), "a normal map's depth_over_texel (texels of height 1) must be a number"),
    (lambda: hf.normal_map_from_height(np.full((4, 4), np.nan), 1.0), "a height map contains NaN or infinite values"),
    (lambda: hf.normal_map_from_height(np.zeros((4, 4, 3)), 1.0), "a height map must be a 2-D array (H×W), got shape (4, 4, 3)"),
]


@pytest.mark.parametrize("call, words", BAD, ids=[w[:40] for _, w in BAD])
def test_bad_parameters_are_one_sentence(call, words):
    _sentence(call, words)
