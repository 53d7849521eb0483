"""The distance map of per-pixel displacement mapping (Donnelly, "Per-Pixel Displacement Mapping with
Distance Functions", GPU Gems 2 ch. 8; TECHNIQUES.md §11–12): a 3-D texture holding, at every voxel of
the box above a height field, the Euclidean distance to the height field's solid, so that a fragment
shader can sphere-trace into the surface in steps that never pass through it.

Units and axes (tangent space, one texel = 1 along u and along v, as the chapter has it): voxel (k, j, i)
is centred at (i + 0.5, j + 0.5, (k + 0.5)·dz) with dz = depth_texels / slices; row j is the height
map's row j as stored (j = 0 the first, top row of the image, where a mesh's v is near 1), z = 0 is the
bottom and z = depth_texels the top (h = 1).  The solid is every point with z <= h·depth_texels of the
texel it lies in (a box per texel: the height field is piecewise constant), tiled in u and v.  On the GPU
it is a W×H×slices 3-D texture (texel (i, j, k) = volume[k, j, i]); the point (x, y, z) in texels sits at
texture coordinate (x/W, y/H, z/depth_texels), where y = (1 − v)·H for a mesh's uv v (rows run down).

How: scipy's exact Euclidean distance transform (`distance_transform_edt`, with the anisotropic voxel
size as `sampling`) of the solid sampled on a grid that holds every point a nearest point can be at:
- across u and v, every half texel: texel centres, edges and corners (an edge or corner is solid up to
  the higher of the texels it touches).  The point of a box nearest to a voxel centre has its x and y
  each either the centre's own or the box's edge, and its z the centre's own or the box's top, so with
  the z samples below it is a sample point: the horizontal part is exact;
- along z, SUBSLICES samples per output slice (voxel centres are samples), each column solid up to its
  height rounded to the nearest sample, so the sampled top is within dz / (2·SUBSLICES) of the true one.
"Exact" therefore means: the exact EDT of that voxelised solid, which differs from the distance to the
true piecewise-constant solid by at most dz / (2·SUBSLICES) = dz/8 texels (the tops move by at most that).
Wrapping: each tile of the output is padded with copies of the field from across its edges, as far as
the largest distance kept; every distance is below the voxel's own height (the floor z = 0 is solid),
and distances are clamped at MAX_REACH texels, so the padding is ceil(min(depth_texels, MAX_REACH)).

Caching: on disk under $CHIAROSCURO_CACHE in `distance/` (bake/cache.py: verified on load, written
atomically), keyed by the height field's bytes, depth_texels, slices and FORMAT_VERSION.
"""

from __future__ import annotations

import hashlib
import json
import math
import time

import numpy as np

from ..errors import InputError
from ..scene.height_map import check_height_field
from .cache import load_entry, meta_array, store_entry

__all__ = ["bench_bake", "check_height_field", "distance_volume", "error_bound"]

#: z samples per output slice; even, so that the slices' centres are samples themselves.
SUBSLICES = 4
#: Distances are exact up to this many texels and clamped there (it bounds the padding, hence the memory).
MAX_REACH = 64.0
MAX_SLICES = 64
#: At most this many output voxels (256 MiB of float32), e.g. 2048×2048×16.
MAX_VOXELS = 1 << 26
#: At most about this many sampled voxels per EDT call (~0.5 GiB of scipy's work arrays): larger fields
#: are baked in tiles, each padded by its own copy of the field around it.
TILE_VOXELS = 1 << 24
#: Bumped whenever the bake's meaning or file layout changes (part of the disk cache key).
FORMAT_VERSION = 1
#: The bake's subfolder of the disk cache (bake/cache.py).
CACHE_FOLDER = "distance"


def error_bound(depth_texels: float, slices: int) -> float:
    """The largest difference (texels) between a baked distance and the distance to the true solid."""
    return depth_texels / slices / (2 * SUBSLICES)


def _check(height, depth_texels, slices) -> tuple[np.ndarray, float, int]:
    height = check_height_field(height)
    if isinstance(depth_texels, bool) or not isinstance(depth_texels, (int, float, np.integer, np.floating)) \
            or not math.isfinite(depth_texels) or depth_texels <= 0:
        raise InputError(f"the distance map's depth_texels must be a positive number of texels, got {depth_texels!r}")
    if isinstance(slices, bool) or not isinstance(slices, (int, np.integer)) or not 1 <= slices <= MAX_SLICES:
        raise InputError(f"the distance map's slices must be a whole number from 1 to {MAX_SLICES}, got {slices!r}")
    voxels = height.size * int(slices)
    if voxels > MAX_VOXELS:
        raise InputError(f"a {height.shape[0]}×{height.shape[1]}×{slices} distance map has {voxels:,} voxels, more than "
                         f"{MAX_VOXELS:,}; use fewer slices or a smaller height map")
    return height, float(depth_texels), int(slices)


def volume_key(height: np.ndarray, depth_texels: float, slices: int) -> str:
    """The disk cache key: the (checked, float32) height field's shape and bytes and the bake's parameters."""
    h = hashlib.sha256(json.dumps([FORMAT_VERSION, height.shape, depth_texels, slices, SUBSLICES, MAX_REACH]).encode())
    h.update(np.ascontiguousarray(height, np.float32).tobytes())
    return h.hexdigest()[:32]


def _half_texel_tops(tops: np.ndarray) -> np.ndarray:
    """(2R−1)×(2C−1) top sample of the half-texel grid: texel centres at even indices, an edge or corner
    (odd) as high as the highest texel it touches, so the sampled solid is the closed union of the boxes."""
    wide = np.empty((tops.shape[0], 2 * tops.shape[1] - 1), tops.dtype)
    wide[:, 0::2] = tops
    wide[:, 1::2] = np.maximum(tops[:, :-1], tops[:, 1:])
    grid = np.empty((2 * tops.shape[0] - 1, wide.shape[1]), tops.dtype)
    grid[0::2] = wide
    grid[1::2] = np.maximum(wide[:-1], wide[1:])
    return grid


def _tile_texels(pad: int, samples: int, extent: int) -> int:
    """Texels per tile along an axis of `extent` texels: equal tiles, as few as keep a padded, half-texel,
    `samples`-deep tile within TILE_VOXELS (but at least 16 texels wide)."""
    widest = max((math.sqrt(TILE_VOXELS / samples) + 1) / 2 - 2 * pad, 16)
    return math.ceil(extent / math.ceil(extent / widest))


def _bake(height: np.ndarray, depth_texels: float, slices: int, progress) -> np.ndarray:
    from scipy.ndimage import distance_transform_edt
    from tqdm import tqdm

    rows, columns = height.shape
    sample_dz = depth_texels / slices / SUBSLICES
    # Samples m·sample_dz for m = 0 … the highest slice centre; higher ones are never the nearest point.
    samples = SUBSLICES * slices - 1
    # Each column's top: its height rounded to the nearest z sample (depth_texels / sample_dz = SUBSLICES·slices).
    tops = np.floor(height.astype(np.float64) * (SUBSLICES * slices) + 0.5).astype(np.int32)
    reach = min(depth_texels, MAX_REACH)
    pad = math.ceil(reach)
    tile_rows, tile_columns = _tile_texels(pad, samples, rows), _tile_texels(pad, samples, columns)
    corners = [(y, x) for y in range(0, rows, tile_rows) for x in range(0, columns, tile_columns)]
    levels = np.arange(samples, dtype=np.int32)[:, None, None]
    centres = slice(SUBSLICES // 2, samples, SUBSLICES)  # the output slices' centres, (k + 0.5)·dz
    volume = np.empty((slices, rows, columns), np.float32)
    bar = tqdm(total=len(corners), unit="tile", desc="baking the distance map",
               disable=None if progress is None else not progress)
    try:
        for y0, x0 in corners:
            y1, x1 = min(y0 + tile_rows, rows), min(x0 + tile_columns, columns)
            # The tile and `pad` texels around it, wrapping: nothing farther than `reach` can be the nearest point.
            ys, xs = np.arange(y0 - pad, y1 + pad) % rows, np.arange(x0 - pad, x1 + pad) % columns
            open_air = levels > _half_texel_tops(tops[np.ix_(ys, xs)])[None]
            distance = distance_transform_edt(open_air, sampling=(sample_dz, 0.5, 0.5))
            volume[:, y0:y1, x0:x1] = distance[centres, 2 * pad:2 * (pad + y1 - y0):2, 2 * pad:2 * (pad + x1 - x0):2]
            bar.update()
    finally:
        bar.close()
    np.minimum(volume, reach, out=volume)
    return volume


def distance_volume(height, depth_texels: float, slices: int = 16, *, cache: bool = True,
                    progress: bool | None = None) -> np.ndarray:
    """(slices, H, W) float32: for voxel (k, j, i) with centre c = (i + 0.5, j + 0.5, (k + 0.5)·dz),
    dz = depth_texels / slices, the Euclidean distance from c to the solid below the height field, in texel
    units (one texel = 1 along u and along v), 0 inside the solid. The solid: points (x, y, z) with
    z <= height[y, x] · depth_texels (x, y in texels, z = 0 the bottom, z = depth_texels the top h = 1).
    The field tiles (wraps) in u and v: distances are measured across the tile edges.

    `height`: an H×W array in [0, 1], an image path or a PIL image (check_height_field).  Exact in the
    sense of the module docstring: the exact EDT of the solid voxelised at half a texel across and dz/4
    along z, within error_bound(depth_texels, slices) = dz/8 texels of the true distance; distances
    above min(depth_texels, MAX_REACH) are clamped there.  `cache`: kept on disk (bake/cache.py) and
    reused; `progress`: a tqdm bar over the tiles baked (None: only on a terminal)."""
    height, depth_texels, slices = _check(height, depth_texels, slices)
    key = volume_key(height, depth_texels, slices)
    shape = (slices,) + height.shape

    def decode(arrays):
        volume = arrays["distance"]
        if volume.shape != shape or volume.dtype != np.float32:
            raise ValueError(f"it holds a {volume.dtype} volume of shape {volume.shape}, not float32 {shape}")
        return volume

    if cache:
        volume = load_entry(CACHE_FOLDER, key, decode, "distance-map")
        if volume is not None:
            return volume
    volume = _bake(height, depth_texels, slices, progress)
    if cache:
        meta = {"format": FORMAT_VERSION, "depth_texels": depth_texels, "slices": slices, "subslices": SUBSLICES}
        store_entry(CACHE_FOLDER, key, {"meta": meta_array(meta), "distance": volume}, "distance-map")
    return volume


def bench_bake(height, depth_texels: float = 16.0, slices: int = 16) -> dict:
    """A bench figure: the bake's speed on `height` (e.g. the demo's bricks), the disk cache bypassed."""
    t0 = time.perf_counter()
    volume = distance_volume(height, depth_texels, slices, cache=False, progress=False)
    seconds = time.perf_counter() - t0
    slices, rows, columns = volume.shape
    return {"name": f"distance-map bake ({columns}×{rows}×{slices} voxels, depth {depth_texels:g} texels, "
                    f"{seconds:.2f} s)", "value": volume.size / seconds / 1e6, "unit": "M voxels/s"}
