"""Image-space edges: Sobel on linear view depth and normals (Recipe(npr_edges=True); TECHNIQUES.md §11).

POST stage, three passes:
  "npr input"   every drawn object again over the camera's finished depth (`equal`; nearer-or-equal for a
                surface writing its depth), through its surface slot: shading normal and linear view depth
                into an rgba32float target (Frame.aov("npr_input"));
  "sobel"       full screen: Gx/Gy of §11 on the input's depth and normals (clamped borders, neighbours
                1 px apart), edge = max(|G_depth|/depth, |G_normal|) > edge_threshold, at the pixel scale;
  "edge rows"   full screen: per pixel the distance along its row to the nearest edge pixel;
  "edge lines"  full screen: from those along its column, a pixel is on a line when an edge pixel lies
                within `Recipe.edge_width` − 1 px (Euclidean disk; width 1 = the edge pixels), which darkens
                the colour (multiply blend); Frame.aov("edges") = (Gx, Gy of depth, |G_normal|, on a line).
The width only thickens the lines: the strength and the threshold never see it.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import replace

import numpy as np

from ...errors import InputError
from ...gpu.flags import BU, SS, TU
from ...gpu.pipelines import bind_group_layout, render_pipeline
from ...gpu.state import Blend, Cull, Depth, PassState
from ...gpu.targets import color_texture
from ...render.context import POST, Stage
from ...render.renderer import after_depth_states, object_state

#: The input pass's fragments, assembled after the forward module of each object's surface slot.
INPUT_SHADER = "techniques/npr/edges.wgsl"
INPUT_ENTRIES = {(False, False): ("vs_position", "fs_npr_input"), (True, False): ("vs_forward_surface", "fs_npr_input_surface"),
                 (True, True): ("vs_forward_surface", "fs_npr_input_surface_depth")}
SOBEL_SHADER = "techniques/npr/sobel.wgsl"
FORMAT = "rgba32float"
#: Each pass's source as a read-only storage texture: on lavapipe its textureLoad costs about half a sampled one.
SOBEL_LAYOUT = ((0, SS.FRAGMENT, "read-only-storage-texture", FORMAT), (1, SS.FRAGMENT, "uniform", False))
#: What the sobel and rows passes read (the input and their own targets): storage-bound (SOBEL_LAYOUT).
SOURCE_USAGE = TU.STORAGE_BINDING
#: Background of the input: no normal, this view depth where the camera's far plane is infinite.
FAR_DEPTH = 1.0e4

#: Input pass: only the surfaces already in the finished depth (`equal`, forward.wgsl's @invariant vertex math).
def input_state(obj) -> PassState:
    return replace(object_state(obj), depth=Depth("equal", write=False))


#: Sobel and rows passes: every pixel once, no depth, each into its own target (the next pass reads it).
SOBEL_STATE = PassState(depth=None, cull=Cull.NONE)
#: Lines pass: every pixel once, no depth; colour × (1 − line) (dst × src), alpha kept.
LINES_STATE = PassState(depth=None, cull=Cull.NONE, blend=Blend("zero", "src", "add", "zero", "one", "add"))


class _Targets:
    def __init__(self, gpu, width, height):
        self.input = color_texture(gpu, width, height, FORMAT, "npr input", SOURCE_USAGE | TU.COPY_DST)
        self.sobel = color_texture(gpu, width, height, FORMAT, "npr sobel", SOURCE_USAGE)
        self.rows = color_texture(gpu, width, height, FORMAT, "npr edge rows", SOURCE_USAGE)
        self.edges = color_texture(gpu, width, height, FORMAT, "npr edges")
        self.params = gpu.buffer(usage=BU.UNIFORM | BU.COPY_DST, size=16)
        self.sobel_group = self._group(gpu, self.input)
        self.rows_group = self._group(gpu, self.sobel)
        self.lines_group = self._group(gpu, self.rows)

    def _group(self, gpu, source):
        return gpu.device.create_bind_group(
            layout=bind_group_layout(gpu, SOBEL_LAYOUT),
            entries=[{"binding": 0, "resource": source.create_view()}, {"binding": 1, "resource": {"buffer": self.params}}])


_TARGETS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _targets(ctx) -> _Targets:
    t = _TARGETS.get(ctx.targets)
    if t is None:
        t = _TARGETS[ctx.targets] = _Targets(ctx.gpu, ctx.width, ctx.height)
    return t


def _fullscreen_pipeline(gpu, state, color_formats, fragment_entry):
    return render_pipeline(gpu, SOBEL_SHADER, state, color_formats, None, (SOBEL_LAYOUT,),
                           vertex_layouts=(), vertex_entry="vs_fullscreen", fragment_entry=fragment_entry)


def _params(threshold, width) -> bytes:
    return np.array([threshold, width, 0, 0], np.float32).tobytes()


def _target(texture) -> dict:
    return {"view": texture.create_view(), "load_op": "clear", "store_op": "store", "clear_value": (0, 0, 0, 0)}


def encode_sobel_and_lines(begin_pass, gpu, t: _Targets, color_attachment, color_format):
    """The "sobel", "edge rows" and "edge lines" passes: t.input -> t.sobel -> t.rows -> the colour
    (darkened) and t.edges."""
    passes = (("sobel", SOBEL_STATE, [_target(t.sobel)], (FORMAT,), "fs_sobel", t.sobel_group),
              ("edge rows", SOBEL_STATE, [_target(t.rows)], (FORMAT,), "fs_edge_rows", t.rows_group),
              ("edge lines", LINES_STATE, [color_attachment, _target(t.edges)], (color_format, FORMAT), "fs_edge_lines", t.lines_group))
    for name, state, attachments, formats, entry, group in passes:
        rp = begin_pass(name, attachments)
        rp.set_pipeline(_fullscreen_pipeline(gpu, state, formats, entry))
        rp.set_bind_group(0, group)
        rp.draw(3)
        rp.end()


def encode_edges(ctx):
    t = _targets(ctx)
    far = ctx.camera.far if ctx.camera.far is not None and math.isfinite(ctx.camera.far) else FAR_DEPTH
    rp = ctx.begin_render_pass("npr input", color_attachments=[
        {"view": t.input.create_view(), "load_op": "clear", "store_op": "store", "clear_value": (0, 0, 0, far)}])
    objects = ctx.drawn_objects()
    if objects is None or objects:
        specs = ctx.surface_specs(objects, INPUT_ENTRIES, (INPUT_SHADER,))
        key = ("npr input",) + tuple((i, spec[3]) for i, spec in sorted(specs.items()))
        rp.execute_bundles([ctx.scene_gpu.bundle(
            key, INPUT_SHADER, after_depth_states(ctx.scene, specs, input_state), (FORMAT,), ctx.gpu.depth_stencil_format,
            "fs_npr_input", objects=objects, object_shading=lambda i: specs[i][:3] + specs[i][4:5],
            extra_groups=ctx.unshadowed_groups())])
    rp.end()
    ctx.gpu.queue.write_buffer(t.params, 0, _params(ctx.recipe.edge_threshold, ctx.recipe.edge_width))
    begin = lambda name, attachments: ctx.begin_render_pass(name, depth=False, color_attachments=attachments)  # noqa: E731
    encode_sobel_and_lines(begin, ctx.gpu, t, ctx.color_attachment(), ctx.targets.color_format)
    read = ctx.read_texture
    ctx.extra_aovs["npr_input"] = lambda: read(t.input).astype(np.float32)
    ctx.extra_aovs["edges"] = lambda: read(t.edges).astype(np.float32)


def sobel(gpu, image, threshold: float = 0.8, width: int = 1) -> np.ndarray:
    """Run the Sobel, rows and lines passes alone on an H×W×4 float image (normal xyz, depth w):
    H×W×4 (Gx, Gy of w, |G xyz| at the pixel scale, on a line of `width` px)."""
    image = np.asarray(image, np.float32)
    if image.ndim != 3 or image.shape[2] != 4 or image.shape[0] < 1 or image.shape[1] < 1:
        raise InputError(f"sobel needs an H×W×4 image (normal xyz, depth w), got shape {image.shape}")
    if not np.all(np.isfinite(image)):
        raise InputError("sobel needs finite values in its image; replace NaN/inf (e.g. the background) first")
    if isinstance(width, bool) or not isinstance(width, int) or not 1 <= width <= 16:
        raise InputError(f"sobel line width must be a whole number of pixels from 1 to 16, got {width!r}")
    from ...gpu.readback import Readback

    h, w = image.shape[:2]
    t = _Targets(gpu, w, h)
    gpu.queue.write_texture({"texture": t.input, "mip_level": 0, "origin": (0, 0, 0)}, image.tobytes(),
                            {"offset": 0, "bytes_per_row": w * 16, "rows_per_image": h}, (w, h, 1))
    gpu.queue.write_buffer(t.params, 0, _params(threshold, width))
    darken = color_texture(gpu, w, h, "rgba32float", "sobel darken")
    enc = gpu.device.create_command_encoder(label="sobel")
    begin = lambda name, attachments: enc.begin_render_pass(color_attachments=attachments)  # noqa: E731
    encode_sobel_and_lines(begin, gpu, t, {"view": darken.create_view(), "load_op": "clear", "store_op": "store",
                                           "clear_value": (1, 1, 1, 1)}, "rgba32float")
    gpu.queue.submit([enc.finish()])
    return Readback(gpu).texture(t.edges).astype(np.float32)


def edge_stages(recipe, scene) -> list:
    return [Stage("npr edges", POST, encode_edges)] if recipe.npr_edges else []
