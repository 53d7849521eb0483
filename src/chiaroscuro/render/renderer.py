"""Renderer: owns the device's targets for one image size and turns
(scene, camera, recipe) into a Frame.

Frame flow (DESIGN.md "How a frame flows"): sync the scene to the GPU
(uploads only when something changed), write the per-frame uniforms, encode
the passes the recipe asks for (static draws replayed from recorded render
bundles), submit once.  Readback happens later, when the Frame is asked.
"""

from __future__ import annotations

import time
import weakref

import numpy as np
import wgpu

from ..errors import InputError
from ..gpu import get_gpu
from ..gpu.pipelines import bind_group_layout, render_pipeline
from ..gpu.readback import Readback
from ..gpu.state import OPAQUE, OPAQUE_TWO_SIDED, FULLSCREEN, PassState
from ..gpu.targets import LDR_FORMAT, TU, check_size, color_texture, depth_stencil_texture
from ..gpu.timing import PassTimer
from ..scene.camera import Camera
from ..scene.scene import Scene
from .frame import Frame
from .recipe import Recipe
from .scene_gpu import SceneGpu

SS = wgpu.ShaderStage
PRESENT_LAYOUT = ((0, SS.FRAGMENT, "unfilterable-texture", "2d"),)
AOV_FORMATS = ("rgba32float", "rgba32float", "r32sint")

FORWARD_SHADER = "render/forward.wgsl"
PRESENT_SHADER = "render/present.wgsl"


def object_state(obj) -> PassState:
    """Back-face culling only where it cannot remove visible surfaces: closed, single-sided meshes."""
    return OPAQUE if (obj.mesh.is_closed and not obj.material.two_sided) else OPAQUE_TWO_SIDED


class TargetSet:
    """Colour (linear), 8-bit sRGB, depth-stencil and a pass timer for one frame in flight."""

    def __init__(self, gpu, width, height, color_format):
        self.color_format = color_format
        self.hdr = color_texture(gpu, width, height, color_format, "hdr colour")
        self.hdr_view = self.hdr.create_view()
        self.ldr = color_texture(gpu, width, height, LDR_FORMAT, "srgb image")
        self.ldr_view = self.ldr.create_view()
        self.depth = depth_stencil_texture(gpu, width, height)
        self.depth_view = self.depth.create_view()
        self.timer = PassTimer(gpu)
        self.present_group = gpu.device.create_bind_group(
            layout=bind_group_layout(gpu, PRESENT_LAYOUT), entries=[{"binding": 0, "resource": self.hdr_view}]
        )
        self.owner = None  # weakref to the Frame using these targets
        self.last_used = 0


class Renderer:
    def __init__(self, width: int = 640, height: int = 480, gpu=None):
        self.gpu = gpu or get_gpu()
        self.width, self.height = check_size(self.gpu, width, height)
        self._readback = Readback(self.gpu)
        self._pool: list[TargetSet] = []
        self._frames_rendered = 0
        self._scenes: "weakref.WeakKeyDictionary[Scene, SceneGpu]" = weakref.WeakKeyDictionary()
        self._aov_targets = None

    # -- public ---------------------------------------------------------------
    def render(self, scene: Scene, camera: Camera, recipe: Recipe | None = None) -> Frame:
        if not isinstance(scene, Scene):
            raise InputError(f"render needs a chiaroscuro Scene, got {type(scene).__name__}")
        if not isinstance(camera, Camera):
            raise InputError(f"render needs a chiaroscuro Camera, got {type(camera).__name__}")
        recipe = recipe or Recipe()
        if not isinstance(recipe, Recipe):
            raise InputError(f"recipe must be a chiaroscuro Recipe, got {type(recipe).__name__}")
        t0 = time.perf_counter()
        targets = self._acquire_targets(recipe.color_format)
        sg = self.scene_gpu(scene)
        sg.sync()
        sg.write_frame(camera, self.width, self.height)
        targets.timer.reset()
        encoder = self.gpu.device.create_command_encoder(label="frame")
        passes = self._encode_forward(encoder, sg, targets, scene, recipe)
        targets.timer.resolve(encoder)
        self.gpu.queue.submit([encoder.finish()])
        cpu_ms = (time.perf_counter() - t0) * 1e3
        frame = Frame(self, targets, scene, camera, recipe, cpu_ms, passes)
        targets.owner = weakref.ref(frame)
        return frame

    def scene_gpu(self, scene: Scene) -> SceneGpu:
        sg = self._scenes.get(scene)
        if sg is None:
            sg = self._scenes[scene] = SceneGpu(self.gpu, scene)
        return sg

    # -- passes ---------------------------------------------------------------
    def _encode_forward(self, encoder, sg, targets, scene, recipe) -> list[str]:
        """Pass "scene": forward shading of every object; state per object from object_state()."""
        bg = scene.background
        fragment = "fs_main" if recipe.shading == "blinn-phong" else "fs_unlit"
        rp = encoder.begin_render_pass(
            color_attachments=[{
                "view": targets.hdr_view, "load_op": "clear", "store_op": "store",
                "clear_value": (bg[0], bg[1], bg[2], 1.0),
            }],
            depth_stencil_attachment={
                "view": targets.depth_view,
                "depth_load_op": "clear", "depth_store_op": "store", "depth_clear_value": 1.0,
                "stencil_load_op": "clear", "stencil_store_op": "store", "stencil_clear_value": 0,
            },
            timestamp_writes=targets.timer.pass_timestamps("scene"),
        )
        if scene.objects:
            constants = (("LIGHT_COUNT", len(scene.lights)),) if fragment == "fs_main" else ()
            rp.execute_bundles([sg.bundle("forward", FORWARD_SHADER, object_state, (targets.color_format,),
                                          self.gpu.depth_stencil_format, fragment, constants=constants)])
        rp.end()
        return ["scene"]

    def _encode_present(self, encoder, targets):
        """Pass "present": linear colour -> 8-bit sRGB; FULLSCREEN state (no depth, every pixel once)."""
        pipeline = render_pipeline(
            self.gpu, PRESENT_SHADER, FULLSCREEN, (LDR_FORMAT,), None, (PRESENT_LAYOUT,),
            vertex_layouts=(), vertex_entry="vs_fullscreen", fragment_entry="fs_present",
        )
        rp = encoder.begin_render_pass(
            color_attachments=[{"view": targets.ldr_view, "load_op": "clear", "store_op": "store", "clear_value": (0, 0, 0, 1)}],
        )
        rp.set_pipeline(pipeline)
        rp.set_bind_group(0, targets.present_group)
        rp.draw(3)
        rp.end()

    def _read_image(self, targets) -> np.ndarray:
        encoder = self.gpu.device.create_command_encoder(label="present + readback")
        self._encode_present(encoder, targets)
        return self._readback.texture(targets.ldr, encoder=encoder)

    def _render_aovs(self, scene, camera) -> dict:
        """Pass "aov": world normal, world position and object id as three float/int targets."""
        if self._aov_targets is None:
            self._aov_targets = (
                [color_texture(self.gpu, self.width, self.height, f, f"aov {f}") for f in AOV_FORMATS],
                depth_stencil_texture(self.gpu, self.width, self.height, "aov depth"),
            )
        colors, depth = self._aov_targets
        sg = self.scene_gpu(scene)
        sg.sync()
        sg.write_frame(camera, self.width, self.height)
        encoder = self.gpu.device.create_command_encoder(label="aov")
        nan = float("nan")
        rp = encoder.begin_render_pass(
            color_attachments=[
                {"view": colors[0].create_view(), "load_op": "clear", "store_op": "store", "clear_value": (nan, nan, nan, 0)},
                {"view": colors[1].create_view(), "load_op": "clear", "store_op": "store", "clear_value": (nan, nan, nan, 0)},
                {"view": colors[2].create_view(), "load_op": "clear", "store_op": "store", "clear_value": (-1, 0, 0, 0)},
            ],
            depth_stencil_attachment={
                "view": depth.create_view(), "depth_load_op": "clear", "depth_store_op": "store", "depth_clear_value": 1.0,
                "stencil_load_op": "clear", "stencil_store_op": "store", "stencil_clear_value": 0,
            },
        )
        if scene.objects:
            rp.execute_bundles([sg.bundle("aov", FORWARD_SHADER, object_state, AOV_FORMATS, self.gpu.depth_stencil_format, "fs_aov")])
        rp.end()
        self.gpu.queue.submit([encoder.finish()])
        normal = self._readback.texture(colors[0])[..., :3].copy()
        position = self._readback.texture(colors[1])[..., :3].copy()
        object_id = self._readback.texture(colors[2])[..., 0].astype(np.int32)
        return {"normal": normal, "position": position, "object_id": object_id}

    def floor_frame(self) -> np.ndarray:
        """The bench's floor: one trivial full-screen pass at this size, read back as 8-bit RGBA."""
        targets = self._acquire_targets("rgba16float")
        pipeline = render_pipeline(
            self.gpu, PRESENT_SHADER, FULLSCREEN, (LDR_FORMAT,), None, (),
            vertex_layouts=(), vertex_entry="vs_fullscreen", fragment_entry="fs_floor",
        )
        targets.timer.reset()
        encoder = self.gpu.device.create_command_encoder(label="floor")
        rp = encoder.begin_render_pass(
            color_attachments=[{"view": targets.ldr_view, "load_op": "clear", "store_op": "store", "clear_value": (0, 0, 0, 1)}],
            timestamp_writes=targets.timer.pass_timestamps("floor"),
        )
        rp.set_pipeline(pipeline)
        rp.draw(3)
        rp.end()
        targets.timer.resolve(encoder)
        image = self._readback.texture(targets.ldr, encoder=encoder)
        self._floor_timings = targets.timer.read()
        return image

    # -- target pool ----------------------------------------------------------
    def _acquire_targets(self, color_format) -> TargetSet:
        self._frames_rendered += 1
        candidates = [t for t in self._pool if t.color_format == color_format]
        free = [t for t in candidates if t.owner is None or t.owner() is None]
        if free:
            t = free[0]
        elif len(candidates) < 2:
            t = TargetSet(self.gpu, self.width, self.height, color_format)
            self._pool.append(t)
        else:
            t = min(candidates, key=lambda c: c.last_used)
            frame = t.owner() if t.owner else None
            if frame is not None:
                frame._evict()
        t.owner = None
        t.last_used = self._frames_rendered
        return t
