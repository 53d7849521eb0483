"""The distance map of distance-map displacement (bake/distance_map.py; TECHNIQUES.md §11–12).

Oracles share no code with the bake: brute-force minima over explicit point sets (every sample point of
the voxelised solid, tiled 3×3) and the exact distance to the true piecewise-constant solid (a box per
texel, distance by clamping), both in plain numpy.
"""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

import chiaroscuro.bake.distance_map as distance_map
from chiaroscuro.bake.distance_map import check_height_field, distance_volume, error_bound
from chiaroscuro.errors import InputError

#: z samples per slice that the bake's docstring promises (its voxelisation, rebuilt here independently).
SUBSLICES = 4


def _bake(height, depth, slices, **kw):
    return distance_volume(height, depth, slices, cache=False, progress=False, **kw)


def _random_field(rows, columns, seed):
    height = np.random.default_rng(seed).random((rows, columns)).astype(np.float32)
    height[0, :3] = (0.0, 1.0, 0.5)  # the extremes and a height on a sample level
    return height


def _centres(rows, columns, depth, slices) -> np.ndarray:
    """(slices·rows·columns)×3 voxel centres (i + 0.5, j + 0.5, (k + 0.5)·dz), in the volume's (k, j, i) order."""
    k, j, i = np.meshgrid(np.arange(slices), np.arange(rows), np.arange(columns), indexing="ij")
    return np.stack([i + 0.5, j + 0.5, (k + 0.5) * depth / slices], -1).reshape(-1, 3)


def _tiled_boxes(height, depth):
    """Every texel box of the 3×3 tiling: its corner (x0, y0) and its top height·depth (it reaches down forever)."""
    rows, columns = height.shape
    j, i = np.meshgrid(np.arange(-rows, 2 * rows), np.arange(-columns, 2 * columns), indexing="ij")
    return i.ravel().astype(float), j.ravel().astype(float), (height[j % rows, i % columns].astype(float) * depth).ravel()


def _nearest(points, candidates_distance, chunk=64) -> np.ndarray:
    return np.concatenate([candidates_distance(points[s:s + chunk]).min(axis=1) for s in range(0, len(points), chunk)])


def _distance_to_true_solid(height, depth, slices) -> np.ndarray:
    """The exact distance from each voxel centre to the union of the texels' boxes x0 ≤ x ≤ x0 + 1,
    y0 ≤ y ≤ y0 + 1, z ≤ top: per axis, how far the point lies outside the box's extent."""
    x0, y0, top = _tiled_boxes(height, depth)

    def distances(p):
        dx = np.maximum(np.abs(p[:, None, 0] - (x0 + 0.5)) - 0.5, 0.0)
        dy = np.maximum(np.abs(p[:, None, 1] - (y0 + 0.5)) - 0.5, 0.0)
        dz = np.maximum(p[:, None, 2] - top, 0.0)
        return np.sqrt(dx * dx + dy * dy + dz * dz)

    rows, columns = height.shape
    return _nearest(_centres(rows, columns, depth, slices), distances).reshape(slices, rows, columns)


def _distance_to_voxelised_solid(height, depth, slices) -> np.ndarray:
    """The brute-force minimum over every sample point of the voxelised solid the bake's docstring describes:
    each box sampled every half texel across (x0, x0 + ½, x0 + 1) and every dz/SUBSLICES up from z = 0 to its
    height rounded to the nearest sample."""
    x0, y0, _ = _tiled_boxes(height, depth)
    rows, columns = height.shape
    sample = depth / slices / SUBSLICES
    tops = np.floor(np.tile(height.astype(float), (3, 3)).ravel() * SUBSLICES * slices + 0.5).astype(int)
    points = []
    for x, y, top in zip(x0, y0, tops):
        gx, gy, gz = np.meshgrid(x + np.array([0.0, 0.5, 1.0]), y + np.array([0.0, 0.5, 1.0]),
                                 np.arange(top + 1) * sample, indexing="ij")
        points.append(np.stack([gx.ravel(), gy.ravel(), gz.ravel()], -1))
    solid = np.unique(np.concatenate(points), axis=0)

    def distances(p):
        return np.sqrt(((p[:, None, :] - solid[None]) ** 2).sum(-1))

    return _nearest(_centres(rows, columns, depth, slices), distances, chunk=16).reshape(slices, rows, columns)


def test_equals_brute_force_over_the_voxelised_solid():
    height = _random_field(10, 12, seed=1)
    baked = _bake(height, 3.0, 6)
    assert baked.shape == (6, 10, 12) and baked.dtype == np.float32
    np.testing.assert_allclose(baked, _distance_to_voxelised_solid(height, 3.0, 6), rtol=0, atol=1e-5)


@pytest.mark.parametrize("shape, depth, slices", [((10, 12), 3.0, 6), ((7, 9), 5.0, 3), ((12, 5), 1.5, 16)])
def test_within_the_stated_bound_of_the_true_solid(shape, depth, slices):
    height = _random_field(*shape, seed=sum(shape))
    error = np.abs(_bake(height, depth, slices) - _distance_to_true_solid(height, depth, slices))
    bound = error_bound(depth, slices)
    assert bound == pytest.approx(depth / slices / 8)
    assert error.max() <= bound + 1e-5, (error.max(), bound)


def test_tiles_give_the_same_volume_as_one_tile(monkeypatch):
    height = _random_field(36, 40, seed=7)
    whole = _bake(height, 5.0, 4)
    monkeypatch.setattr(distance_map, "TILE_VOXELS", 1000)  # every tile at its 16-texel minimum: 3×3 tiles
    tiled = _bake(height, 5.0, 4)
    np.testing.assert_array_equal(tiled, whole)
    error = np.abs(tiled - _distance_to_true_solid(height, 5.0, 4))
    assert error.max() <= error_bound(5.0, 4) + 1e-5


def _single_feature(rows, columns, depth, slices, row, column, level):
    """A flat field but one texel at `level` (on a sample level, so the voxelised solid is the true one), and
    its exact distances: min(the height above the floor, the distance to the texel's box), the box nearest
    across the wrap."""
    height = np.zeros((rows, columns), np.float32)
    height[row, column] = level
    c = _centres(rows, columns, depth, slices).reshape(slices, rows, columns, 3)
    ax = np.abs(c[..., 0] - (column + 0.5))
    ay = np.abs(c[..., 1] - (row + 0.5))
    dx = np.maximum(np.minimum(ax, columns - ax) - 0.5, 0.0)
    dy = np.maximum(np.minimum(ay, rows - ay) - 0.5, 0.0)
    dz = np.maximum(c[..., 2] - level * depth, 0.0)
    return height, np.minimum(c[..., 2], np.sqrt(dx ** 2 + dy ** 2 + dz ** 2))


@pytest.mark.parametrize("tile_voxels", [None, 1000])
@pytest.mark.parametrize("rows, columns, depth, slices, row, column, level",
                         [(9, 8, 8.0, 4, 4, 3, 0.5), (40, 36, 12.0, 4, 20, 17, 1.0), (40, 36, 12.0, 6, 2, 33, 0.75)])
def test_single_feature_is_exact(monkeypatch, tile_voxels, rows, columns, depth, slices, row, column, level):
    """Also baked in 16-texel tiles, where the feature lies up to `depth` texels beyond a tile's edge."""
    if tile_voxels:
        monkeypatch.setattr(distance_map, "TILE_VOXELS", tile_voxels)
    height, expected = _single_feature(rows, columns, depth, slices, row, column, level)
    np.testing.assert_allclose(_bake(height, depth, slices), expected, rtol=0, atol=1e-5)


def test_distances_are_clamped_at_the_reach(monkeypatch):
    monkeypatch.setattr(distance_map, "MAX_REACH", 3.0)
    monkeypatch.setattr(distance_map, "TILE_VOXELS", 1000)
    height, expected = _single_feature(40, 36, 12.0, 4, 20, 17, 1.0)
    volume = _bake(height, 12.0, 4)
    assert volume.max() == 3.0
    np.testing.assert_allclose(volume, np.minimum(expected, 3.0), rtol=0, atol=1e-5)


def test_distances_wrap_across_the_tile_edges():
    """A full-height texel in column 0 and row 0 is half a texel (its box's edge) from the texel centres of
    column W−1 and row H−1 beside it, as from column 1 and row 1."""
    rows, columns, depth, slices = 10, 12, 4.0, 4
    height = np.zeros((rows, columns), np.float32)
    height[0, 0] = 1.0
    volume = _bake(height, depth, slices)
    above_half = slice(1, None)  # slices whose centre is above 0.5: the floor is farther than the feature
    np.testing.assert_allclose(volume[above_half, 0, columns - 1], 0.5, atol=1e-6)
    np.testing.assert_allclose(volume[above_half, rows - 1, 0], 0.5, atol=1e-6)
    np.testing.assert_allclose(volume[above_half, rows - 1, columns - 1], np.hypot(0.5, 0.5), atol=1e-6)
    np.testing.assert_array_equal(volume[:, :, columns - 1], volume[:, :, 1])
    np.testing.assert_array_equal(volume[:, rows - 1, :], volume[:, 1, :])


def test_zero_inside_positive_outside_and_lipschitz():
    rows, columns, depth, slices = 14, 11, 6.0, 8
    height = _random_field(rows, columns, seed=3)
    volume = _bake(height, depth, slices).astype(np.float64)
    z = (np.arange(slices) + 0.5) * depth / slices
    surface = height[None].astype(np.float64) * depth
    bound = error_bound(depth, slices)
    inside, outside = z[:, None, None] < surface - bound, z[:, None, None] > surface + bound
    assert inside.any() and outside.any()
    assert (volume[inside] == 0).all() and (volume[outside] > 0).all()
    for axis, spacing in ((0, depth / slices), (1, 1.0), (2, 1.0)):  # neighbours, across the wrap in u and v
        step = np.abs(volume - np.roll(volume, 1, axis=axis))
        if axis == 0:
            step = step[1:]  # slice 0 and the top slice are not neighbours
        assert step.max() <= spacing + 1e-5, (axis, step.max())


@pytest.fixture
def counted_edt(monkeypatch):
    """The EDT calls made (one per tile baked): scipy's own function, counted."""
    import scipy.ndimage

    calls = []
    edt = scipy.ndimage.distance_transform_edt

    def counted(*args, **kw):
        calls.append(1)
        return edt(*args, **kw)

    monkeypatch.setattr(scipy.ndimage, "distance_transform_edt", counted)
    return calls


def test_a_cache_hit_returns_the_same_volume_without_baking(tmp_path, monkeypatch, counted_edt):
    monkeypatch.setenv("CHIAROSCURO_CACHE", str(tmp_path))
    height = _random_field(10, 12, seed=5)
    first = distance_volume(height, 3.0, 6, progress=False)
    assert len(counted_edt) == 1 and len(list((tmp_path / "distance").glob("*.npz"))) == 1
    again = distance_volume(height.copy(), 3.0, 6, progress=False)
    assert len(counted_edt) == 1
    np.testing.assert_array_equal(again, first)
    assert again.dtype == np.float32 and again.shape == first.shape
    distance_volume(height, 3.0, 6, cache=False, progress=False)  # cache=False always bakes
    distance_volume(height, 3.5, 6, progress=False)  # another depth is another entry
    distance_volume(height, 3.0, 5, progress=False)  # and other slices
    changed = height.copy()
    changed[2, 2] = 1.0 - changed[2, 2]
    distance_volume(changed, 3.0, 6, progress=False)  # and another height field
    assert len(counted_edt) == 5 and len(list((tmp_path / "distance").glob("*.npz"))) == 4


def _truncate(entry, other_entry):
    entry.write_bytes(entry.read_bytes()[:200])


def _rename_other_over(entry, other_entry):
    other_entry.replace(entry)  # a valid entry of another height field under this one's name


@pytest.mark.parametrize("damage, words", [(_truncate, "damaged"), (_rename_other_over, "baked for other content")])
def test_a_damaged_entry_is_baked_again_with_one_warning(tmp_path, monkeypatch, counted_edt, damage, words):
    from chiaroscuro.errors import CacheWarning

    monkeypatch.setenv("CHIAROSCURO_CACHE", str(tmp_path))
    height = _random_field(10, 12, seed=6)
    first = distance_volume(height, 3.0, 6, progress=False)
    (entry,) = (tmp_path / "distance").iterdir()
    distance_volume(1.0 - height, 3.0, 6, progress=False)
    (other_entry,) = [p for p in (tmp_path / "distance").iterdir() if p != entry]
    damage(entry, other_entry)
    with pytest.warns(CacheWarning, match=words):
        again = distance_volume(height, 3.0, 6, progress=False)
    assert len(counted_edt) == 3
    np.testing.assert_array_equal(again, first)
    np.testing.assert_array_equal(distance_volume(height, 3.0, 6, progress=False), first)  # the entry was rewritten
    assert len(counted_edt) == 3


def test_an_unwritable_cache_still_gives_the_volume_with_one_warning(tmp_path, monkeypatch):
    from chiaroscuro.errors import CacheWarning

    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("CHIAROSCURO_CACHE", str(blocker / "cache"))
    height = _random_field(10, 12, seed=8)
    with pytest.warns(CacheWarning, match="CHIAROSCURO_CACHE") as record:
        volume = distance_volume(height, 3.0, 6, progress=False)
    assert len(record) == 1
    np.testing.assert_array_equal(volume, _bake(height, 3.0, 6))


def test_the_progress_bar_counts_the_tiles(monkeypatch, capsys):
    monkeypatch.setattr(distance_map, "TILE_VOXELS", 1000)
    distance_volume(_random_field(36, 40, seed=2), 5.0, 4, cache=False, progress=True)
    err = capsys.readouterr().err
    assert "baking the distance map" in err and "9/9" in err, err


def test_images_are_read_as_grey_levels(tmp_path):
    levels = np.random.default_rng(4).integers(0, 65536, size=(6, 7)).astype(np.uint16)
    Image.fromarray(levels).save(tmp_path / "deep.png")
    np.testing.assert_allclose(check_height_field(tmp_path / "deep.png"), levels / 65535.0, rtol=0, atol=1e-7)
    grey = (levels >> 8).astype(np.uint8)
    Image.fromarray(grey).save(tmp_path / "grey.png")
    np.testing.assert_allclose(check_height_field(str(tmp_path / "grey.png")), grey / 255.0, rtol=0, atol=1e-7)
    np.testing.assert_allclose(check_height_field(Image.fromarray(grey)), grey / 255.0, rtol=0, atol=1e-7)
    np.testing.assert_array_equal(_bake(tmp_path / "grey.png", 2.0, 2), _bake(grey / 255.0, 2.0, 2))
    assert check_height_field(np.zeros((3, 4, 1))).shape == (3, 4)


BAD = [
    (np.zeros((3, 4, 5)), {}, "a height map must be a 2-D array (H×W), got shape (3, 4, 5)"),
    (np.zeros(5), {}, "a height map must be a 2-D array (H×W), got shape (5,)"),
    (np.zeros((1, 5)), {}, "a height map must be from 2×2 to 4096×4096 texels, got 1×5"),
    (np.zeros((2, 4097)), {}, "a height map must be from 2×2 to 4096×4096 texels, got 2×4097"),
    (np.array([[0.5, np.nan], [0.1, 0.2]]), {}, "a height map contains NaN or infinite values"),
    (np.array([[0.5, np.inf], [0.1, 0.2]]), {}, "a height map contains NaN or infinite values"),
    (np.array([[-0.2, 1.3], [0.1, 0.2]]), {}, "a height map's values must lie in [0, 1] (got -0.2 … 1.3)"),
    (np.array([["a", "b"], ["c", "d"]]), {}, "a height map must be an array of numbers, got <U1 values"),
    ([[0.1, 0.2], [0.3]], {}, "a height map must be a 2-D array (H×W) of numbers, got list"),
    ("/no/such/height.png", {}, "no such height map file: /no/such/height.png"),
    (np.zeros((4, 4)), {"depth_texels": 0.0}, "depth_texels must be a positive number of texels, got 0.0"),
    (np.zeros((4, 4)), {"depth_texels": float("nan")}, "depth_texels must be a positive number of texels, got nan"),
    (np.zeros((4, 4)), {"depth_texels": "4"}, "depth_texels must be a positive number of texels, got '4'"),
    (np.zeros((4, 4)), {"slices": 0}, "slices must be a whole number from 1 to 64, got 0"),
    (np.zeros((4, 4)), {"slices": 2.5}, "slices must be a whole number from 1 to 64, got 2.5"),
    (np.zeros((4, 4)), {"slices": 65}, "slices must be a whole number from 1 to 64, got 65"),
    (np.zeros((4096, 4096), np.float32), {"slices": 8}, "a 4096×4096×8 distance map has 134,217,728 voxels"),
]


@pytest.mark.parametrize("height, kw, words", BAD, ids=[w[:40] for _, _, w in BAD])
def test_bad_input_is_one_sentence(height, kw, words):
    kw = {"depth_texels": 4.0, "slices": 4, **kw}
    with pytest.raises(InputError) as caught:
        distance_volume(height, kw["depth_texels"], kw["slices"], cache=False, progress=False)
    message = str(caught.value)
    assert words in message and "\n" not in message and message.count(". ") == 0, message


def test_an_unreadable_image_is_one_sentence(tmp_path):
    (tmp_path / "broken.png").write_bytes(b"not a png")
    with pytest.raises(InputError, match=r"^could not read height map .*broken\.png: ") as caught:
        check_height_field(tmp_path / "broken.png")
    assert "\n" not in str(caught.value)


def test_the_bench_figure_names_the_volume_and_bakes_without_the_cache(tmp_path, monkeypatch, counted_edt):
    monkeypatch.setenv("CHIAROSCURO_CACHE", str(tmp_path))
    figure = distance_map.bench_bake(_random_field(10, 12, seed=9), 3.0, 6)
    assert figure["name"].startswith("distance-map bake (12×10×6 voxels, depth 3 texels, ") and figure["unit"] == "M voxels/s"
    assert np.isfinite(figure["value"]) and figure["value"] > 0
    assert len(counted_edt) == 1 and not (tmp_path / "distance").exists()
