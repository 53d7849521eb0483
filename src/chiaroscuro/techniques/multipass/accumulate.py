"""The accumulation buffer on WebGPU (TECHNIQUES.md §14).

A frame whose recipe asks for it (``samples`` > 1, ``aperture`` > 0 or ``shutter`` > 0) is N sub-frames, each
the frame's whole stage list (shadows, CSG, … compose) rendered with its own camera and object transforms, then one
more render of the centre sample — un-jittered pinhole camera at time 0 — whose depth, visibility masks and AOVs
are the frame's, with its colour replaced by the average (so the centre's built-in shading is only its depth
pass: FrameContext.colour_discarded).  So Frame.color / image() are the average while Frame.depth and
Frame.aov(...) describe the un-jittered centre sample.

The average, a group of K sub-frames at a time (K = group_size: up to MAX_GROUP = 8, fewer where K colour layers
would take more than GROUP_BUDGET = 64 MiB): sub-frame j of a group draws its colour into layer j of a texture
array of the frame's colour format; after a group, pass "accumulate" reads its K layers in one fragment and adds
their sum Σ_j c_j into an rgba32float sum; the last group's pass is "resolve", after the centre sample: (the sum
of the groups before it + the last group's sum) / N, written into the frame's colour.  One full-screen pass per
group instead of a read-modify-write of the sum per sub-frame, and none at all, nor a sum texture, when N <= K
(aa8 at 1024×768 in rgba16float).  Divided by N once, at the end: a pixel that is c in every sub-frame comes out
c exactly (× fl(1/N) per sub-frame left it an ulp short for some N, a half-float step dark once stored); the
colour is the float64 mean of the sub-frames within 1e-6 relative (tests/multipass/test_groups.py).

Sub-frame k (N sub-frames):
  * antialiasing (samples > 1): the image shifts by the jitter table's (jx, jy) pixels (Red Book tables for
    N in 2, 3, 4, 8, 15, 24, 66, else Halton centred to zero mean; with depth of field the lens pattern turned
    90° in a disk of diameter 1 px, see sample_offsets) — Camera.with_jitter, a clip-space translation; every
    pattern has zero mean, so the average image does not drift;
  * depth of field (aperture a > 0, N >= 8): the eye moves by e = a·u_k in its lens plane (u_k from
    math3d.lens_samples(N): stratified rings with exactly a uniform disk's mean 0 and E[ux²] = E[uy²] = 1/4),
    the view translated by (−ex, −ey, 0), and the image shifted back so points at the focus distance f stay put.
    accFrustum's frustum shift dx = −eyedx·near/f is, in clip space, adding P00·ex/f·w to clip x (NDC shift
    P00·ex/f, i.e. P00·ex/f·W/2 pixels of jitter; likewise y with P11, H).
    A point at view depth d then moves by Δx_ndc = P00·ex·(1/f − 1/d): zero at d = f, a blur disk of
    W·P00·a·|1/f − 1/d| pixels in diameter elsewhere, whose second moment the lens samples reproduce exactly.
    Orthographic cameras have no depth of field.
  * motion blur (shutter s > 0, N >= 8): time t_k = (k + ½)/N·s (stratified, symmetric about mid-shutter s/2,
    so a blurred object sits where it is at s/2); each object's model matrix is translated by velocity·t_k —
    only the object table is rewritten, the recorded bundles stay.

Two ways to run the N + 1 sub-frames (the same pixels, bit for bit: tests/multipass):
  * replayed (every planned stage is Stage.camera_only): the stage list is encoded once for the sub-frames and
    once for the centre sample, each into a recording (_Recording); all N + 1 cameras' FrameUniforms (and with
    motion blur object tables) are packed as one batch (sub_frame_records) and uploaded in one write each
    (SceneGpu.write_sub_frames); each sub-frame is then a buffer copy of its record into the frame uniforms
    (SceneGpu.select_sub_frame) followed by the recorded passes and bundles replayed into the frame's one
    encoder: one submission, and Python per sub-frame is only the replayed wgpu calls.  A copy rather than a
    dynamic offset on group 0, so every bundle and stage binds the frame uniforms as it did, unchanged (a bundle
    fixes its offsets when recorded: offsets would need N bundles per draw list);
    The sub-frame's recording draws into the frame's colour; a copy with that attachment moved to layer j
    (_Recording.retargeted) is replayed for the j-th sub-frame of each group;
  * per sub-frame (a stage is not camera_only: shadow volumes, CSG, shadow-map lookups, … read ctx.camera or
    write camera-dependent uniforms while encoding): each sub-frame writes its uniforms with queue.write_buffer
    and is encoded and submitted on its own (N + 1 submissions), which keeps those writes ordered; it draws into
    the frame's colour, copied into its group layer (the same texels the replayed path draws there).
Caches derived on the CPU from object transforms (e.g. shadow-volume silhouettes) stay at time 0 during motion
blur.
"""

from __future__ import annotations

import functools

import numpy as np

from ... import math3d
from ...errors import InputError
from ...gpu.flags import SS, TU
from ...gpu.layout import register_generated
from ...gpu.pipelines import bind_group_layout, render_pipeline
from ...gpu.readback import BYTES_PER_TEXEL
from ...gpu.state import ADDITIVE, FULLSCREEN, PassState
from ...gpu.targets import color_texture
from ...render.registry import FrameDriver
from ...render import uniforms
from ...scene.camera import Camera

SHADER = "techniques/multipass/accumulate.wgsl"
ACCUM_FORMAT = "rgba32float"  # never unorm8: N sub-frames would lose log2(N) bits (§14)
#: Sub-frames summed by one pass at most (K), and the bytes their colour layers may take: in rgba16float 1024×1024
#: fits 8, 1920×1080 4, 2048×2048 2, 4096×2048 and larger 1 (each sub-frame its own group, as before grouping).
MAX_GROUP = 8
GROUP_BUDGET = 64 * 2**20
#: The group layers' and the sum's usage: drawn into (a copy for per_sub_frame) and read as read-only storage
#: textures, whose textureLoad costs about half a sampled texture's on lavapipe (both colour formats, rgba16float
#: and rgba32float, are WebGPU core storage formats).
LAYER_USAGE = TU.RENDER_ATTACHMENT | TU.STORAGE_BINDING | TU.COPY_DST
SUM_USAGE = TU.STORAGE_BINDING


def group_layout(color_format: str) -> tuple:
    """Group 0 of pass "accumulate" and of a single group's "resolve": the group's layers."""
    return ((0, SS.FRAGMENT, "read-only-storage-texture", (color_format, "2d-array")),)


def last_group_layout(color_format: str) -> tuple:
    """The last group's "resolve": the group's layers and the sum of the groups before it."""
    return group_layout(color_format) + ((1, SS.FRAGMENT, "read-only-storage-texture", ACCUM_FORMAT),)


@functools.cache
def shader(color_format: str) -> tuple:
    """accumulate.wgsl after the declaration of its layers, whose storage texture type names their format
    (registered once per format)."""
    path = f"techniques/multipass/accumulate_layers_{color_format}.wgsl"
    register_generated(path, "// Generated by techniques/multipass/accumulate.py (shader): the group layers.\n"
                             f"@group(0) @binding(0) var sub_frames: texture_storage_2d_array<{color_format}, read>;\n")
    return path, SHADER

#: Pass "accumulate": every pixel once, a group's share added to the float32 sum (exact adds: 1 × src + 1 × dst).
ACCUMULATE_STATE = PassState(depth=None, cull=FULLSCREEN.cull, blend=ADDITIVE)
#: Pass "resolve": the average replaces the frame's colour (the centre sample's), every pixel once.
RESOLVE_STATE = FULLSCREEN


def sample_count(recipe) -> int:
    """Sub-frames of a recipe: `samples`, at least 8 with depth of field or motion blur; 1 = no accumulation."""
    n = recipe.samples
    if recipe.aperture > 0.0 or recipe.shutter > 0.0:
        n = max(n, 8)
    return n


def _read_only(table: np.ndarray) -> np.ndarray:
    table.setflags(write=False)
    return table


@functools.lru_cache(maxsize=32)  # a frame's fixed patterns: made once, not per frame
def pixel_jitter(n: int) -> np.ndarray:
    """n zero-mean sub-pixel offsets (pixels): the Red Book table when there is one, else centred Halton (2, 3)."""
    return _read_only(np.array(math3d.jitter_table(n) if n in math3d.JITTER else math3d.halton_jitter(n), np.float64))


@functools.lru_cache(maxsize=32)
def lens_samples(n: int) -> np.ndarray:
    """math3d.lens_samples(n), read-only."""
    return _read_only(np.array(math3d.lens_samples(n), np.float64))


def shutter_times(n: int, shutter: float) -> np.ndarray:
    """Stratified shutter times t_k = (k + ½)/N · shutter, seconds: mean and mirror point shutter/2."""
    return (np.arange(n) + 0.5) / n * shutter


def sample_offsets(recipe) -> tuple:
    """(pixel jitter in pixels, lens positions in the unit disk), N×2 each, both zero-mean; zeros where off."""
    n = sample_count(recipe)
    none = np.zeros((n, 2))
    if recipe.aperture == 0.0:
        return (pixel_jitter(n) if recipe.samples > 1 else none), none
    lens = lens_samples(n)
    if recipe.samples == 1:
        return none, lens
    # With depth of field the pixel jitter is the lens pattern turned 90° and shrunk into the pixel's inscribed
    # disk: a sub-frame's image offset is then (c·I + ½·R90)·u_k, a scaled rotation, so the pixel filter's
    # variance (1/16 px²) adds to the circle of confusion's with no cross term (a separate table paired sample by
    # sample adds 2c·E[j·u], about 1 % of the blur at 64 samples).
    return 0.5 * np.stack([-lens[:, 1], lens[:, 0]], axis=-1), lens


def focus_distance(camera: Camera, recipe) -> float:
    """The distance that stays sharp: recipe.focus_distance, else the camera's look-at target distance."""
    if recipe.focus_distance is not None:
        return recipe.focus_distance
    if camera.target_distance is None:
        raise InputError("depth of field needs a focus distance: set Recipe(focus_distance=...) or make the camera "
                         "with Camera.look_at, whose target is in focus")
    return camera.target_distance


def unjittered_projection(camera: Camera, width: int, height: int) -> np.ndarray:
    """The camera's projection without its pixel jitter."""
    return (camera if camera.jitter == (0.0, 0.0) else camera.with_jitter(0.0, 0.0)).projection(width, height)


def sample_views(camera: Camera, recipe, width: int, height: int) -> tuple:
    """The N sub-frames' view matrices (N×4×4) and pixel jitters (N×2, (jx, jy)): pixel jitter (samples > 1) and
    lens offsets with the accFrustum shift, for all sub-frames at once (numpy)."""
    n = sample_count(recipe)
    jitter, lens = sample_offsets(recipe)
    lens = recipe.aperture * lens
    jitters = np.asarray(camera.jitter, np.float64) + jitter
    view = np.asarray(camera.view)  # a plain array: the frozen one's numpy hooks cost more than the maths here
    views = np.repeat(view[None], n, axis=0)
    if recipe.aperture > 0.0:
        if camera.orthographic:
            raise InputError("depth of field needs a perspective camera; use aperture=0 with an orthographic camera")
        proj = unjittered_projection(camera, width, height)
        focus = focus_distance(camera, recipe)
        moved = np.any(lens != 0.0, axis=1)  # sub-frames whose eye moves (all but a lens sample at the centre)
        eye_shift = np.repeat(np.eye(4)[None], n, axis=0)
        eye_shift[:, 0, 3], eye_shift[:, 1, 3] = -lens[:, 0], -lens[:, 1]
        views[moved] = np.matmul(eye_shift[moved], view)
        jitters[moved, 0] += proj[0, 0] * lens[moved, 0] / focus * width / 2.0
        jitters[moved, 1] += proj[1, 1] * lens[moved, 1] / focus * height / 2.0
    return views, jitters


def sample_cameras(camera: Camera, recipe, width: int, height: int) -> list:
    """The N sub-frame cameras (sample_views)."""
    views, jitters = sample_views(camera, recipe, width, height)
    return [Camera(view=view, fov_y=camera.fov_y, near=camera.near, far=camera.far, orthographic=camera.orthographic,
                   ortho_height=camera.ortho_height, jitter=(float(jx), float(jy)), far_epsilon=camera.far_epsilon)
            for view, (jx, jy) in zip(views, jitters)]


def sub_frame_records(camera: Camera, recipe, centre: np.ndarray, width: int, height: int) -> np.ndarray:
    """N + 1 FrameUniforms records: sub-frame k's at k (byte for byte pack_frame of sample_cameras' camera k:
    tests/multipass/test_sub_frames.py), `centre` (the centre camera's pack_frame record) last; only the camera
    fields differ, so the rest is copied from it and the N cameras' matrices are computed as one batch."""
    views, jitters = sample_views(camera, recipe, width, height)
    n = len(views)
    records = np.repeat(centre[None], n + 1)
    base = unjittered_projection(camera, width, height)
    # Camera.projection's jitter (math3d.jitter_projection: a clip-space shift T @ P), where it applies it
    shift = np.repeat(np.eye(4)[None], n, axis=0)
    shift[:, 0, 3], shift[:, 1, 3] = 2.0 * jitters[:, 0] / width, 2.0 * jitters[:, 1] / height
    projections = np.repeat(base[None], n, axis=0)
    jittered = np.any(jitters != 0.0, axis=1)
    projections[jittered] = np.matmul(shift[jittered], base)
    uniforms.pack_views(records[:n], views, projections, camera.orthographic)
    return records


def sub_frame_tables(sg, scene, recipe) -> np.ndarray:
    """N + 1 object tables for motion blur: table k with each model matrix translated by velocity·t_k (k < N),
    the last at time 0 (the centre sample)."""
    n = sample_count(recipe)
    records = sg.object_records  # the scene's, as sg.sync() packed them
    moved = np.repeat(records[None], n + 1, axis=0)
    velocity = np.array([o.velocity for o in scene.objects], np.float64)
    # column-major: the translation is row 3; float32 += float32(velocity · t), as one record at a time would
    moved["model"][:n, :, 3, :3] += (velocity[None] * shutter_times(n, recipe.shutter)[:, None, None]).astype(np.float32)
    tables = np.zeros((n + 1, len(records), sg.stride), np.uint8)
    tables[..., : records.dtype.itemsize] = moved.view(np.uint8).reshape(n + 1, len(records), -1)
    return tables


def _moving(scene, recipe) -> bool:
    return recipe.shutter > 0.0 and any(np.any(o.velocity != 0.0) for o in scene.objects)


def group_size(n: int, width: int, height: int, color_format: str) -> int:
    """Sub-frames per group (K): all N up to MAX_GROUP, fewer where K colour layers of this size and format would
    pass GROUP_BUDGET bytes (at least 1: then each sub-frame is its own group, as before grouping)."""
    layer = width * height * BYTES_PER_TEXEL[color_format]
    return max(1, min(n, MAX_GROUP, GROUP_BUDGET // layer))


def _group_layers(gpu, targets, size: int) -> dict:
    """`size` colour layers of the target set's format (one texture array), their render views, and the bind
    group reading them all."""
    texture = gpu.device.create_texture(label="accumulation group layers", size=(targets.width, targets.height, size),
                                        format=targets.color_format,
                                        usage=LAYER_USAGE)
    array = texture.create_view(dimension="2d-array")
    return {"texture": texture, "array": array,
            "layers": [texture.create_view(dimension="2d", base_array_layer=j, array_layer_count=1) for j in range(size)],
            "read_group": gpu.device.create_bind_group(layout=bind_group_layout(gpu, group_layout(targets.color_format)),
                                                       entries=[{"binding": 0, "resource": array}])}


def _group_sum(gpu, targets, layers: dict) -> dict:
    """The rgba32float sum of the groups before the last, and the bind group reading `layers` and it."""
    view = color_texture(gpu, targets.width, targets.height, ACCUM_FORMAT, "accumulation sum", SUM_USAGE).create_view()
    return {"sum": view, "read_group_and_sum": gpu.device.create_bind_group(
        layout=bind_group_layout(gpu, last_group_layout(targets.color_format)),
        entries=[{"binding": 0, "resource": layers["array"]}, {"binding": 1, "resource": view}])}


class _Groups:
    """A frame's N sub-frames in groups of K (group_size; module docstring): the group layers, one per sub-frame
    of a group, and when there is more than one group the rgba32float sum of the groups before the last (both
    kept with the target set for its later frames)."""

    def __init__(self, renderer, targets, n: int):
        self.gpu, self.n, self.color_format = renderer.gpu, n, targets.color_format
        self.size = group_size(n, renderer.width, renderer.height, targets.color_format)
        #: (first sub-frame, sub-frames) of each group, in order.
        self.spans = [(start, min(self.size, n - start)) for start in range(0, n, self.size)]
        kept = getattr(targets, "_accumulation", None)
        if kept is None or len(kept["layers"]) < self.size:
            kept = targets._accumulation = _group_layers(self.gpu, targets, self.size)
        if len(self.spans) > 1 and "sum" not in kept:
            kept.update(_group_sum(self.gpu, targets, kept))
        self.kept = kept
        self.texture, self.layers = kept["texture"], kept["layers"]

    def _fullscreen(self, encoder, timer, name, state, fmt, entry, layout, group, count, attachment):
        pipeline = render_pipeline(self.gpu, shader(self.color_format), state, (fmt,), None, (layout,), vertex_layouts=(),
                                   vertex_entry="vs_fullscreen", fragment_entry=entry,
                                   constants=(("GROUP_SIZE", count), ("SAMPLES", float(self.n))))
        rp = encoder.begin_render_pass(color_attachments=[attachment], timestamp_writes=timer.pass_timestamps(name))
        rp.set_pipeline(pipeline)
        rp.set_bind_group(0, group)
        rp.draw(3)
        rp.end()

    def accumulate(self, encoder, timer, index: int):
        """Pass "accumulate" after group `index` (not the last): the Σ of its layers added to the sum
        (which the first group clears)."""
        self._fullscreen(encoder, timer, "accumulate", ACCUMULATE_STATE, ACCUM_FORMAT, "fs_sum",
                         group_layout(self.color_format),
                         self.kept["read_group"], self.spans[index][1],
                         {"view": self.kept["sum"], "load_op": "clear" if index == 0 else "load", "store_op": "store",
                          "clear_value": (0.0, 0.0, 0.0, 0.0)})

    def resolve(self, ctx):
        """Pass "resolve", after the centre sample (whose colour it replaces): the last group's share plus the sum of
        the groups before it (if any) into the frame's colour."""
        entry, layout, group = (("fs_group", group_layout(self.color_format), self.kept["read_group"])
                                if len(self.spans) == 1 else
                                ("fs_last_group", last_group_layout(self.color_format), self.kept["read_group_and_sum"]))
        self._fullscreen(ctx.encoder, ctx.timer, "resolve", RESOLVE_STATE, ctx.targets.color_format, entry, layout,
                         group, self.spans[-1][1], {"view": ctx.targets.hdr_view, "load_op": "load", "store_op": "store"})
        ctx.passes.append("resolve")
        ctx.steps.append("resolve")


class _Recording:
    """Stands in for a command encoder while commands are encoded once: keeps every call, and the calls on the
    passes it begins, to replay them (replay) into a real encoder as often as needed."""

    def __init__(self):
        self.calls = []

    def __getattr__(self, method):
        def record(*args, **kwargs):
            begun = _Recording() if method.startswith("begin_") else None
            self.calls.append((method, args, kwargs, begun))
            return begun
        return record

    def retargeted(self, view, into) -> "_Recording":
        """These calls with the colour attachment `view` of every pass they begin replaced by `into` (the passes'
        own calls shared, not copied).  Attachments only: a camera_only stage binds none of the frame's colour
        as a texture (none reads it today; one that did would read the frame's target, not the layer)."""
        moved = _Recording()
        for method, args, kwargs, begun in self.calls:
            if begun is not None and "color_attachments" in kwargs:
                kwargs = dict(kwargs, color_attachments=[dict(a, view=into) if a["view"] is view else a
                                                         for a in kwargs["color_attachments"]])
            moved.calls.append((method, args, kwargs, begun))
        return moved

    def replay(self, target, timer, names):
        """The recorded calls on `target`; a pass recorded with timestamps gets the timer's next pair, under the
        name `names` gave its recorded pair (the timer allocated them while recording)."""
        for method, args, kwargs, begun in self.calls:
            if begun is None:
                getattr(target, method)(*args, **kwargs)
                continue
            stamps = kwargs.get("timestamp_writes")
            if stamps is not None:
                kwargs = dict(kwargs, timestamp_writes=timer.pass_timestamps(names[timer.pass_index(stamps)]))
            begun.replay(getattr(target, method)(*args, **kwargs), timer, names)


def replayed_frame(renderer, plan, camera, encoder):
    """The N sub-frames and the centre sample from one encoding of the stage list (module docstring)."""
    targets, scene, sg, recipe = plan.targets, plan.scene, plan.scene_gpu, plan.recipe
    n = sample_count(recipe)
    groups = _Groups(renderer, targets, n)
    moving = _moving(scene, recipe)
    own = sg.frame_record(camera, renderer.width, renderer.height)  # the frame camera's, already packed
    sg.write_sub_frames(sub_frame_records(camera, recipe, own, renderer.width, renderer.height),
                        sub_frame_tables(sg, scene, recipe) if moving else None)
    sub_frame = _Recording()
    sub = renderer.encode_frame(plan, camera, sub_frame)
    into_layer = [sub_frame.retargeted(targets.hdr_view, layer) for layer in groups.layers]  # sub-frame j of a group
    # The centre sample (the frame's own camera at time 0: its depth, masks and AOVs are the frame's) after the
    # sub-frames' encoding, which would reset what it defers (FrameContext); its colour is the resolve's.
    centre = _Recording()
    ctx = renderer.encode_frame(plan, camera, centre, colour_discarded=True)
    timer = targets.timer
    names = list(timer.names)  # the pairs the recordings hold, allocated again on replay in frame order
    timer.reset()
    ctx.encoder = encoder
    passes, steps = [], []
    for index, (start, count) in enumerate(groups.spans):
        for j in range(count):
            sg.select_sub_frame(encoder, start + j, moving)
            into_layer[j].replay(encoder, timer, names)
        passes += sub.passes * count
        steps += sub.steps * count
        if index < len(groups.spans) - 1:
            groups.accumulate(encoder, timer, index)
            passes.append("accumulate")
            steps.append("accumulate")
    sg.select_sub_frame(encoder, n, moving)
    centre.replay(encoder, timer, names)
    groups.resolve(ctx)
    ctx.passes[:0] = passes
    ctx.steps[:0] = steps
    return ctx


def per_sub_frame(renderer, plan, camera, encoder):
    """The fallback: each sub-frame's uniforms written, its stage list encoded (drawing into the frame's colour, then
    copied into its group layer: only a recording can be retargeted) and submitted on its own."""
    targets, scene, sg, recipe = plan.targets, plan.scene, plan.scene_gpu, plan.recipe
    n = sample_count(recipe)
    gpu = renderer.gpu
    groups = _Groups(renderer, targets, n)
    cams = sample_cameras(camera, recipe, renderer.width, renderer.height)
    tables = sub_frame_tables(sg, scene, recipe) if _moving(scene, recipe) else None
    passes, steps = [], []
    for index, (start, count) in enumerate(groups.spans):
        for j in range(count):
            k = start + j
            sg.write_frame(cams[k], renderer.width, renderer.height)
            if tables is not None:
                gpu.queue.write_buffer(sg.object_buffer, 0, tables[k].tobytes())
            sub = gpu.device.create_command_encoder(label=f"accumulation sub-frame {k}")
            ctx = renderer.encode_frame(plan, cams[k], sub)
            sub.copy_texture_to_texture({"texture": targets.hdr}, {"texture": groups.texture, "origin": (0, 0, j)},
                                        (renderer.width, renderer.height, 1))
            passes += ctx.passes
            steps += ctx.steps
            if j == count - 1 and index < len(groups.spans) - 1:
                groups.accumulate(sub, targets.timer, index)
                passes.append("accumulate")
                steps.append("accumulate")
            gpu.queue.submit([sub.finish()])
    # The centre sample: the frame's own camera at time 0 gives depth, visibility masks and AOVs.
    sg.write_frame(camera, renderer.width, renderer.height)
    if tables is not None:
        gpu.queue.write_buffer(sg.object_buffer, 0, tables[n].tobytes())
    ctx = renderer.encode_frame(plan, camera, encoder, colour_discarded=True)
    groups.resolve(ctx)
    ctx.passes[:0] = passes
    ctx.steps[:0] = steps
    return ctx


def accumulate_frame(renderer, plan, camera, encoder):
    """The frame driver (DRIVER): the N sub-frames and the centre sample, replayed from one encoding when every
    stage is camera_only, else per sub-frame; returns the centre sample's context, recorded in `encoder` (the
    renderer submits it)."""
    replayable = all(stage.camera_only for stage in plan.stages)
    return (replayed_frame if replayable else per_sub_frame)(renderer, plan, camera, encoder)


#: The accumulation record's frame driver: the renderer runs it for a recipe with more than one sub-frame.
DRIVER = FrameDriver("the accumulation buffer", lambda recipe: sample_count(recipe) > 1, accumulate_frame)
