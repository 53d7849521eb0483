"""Cube maps as function tables (the lecture's "other utilization" of cube maps: "3D vector normalization;
storage of any computationally demanding function (up to R³ → R³) for shaders"), and the cube-map convention
every technique's cubes follow (FACE_AXES, face_directions): a core service, used by the Lafortune lobe table
(techniques/brdf/lobe_table.py), the normalisation cube map (techniques/function_tables) and the environment.

Faces in WebGPU's order +X, −X, +Y, −Y, +Z, −Z; texel (row y, column x) of face f at face coordinates
s = 2(x + ½)/N − 1, t = 2(y + ½)/N − 1 looks along (unnormalised) FACE_AXES[f](s, t) — the cube-map
convention of OpenGL / Vulkan / WebGPU, which the environment's direction-encoding test checks on the GPU.

A table is a cube (or a cube array: several functions, one cube each) whose texel along direction d holds
fn(d) (rgb), so a shader replaces the evaluation by one filtered lookup `textureSample(table, s, d)`.
Two builders, cached per device (cache "function_tables") by the values the function depends on:

    numpy_cube_table(gpu, fn, size, key)     a cheap function, evaluated in numpy at the texel centres
    compute_cube_table(gpu, shader, ...)     a costly one, evaluated on the GPU by a compute shader (one
                                             invocation per texel: cube_table.wgsl gives its direction)

Texels are rgba16float: filterable on every adapter, 11 significant bits (relative 2^-11 ≈ 0.05 %, below
the linear interpolation error of the sizes used), finite below 65504.
"""

from __future__ import annotations

import numpy as np

from ..gpu.flags import SS, TU
from ..gpu.pipelines import bind_group_layout, compute_pipeline
from ..gpu.pipelines import sampler

FACE_AXES = (
    lambda s, t: (np.ones_like(s), -t, -s),
    lambda s, t: (-np.ones_like(s), -t, s),
    lambda s, t: (s, np.ones_like(s), t),
    lambda s, t: (s, -np.ones_like(s), -t),
    lambda s, t: (s, -t, np.ones_like(s)),
    lambda s, t: (-s, -t, -np.ones_like(s)),
)
def face_directions(n: int) -> np.ndarray:
    """6×n×n×3 unit directions of the texel centres."""
    c = (np.arange(n) + 0.5) / n * 2 - 1
    s, t = np.meshgrid(c, c)  # s along columns, t along rows
    d = np.stack([np.stack(axes(s, t), -1) for axes in FACE_AXES])
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def table_sampler(gpu):
    """Linear, clamped: how every cube table is read."""
    return sampler(gpu, mag_filter="linear", min_filter="linear", address_mode_u="clamp-to-edge",
                   address_mode_v="clamp-to-edge", address_mode_w="clamp-to-edge")


FORMAT = "rgba16float"
#: The largest value a table texel holds (rgba16float's largest finite number).
LARGEST = 65504.0
#: The compute shader's workgroup (x, y): texels of one face.
WORKGROUP = 8
#: The storage binding every table-building shader writes (cube_table.wgsl).
TABLE_ENTRY = (0, SS.COMPUTE, "storage-texture", (FORMAT, "2d-array"))


def _cached(gpu, key, build):
    cache = gpu.cache("function_tables")
    view = cache.get(key)
    if view is None:
        view = cache[key] = build()
    return view


def numpy_cube_texels(fn, size: int) -> np.ndarray:
    """6×N×N×4 texels (FORMAT's float16, alpha 1) of fn(unit directions 6×N×N×3) -> rgb at the texel centres."""
    values = np.asarray(fn(face_directions(size)), np.float32)
    return np.concatenate([values, np.ones(values.shape[:-1] + (1,), np.float32)], axis=-1).astype(np.float16)


def numpy_cube_table(gpu, fn, size: int, key, label: str = "cube table", dimension: str = "cube"):
    """A view ("cube", or a one-cube "cube-array") whose texel along d is fn(d) (numpy_cube_texels); cached by
    `key` (what fn depends on), the size and the view's dimension."""
    return _cached(gpu, ("numpy", key, size, dimension),
                   lambda: gpu.texture_layers(numpy_cube_texels(fn, size), FORMAT, dimension, label))


def compute_cube_table(gpu, shader: str, entry: str, size: int, cubes: int, resources: tuple, key, constants: tuple = (),
                       label: str = "cube table", cached: bool = True, before: tuple = ()):
    """A "cube-array" view of `cubes` cubes of size² texels per face, written by the compute shader `shader`
    (its entry `entry` runs once per texel, id = (column, row, layer), and includes cube_table.wgsl);
    `resources`: ((layout entry, resource), ...) of its own group-0 bindings after the table's, or a function
    returning them (called only when the table is built, so a cached table costs no scratch buffers); `before`:
    ((entry, workgroups (x, y, z)), ...) of the same shader dispatched first (what the texels share); cached by
    `key` (the values the function depends on), the shader, the size and `constants` (its overrides), unless
    `cached` is False (the bench's build timing)."""
    def build():
        bound = resources() if callable(resources) else resources
        texture = gpu.device.create_texture(label=label, size=(size, size, 6 * cubes), format=FORMAT, dimension="2d",
                                            usage=TU.STORAGE_BINDING | TU.TEXTURE_BINDING)
        layout = (TABLE_ENTRY,) + tuple(entry_ for entry_, _ in bound)
        storage = texture.create_view(dimension="2d-array", array_layer_count=6 * cubes)
        group = gpu.device.create_bind_group(layout=bind_group_layout(gpu, layout), entries=[
            {"binding": e[0], "resource": r} for e, r in ((TABLE_ENTRY, storage),) + tuple(bound)])
        overrides = (("CUBE_TABLE_SIZE", size),) + tuple(constants)
        encoder = gpu.device.create_command_encoder(label=label)
        cp = encoder.begin_compute_pass(label=label)
        cp.set_bind_group(0, group)
        groups = -(-size // WORKGROUP)
        for name, workgroups in tuple(before) + ((entry, (groups, groups, 6 * cubes)),):
            cp.set_pipeline(compute_pipeline(gpu, shader, name, (layout,), overrides))
            cp.dispatch_workgroups(*workgroups)
        cp.end()
        gpu.queue.submit([encoder.finish()])
        return texture.create_view(dimension="cube-array", array_layer_count=6 * cubes)

    if not cached:
        return build()
    return _cached(gpu, ("compute", shader, entry, key, size, cubes, tuple(constants)), build)


SAMPLE_SHADER = "render/cube_table_sample.wgsl"
SAMPLE_LAYOUT = ((0, SS.COMPUTE, "read-only-storage", False), (1, SS.COMPUTE, "storage", False),
                 (2, SS.COMPUTE, "cube-array-texture", None), (3, SS.COMPUTE, "sampler", "filtering"))


def sample_cube_table(gpu, view, directions, cube: int = 0, filtering=None) -> np.ndarray:
    """K×3 rgb that `view` (a cube-array table) gives along K directions (cube `cube`), sampled on the GPU as
    a slot samples it (`filtering`: the sampler, default linear, clamped, as the Lafortune slot's)."""
    from ..gpu.flags import BU

    d = np.asarray(directions, np.float32).reshape(-1, 3)
    rows = np.concatenate([d, np.full((len(d), 1), cube, np.float32)], axis=1)
    size = rows.nbytes
    inputs = gpu.buffer(rows, BU.STORAGE, label="cube table probe directions")
    outputs = gpu.buffer(size=size, usage=BU.STORAGE | BU.COPY_SRC, label="cube table probe values")
    staging = gpu.buffer(size=size, usage=BU.MAP_READ | BU.COPY_DST, label="cube table probe staging")
    group = gpu.device.create_bind_group(layout=bind_group_layout(gpu, SAMPLE_LAYOUT), entries=[
        {"binding": 0, "resource": {"buffer": inputs, "offset": 0, "size": size}},
        {"binding": 1, "resource": {"buffer": outputs, "offset": 0, "size": size}},
        {"binding": 2, "resource": view}, {"binding": 3, "resource": filtering or table_sampler(gpu)}])
    encoder = gpu.device.create_command_encoder(label="cube table probe")
    cp = encoder.begin_compute_pass()
    cp.set_pipeline(compute_pipeline(gpu, SAMPLE_SHADER, "sample_table", (SAMPLE_LAYOUT,)))
    cp.set_bind_group(0, group)
    cp.dispatch_workgroups(-(-len(rows) // 64))
    cp.end()
    encoder.copy_buffer_to_buffer(outputs, 0, staging, 0, size)
    gpu.queue.submit([encoder.finish()])
    return np.frombuffer(gpu.read_mapped(staging), np.float32).reshape(-1, 4)[:, :3].astype(np.float64)
