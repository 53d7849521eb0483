"""Surface slot "distance-map" (distance_map.wgsl): per-pixel displacement by sphere tracing a distance volume
(Donnelly, GPU Gems 2 ch. 8; the lecture's displacement mapping and distance volume slides) for
Material(surface=cs.DistanceMapped(height, depth, iterations, slices)).

The volume is bake/distance_map.distance_volume of the height field at the material's depth in texels
(detail.depth_in_texels: it depends on the mesh's uv scale, so one volume per (choice, mesh)), uploaded as
float16 as a 2-D array of slice pairs (layer k holds slices k and k + 1: a bilinear read of one layer and a
lerp between its two channels is the trilinear read, with half the texel fetches of a 3-D texture's, which
cost lavapipe most of the march).  The fragment's traced point is the surface's position, so the fragment writes its depth
(Slot.writes_depth) and the depth pre-pass, the AOVs and the shadows reading the camera depth see the carved
surface; fragments whose ray leaves the mesh's uv extent (the hull's open sides) are discarded."""

from __future__ import annotations

import numpy as np

from ...bake.distance_map import distance_volume
from ...gpu.flags import BU, SS
from ...gpu.layout import Struct, generated_include
from ...render.shading import MaterialSlot, Slot, SlotFill
from .detail import (DISTANCE_VOLUME, HEIGHT_SLOPE, MAP_SAMPLER, NORMAL_MAP, UNIFORM, depth_in_texels,
                     detail_uniform, height_slope_view, map_sampler, normal_map_resources, normal_mapped)

#: The march's own per-(material, mesh) uniform: what the shared SurfaceDetail does not hold.
DISTANCE_MARCH = Struct("DistanceMarch", (
    ("uv_bounds", "vec4<f32>", "the mesh's uv extent (min u, min v, max u, max v): a traced point outside it left\n"
                               "the hull through its open side"),
    ("slices", "vec4<f32>", "x = the number of slices; y = the highest slice centre's index (slices − 1: above it,\n"
                            "and below 0, the read clamps); z = a slice's thickness (texels); w = its reciprocal"),
))
generated_include("techniques/surface/distance_march.wgsl", (DISTANCE_MARCH,), __name__)
MARCH_UNIFORM = (6, SS.FRAGMENT, "uniform", False)

DISTANCE_MAP_SLOT = Slot("surface", "distance-map", "techniques/surface/distance_map.wgsl",
                         layout=(UNIFORM, MAP_SAMPLER, NORMAL_MAP, DISTANCE_VOLUME, MARCH_UNIFORM, HEIGHT_SLOPE),
                         per_vertex=True, writes_depth=True, reads_view=True)


def volume_texels(volume: np.ndarray) -> np.ndarray:
    """The (slices, H, W) distances as the GPU holds them (float16, one channel): what the fragment samples,
    and what a CPU replica of its march must sample too."""
    return volume.astype(np.float16)[..., None]


def slice_pairs(texels: np.ndarray) -> np.ndarray:
    """(slices − 1, H, W, 2) of volume_texels' (slices, H, W, 1): layer k = (slice k, slice k + 1), what the
    fragment reads (distance_map.wgsl distance_at)."""
    return np.concatenate([texels[:-1], texels[1:]], -1)


def material_volume(choice, mesh) -> np.ndarray:
    """The (slices, H, W) float32 distance volume of a DistanceMapped choice on `mesh` (texel units; z extent
    depth_in_texels of the choice's depth on this mesh); baked once, then from the disk cache."""
    return distance_volume(choice.height, depth_in_texels(choice.depth, choice.height, mesh), choice.slices)


def _per_draw(gpu, choice, mesh):
    """(volume view, march uniform) of one (choice, mesh), cached per device by both (they are immutable)."""
    cache = gpu.cache("surface_maps")
    key = ("distance-map", id(choice), id(mesh))
    hit = cache.get(key)
    if hit is None or hit[1] is not choice or hit[2] is not mesh:
        view = gpu.texture_layers(slice_pairs(volume_texels(material_volume(choice, mesh))), "rg16float", label="distance volume")
        uvs = np.asarray(mesh.render.uvs, np.float64)
        rec = np.zeros((), DISTANCE_MARCH.dtype)
        rec["uv_bounds"] = (*uvs.min(0), *uvs.max(0))
        thickness = depth_in_texels(choice.depth, choice.height, mesh) / choice.slices
        rec["slices"] = (choice.slices, choice.slices - 1, thickness, 1.0 / thickness)
        buf = gpu.buffer(rec.tobytes(), BU.UNIFORM, label="distance march")
        hit = cache[key] = ((view, {"buffer": buf, "offset": 0, "size": buf.size}), choice, mesh)
    return hit[0]


def distance_map_fill(ctx, obj, choice) -> SlotFill:
    gpu, mesh = ctx.gpu, obj.mesh
    uniform = detail_uniform(gpu, obj.material, mesh, choice.height, choice.depth)
    volume, march = _per_draw(gpu, choice, mesh)
    resources = ((UNIFORM[0], uniform), (MAP_SAMPLER[0], map_sampler(gpu))) + normal_map_resources(gpu, obj.material) + (
        (HEIGHT_SLOPE[0], height_slope_view(gpu, choice.height)), (DISTANCE_VOLUME[0], volume), (MARCH_UNIFORM[0], march))
    constants = (("ITERATIONS", choice.iterations),) + normal_mapped(obj.material)
    return SlotFill(DISTANCE_MAP_SLOT, constants, resources,
                    key=(uniform["buffer"], march["buffer"]) + tuple(r for _, r in resources[1:-1]))


#: Material(surface=cs.DistanceMapped(...)) is drawn with this (the surface record).
DISTANCE_MAP_MATERIAL_SLOT = MaterialSlot("surface", "distance-map", distance_map_fill)
