"""`Recipe(ambient_occlusion=True)`: the forward pass with each object's ambient term scaled by its baked
per-vertex accessibility (bake/ambient.py: cosine-weighted, embree), of the side facing the camera.

Which bake: the scene's own (the latest `bake_ambient_occlusion(scene, ...)`, the user's or an earlier
render's) unless the Recipe asks for another ray count (`ambient_occlusion_rays`) or maximum distance
(`ambient_occlusion_distance`); a field left at None takes the scene's bake's value, else the default
(256 rays, no limit).  A bake is reused from memory or the disk cache when one matches; its records are
uploaded once per bake into one storage buffer.

Stage "ambient occlusion" (after the visibility stages) fills the ambient slot of every object's forward
fragment with ambient.wgsl (render/shading.py; no pass of its own, Frame.steps lists it): the ambient term
× A, and the bent normal B handed to the environment slot, which looks the irradiance up along B × A.
"""

from __future__ import annotations

import weakref

import numpy as np

from ...bake.ambient import DEFAULT_RAYS, bake_ambient_occlusion, latest_bake
from ...errors import InputError
from ...gpu.flags import BU, SS
from ...render.context import VISIBILITY, Stage
from ...render.shading import Slot, SlotFill, shaded_parts

#: The per-vertex records and the per-object first record, read by the vertex stage (ambient range of group 3).
ACCESSIBILITY_SLOT = Slot("ambient", "accessibility", "techniques/ambient/ambient.wgsl", layout=(
    (16, SS.VERTEX, "read-only-storage", False),
    (17, SS.VERTEX, "read-only-storage", False),
), per_vertex=True)
#: scene -> (GPU id, the bake uploaded, its slot fill).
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
    """(records 2V×4 float32: per render vertex of every row of render/shading.shaded_parts — the scene's
    objects, then the CSG primitives — the front's then the back's A and bent normal, the first vertex per
    row).  A single-sided object's back repeats its front."""
    baked = {o.index: o for o in bake.objects}
    records, first = [], []
    count = 0
    for i, part in enumerate(shaded_parts(scene)):
        n = len(part.mesh.render.positions)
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


def _fill(ctx) -> SlotFill:
    scene = ctx.scene
    bake = render_bake(scene, ctx.recipe)
    have = _UPLOADS.get(scene)
    if have is not None and have[0] == id(ctx.gpu) and have[1] is bake:
        return have[2]
    records, first = occlusion_records(scene, bake)
    device = ctx.gpu.device
    usage = BU.STORAGE
    rec_buf = device.create_buffer_with_data(data=records.tobytes(), usage=usage)
    first_buf = device.create_buffer_with_data(data=np.pad(first, (0, 3)).tobytes(), usage=usage)
    fill = SlotFill(ACCESSIBILITY_SLOT, (), (
        (16, {"buffer": rec_buf, "offset": 0, "size": rec_buf.size}),
        (17, {"buffer": first_buf, "offset": 0, "size": first_buf.size}),
    ), key=(rec_buf, first_buf))
    _UPLOADS[scene] = (id(ctx.gpu), bake, fill)
    return fill


def encode_ambient_occlusion(ctx):
    """Stage "ambient occlusion": every object's ambient slot reads the bake."""
    fill = _fill(ctx)
    ctx.note_inline_step("ambient occlusion")
    ctx.fill_slot("ambient", lambda index, obj: fill, "ambient occlusion")


def ambient_occlusion_stages(recipe, scene) -> list:
    if not recipe.ambient_occlusion:
        return []
    if recipe.shading == "unlit":
        raise InputError("ambient_occlusion scales the ambient term of lit shading; unlit shading has none")
    return [Stage("ambient occlusion", VISIBILITY + 6, encode_ambient_occlusion, direct=True, camera_only=True)]  # a slot fill
