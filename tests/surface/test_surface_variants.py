"""tools/surface_variants.py, the cost probes of the surface slots: every set's WGSL edits still find the text
they replace (a stale edit stops the whole set), and the coarse-step set's bounds volume is a lower bound of
the filtered distance it stands for (scipy's trilinear read of the same float16 volume, the slot's semantics
beyond the outer slice centres), so its coarse steps never pass the surface the filtered ones converge to."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from scipy.ndimage import map_coordinates

from chiaroscuro.bake.distance_map import distance_volume
from chiaroscuro.techniques.surface import height_fields as hf
from chiaroscuro.techniques.surface.distance_map import volume_texels

TOOL = Path(__file__).resolve().parents[2] / "tools" / "surface_variants.py"


@pytest.fixture(scope="module")
def variants():
    spec = importlib.util.spec_from_file_location("surface_variants", TOOL)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


SETS = ("offset", "occlusion", "distance", "coarse", "normal", "frame", "sampler", "reads", "ceiling", "skip", "normal-read",
        "march-counter", "sample0", "sample0-others", "t-rsqrt", "unrolled", "four-per-pass", "four-per-pass-others",
        "four-per-pass-by-angle", "one-per-pass", "one-per-pass-others", "skip-tests", "before")


def test_every_set_is_checked(variants):
    assert sorted(variants.SETS) == sorted(SETS)


@pytest.mark.parametrize("name", SETS)
def test_every_variant_edit_still_applies(variants, name):
    for v in variants.SETS[name]():
        if v.slot:
            slot = variants.variant_slot(v)  # raises SystemExit on an edit whose text is gone
            assert slot.wgsl.endswith(Path(getattr(*v.slot).wgsl).name)


def test_the_coarse_bounds_never_exceed_the_filtered_distance(variants):
    height, depth, slices = hf.sines(32), 4.8, 16
    texels = volume_texels(distance_volume(height, depth, slices))
    volume = texels[..., 0].astype(np.float64)
    thickness, margin = depth / slices, 30
    cells = variants.coarse_bounds(texels, thickness, margin)
    rng = np.random.default_rng(7)
    n = 100_000
    # march points: x, y in texels (past the tile on both sides), z in slices up from the lowest centre
    x, y, z = rng.uniform(-25, 57, n), rng.uniform(-25, 57, n), rng.uniform(-0.5, slices - 0.5, n)
    s = np.clip(z, 0, slices - 1)
    padded = np.pad(volume, ((0, 0), (1, 1), (1, 1)), mode="wrap")
    filtered = map_coordinates(padded, [s, np.mod(y - 0.5, 32) + 1, np.mod(x - 0.5, 32) + 1], order=1, mode="nearest")
    filtered = np.maximum(filtered - np.abs(z - s) * thickness, 0.0)
    bound = cells[np.floor(z + 1).astype(int), np.floor(y - 0.5).astype(int) + margin, np.floor(x - 0.5).astype(int) + margin]
    assert np.all(bound <= filtered + 1e-6), (bound - filtered).max()
    assert np.mean(filtered - bound) < 0.25  # and close below it: the coarse steps make headway
    # the outer ring is 0: a ray that clamps there stays put
    assert not cells[:, [0, -1], :].any() and not cells[:, :, [0, -1]].any()
