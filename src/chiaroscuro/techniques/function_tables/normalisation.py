"""The normalisation cube map (the lecture: cube maps' "other utilization: 3D vector normalization"): a
cube whose texel along d holds normalize(d), read by the surface slot "vertex-normal-cube"
(normalisation_cube.wgsl) for Material(surface=cs.VertexNormal(normalise="cube")) in place of normalize().

Size 128² per face (rgba16float, 768 KiB): linear filtering between unit texel vectors shortens them by at most
1 − cos(half a texel) and turns them by a fraction of that; at 128² a texel spans at most 0.9°, and the
normals read back lie within NORMALISATION_BOUND_DEG of normalize()'s (tests/function_tables measure it;
the bench says what it costs).
"""

from __future__ import annotations

import numpy as np

from ...gpu.flags import SS
from ...render.shading import MaterialSlot, Slot, SlotFill
from .cube_table import numpy_cube_table, table_sampler

CUBE_SIZE = 128
#: The largest angle (degrees) between the cube's normal and normalize()'s the tests allow.
NORMALISATION_BOUND_DEG = 0.1

NORMALISATION_SLOT = Slot("surface", "vertex-normal-cube", "techniques/function_tables/normalisation_cube.wgsl",
                          layout=((0, SS.FRAGMENT, "cube-texture", None), (1, SS.FRAGMENT, "sampler", "filtering")))


def unit(directions: np.ndarray) -> np.ndarray:
    """The function the cube tabulates: d / |d|."""
    return directions / np.linalg.norm(directions, axis=-1, keepdims=True)


def normalisation_cube(gpu, size: int = CUBE_SIZE):
    """The normalisation cube (a "cube" view), made once per device and size."""
    return numpy_cube_table(gpu, unit, size, key="normalisation", label="normalisation cube")


def normalisation_fill(gpu) -> SlotFill:
    cube = normalisation_cube(gpu)
    clamped = table_sampler(gpu)
    return SlotFill(NORMALISATION_SLOT, (), ((0, cube), (1, clamped)), key=(cube, clamped))


#: Material(surface=cs.VertexNormal(normalise="cube")) is drawn with this (the function_tables record).
NORMALISATION_MATERIAL_SLOT = MaterialSlot("surface", "vertex-normal-cube", lambda ctx, obj, choice: normalisation_fill(ctx.gpu))
