"""Silhouette contours (Recipe(contours=True)): edges between a front- and a back-facing face.

OVERLAY stage, pass "contours": every manifold edge of every drawn mesh (Mesh.edges adjacency, uploaded
once per mesh as a storage buffer of its endpoints and both faces' third corners) is one instance of a
six-vertex quad; the vertex stage keeps only silhouette edges and widens them to `Recipe.contour_width`
pixels in screen space: at most INNER_PX over the silhouette's front face, the rest outwards (the
lecture's thick lines that "stick out" of the silhouette).  The quad's depth is the edge's own on the
outside and the front face's plane on the inside, so no offset grows with the width; the ordinary depth
test against the shaded surfaces (CONTOUR_STATE) hides it behind nearer ones; no depth write.

CSG objects (drawn by the CSG stages, not the forward passes) give the edges of their exact Boolean solid
(render.scene_gpu.caster_mesh: manifold3d, once per edit of the tree, the solid the shadows cast with),
tested against the camera depth the CSG depth passes wrote.  That solid's faces are pieces of the very
triangles the CSG passes draw (the primitives' own tessellation), so its silhouette is the CSG image's up
to manifold3d's float32 output vertices (~1e-7 relative: far below a pixel).
"""

from __future__ import annotations

import numpy as np

from ...gpu.flags import BU, SS
from ...gpu.pipelines import bind_group_layout, render_pipeline
from ...gpu.state import Cull, Depth, PassState
from ...render.context import OVERLAY, Stage
from ...render.display import display_constants
from ...render.scene_gpu import FRAME_LAYOUT, OBJECT_LAYOUT, caster_mesh

SHADER = "techniques/npr/contours.wgsl"
CONTOUR_LAYOUT = ((0, SS.VERTEX, "read-only-storage", False), (1, SS.VERTEX | SS.FRAGMENT, "uniform", False))
#: How far a contour reaches over the silhouette's own front face, pixels: enough to cover the pixels
#: the silhouette passes through; the rest of the width lies outside, where nothing of its face is.
INNER_PX = 1.0
CONTOUR_COLOR = (0.0, 0.0, 0.0, 1.0)
#: Quads over the shaded image: drawn where not behind a nearer surface, no depth write (contours do not
#: hide each other), both windings (a quad has no facing).  The inner corners lie on the front face's
#: plane, so the quad meets its own face where it reaches INNER_PX in; the bias (8 depth-format units
#: and one pixel of the quad's own slope, towards the camera: constant in pixels, not in widths) breaks
#: that tie and covers the next face where the front face is thinner than INNER_PX on screen (without
#: it 2–3 % of the pixels on the silhouette go missing in tests/npr/test_contours.py).
#: (Depth.bias counts away from the viewer, so towards it is negative, in either depth convention.)
CONTOUR_STATE = PassState(depth=Depth("nearer-or-equal", write=False, bias=-8, bias_slope_scale=-1.0), cull=Cull.NONE)


def edge_records(mesh) -> np.ndarray:
    """E×4×4 float32: per manifold edge a, b (as in face 0), face 0's and face 1's third corners (w = 1)."""
    adj = mesh.edges
    keep = adj.faces[:, 1] >= 0
    faces = np.asarray(mesh.faces)
    v = np.asarray(mesh.vertices, np.float64)
    a, b = adj.vertices[keep, 0], adj.vertices[keep, 1]
    f0, f1 = faces[adj.faces[keep, 0]], faces[adj.faces[keep, 1]]
    third = lambda f: f.sum(axis=1) - a - b  # noqa: E731  (the corner that is neither a nor b)
    out = np.ones((int(keep.sum()), 4, 4), np.float32)
    for k, idx in enumerate((a, b, third(f0), third(f1))):
        out[:, k, :3] = v[idx]
    return out


def _mesh_edges(gpu, mesh, params_buffer):
    """(bind group, edge count) of a mesh, built once per mesh and device."""
    store = mesh.__dict__.setdefault("_npr_contour_edges", {})
    entry = store.get(id(gpu))
    if entry is None:
        records = edge_records(mesh)
        data = records.tobytes() if len(records) else bytes(64)
        buffer = gpu.buffer(data, BU.STORAGE)
        group = gpu.device.create_bind_group(layout=bind_group_layout(gpu, CONTOUR_LAYOUT), entries=[
            {"binding": 0, "resource": {"buffer": buffer}}, {"binding": 1, "resource": {"buffer": params_buffer}}])
        entry = store[id(gpu)] = (group, len(records), buffer)
    return entry[0], entry[1]


def _params_buffer(gpu):
    cache = gpu.cache("npr_contours")
    if "params" not in cache:
        cache["params"] = gpu.buffer(usage=BU.UNIFORM | BU.COPY_DST, size=32)
    return cache["params"]


def contour_params(line_width) -> bytes:
    """The Contour uniform of contours.wgsl: (width, INNER_PX, 0, 0), colour."""
    return np.array([line_width, INNER_PX, 0.0, 0.0, *CONTOUR_COLOR], np.float32).tobytes()


def contour_meshes(ctx) -> list:
    """(object index, mesh) of every object in the camera image: the built-in passes' objects by their mesh,
    CSG objects (drawn by the CSG stages instead, their `mesh` a stand-in box) by their exact Boolean solid
    (caster_mesh: computed once per edit of the tree), an empty solid not at all."""
    drawn = ctx.drawn_objects()
    out = []
    for i, obj in enumerate(ctx.scene.objects):
        if obj.csg is None and drawn is not None and i not in drawn:
            continue
        mesh = caster_mesh(obj)
        if mesh is not None:
            out.append((i, mesh))
    return out


def encode_contours(ctx):
    gpu, sg = ctx.gpu, ctx.scene_gpu
    params = _params_buffer(gpu)
    gpu.queue.write_buffer(params, 0, contour_params(ctx.recipe.contour_width))
    meshes = contour_meshes(ctx)
    display = display_constants(ctx.recipe, ctx.targets.color_format)  # a direct frame's display transform, else none
    key = ("npr contours", tuple(i for i, _ in meshes), ctx.targets.color_format, display)
    bundle = sg.bundles.get(key)
    if bundle is None:
        pipeline = render_pipeline(gpu, SHADER, CONTOUR_STATE, (ctx.targets.color_format,), gpu.depth_stencil_format,
                                   (FRAME_LAYOUT, OBJECT_LAYOUT, CONTOUR_LAYOUT), vertex_layouts=(),
                                   vertex_entry="vs_contour", fragment_entry="fs_contour", constants=display)
        enc = gpu.device.create_render_bundle_encoder(color_formats=[ctx.targets.color_format],
                                                      depth_stencil_format=gpu.depth_stencil_format)
        enc.set_pipeline(pipeline)
        enc.set_bind_group(0, sg.frame_group)
        for i, mesh in meshes:
            group, count = _mesh_edges(gpu, mesh, params)
            if count:
                enc.set_bind_group(1, sg.object_groups[i], [i * sg.stride])
                enc.set_bind_group(2, group)
                enc.draw(6, count)
        bundle = sg.bundles[key] = enc.finish()
    rp = ctx.begin_render_pass("contours")
    rp.execute_bundles([bundle])
    rp.end()


def contour_stages(recipe, scene) -> list:
    # camera_only: the contour quads are built in the vertex shader from the frame uniforms (eye, view_proj)
    return [Stage("contours", OVERLAY, encode_contours, direct=True, camera_only=True)] if recipe.contours else []
