"""`Recipe(ambient_occlusion=True)`: the forward pass with each object's ambient term scaled by its baked
per-vertex accessibility (bake/ambient.py: cosine-weighted, embree).  The bake runs on first use and is
cached on the scene's version; its records are uploaded once per bake into one storage buffer.

Stage "ambient occlusion" (after the visibility stages): makes the shading pass the fs_occluded variant of
ambient.wgsl (no pass of its own; Frame.steps lists it).  Bent normals are baked but not used in shading
yet (they matter for environment lighting, which cannot be stacked with this variant yet).
"""

from __future__ import annotations

import weakref

import numpy as np
import wgpu

from ...bake.ambient import bake_ambient_occlusion
from ...errors import InputError
from ...gpu.pipelines import bind_group_layout
from ...render.context import VISIBILITY, ShadingVariant, Stage, register_stage_provider

SHADER = "techniques/ambient/ambient.wgsl"
SS = wgpu.ShaderStage
OCCLUSION_LAYOUT = (
    (0, SS.VERTEX, "read-only-storage", False),
    (1, SS.VERTEX, "read-only-storage", False),
)
_UPLOADS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def occlusion_records(scene, bake) -> tuple[np.ndarray, np.ndarray]:
    """(records V×4 float32: A and the bent normal per render vertex of every object, first record per object)."""
    baked = {o.index: o for o in bake.objects}
    records, first = [], []
    count = 0
    for i, obj in enumerate(scene.objects):
        n = len(obj.mesh.render.positions)
        first.append(count)
        o = baked.get(i)
        if o is None or len(o.accessibility) != n:
            block = np.zeros((n, 4), np.float32)
            block[:, 0] = 1.0  # not baked: fully open
        else:
            block = np.concatenate([o.accessibility[:, None], o.bent_normals], axis=1).astype(np.float32)
        records.append(block)
        count += n
    return np.concatenate(records) if records else np.ones((1, 4), np.float32), np.asarray(first or [0], np.uint32)


def _group(ctx):
    scene = ctx.scene
    key = (id(ctx.gpu), scene.version)
    have = _UPLOADS.get(scene)
    if have is not None and have[0] == key:
        return have[1]
    records, first = occlusion_records(scene, bake_ambient_occlusion(scene))
    device = ctx.gpu.device
    usage = wgpu.BufferUsage.STORAGE
    rec_buf = device.create_buffer_with_data(data=records.tobytes(), usage=usage)
    first_buf = device.create_buffer_with_data(data=np.pad(first, (0, 3)).tobytes(), usage=usage)
    group = device.create_bind_group(layout=bind_group_layout(ctx.gpu, OCCLUSION_LAYOUT), entries=[
        {"binding": 0, "resource": {"buffer": rec_buf, "offset": 0, "size": rec_buf.size}},
        {"binding": 1, "resource": {"buffer": first_buf, "offset": 0, "size": first_buf.size}},
    ])
    _UPLOADS[scene] = (key, group)
    return group


def encode_ambient_occlusion(ctx):
    ctx.note_inline_step("ambient occlusion")
    ctx.take_over_shading(ShadingVariant(0, SHADER, "fs_occluded", (), (OCCLUSION_LAYOUT, _group(ctx))), "ambient occlusion")


@register_stage_provider
def ambient_occlusion_stages(recipe, scene) -> list:
    if not recipe.ambient_occlusion:
        return []
    if recipe.shading == "unlit":
        raise InputError("ambient_occlusion scales the ambient term of lit shading; unlit shading has none")
    return [Stage("ambient occlusion", VISIBILITY + 6, encode_ambient_occlusion)]
