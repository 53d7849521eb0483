"""What every surface-detail slot shares (techniques/surface): the per-draw uniform, the group-3 bindings of
the surface range (render/shading.FIRST_BINDING: 0–7) and the GPU copies of a material's maps.

    binding 0  SurfaceDetail uniform (this file's struct: texel sizes, scales), one per (material, mesh)
    binding 1  linear sampler, repeating in u and v (the maps tile)
    binding 2  the material's normal map (rgba8unorm: linear, n = 2·rgb − 1)
    binding 3  the height field (r16float, filterable)
    binding 4  the distance volume (rg16float slice pairs, a 2-D array; distance_map.py)
    binding 5  the height field's ceiling pyramid (r32float, its levels side by side in one texture: ceiling_atlas;
               read with textureLoad): parallax.wgsl's empty-space skipping
    binding 6  the distance map's DistanceMarch uniform (distance_map.py)
    binding 7  the height field's slope (rg16float: half the height difference of the texel's two neighbours
               along u and along +v), so a normal costs one bilinear read instead of four

A slot declares (in its Slot.layout) only the bindings it reads; tangent_frame.wgsl declares them all, so
an unused one costs nothing.  Units: heights and depths are in the mesh's own units (before its transform,
which scales them with the mesh); Mesh.uv_scale turns them into texture units.
"""

from __future__ import annotations

import numpy as np

from ...gpu.cache import by_identity
from ...gpu.flags import SS
from ...gpu.layout import Struct, generated_include
from ...gpu.pipelines import sampler

SURFACE_DETAIL = Struct("SurfaceDetail", (
    ("texel", "vec4<f32>", "xy = the mesh's units per unit of u and of v (Mesh.uv_scale); zw = the height map's\n"
                           "width and height in texels"),
    ("scale", "vec4<f32>", "x = normal_scale (tangent-space x, y of the normal map); y = the height of h = 1 in the\n"
                           "mesh's units (bump: raised; parallax, distance map: the carved depth); z = that depth in\n"
                           "height-map texels along u (the distance volume's z extent); w = 1 when the material\n"
                           "has a normal map"),
))
generated_include("techniques/surface/surface_detail.wgsl", (SURFACE_DETAIL,), __name__)

UNIFORM = (0, SS.FRAGMENT, "uniform", False)
MAP_SAMPLER = (1, SS.FRAGMENT, "sampler", "filtering")
NORMAL_MAP = (2, SS.FRAGMENT, "texture", "float")
HEIGHT_MAP = (3, SS.FRAGMENT, "texture", "float")
DISTANCE_VOLUME = (4, SS.FRAGMENT, "array-texture", None)
HEIGHT_CEILING = (5, SS.FRAGMENT, "unfilterable-texture", None)
HEIGHT_SLOPE = (7, SS.FRAGMENT, "texture", "float")


def _view(gpu, source, fmt, label, texels=lambda a: a):
    """One texture per distinct array (cached per device by the source array itself, which is read-only;
    `texels(source)` is what is uploaded, computed on a miss only)."""
    return by_identity(gpu.cache("surface_maps"), (source,), fmt, lambda: gpu.texture(texels(source), fmt, label))


def normal_map_view(gpu, material):
    return _view(gpu, material.normal_map, "rgba8unorm", "normal map")


def height_view(gpu, height: np.ndarray):
    return _view(gpu, height, "r16float", "height field", lambda h: h.astype(np.float16)[..., None])


def height_slope_texels(height: np.ndarray) -> np.ndarray:
    """H×W×2 float16: per texel (h[u + 1] − h[u − 1]) / 2 and (h[v + 1] − h[v − 1]) / 2 of the field as the GPU
    holds it (float16), wrapping (the maps tile); rows run down the image, against +v.  Bilinear filtering
    is linear and commutes with whole-texel shifts, so this map filtered at uv equals the central difference
    of the filtered heights one texel either side of uv (tangent_frame.wgsl height_gradient)."""
    h = height.astype(np.float16).astype(np.float64)
    along_u = 0.5 * (np.roll(h, -1, axis=1) - np.roll(h, 1, axis=1))
    along_v = 0.5 * (np.roll(h, 1, axis=0) - np.roll(h, -1, axis=0))
    return np.stack([along_u, along_v], -1).astype(np.float16)


def height_slope_view(gpu, height: np.ndarray):
    return _view(gpu, height, "rg16float", "height slope", height_slope_texels)


#: Levels of the ceiling pyramid: level l's cells are 2^l texels wide, reaching 2^l texels (1 to 8).
CEILING_LEVELS = 4
#: Texels the ceiling's window reaches past the bilinear footprint, either side: the GPU's texel coordinate
#: of a sample and parallax.wgsl's own may differ by a rounding step.
CEILING_MARGIN = 1
#: Added to every ceiling: a bilinear read is a convex blend of its four texels, and this covers the blend's
#: own float rounding (heights are at most 1, their float32 step 6e-8).
CEILING_SLACK = 1.0e-6


def window_max(h: np.ndarray, below: int, above: int, axis: int) -> np.ndarray:
    """Per index i along `axis`, the max of h over i − below … i + above, wrapping (the maps tile)."""
    out = h.copy()
    for d in range(-below, above + 1):
        np.maximum(out, np.roll(h, -d, axis=axis), out=out)
    return out


def block_max(h: np.ndarray, size: int, axis: int) -> np.ndarray:
    """Max over blocks of `size` along `axis`: len // size blocks, the last one taking the remainder too
    (a mip level is floor(len / 2^l) texels long)."""
    n = max(1, h.shape[axis] // size)
    edges = [k * size for k in range(n)]
    return np.maximum.reduceat(h, edges, axis=axis)


def height_ceiling_levels(height: np.ndarray, levels: int = CEILING_LEVELS) -> list:
    """The ceiling pyramid of a height field as the GPU holds it (float16): level l (cells of s = 2^l texels
    along u and v, rows down the image as the height map's) holds, per cell, an upper bound of every bilinear
    read at a point no further than s texels (along u and along v) from a point in the cell.  Such a point
    lies within [X·s − s, X·s + 2s) along u, whose bilinear footprint is texels X·s − s − 1 … X·s + 2s: so
    the max over each texel's window i − s − 1 … i + s + 1 (plus CEILING_MARGIN), then over the cell's texels."""
    h = height.astype(np.float16).astype(np.float32)
    out = []
    for level in range(ceiling_level_count(h.shape, levels)):
        s = 1 << level
        m = h
        for axis in (0, 1):
            m = block_max(window_max(m, s + 1 + CEILING_MARGIN, s + 1 + CEILING_MARGIN, axis), s, axis)
        out.append((m + np.float32(CEILING_SLACK)).astype(np.float32))
    return out


def ceiling_level_count(shape: tuple, levels: int = CEILING_LEVELS) -> int:
    """How many ceiling levels a height field of `shape` has: CEILING_LEVELS, fewer where level l's cells
    (2^l texels) would be larger than the map along its shorter side: every level keeps a whole cell along
    u and v, which ceiling_origin's packing needs (a level of floor(H / 2^l) = 0 rows would overlap the one
    before it)."""
    return min(levels, min(shape).bit_length())


def ceiling_origin(level: int, shape: tuple) -> tuple:
    """(row, column) where level `level` starts in ceiling_atlas (parallax.wgsl ceiling_origin): level 0 at the
    origin, each level l ≥ 1 right of it at row H − floor(H / 2^(l − 1)) (no loop in the shader; it clears
    the level above, floor(H / 2^(l − 1)) − floor(H / 2^l) ≥ floor(H / 2^l) rows)."""
    h, w = shape
    return (0, 0) if level == 0 else (h - (h >> (level - 1)), w)


def ceiling_atlas(levels: list) -> np.ndarray:
    """The ceiling levels in one r32float image, each at its ceiling_origin: one texture read by coordinates
    (lavapipe pays for a mip level that differs between lanes more than for coordinates that do)."""
    shape = levels[0].shape
    origins = [ceiling_origin(level, shape) for level in range(len(levels))]
    atlas = np.zeros((max(y + m.shape[0] for (y, _), m in zip(origins, levels)),
                      max(x + m.shape[1] for (_, x), m in zip(origins, levels))), np.float32)
    for (y, x), m in zip(origins, levels):
        atlas[y:y + m.shape[0], x:x + m.shape[1]] = m
    return atlas


def height_ceiling_view(gpu, height: np.ndarray):
    return _view(gpu, height, "r32float", "height ceiling", lambda h: ceiling_atlas(height_ceiling_levels(h))[..., None])


def map_sampler(gpu):
    return sampler(gpu, mag_filter="linear", min_filter="linear", mipmap_filter="linear",
                   address_mode_u="repeat", address_mode_v="repeat")


def depth_in_texels(height_depth: float, height: np.ndarray, mesh) -> float:
    """A carved depth in the mesh's units as height-map texels along u (the distance volume's metric)."""
    return float(height_depth * height.shape[1] / mesh.uv_scale[0])


def normal_mapped(material) -> tuple:
    """The override constant of tangent_frame.wgsl detail_normal: whether the material has a normal map."""
    return (("NORMAL_MAPPED", int(material.normal_map is not None)),)


def detail_uniform(gpu, material, mesh, height=None, depth: float = 0.0):
    """The SurfaceDetail uniform of one draw, cached per device by its values (a new Material with the same
    values, or another slot's use of the same material, finds the right one)."""
    rec = np.zeros((), SURFACE_DETAIL.dtype)
    shape = height.shape if height is not None else (1, 1)
    rec["texel"] = (*mesh.uv_scale, shape[1], shape[0])
    rec["scale"] = (material.normal_scale, depth, depth_in_texels(depth, height, mesh) if height is not None else 0.0,
                    1.0 if material.normal_map is not None else 0.0)
    return gpu.uniform(rec.tobytes(), "surface detail")


def normal_map_resources(gpu, material) -> tuple:
    """(binding, resource) of the normal map: the material's own, or a flat 1×1 stand-in (never read)."""
    if material.normal_map is not None:
        return ((NORMAL_MAP[0], normal_map_view(gpu, material)),)
    flat = gpu.cache("surface_maps").get("flat")
    if flat is None:
        flat = gpu.cache("surface_maps")["flat"] = gpu.texture(np.array([[[128, 128, 255, 255]]], np.uint8), "rgba8unorm", "flat normal map")
    return ((NORMAL_MAP[0], flat),)
