"""FrameContext and stages: how techniques add their passes to a frame.

A frame is a list of stages run in `order`; each stage records passes into
the frame's one command encoder (one submission per frame).  Techniques
list their *stage providers* — functions (recipe, scene) -> [Stage] — in their
record (render/registry.py, Technique.stages); the renderer adds its own
built-in stages (depth pre-pass when a stage asks for it, forward shading).

Orders (smaller first):
    LIGHT_SPACE  10  passes from lights or probes: shadow maps, dynamic cube maps
    DEPTH        20  the camera's depth: pre-pass, image-space CSG depth
    VISIBILITY   30  screen-space per-light visibility masks (shadow volumes, map lookups)
    SHADE        50  forward shading (reads the visibility masks)
    OVERLAY      60  passes drawn over shaded surfaces (planar shadows, contours)
    POST         80  image-space post effects

Attachments clear on their first use in a frame and load afterwards, so a
stage never needs to know which stage ran before it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from ..gpu.state import CLEAR_DEPTH
from .display import display_color

LIGHT_SPACE, DEPTH, VISIBILITY, SHADE, OVERLAY, POST = 10, 20, 30, 50, 60, 80

#: The visibility masks: one layer per light, 1 = fully lit.  r32float so the
#: AOV reads back exactly what the shading pass used.
VISIBILITY_FORMAT = "r32float"


@dataclass
class Stage:
    name: str
    order: int
    encode: Callable  # encode(ctx) -> None
    #: The stage needs the camera's depth before it runs (a depth pre-pass is added).
    needs_depth: bool = False
    #: The stage works on a direct frame, drawn straight into the 8-bit sRGB target (render/display.py): it reads
    #: and blends with none of the frame's linear colour, and what it draws into the colour target goes through
    #: the display transform there (display_constants).  One stage without it renders the frame HDR + present.
    direct: bool = False
    #: Its commands depend on the camera and the object transforms only through the scene's frame uniforms and
    #: object table (SceneGpu.frame_buffer, object_buffer): recorded once for the frame's camera, they replay for
    #: another after those change in the encoder (the accumulation buffer's sub-frames; what the stage leaves on
    #: the context, e.g. a lazily rendered AOV, stays the frame camera's).  False (the safe default): it reads
    #: ctx.camera into its commands or writes camera-dependent uniforms while encoding: re-encoded per sub-frame.
    camera_only: bool = False


class FrameContext:
    """What a stage may use while encoding one frame."""

    def __init__(self, renderer, targets, scene, scene_gpu, camera, recipe, encoder, colour_discarded=False):
        self.renderer = renderer
        self.gpu = renderer.gpu
        self.width, self.height = renderer.width, renderer.height
        self.targets = targets
        self.scene = scene
        self.scene_gpu = scene_gpu
        self.camera = camera
        self.recipe = recipe
        self.encoder = encoder
        self.timer = targets.timer
        #: The GPU passes recorded, in order; `steps` adds work done inside another pass.
        self.passes: list[str] = []
        self.steps: list[str] = []
        #: Depth already holds the visible surfaces (shading then tests `equal`).
        self.depth_ready = False
        #: Its colour is overwritten afterwards, its depth, stencil and masks kept (the accumulation buffer's centre
        #: sample): the built-in shading draws only the depth.
        self.colour_discarded = colour_discarded
        #: Bit i set: light i's visibility is in layer i of the visibility masks.
        self.shadowed_lights = 0
        #: Slot kind -> (provider(index, obj) -> SlotFill | None, technique): the frame-wide choices techniques
        #: made for the forward fragment's slots (render/shading.py; fill_slot).
        self.slot_providers: dict = {}
        #: Objects the built-in forward stage must not draw (drawn by a technique instead, e.g. CSG).
        self.skip_objects: set = set()
        #: Objects (indices) whose shading fragment a technique's slot made heavy (depth-map absorption's
        #: absorbers) read their shadow maps' visibility from the screen-space masks rather than looking it up
        #: inside the shading pass (on lavapipe the in-pass lookups beside absorption's reads cost twice the two
        #: apart); the shadow maps write those masks over these objects only, the others keep the in-pass lookup.
        self.masked_objects: frozenset = frozenset()
        #: Extra debug images a technique publishes for Frame.aov (name -> callable returning numpy).
        self.extra_aovs: dict = {}
        #: Techniques that draw skipped objects themselves also draw them into the AOV targets:
        #: hook(renderer, encoder, aov_color_views, aov_depth_view) runs after the built-in AOV pass.
        self.aov_hooks: list = []
        #: Work a stage left in flight, each finish() run after every stage has encoded and before the frame is
        #: submitted (SCS discovery's wait for its queries: the other stages encode meanwhile); None where whoever
        #: encodes the frame submits it without running them (frame drivers' sub-frames): a stage then finishes
        #: its work before it returns.
        self.before_submit: list | None = None
        self._cleared: set = set()
        if targets.masks is not None:
            targets.masks.on_demand.clear()  # a previous frame's deferred layers are not this frame's

    # -- attachments -----------------------------------------------------------
    def _load(self, key) -> str:
        if key in self._cleared:
            return "load"
        self._cleared.add(key)
        return "clear"

    def color_attachment(self) -> dict:
        bg = self.scene.background
        if self.targets.direct:  # the 8-bit target clears to the background as the present pass shows it
            bg = display_color(self.recipe, bg[:3]).tolist()
        return {"view": self.targets.color_view, "load_op": self._load("color"), "store_op": "store",
                "clear_value": (bg[0], bg[1], bg[2], 1.0)}

    def depth_attachment(self, clear_stencil: bool = False) -> dict:
        """The camera's depth-stencil; `clear_stencil` clears the stencil even when depth is loaded."""
        depth_op = self._load("depth")
        stencil_op = "clear" if (clear_stencil or depth_op == "clear") else "load"
        return {"view": self.targets.depth_view,
                "depth_load_op": depth_op, "depth_store_op": "store", "depth_clear_value": CLEAR_DEPTH,
                "stencil_load_op": stencil_op, "stencil_store_op": "store", "stencil_clear_value": 0}

    def begin_render_pass(self, name: str, color: bool = True, depth: bool = True, clear_stencil: bool = False,
                          color_attachments=None, depth_stencil_attachment=None):
        """A render pass on the frame's targets (or the attachments given), timed under `name`."""
        if color_attachments is None:
            color_attachments = [self.color_attachment()] if color else []
        if depth_stencil_attachment is None and depth:
            depth_stencil_attachment = self.depth_attachment(clear_stencil)
        self.passes.append(name)
        self.steps.append(name)
        return self.encoder.begin_render_pass(
            color_attachments=color_attachments,
            depth_stencil_attachment=depth_stencil_attachment,
            timestamp_writes=self.timer.pass_timestamps(name),
        )

    def note_inline_step(self, name: str):
        """List `name` in Frame.steps (not Frame.passes) for work a later pass does inside itself (the
        shading pass's shadow-map lookups): it has no pass, so no timing, of its own."""
        self.steps.append(name)

    def fill_slot(self, kind: str, provider, technique: str):
        """Fill slot `kind` of the forward fragment for this frame: `provider(index, obj)` returns the
        SlotFill for scene object `index` (None: the object keeps its material's or the default choice).
        One technique per slot kind and frame; two would each replace the other's term, so that is an
        error naming both."""
        from ..errors import InputError

        current = self.slot_providers.get(kind)
        if current is not None and current[1] != technique:
            raise InputError(f"{technique} and {current[1]} both fill the {kind} slot of the shading; choose one of them")
        self.slot_providers[kind] = (provider, technique)

    def forward_bundle(self, objects, states, color_format, frame_group=None, slot_providers=None, masks=None):
        """The renderer's recorded forward shading of `objects` for a pass of a technique's own (see
        Renderer.forward_bundle: another camera's frame group, slot providers of its own, no masks)."""
        return self.renderer.forward_bundle(self, objects, states, color_format, frame_group, slot_providers, masks)

    def masks_group(self):
        """Group 2 of a pass shading with the visibility masks (render/shaders/visibility.wgsl): this frame's masks
        when a light is shadowed, else a 1×1 stand-in (SHADOWED_LIGHTS = 0 never reads it)."""
        if self.shadowed_lights:
            return self.targets.masks.group
        from .renderer import _no_masks  # the renderer keeps the stand-in; it imports this module

        return _no_masks(self.gpu).group

    def require_depth(self):
        """The camera's depth of every drawn object, now, for a stage that learns only while encoding that it
        needs it (the planned pre-pass, Stage.needs_depth, is the usual way)."""
        if not self.depth_ready:
            self.renderer._encode_depth_prepass(self)

    def begin_compute_pass(self, name: str):
        self.passes.append(name)
        self.steps.append(name)
        ts = self.timer.pass_timestamps(name)
        return self.encoder.begin_compute_pass(timestamp_writes=ts) if ts else self.encoder.begin_compute_pass()

    # -- visibility masks --------------------------------------------------------
    def visibility_layer(self, light_index: int):
        """A render-attachment view of light `light_index`'s visibility mask (cleared to 1 on first use)."""
        t = self.targets.visibility_masks(self.gpu, len(self.scene.lights))
        self.shadowed_lights |= 1 << light_index
        key = ("visibility", light_index)
        return {"view": t.layer_views[light_index], "load_op": self._load(key), "store_op": "store",
                "clear_value": (1.0, 0.0, 0.0, 0.0)}

    def visibility_on_demand(self, light_index: int, fill):
        """Light `light_index`'s visibility is computed inside the shading pass; `fill(encoder, attachment)`
        records a pass writing it (from this frame's depth) into its mask layer, run only when the frame's
        masks are read (VisibilityMasks.texture: Frame.aov("visibility"), or before these targets are reused)."""
        t = self.targets.visibility_masks(self.gpu, len(self.scene.lights))
        self.shadowed_lights |= 1 << light_index
        attachment = {"view": t.layer_views[light_index], "load_op": "clear", "store_op": "store",
                      "clear_value": (1.0, 0.0, 0.0, 0.0)}
        t.on_demand[light_index] = lambda encoder: fill(encoder, attachment)

    # -- what techniques use of the renderer -------------------------------------------------------------------
    def drawn_objects(self):
        """Indices of the objects the built-in passes draw this frame (those not in skip_objects): None for all,
        () for none."""
        return self.renderer._forward_objects(self)

    def surface_specs(self, objects, entries, extra_files=()) -> dict:
        """{object index: render/shading.surface_spec} of `objects` (None: all) for a technique's pass that
        draws only the objects' surfaces: `entries` its (vertex, fragment) entries by (per-vertex data, writes
        depth), defined in `extra_files` (assembled after the forward module). Bind unshadowed_groups() at 2."""
        return self.renderer._surface_specs(self, objects, entries, extra_files)

    def traced_surfaces(self, objects=None) -> dict:
        """{object index: surface_spec of the depth pre-pass} of `objects` (None: all) whose surface slot writes
        its own depth (distance maps): the passes that draw meshes over the finished depth test them
        nearer-or-equal (render.renderer.over_traced_depth), the shadow maps' light pass traces them."""
        from .shading import DEPTH_PASS_ENTRIES, writes_depth

        return {i: spec for i, spec in self.surface_specs(objects, DEPTH_PASS_ENTRIES).items() if writes_depth(spec)}

    def unshadowed_groups(self) -> tuple:
        """Group 2 of a surface pass without lights (the stand-in masks; the slots' group 3 follows)."""
        return self.renderer._unshadowed()

    def encode_depth_prepass(self):
        """Record pass "depth" now: the camera's depth of every drawn object, no colour (see require_depth)."""
        self.renderer._encode_depth_prepass(self)

    def read_texture(self, texture, **options):
        """A colour texture as numpy, through the renderer's staging buffers (for AOVs read after the frame)."""
        return self.renderer._readback.texture(texture, **options)

    def read_stencil(self, texture):
        """The stencil of a depth-stencil texture as numpy (for AOVs read after the frame)."""
        return self.renderer._readback.stencil(texture)
