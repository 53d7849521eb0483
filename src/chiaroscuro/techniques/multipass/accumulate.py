"""The accumulation buffer on WebGPU (TECHNIQUES.md §14).

A frame whose recipe asks for it (``samples`` > 1, ``aperture`` > 0 or ``shutter`` > 0) is N sub-frames, each
the frame's whole stage list (shadows, CSG, … compose) rendered with its own camera and object transforms,
each added into an rgba32float accumulation target with blend constant 1/N (pass "accumulate"), then one more
render of the centre sample — un-jittered pinhole camera at time 0 — whose depth, visibility masks and AOVs are
the frame's, with its colour replaced by the accumulated one (pass "resolve").  So Frame.color / image() are the
average while Frame.depth and Frame.aov(...) describe the un-jittered centre sample.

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

The per-sample uniforms are queue.write_buffer calls between sub-frames, so a frame is N + 1 submissions
(techniques such as shadow volumes write their own camera uniforms while encoding, which only per-sub-frame
submissions keep ordered).  Caches derived on the CPU from object transforms (e.g. shadow-volume silhouettes)
stay at time 0 during motion blur.
"""

from __future__ import annotations

import numpy as np

from ... import math3d
from ...errors import InputError
from ...gpu.pipelines import bind_group_layout, render_pipeline
from ...gpu.state import ACCUMULATE_CONSTANT, FULLSCREEN, PassState
from ...gpu.targets import color_texture
from ...render.registry import FrameDriver
from ...render.renderer import PRESENT_LAYOUT
from ...render import uniforms
from ...scene.camera import Camera

SHADER = "techniques/multipass/accumulate.wgsl"
ACCUM_FORMAT = "rgba32float"  # never unorm8: N sub-frames would lose log2(N) bits (§14)

#: Pass "accumulate": every pixel once, sub-frame colour × constant (1/N) added to the accumulation target.
ACCUMULATE_STATE = PassState(depth=None, cull=FULLSCREEN.cull, blend=ACCUMULATE_CONSTANT)
#: Pass "resolve": the accumulated average replaces the frame's colour, every pixel once.
RESOLVE_STATE = FULLSCREEN


def sample_count(recipe) -> int:
    """Sub-frames of a recipe: `samples`, at least 8 with depth of field or motion blur; 1 = no accumulation."""
    n = recipe.samples
    if recipe.aperture > 0.0 or recipe.shutter > 0.0:
        n = max(n, 8)
    return n


def pixel_jitter(n: int) -> np.ndarray:
    """n zero-mean sub-pixel offsets (pixels): the Red Book table when there is one, else centred Halton (2, 3)."""
    return math3d.jitter_table(n) if n in math3d.JITTER else math3d.halton_jitter(n)


def shutter_times(n: int, shutter: float) -> np.ndarray:
    """Stratified shutter times t_k = (k + ½)/N · shutter, seconds: mean and mirror point shutter/2."""
    return (np.arange(n) + 0.5) / n * shutter


def sample_offsets(recipe) -> tuple:
    """(pixel jitter in pixels, lens positions in the unit disk), N×2 each, both zero-mean; zeros where off."""
    n = sample_count(recipe)
    none = np.zeros((n, 2))
    if recipe.aperture == 0.0:
        return (pixel_jitter(n) if recipe.samples > 1 else none), none
    lens = math3d.lens_samples(n)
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


def sample_cameras(camera: Camera, recipe, width: int, height: int) -> list:
    """The N sub-frame cameras: pixel jitter (samples > 1) and lens offsets with the accFrustum shift."""
    n = sample_count(recipe)
    jitter, lens = sample_offsets(recipe)
    lens = recipe.aperture * lens
    if recipe.aperture > 0.0:
        if camera.orthographic:
            raise InputError("depth of field needs a perspective camera; use aperture=0 with an orthographic camera")
        proj = camera.with_jitter(0.0, 0.0).projection(width, height)
        focus = focus_distance(camera, recipe)
    cams = []
    for k in range(n):
        ex, ey = lens[k]
        jx, jy = camera.jitter[0] + jitter[k, 0], camera.jitter[1] + jitter[k, 1]
        view = camera.view
        if ex or ey:
            view = math3d.translate((-ex, -ey, 0.0)) @ camera.view
            jx += proj[0, 0] * ex / focus * width / 2.0
            jy += proj[1, 1] * ey / focus * height / 2.0
        cams.append(Camera(view=view, fov_y=camera.fov_y, near=camera.near, far=camera.far,
                           orthographic=camera.orthographic, ortho_height=camera.ortho_height,
                           jitter=(float(jx), float(jy)), far_epsilon=camera.far_epsilon))
    return cams


def _object_table(sg, records) -> bytes:
    table = np.zeros((len(records), sg.stride), np.uint8)
    table[:, : records.dtype.itemsize] = records.view(np.uint8).reshape(len(records), -1)
    return table.tobytes()


def _accumulation_target(renderer, targets):
    """The rgba32float accumulation texture of a target set, with the bind groups of both copy passes."""
    acc = getattr(targets, "_accumulation", None)
    if acc is None:
        gpu = renderer.gpu
        texture = color_texture(gpu, renderer.width, renderer.height, ACCUM_FORMAT, "accumulation buffer")
        view = texture.create_view()
        layout = bind_group_layout(gpu, PRESENT_LAYOUT)
        acc = targets._accumulation = {
            "view": view,
            "read_hdr": gpu.device.create_bind_group(layout=layout, entries=[{"binding": 0, "resource": targets.hdr_view}]),
            "read_acc": gpu.device.create_bind_group(layout=layout, entries=[{"binding": 0, "resource": view}]),
        }
    return acc


def _fullscreen(ctx, name, state, fmt, group, attachment, blend_constant=None):
    pipeline = render_pipeline(ctx.gpu, SHADER, state, (fmt,), None, (PRESENT_LAYOUT,), vertex_layouts=(),
                               vertex_entry="vs_fullscreen", fragment_entry="fs_copy")
    rp = ctx.begin_render_pass(name, depth=False, color_attachments=[attachment])
    rp.set_pipeline(pipeline)
    rp.set_bind_group(0, group)
    if blend_constant is not None:
        rp.set_blend_constant(blend_constant)
    rp.draw(3)
    rp.end()


def accumulate_frame(renderer, plan, camera, encoder):
    """The frame driver (DRIVER): submit the N sub-frames, each the renderer's own frame (Renderer.encode_frame)
    with its camera and object transforms, and return the centre sample's context recorded in `encoder` (the
    renderer submits it)."""
    targets, scene, sg, recipe = plan.targets, plan.scene, plan.scene_gpu, plan.recipe
    n = sample_count(recipe)
    gpu = renderer.gpu
    acc = _accumulation_target(renderer, targets)
    cams = sample_cameras(camera, recipe, renderer.width, renderer.height)
    moving = recipe.shutter > 0.0 and any(np.any(o.velocity != 0.0) for o in scene.objects)
    records = uniforms.pack_objects(scene.objects) if moving else None
    times = shutter_times(n, recipe.shutter)
    passes, steps = [], []
    for k in range(n):
        sg.write_frame(cams[k], renderer.width, renderer.height)
        if moving:
            moved = records.copy()
            for i, o in enumerate(scene.objects):
                moved[i]["model"][3, :3] += (o.velocity * times[k]).astype(np.float32)  # column-major: row 3
            gpu.queue.write_buffer(sg.object_buffer, 0, _object_table(sg, moved))
        sub = gpu.device.create_command_encoder(label=f"accumulation sub-frame {k}")
        ctx = renderer.encode_frame(plan, cams[k], sub)
        _fullscreen(ctx, "accumulate", ACCUMULATE_STATE, ACCUM_FORMAT, acc["read_hdr"],
                    {"view": acc["view"], "load_op": "clear" if k == 0 else "load", "store_op": "store",
                     "clear_value": (0.0, 0.0, 0.0, 0.0)}, blend_constant=(1.0 / n,) * 4)
        gpu.queue.submit([sub.finish()])
        passes += ctx.passes
        steps += ctx.steps
    # The centre sample: the frame's own camera at time 0 gives depth, visibility masks and AOVs.
    sg.write_frame(camera, renderer.width, renderer.height)
    if moving:
        gpu.queue.write_buffer(sg.object_buffer, 0, _object_table(sg, records))
    ctx = renderer.encode_frame(plan, camera, encoder)
    _fullscreen(ctx, "resolve", RESOLVE_STATE, targets.color_format, acc["read_acc"],
                {"view": targets.hdr_view, "load_op": "load", "store_op": "store"})
    ctx.passes[:0] = passes
    ctx.steps[:0] = steps
    return ctx


#: The accumulation record's frame driver: the renderer runs it for a recipe with more than one sub-frame.
DRIVER = FrameDriver("the accumulation buffer", lambda recipe: sample_count(recipe) > 1, accumulate_frame)
