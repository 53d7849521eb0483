"""The normalisation cube map (the lecture: cube maps' "other utilization: 3D vector normalization"): a
cube whose texel along d holds normalize(d), read by the surface slot "vertex-normal-cube"
(normalisation_cube.wgsl) for Material(surface=cs.VertexNormal(normalise="cube")) in place of normalize().

Size 128² per face (rgba16float, 768 KiB).  Read on lavapipe along 20000 random directions, the looked-up
normal is within 0.019° of normalize()'s away from the faces' edges (rgba16float's rounding: the same at
64² and 256²) and | |n| − 1 | ≤ 3.3e-4; within a texel of an edge, where the seamless filter's footprint
spans two faces, the error is first-order in the texel size: 0.41° at 32², 0.20° at 64², 0.10° at 128²,
0.055° at 256².  128² keeps every normal within NORMALISATION_BOUND_DEG (a shading difference < 0.3 % in the
tests); the bench says what the lookup costs against normalize().
"""

from __future__ import annotations

import numpy as np

from ...gpu.flags import SS
from ...render.shading import MaterialSlot, Slot, SlotFill
from ...render.cube_tables import numpy_cube_table, sample_cube_table, table_sampler

CUBE_SIZE = 128
#: The largest angle (degrees) between the cube's normal and normalize()'s the tests allow.
NORMALISATION_BOUND_DEG = 0.12
#: The largest | |n| − 1 | of the cube's normals the tests allow.
LENGTH_BOUND = 1e-3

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


def normalisation_angle(count: int = 20000) -> dict:
    """The normalisation cube's angle to the exact direction (max value; mean in the name), sampled on the GPU."""
    from ...gpu.device import get_gpu

    gpu = get_gpu()
    d = np.random.default_rng(1).normal(size=(count, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    probe = numpy_cube_table(gpu, unit, CUBE_SIZE, "normalisation", "normalisation probe", "cube-array")
    got = sample_cube_table(gpu, probe, d)
    angle = np.degrees(np.arccos(np.clip(np.sum(got * d, 1) / np.linalg.norm(got, axis=1), -1, 1)))
    length = np.abs(np.linalg.norm(got, axis=1) - 1)
    return {"name": f"function tables / normalisation cube {CUBE_SIZE}² vs exact unit directions, {count} "
                    f"random directions: max angle (mean {angle.mean():.4f}°, max | |n| − 1 | {length.max():.1e})",
            "value": float(angle.max()), "unit": "°"}


BENCH_FIGURES = (normalisation_angle,)
