"""What every surface-detail slot shares (techniques/surface): the per-draw uniform, the group-3 bindings of
the surface range (render/shading.FIRST_BINDING: 0–7) and the GPU copies of a material's maps.

    binding 0  SurfaceDetail uniform (this file's struct: texel sizes, scales), one per (material, mesh)
    binding 1  linear sampler, repeating in u and v (the maps tile)
    binding 2  the material's normal map (rgba8unorm: linear, n = 2·rgb − 1)
    binding 3  the height field (r16float, filterable)
    binding 4  the distance volume (rg16float slice pairs, a 2-D array; distance_map.py); binding 5 unused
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
