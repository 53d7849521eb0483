"""`Recipe(ambient_occlusion=True)`: the forward pass with each object's ambient term scaled by its baked
per-vertex accessibility (bake/ambient.py: cosine-weighted, embree), of the side facing the camera.

Which bake: the scene's own (the latest `bake_ambient_occlusion(scene, ...)`, the user's or an earlier
render's) unless the Recipe asks for another ray count (`ambient_occlusion_rays`) or maximum distance
(`ambient_occlusion_distance`); a field left at None takes the scene's bake's value, else the default
(256 rays, no limit).  A bake is reused from memory or the disk cache when one matches; its records are
uploaded once per bake into one storage buffer.

Stage "ambient occlusion" (after the visibility stages): makes the shading pass the fs_occluded variant of
ambient.wgsl (no pass of its own; Frame.steps lists it).  Bent normals are baked but not used in shading
yet (they matter for environment lighting, which cannot be stacked with this variant yet).
"""

from __future__ import annotations

import weakref

import numpy as np
import wgpu

from ...bake.ambient import DEFAULT_RAYS, bake_ambient_occlusion, latest_bake
from ...errors import InputError
from ...gpu.pipelines import bind_group_layout
from ...render.context import VISIBILITY, ShadingVariant, Stage

SHADER = "techniques/ambient/ambient.wgsl"
SS = wgpu.ShaderStage
OCCLUSION_LAYOUT = (
    (0, SS.VERTEX, "read-only-storage", False),
    (1, SS.VERTEX, "read-only-storage", False),
)
#: scene -> (GPU id, the bake uploaded, its bind group).
_UPLOADS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def render_bake(scene, recipe):
    """The bake a frame of `recipe` uses (see the module docstring); bakes only when none matches."""
    latest = latest_bake(scene)
    rays = recipe.ambient_occlusion_rays or (latest.rays if latest else DEFAULT_RAYS)
    distance = recipe.ambient_occlusion_distance
    if distance is None:
        distance = latest.max_distance if latest else None
    return bake_ambient_occlusion(scene, rays, distance, latest.seed if latest else 0)


def occlusion_records(scene, bake) -> tuple[np.ndarray, np.ndarray]:
    """(records 2V×4 float32: per render vertex of every object the front's then the back's A and bent
    normal, the first vertex per object).  A single-sided object's back repeats its front."""
    baked = {o.index: o for o in bake.objects}
    records, first = [], []
    count = 0
    for i, obj in enumerate(scene.objects):
        n = len(obj.mesh.render.positions)
        first.append(count)
        o = baked.get(i)
        if o is None or len(o.accessibility) != n:
            block = np.zeros((n, 2, 4), np.float32)
            block[:, :, 0] = 1.0  # not baked: fully open
        else:
            front = np.concatenate([o.accessibility[:, None], o.bent_normals], axis=1)
            back = np.concatenate([o.back_accessibility[:, None], o.back_bent_normals], axis=1) if o.two_sided else front
            block = np.stack([front, back], axis=1).astype(np.float32)
        records.append(block.reshape(-1, 4))
        count += n
    return np.concatenate(records) if records else np.ones((2, 4), np.float32), np.asarray(first or [0], np.uint32)


def _group(ctx):
    scene = ctx.scene
    bake = render_bake(scene, ctx.recipe)
    have = _UPLOADS.get(scene)
    if have is not None and have[0] == id(ctx.gpu) and have[1] is bake:
        return have[2]
    records, first = occlusion_records(scene, bake)
    device = ctx.gpu.device
    usage = wgpu.BufferUsage.STORAGE
    rec_buf = device.create_buffer_with_data(data=records.tobytes(), usage=usage)
    first_buf = device.create_buffer_with_data(data=np.pad(first, (0, 3)).tobytes(), usage=usage)
    group = device.create_bind_group(layout=bind_group_layout(ctx.gpu, OCCLUSION_LAYOUT), entries=[
        {"binding": 0, "resource": {"buffer": rec_buf, "offset": 0, "size": rec_buf.size}},
        {"binding": 1, "resource": {"buffer": first_buf, "offset": 0, "size": first_buf.size}},
    ])
    _UPLOADS[scene] = (id(ctx.gpu), bake, group)
    return group


def encode_ambient_occlusion(ctx):
    ctx.note_inline_step("ambient occlusion")
    ctx.take_over_shading(ShadingVariant(0, SHADER, "fs_occluded", (), (OCCLUSION_LAYOUT, _group(ctx))), "ambient occlusion")


def ambient_occlusion_stages(recipe, scene) -> list:
    if not recipe.ambient_occlusion:
        return []
    if recipe.shading == "unlit":
        raise InputError("ambient_occlusion scales the ambient term of lit shading; unlit shading has none")
    return [Stage("ambient occlusion", VISIBILITY + 6, encode_ambient_occlusion)]
