"""Renderer: owns the device's targets for one image size and turns
(scene, camera, recipe) into a Frame.

Frame flow (DESIGN.md "How a frame flows"): sync the scene to the GPU
(uploads only when something changed), write the per-frame uniforms, encode
the passes the recipe asks for (static draws replayed from recorded render
bundles), submit once.  Readback happens later, when the Frame is asked.
"""

from __future__ import annotations

import functools
import threading
import time
import weakref
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..gpu import get_gpu
from ..gpu.flags import SS
from ..gpu.pipelines import bind_group_layout, render_pipeline
from ..gpu.readback import Readback
from dataclasses import replace

from ..gpu.state import CLEAR_DEPTH, FULLSCREEN, OPAQUE, OPAQUE_TWO_SIDED, ColorMask, Depth, PassState
from ..gpu.targets import LDR_FORMAT, TU, check_size, color_texture, depth_stencil_texture
from ..gpu.timing import PassTimer
from ..scene.camera import Camera
from ..scene.lights import PointLight, SpotLight
from ..scene.scene import Scene
from . import registry
from .context import DEPTH, SHADE, VISIBILITY_FORMAT, FrameContext, Stage
from .display import display_constants, renders_direct, tone_constants
from .frame import Frame
from .recipe import Recipe
from .scene_gpu import SceneGpu, texture_terms
from .shading import (AOV_PASS_ENTRIES, DEFAULT_ENTRIES, DEFAULT_SHADER, DEPTH_PASS_ENTRIES, SlotContext, shading_spec,
                      surface_spec, trimmed_entries, unlit_entries, writes_depth)

#: The present pass's source by the frame's colour format: (its group 0 layout, its fragment entry).  The linear
#: colour is read as a read-only storage texture (its textureLoad 0.77-0.82x a sampled one's on lavapipe), so the
#: HDR target has HDR_USAGE; a direct frame's 8-bit image (-srgb: no storage format) stays sampled.
PRESENT_SOURCES = {
    LDR_FORMAT: (((0, SS.FRAGMENT, "unfilterable-texture", "2d"),), "fs_present"),
    "rgba16float": (((1, SS.FRAGMENT, "read-only-storage-texture", "rgba16float"),), "fs_present_rgba16float"),
    "rgba32float": (((2, SS.FRAGMENT, "read-only-storage-texture", "rgba32float"),), "fs_present_rgba32float"),
}
HDR_USAGE = TU.STORAGE_BINDING
#: The masks as a read-only storage texture (VisibilityMasks has STORAGE_BINDING): a cheaper textureLoad on lavapipe.
VISIBILITY_LAYOUT = ((0, SS.FRAGMENT, "read-only-storage-texture", (VISIBILITY_FORMAT, "2d-array")),)
AOV_FORMATS = ("rgba32float", "rgba32float", "r32sint")


class FramePlan(NamedTuple):
    """What every (sub-)frame of one render shares: its targets, scene and recipe, and the planned stages."""

    targets: object
    scene: Scene
    scene_gpu: SceneGpu
    recipe: Recipe
    stages: list

PRESENT_SHADER = "render/present.wgsl"


def wound(state: PassState, obj) -> PassState:
    """`state` for `obj`'s winding: the front face clockwise under a mirroring transform (det < 0 turns
    counter-clockwise triangles clockwise on screen, and culling and `front_facing` must still mean the
    mesh's outer side).  Every pass drawing an object's triangles with culling or front_facing uses it."""
    return replace(state, front_face="cw") if obj.mirrored else state


def object_state(obj) -> PassState:
    """Back-face culling only where it cannot remove visible surfaces: closed, single-sided meshes."""
    return wound(OPAQUE if (obj.mesh.is_closed and not obj.material.two_sided) else OPAQUE_TWO_SIDED, obj)


def material_constants(obj) -> tuple:
    """Per-object WGSL overrides of forward_shading.wgsl: which per-term textures are sampled and whether
    the vertex colours are read at all (meshes without them pay nothing)."""
    return (("TEXTURES", texture_terms(obj.material)), ("HAS_VERTEX_COLORS", 1 if obj.mesh.has_colors else 0))


def light_kind_constants(scene) -> tuple:
    """POINT_LIGHTS / SPOT_LIGHTS bitmasks of forward.wgsl, so each light's kind is known when compiling."""
    point = sum(1 << i for i, light in enumerate(scene.lights) if isinstance(light, PointLight))
    spot = sum(1 << i for i, light in enumerate(scene.lights) if isinstance(light, SpotLight))
    return (("POINT_LIGHTS", point), ("SPOT_LIGHTS", spot))


def depth_only_state(obj) -> PassState:
    """Depth pre-pass: the same culling as shading, depth written, colour untouched."""
    return replace(object_state(obj), color_mask=ColorMask.NONE)


def shade_after_depth_state(obj) -> PassState:
    """Shading over a finished depth buffer: only the surface already there (`equal`, @invariant position)."""
    return replace(object_state(obj), depth=Depth("equal", write=False))


def over_traced_depth(state: PassState) -> PassState:
    """`state` (an `equal` test over the finished depth) for a surface that writes its own depth: its pre-pass
    depth is the slot's arithmetic run again, not the rasteriser's invariant interpolation, so nearer-or-equal,
    which still passes nothing behind it."""
    return replace(state, depth=replace(state.depth, compare="nearer-or-equal"))


def _own_depth_state(own_depth, states, obj) -> PassState:
    return over_traced_depth(states(obj)) if id(obj) in own_depth else states(obj)


def after_depth_states(scene, specs, states):
    """`states` for the draws of `specs` ({index: spec}), over_traced_depth for those writing their depth."""
    own_depth = {id(scene.objects[i]) for i, spec in specs.items() if writes_depth(spec)}
    return functools.partial(_own_depth_state, own_depth, states) if own_depth else states


class VisibilityMasks:
    """One r32float layer per light: the screen-space visibility the shading pass multiplies in."""

    def __init__(self, gpu, width, height, layers):
        self.gpu = gpu
        self.layers = layers
        self._texture = gpu.device.create_texture(
            label="visibility masks", size=(width, height, layers), format=VISIBILITY_FORMAT,
            usage=TU.RENDER_ATTACHMENT | TU.TEXTURE_BINDING | TU.COPY_SRC | TU.STORAGE_BINDING,
        )
        #: light -> fill(encoder): layers written only when read (FrameContext.visibility_on_demand).
        self.on_demand: dict = {}
        self.array_view = self._texture.create_view(dimension="2d-array")
        self.layer_views = [
            self._texture.create_view(dimension="2d", base_array_layer=i, array_layer_count=1) for i in range(layers)
        ]
        self.group = gpu.device.create_bind_group(
            layout=bind_group_layout(gpu, VISIBILITY_LAYOUT), entries=[{"binding": 0, "resource": self.array_view}]
        )

    def fill_pending(self, encoder):
        """Record the passes of the layers still to be filled on demand."""
        pending, self.on_demand = self.on_demand, {}
        for fill in pending.values():
            fill(encoder)

    @property
    def texture(self):
        """The masks' texture for reading, with the on-demand layers filled first."""
        if self.on_demand:
            encoder = self.gpu.device.create_command_encoder(label="visibility on demand")
            self.fill_pending(encoder)
            self.gpu.queue.submit([encoder.finish()])
        return self._texture


class TargetSet:
    """Colour (linear), 8-bit sRGB, depth-stencil, visibility masks and a pass timer for one frame in flight.

    `color_format` is what the frame's passes draw colour into: a linear format (then `hdr` holds it and the
    present pass maps it to `ldr`), or LDR_FORMAT for a direct frame (render/display.py: no `hdr`, the passes
    draw `ldr` itself through the display transform)."""

    def __init__(self, gpu, width, height, color_format):
        self.width, self.height = width, height
        self.color_format = color_format
        self.direct = color_format == LDR_FORMAT
        self.ldr = color_texture(gpu, width, height, LDR_FORMAT, "srgb image")
        self.ldr_view = self.ldr.create_view()
        self.hdr = None if self.direct else color_texture(gpu, width, height, color_format, "hdr colour", HDR_USAGE)
        self.hdr_view = None if self.direct else self.hdr.create_view()
        #: The view the frame's passes draw colour into (FrameContext.color_attachment).
        self.color_view = self.ldr_view if self.direct else self.hdr_view
        self.depth = depth_stencil_texture(gpu, width, height)
        self.depth_view = self.depth.create_view()
        self.timer = PassTimer(gpu)
        layout, self.present_entry = PRESENT_SOURCES[color_format]
        self.present_layout = layout
        self.present_group = gpu.device.create_bind_group(
            layout=bind_group_layout(gpu, layout), entries=[{"binding": layout[0][0], "resource": self.color_view}]
        )
        self.masks: VisibilityMasks | None = None
        self.owner = None  # weakref to the Frame using these targets
        self.last_used = 0

    def visibility_masks(self, gpu, lights: int) -> VisibilityMasks:
        if self.masks is None or self.masks.layers < max(1, lights):
            self.masks = VisibilityMasks(gpu, self.width, self.height, max(1, lights))
        return self.masks


def _no_masks(gpu) -> VisibilityMasks:
    """A 1×1 single-layer stand-in bound when no light is shadowed."""
    cache = gpu.cache("render")
    if "no_masks" not in cache:
        cache["no_masks"] = VisibilityMasks(gpu, 1, 1, 1)
    return cache["no_masks"]


def serialised(method):
    """`method` run holding the renderer's lock: its targets, staging buffers and per-scene GPU state are
    shared by every frame it makes, so two threads must not encode, submit or map them at once."""
    @functools.wraps(method)
    def locked(self, *args, **kwargs):
        with self.lock:
            return method(self, *args, **kwargs)
    return locked


class Renderer:
    """Renders scenes at one image size.

    Threads: a Renderer may be shared between threads.  Its renders, and every read of a Frame it made
    (image, colour, depth, AOVs, timings), take the renderer's `lock` (a re-entrant lock), so they run one
    at a time and give the same pixels as in one thread; for renders that overlap in time, use one
    Renderer per thread.  Scenes are held weakly: a scene the user drops is freed with its GPU objects.
    """

    def __init__(self, width: int = 640, height: int = 480, gpu=None):
        #: Serialises this renderer's GPU work and Frame readbacks across threads (see the class docstring).
        self.lock = threading.RLock()
        self.gpu = gpu or get_gpu()
        self.width, self.height = check_size(self.gpu, width, height)
        self._readback = Readback(self.gpu)
        self._pool: list[TargetSet] = []
        self._frames_rendered = 0
        self._scenes: "weakref.WeakKeyDictionary[Scene, SceneGpu]" = weakref.WeakKeyDictionary()
        self._aov_targets = None

    # -- public ---------------------------------------------------------------
    @serialised
    def render(self, scene: Scene, camera: Camera, recipe: Recipe | None = None) -> Frame:
        if not isinstance(scene, Scene):
            raise InputError(f"render needs a chiaroscuro Scene, got {type(scene).__name__}")
        if not isinstance(camera, Camera):
            raise InputError(f"render needs a chiaroscuro Camera, got {type(camera).__name__}")
        recipe = recipe or Recipe()
        if not isinstance(recipe, Recipe):
            raise InputError(f"recipe must be a chiaroscuro Recipe, got {type(recipe).__name__}")
        t0 = time.perf_counter()
        if camera.fit_to_scene:  # framing cameras: near/far around the scene now (other cameras pay nothing)
            camera = camera.fitted_to(scene.bounds(), self.width / self.height)
        stages = self._plan(recipe, scene)  # may raise on a bad recipe before any GPU work
        driver = registry.frame_driver(recipe)
        # No stage reading the linear colour: the frame draws the 8-bit image directly (render/display.py).
        targets = self._acquire_targets(LDR_FORMAT if renders_direct(recipe, stages, driver) else recipe.color_format)
        sg = self.scene_gpu(scene)
        sg.sync()
        sg.write_frame(camera, self.width, self.height)
        targets.timer.reset()
        encoder = self.gpu.device.create_command_encoder(label="frame")
        plan = FramePlan(targets, scene, sg, recipe, stages)
        # A frame driver the recipe selects (the accumulation buffer, techniques/multipass) submits its sub-frames
        # itself and hands back the context of the one it recorded in `encoder`.
        ctx = driver.run(self, plan, camera, encoder) if driver else self.encode_frame(plan, camera, encoder, finish_later=True)
        for finish in ctx.before_submit or ():
            finish()
        targets.timer.resolve(encoder)
        commands = encoder.finish()
        t1 = time.perf_counter()
        self.gpu.queue.submit([commands])
        # Python's share (planning, uploads, encoding) apart from the driver's submit, which on a
        # software rasteriser may itself wait for or start GPU work.
        cpu_ms, submit_ms = (t1 - t0) * 1e3, (time.perf_counter() - t1) * 1e3
        frame = Frame(self, targets, scene, camera, recipe, (cpu_ms, submit_ms), ctx)
        targets.owner = weakref.ref(frame)
        return frame

    def encode_frame(self, plan: FramePlan, camera: Camera, encoder, colour_discarded=False, finish_later=False) -> FrameContext:
        """One frame seen by `camera`: a FrameContext and every planned stage encoded into `encoder` (a frame
        driver calls this per sub-frame; colour_discarded: see FrameContext).  finish_later: the caller runs
        ctx.before_submit before it submits `encoder` (render does); otherwise stages finish what they start."""
        ctx = FrameContext(self, plan.targets, plan.scene, plan.scene_gpu, camera, plan.recipe, encoder, colour_discarded)
        if finish_later:
            ctx.before_submit = []
        for stage in plan.stages:
            stage.encode(ctx)
        return ctx

    def _plan(self, recipe, scene) -> list[Stage]:
        """The frame's stages: every record's providers', a depth pre-pass if one needs depth, forward shading."""
        stages = [st for provider in registry.stage_providers() for st in provider(recipe, scene)]
        if any(st.needs_depth for st in stages):
            stages.append(Stage("depth", DEPTH, self._encode_depth_prepass, direct=True, camera_only=True))
        stages.append(Stage("scene", SHADE, self._encode_forward, direct=True, camera_only=True))  # bundles over the frame uniforms; forward_bundle: display_constants
        return sorted(stages, key=lambda st: st.order)

    @serialised
    def scene_gpu(self, scene: Scene) -> SceneGpu:
        sg = self._scenes.get(scene)
        if sg is None:
            sg = self._scenes[scene] = SceneGpu(self.gpu, scene)
        return sg

    # -- passes ---------------------------------------------------------------
    def _encode_depth_prepass(self, ctx):
        """Pass "depth": the camera's depth of every drawn object, no colour (DEPTH_ONLY state): the
        rasteriser's, or, for a surface slot that writes depth (distance-map displacement), the slot's."""
        rp = ctx.begin_render_pass("depth", color=False)
        objects = self._forward_objects(ctx)
        if objects is None or objects:
            specs = self._surface_specs(ctx, objects, DEPTH_PASS_ENTRIES)
            key = ("depth",) + tuple((i, spec[3]) for i, spec in sorted(specs.items()) if spec[4][1])
            rp.execute_bundles([ctx.scene_gpu.bundle(
                key, DEFAULT_SHADER, depth_only_state, (), self.gpu.depth_stencil_format, None, objects=objects,
                vertex_entry="vs_position", object_shading=lambda i: specs[i][:3] + specs[i][4:5],
                extra_groups=self._unshadowed())])
        rp.end()
        ctx.depth_ready = True

    def _unshadowed(self):
        """Group 2 of the passes that draw a surface slot's fragment without lights: the stand-in masks (the
        slots' group 3 comes after it)."""
        return ((VISIBILITY_LAYOUT, _no_masks(self.gpu).group),)

    def _surface_specs(self, ctx, objects, entries, extra_files=()):
        """{object index: surface_spec} of the objects a surface pass draws (None: all)."""
        scene = ctx.scene_gpu.scene
        return {i: surface_spec(ctx, i, scene.objects[i], entries, extra_files)
                for i in (range(len(scene.objects)) if objects is None else objects)}

    def _forward_objects(self, ctx):
        """Indices of the objects the built-in passes draw: None for all, () for none."""
        n = len(ctx.scene.objects)
        if not ctx.skip_objects:
            return None if n else ()
        return tuple(i for i in range(n) if i not in ctx.skip_objects)

    def _encode_forward(self, ctx):
        """Pass "scene": forward shading of every object the built-in passes draw (forward_bundle), depth test
        `equal` when the depth is already there (pre-pass); only the depth pre-pass when the colour is discarded."""
        if ctx.colour_discarded:
            ctx.require_depth()  # the same depth (invariant position), at a depth-only pass's cost
            return
        rp = ctx.begin_render_pass("scene")
        objects = self._forward_objects(ctx)
        if objects is None or objects:
            states = shade_after_depth_state if ctx.depth_ready else object_state
            rp.execute_bundles([self.forward_bundle(ctx, objects, states, ctx.targets.color_format)])
        rp.end()

    def forward_bundle(self, ctx, objects, states, color_format, frame_group=None, slot_providers=None, masks=None):
        """The recorded forward shading of `objects` (None: all): each object through the fragment assembled
        from its slot choices this frame (render/shading.py: a technique's frame-wide fill, else its
        material's own, else the default), lights × their visibility; PassState per object from `states`.

        For passes of the forward shading from elsewhere (a dynamic cube map's faces): `frame_group` the
        camera's frame uniforms (default: this frame's), `slot_providers` replacing the frame's ({kind:
        provider} — e.g. the environment without the cube being drawn), `masks` False for no visibility masks
        (lights unshadowed: the masks are the camera's screen-space ones)."""
        scene, sg = ctx.scene, ctx.scene_gpu
        display = display_constants(ctx.recipe, color_format)  # a direct frame's display transform, else none
        if ctx.recipe.shading == "unlit":
            own_depth = ()
            if states is shade_after_depth_state:  # a traced surface's pre-pass depth lies behind its mesh: unlit
                traced = ctx.traced_surfaces(objects)  # draws the mesh, nearer-or-equal
                states = after_depth_states(scene, traced, states)
                own_depth = tuple(sorted(traced))
            entries = {i: unlit_entries(scene.objects[i]) for i in (range(len(scene.objects)) if objects is None else objects)}
            return sg.bundle(("unlit", states, frame_group, own_depth) + tuple(sorted(entries.items())), DEFAULT_SHADER,
                             states, (color_format,), self.gpu.depth_stencil_format, None, objects=objects,
                             constants=display, object_constants=material_constants, frame_group=frame_group,
                             object_shading=lambda i: (DEFAULT_SHADER, (), None, entries[i]))  # unlit reads no slot varyings
        shadowed = ctx.shadowed_lights if masks is None else 0
        constants = (("LIGHT_COUNT", len(scene.lights)), ("SHADOWED_LIGHTS", shadowed)) + light_kind_constants(scene) + display
        masks_group = ctx.masks_group() if shadowed else _no_masks(self.gpu).group
        providers = ctx.slot_providers if slot_providers is None else {kind: (p, "caller") for kind, p in slot_providers.items()}
        specs = {i: trimmed_entries(shading_spec(ctx, i, scene.objects[i], providers), scene.objects[i])
                 for i in (range(len(scene.objects)) if objects is None else objects)}
        key = ("forward", states, masks_group, frame_group) + tuple((i, spec[3]) for i, spec in sorted(specs.items()))
        if states is shade_after_depth_state:
            states = after_depth_states(scene, specs, states)
        return sg.bundle(key, DEFAULT_SHADER, states, (color_format,), self.gpu.depth_stencil_format, DEFAULT_ENTRIES[1],
                         objects=objects, constants=constants, extra_groups=((VISIBILITY_LAYOUT, masks_group),),
                         object_constants=material_constants, object_shading=lambda i: specs[i][:3] + specs[i][4:5],
                         frame_group=frame_group)

    def _encode_present(self, encoder, targets, recipe, view=None, fmt=LDR_FORMAT):
        """Pass "present": linear colour × recipe.exposure, tone mapped, -> 8-bit sRGB (our image target,
        or a window's texture `view` of format `fmt`); FULLSCREEN state (no depth, every pixel once).  A direct
        frame's source is its finished 8-bit image: copied as it is (exposure 1, no tone mapping)."""
        encode = () if fmt.endswith("-srgb") else (("ENCODE_SRGB", 1),)
        if not targets.direct:
            encode += tone_constants(recipe)
        pipeline = render_pipeline(
            self.gpu, PRESENT_SHADER, FULLSCREEN, (fmt,), None, (targets.present_layout,),
            vertex_layouts=(), vertex_entry="vs_fullscreen", fragment_entry=targets.present_entry, constants=encode,
        )
        rp = encoder.begin_render_pass(
            color_attachments=[{"view": view or targets.ldr_view, "load_op": "clear", "store_op": "store",
                                "clear_value": (0, 0, 0, 1)}],
        )
        rp.set_pipeline(pipeline)
        rp.set_bind_group(0, targets.present_group)
        rp.draw(3)
        rp.end()

    @serialised
    def present(self, frame, texture):
        """Draw a frame's colour into another texture of this size (a window's surface texture)."""
        targets = frame._live_targets()
        encoder = self.gpu.device.create_command_encoder(label="present to window")
        self._encode_present(encoder, targets, frame.recipe, texture.create_view(), texture.format)
        self.gpu.queue.submit([encoder.finish()])

    @serialised
    def _read_image(self, targets, recipe) -> np.ndarray:
        if targets.direct:  # the frame drew its 8-bit image itself
            return self._readback.texture(targets.ldr)
        encoder = self.gpu.device.create_command_encoder(label="present + readback")
        self._encode_present(encoder, targets, recipe)
        return self._readback.texture(targets.ldr, encoder=encoder)

    @serialised
    def _render_aovs(self, scene, camera, skip_objects=frozenset(), hooks=()) -> dict:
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
                "view": depth.create_view(), "depth_load_op": "clear", "depth_store_op": "store", "depth_clear_value": CLEAR_DEPTH,
                "stencil_load_op": "clear", "stencil_store_op": "store", "stencil_clear_value": 0,
            },
        )
        objects = tuple(i for i in range(len(scene.objects)) if i not in skip_objects) if skip_objects else None
        if objects is None and scene.objects or objects:
            specs = self._surface_specs(SlotContext(self.gpu, sg), objects, AOV_PASS_ENTRIES)  # the material's surface
            key = ("aov",) + tuple((i, spec[3]) for i, spec in sorted(specs.items()))
            rp.execute_bundles([sg.bundle(key, DEFAULT_SHADER, object_state, AOV_FORMATS, self.gpu.depth_stencil_format,
                                          "fs_aov", objects=objects, vertex_entry="vs_position",
                                          object_shading=lambda i: specs[i][:3] + specs[i][4:5],
                                          extra_groups=self._unshadowed())])
        rp.end()
        for hook in hooks:
            hook(self, encoder, [c.create_view() for c in colors], depth.create_view())
        self.gpu.queue.submit([encoder.finish()])
        normal = self._readback.texture(colors[0])[..., :3].copy()
        position = self._readback.texture(colors[1])[..., :3].copy()
        object_id = self._readback.texture(colors[2])[..., 0].astype(np.int32)
        return {"normal": normal, "position": position, "object_id": object_id}

    @serialised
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
