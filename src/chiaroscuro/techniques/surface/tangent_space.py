"""Debug view "tangent-space-lighting" (tangent_space.wgsl): the lecture's vertex-shader variant of normal
mapping, L (the first light) and V moved into tangent space per vertex and the fragment lit with the normal
map's texel directly (Blinn-Phong, the material's terms, emissive and ambient; no shadows, no environment).
Objects without a tangent-space normal map are lit with the unperturbed normal (0, 0, 1).

Every frame publishes it as Frame.aov("tangent_space_lighting") (H×W×3 linear floats), rendered only when
asked: the stage below records no pass.  `render --view tangent-space-lighting` shows it sRGB-encoded."""

from __future__ import annotations

import numpy as np

from ...gpu.readback import Readback
from ...gpu.state import CLEAR_DEPTH
from ...gpu.targets import color_texture, depth_stencil_texture
from ...reference.shading import linear_to_srgb
from ...render.context import POST, Stage
from ...render.renderer import VISIBILITY_LAYOUT, light_kind_constants, material_constants, object_state
from ...render.shading import DEFAULT_FILLS, SLOT_KINDS, SlotContext, slot_spec
from .maps import normal_map_fill

AOV = "tangent_space_lighting"
VIEW = "tangent-space-lighting"
SHADER = ("techniques/surface/tangent_space.wgsl",)
ENTRIES = ("vs_tangent_space", "fs_tangent_space")
#: Float, so the view compares with the frame's linear colour to the last bits (tests/surface).
FORMAT = "rgba32float"


def _targets(gpu, width, height):
    """Colour and depth targets of this size, made once per device."""
    cache = gpu.cache("tangent_space_targets")
    if (width, height) not in cache:
        cache[(width, height)] = (color_texture(gpu, width, height, FORMAT, "tangent-space lighting"),
                                  depth_stencil_texture(gpu, width, height, "tangent-space lighting depth"))
    return cache[(width, height)]


def tangent_space_lighting(renderer, scene, camera, masks_group) -> np.ndarray:
    """H×W×3 float32 linear colour of `scene` seen by `camera`, lit in tangent space (module docstring);
    `masks_group`: the frame's group 2 (the shader declares the masks it never reads)."""
    gpu, width, height = renderer.gpu, renderer.width, renderer.height
    sg = renderer.scene_gpu(scene)
    sg.sync()
    sg.write_frame(camera, width, height)
    slot_ctx = SlotContext(gpu, sg)
    rest = tuple(DEFAULT_FILLS[k] for k in SLOT_KINDS[1:])
    # The normal-map slot's own fill (its uniform, sampler and map, or the flat stand-in): the same texels.
    specs = {i: slot_spec(gpu, (normal_map_fill(slot_ctx, obj, None),) + rest, sg.slot_specs)
             for i, obj in enumerate(scene.objects)}
    constants = (("LIGHT_COUNT", min(len(scene.lights), 1)),) + light_kind_constants(scene)
    color, depth = _targets(gpu, width, height)
    encoder = gpu.device.create_command_encoder(label="tangent-space lighting")
    bg = scene.background
    rp = encoder.begin_render_pass(
        color_attachments=[{"view": color.create_view(), "load_op": "clear", "store_op": "store",
                            "clear_value": (bg[0], bg[1], bg[2], 1.0)}],
        depth_stencil_attachment={"view": depth.create_view(), "depth_load_op": "clear", "depth_store_op": "store",
                                  "depth_clear_value": CLEAR_DEPTH, "stencil_load_op": "clear",
                                  "stencil_store_op": "store", "stencil_clear_value": 0})
    if scene.objects:
        key = ("tangent-space", masks_group) + tuple((i, spec[3]) for i, spec in sorted(specs.items()))
        # The forward pass's state per object (culling as it culls), depth nearer: the visible surface.
        rp.execute_bundles([sg.bundle(key, SHADER, object_state, (FORMAT,), gpu.depth_stencil_format, ENTRIES[1],
                                      constants=constants, extra_groups=((VISIBILITY_LAYOUT, masks_group),),
                                      object_constants=material_constants, vertex_entry=ENTRIES[0],
                                      object_shading=lambda i: (SHADER, specs[i][1], specs[i][2], ENTRIES))])
    rp.end()
    gpu.queue.submit([encoder.finish()])
    return Readback(gpu).texture(color)[..., :3].astype(np.float32)


def _publish(ctx):
    renderer, scene, camera, masks = ctx.renderer, ctx.scene, ctx.camera, ctx.masks_group()
    version = scene.version

    def read():
        if scene.version != version:
            from ...errors import ChiaroscuroError

            raise ChiaroscuroError("the scene changed after this frame was rendered; ask for AOVs before changing it")
        return tangent_space_lighting(renderer, scene, camera, masks)

    ctx.extra_aovs[AOV] = read


def stages(recipe, scene) -> list:
    """Every frame: publish the AOV (no pass is recorded; it renders when read)."""
    return [Stage("tangent-space lighting", POST, _publish, direct=True, camera_only=True)]  # no pass: read, it renders the frame's camera


def picture(frame) -> np.ndarray:
    """The debug view: the AOV sRGB-encoded, as the colour image (exposure 1, no tone mapping)."""
    return linear_to_srgb(np.clip(frame.aov(AOV), 0.0, 1.0))


DEBUG_VIEWS = {VIEW: picture}
