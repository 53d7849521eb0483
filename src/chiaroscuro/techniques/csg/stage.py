"""Image-space CSG in the frame: OpenCSG's rendering model on the stage mechanism.

Stages (render/context.py):

- "csg skip" (order 9, before any light-space pass): the CSG objects join
  ctx.skip_objects, so built-in passes never draw their stand-in box; shadow
  techniques draw their exact solid instead (render.scene_gpu.caster_mesh,
  csg/boolean.py: the Boolean mesh, computed once per edit of the tree and
  only when a light has shadows);
- "csg" (DEPTH): every product of every CSG object is rendered into a
  scratch depth layer (SCS for convex products, Goldfeather otherwise) and
  the layers are merged into the camera depth by a z-test (`fs_merge`,
  depth `nearer`).  One SCS product into a fresh depth buffer is rendered
  straight into it.  Afterwards the camera depth holds the CSG surfaces, so
  ordinary objects drawn later (depth pre-pass, forward shading) composite
  through the shared depth buffer;
- "csg shade" (SHADE, before the forward pass): every primitive is drawn
  again with depth `equal` — intersected solids by their front faces,
  subtracted ones by their back faces (normals turned to the viewer) —
  through the forward fragment assembled from its own slot choices
  (render/shading.py: the frame's providers, then the primitive's material),
  so CSG pixels get every BRDF, per-term texture, ambient occlusion,
  environment term and shadow the forward pass gives other objects (from a
  view's second frame without the draws that SCS sampling counted shading
  nothing: scs.sample_sequence).  Its
  vertex stage is csg_forward.wgsl's vs_csg_forward, whose clip position is
  csg_clip.wgsl's like the depth passes' (bit-identical, so `equal` holds).
  Each primitive has its own ObjectData record (its material, model = object
  × primitive transform, ids.x = the CSG object's id, ids.y = its row of the
  slots' tables after the scene's objects: render/shading.shaded_parts) in
  the record table, bound as `object` by a dynamic offset, and its own
  group-1 bind group (its material's textures), built once per scene version.
  Shadow maps: with CSG in the frame the shadow-map technique keeps its
  lookup pass (its in-shading lookups need every receiver in the forward
  pass), so CSG pixels read the visibility masks like the forward pass does.

Buffers: the camera depth gets the CSG depth (merged by `nearer`); its
stencil is left cleared.  Frame.aov("normal" / "position" / "object_id")
works through an AOV hook that repeats the depth stage into the AOV depth
and draws the primitives with the forward module's `fs_aov`; Frame.aov("csg_depth_complexity") counts the
primitive faces under each pixel (the debug view).

Per frame, screen boxes prune products (Goldfeather's geometric pruning,
again in screen space) and pick the algorithm per product: a product whose
primitives might hold the camera (a box crossing the near plane) goes to
Goldfeather's general form, which classifies both faces of every primitive.
With csg="auto" a convex product is planned both ways (each plan bounded,
scs.sweeps_bound) and the plan with fewer draws is kept (`_cheaper_plan`).

A still view (a plan's second use) draws less for the same pixels: its SCS
sequences sampled (scs.sample_sequence), each solid's mark and push
scissored to the box its push moves depth in (scs.sample_boxes, PUSH_BOXES),
the solids of one step that share a mesh as one instanced draw (DrawList,
MERGE_DRAWS), every culled draw from the triangles that can face its kept
side (facing.py, CULL_ON_CPU; a mark or push in its push box from those that
meet the box: _boxed_draws), each shading draw from those of them that may
pass `equal` on its product's depth (facing.may_pass_equal, CULL_SHADING),
and its depth passes' commands replayed as recorded (`_replayed`).
"""

from __future__ import annotations

import collections
import warnings
import weakref
from dataclasses import dataclass, field

import numpy as np

from ...errors import InputError
from ...gpu.flags import BU, SS, TU
from ...gpu.pass_calls import PassRecording
from ...gpu.pipelines import MESH_VERTEX, bind_group_layout, render_pipeline
from ...gpu.readback import Readback
from ...gpu.state import ADDITIVE, CLEAR_DEPTH, FAR_DEPTH, NEAR_DEPTH, ColorMask, Cull, Depth, PassState, Stencil, StencilFace
from ...render import uniforms
from ...render.context import DEPTH, LIGHT_SPACE, SHADE, Stage
from ...render.display import display_constants
from ...render.renderer import VISIBILITY_LAYOUT  # the masks at group 2, as render/shaders/visibility.wgsl declares them
from ...render.renderer import light_kind_constants, material_constants
from ...render.scene_gpu import FRAME_LAYOUT, OBJECT_LAYOUT, OBJECT_STRIDE, gpu_mesh
from ...gpu.layout import register_generated
from ...render.shading import DEFAULT_ENTRIES, DEFAULT_SHADER, shaded_parts, shading_spec, writes_depth
from ...render.varyings import vertex_entries
from ...scene.scene import WeakScene
from ... import math3d
from .facing import FacingIndices, IndexSource, InsideIndices

#: Views whose frame plans are kept (least recently used dropped): an accumulated frame plans every sub-frame's
#: jittered view, so 64 keep the plans (and their sampled sequences) of frames of up to 63 sub-frames; a cache of
#: 8 that was cleared when full re-planned every sub-frame of aa16 on every frame.
PLANS_KEPT = 64
#: Still views cull back faces on the CPU (facing.py): culled draws submit only the triangles they keep.
#: Pixels are the same either way (tests/csg/test_still_view_draws.py); False is the bench's A/B baseline.
CULL_ON_CPU = True
#: Still views draw the solids of one SCS step that share a mesh as one instanced draw (DrawList): where their
#: push boxes lie close together (MERGED_AREA), or where a sequence is too long for push boxes (scs.sample_boxes;
#: the three OpenCSG models' steps draw per solid, in their own boxes, which is cheaper on lavapipe).
#: Pixels are the same either way (tests/csg/test_still_view_draws.py); False is the bench's A/B baseline.
MERGE_DRAWS = True
#: Still views shade only the triangles that may pass the shading pass's `equal` test on their product's depth
#: (read back once per view after SCS sampling: facing.may_pass_equal), in CPU culling's index ranges.
#: Pixels are the same either way (tests/csg/test_still_view_draws.py); False is the A/B baseline.
CULL_SHADING = True


SHADER = "techniques/csg/csg.wgsl"
SCREEN_SHADER = "techniques/csg/screen.wgsl"
#: The primitives' vertex stage in the forward module, assembled after the forward pass's own files.
FORWARD_VERTEX = "techniques/csg/csg_forward.wgsl"
#: The primitive table, and the draw codes of a plan's merged draws (csg.wgsl `listed`, DrawList).
PRIMITIVE_LAYOUT = ((0, SS.VERTEX | SS.FRAGMENT, "read-only-storage", False), (1, SS.VERTEX, "read-only-storage", False))
#: An instance_index at or above this is LISTED + the entry of a merged draw's first code in its DrawList
#: (csg.wgsl's draw_code); below it, the draw code itself (4 · record + bias).
LISTED = 1 << 30
#: A merged draw of scissored solids (scs.sample_boxes) is drawn in their boxes' bounding box when that is at most
#: this many times their area; else one draw per solid in its own box (lavapipe drops a triangle outside the
#: scissor before rasterising it, which saves more than a draw's fixed cost).
MERGED_AREA = 1.5
LAYERS_LAYOUT = ((0, SS.FRAGMENT, "depth-texture", "2d-array"),)
AOV_FORMATS = ("rgba32float", "rgba32float", "r32sint")
COUNT_FORMAT = "r32float"
#: Scratch depth layers merged per merge pass.
MERGE_LAYERS = 8
#: Bias codes (csg.wgsl): none, towards the eye, away from the eye.
BIAS_NONE, BIAS_TOWARD, BIAS_AWAY = 0, 1, 2
#: Tie-break between coplanar faces of same-role primitives: (rank mod 3) × this, relative to the (reversed-Z)
#: depth like csg.wgsl's DEPTH_BIAS: 3 ulps of float32 at worst (2^-23 relative; two rasterisations of one
#: plane differ by up to 2 ulps), whatever the distance and the near plane.  Stays far below DEPTH_BIAS.
TIE_RELATIVE = 3.6e-7
TIE_LEVELS = 3

# -- pass states of the shared passes ------------------------------------------------
#: z-test merge of product layers into the target depth: nearest wins (Goldfeather's product merge).
MERGE = PassState(depth=Depth("nearer", write=True), cull=Cull.NONE, color_mask=ColorMask.NONE)
#: Shading of intersected solids: only the surface the depth stage left (`equal`), front faces.
SHADE_FRONT = PassState(depth=Depth("equal", write=False), cull=Cull.BACK)
#: Shading of subtracted solids: their back faces (the inside of the cut), `equal`.
SHADE_BACK = PassState(depth=Depth("equal", write=False), cull=Cull.FRONT)
#: Depth-complexity view: every face of every primitive adds one, no depth test.
COUNT_FACES = PassState(depth=None, cull=Cull.NONE, blend=ADDITIVE)
#: Collapsed-viewport quad that sets depth where the stencil test passes (value = the viewport's depth).
SET_DEPTH = PassState(depth=Depth("always", write=True), cull=Cull.NONE, color_mask=ColorMask.NONE)
#: Quad that zeroes the stencil (depth untouched): restarting stencil references past 255.
CLEAR_STENCIL = PassState(depth=Depth("always", write=False), cull=Cull.NONE, color_mask=ColorMask.NONE,
                          stencil=Stencil.both(StencilFace("always", "zero", "zero", "zero")))
#: Reset to far where the stencil differs from the reference (Goldfeather parity / SCS count), stencil zeroed.
RESET_NOT_EQUAL = PassState(depth=Depth("always", write=True), cull=Cull.NONE, color_mask=ColorMask.NONE,
                            stencil=Stencil.both(StencilFace("not-equal", "zero", "zero", "zero")))
#: Reset to far where the stencil equals the reference (SCS clipping marks), stencil zeroed.
RESET_EQUAL = PassState(depth=Depth("always", write=True), cull=Cull.NONE, color_mask=ColorMask.NONE,
                        stencil=Stencil.both(StencilFace("equal", "zero", "zero", "zero")))


# --------------------------------------------------------------------------- per-scene tables


@dataclass
class CsgObject:
    index: int  # into scene.objects
    node: object
    normalized: object
    base: int  # first record of this object in the table
    algorithm: str  # "scs" or "goldfeather" for recipe "auto"
    all_convex: bool


class SceneTables:
    """Every CSG primitive of a scene as one record table + GPU meshes, rebuilt when the trees change."""

    scene = WeakScene()  # _TABLES is keyed weakly on the scene: its value must not hold the scene

    def __init__(self, gpu, scene):
        self.gpu = gpu
        self.scene = scene
        self.key = None
        self.version = -1
        self.recipe_algorithm = None
        #: SCS lens footprints by (view, pair of primitives and their placements): an edit recomputes only
        #: the pairs of the primitives it moved.
        self.footprints: dict = {}
        self.buffer = None
        self.objects: list[CsgObject] = []
        #: SceneGpu -> its group 1 per record (forward_groups).
        self._forward_groups: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
        #: view key -> FramePlan, least recently used first (plan_frame; at most PLANS_KEPT).
        self.plans: "collections.OrderedDict" = collections.OrderedDict()
        #: The draws a product (its records) made when it last found its sequence on the GPU (scs.discover_sequence):
        #: csg="auto" takes them as the next view's SCS draws (an estimate: it may choose otherwise than the
        #: planned bound would).
        self.discovered_draws: dict = {}
        #: The steps (solids that moved) the last view that found a product's sequence kept: the next view's round 0.
        self.discovered_steps: dict = {}
        #: facing.InsideIndices by products and margin step (inside_indices), for this scene version's placements.
        self.inside: dict = {}

    def sync(self, algorithm: str = "auto"):
        scene = self.scene
        key = tuple((i, id(o.csg)) for i, o in enumerate(scene.objects) if getattr(o, "csg", None) is not None)
        if key != self.key:
            objects, meshes, prims, owners = [], [], [], []
            for i, _ in key:
                node = scene.objects[i].csg
                normalized = node.normal_form()
                all_convex = all(p.convex for p in normalized.primitives)
                objects.append(CsgObject(i, node, normalized, len(prims), "scs" if all_convex else "goldfeather", all_convex))
                for p in normalized.primitives:
                    prims.append(p)
                    owners.append(i)
                    meshes.append(gpu_mesh(self.gpu, p.mesh))
            self.objects, self.meshes, self.prims, self.owners = objects, meshes, prims, np.array(owners, np.int64)
            self.convex = np.array([p.convex for p in prims], bool)
            self.convexity = np.array([p.convexity for p in prims], np.int64)
            self.local_corners = np.array([_corners(p.mesh.bounds) for p in prims]).reshape(-1, 8, 3)
            size = max(1, len(prims)) * OBJECT_STRIDE
            if self.buffer is None or self.buffer.size < size:
                # Storage for the CSG passes (csg.wgsl), uniform with a dynamic offset for the shading pass.
                self.buffer = self.gpu.device.create_buffer(size=size, usage=BU.UNIFORM | BU.STORAGE | BU.COPY_DST,
                                                            label="csg primitives")
                no_list = self.gpu.device.create_buffer(size=16, usage=BU.STORAGE, label="csg: no merged draws")
                self.group = primitive_group(self.gpu, self.buffer, no_list)
            self.key = key
            self.version = -1
            self.plans.clear()
            self.discovered_draws.clear()  # keyed by record indices: another set of primitives now
            self.discovered_steps.clear()
        if scene.version != self.version or algorithm != self.recipe_algorithm:
            self._write_records(algorithm)
            self.version = scene.version
            self.recipe_algorithm = algorithm
            self.plans.clear()
            self.inside.clear()
        return self

    def _write_records(self, algorithm):
        scene = self.scene
        n = len(self.prims)
        # Tie-break rank: the primitive's creation order within its object (not its place in the tree),
        # so equivalent trees — (A ∪ B) ∩ C and (A ∩ C) ∪ (B ∩ C), any order of subtractions — match exactly.
        tie = np.zeros(max(1, n))
        for obj in self.objects:
            algo = obj.algorithm if algorithm == "auto" else algorithm
            prims = obj.normalized.primitives
            rank = np.argsort(np.argsort([p.uid for p in prims]))
            tie[obj.base:obj.base + len(prims)] = (-1.0 if algo == "scs" else 1.0) * (rank % TIE_LEVELS) * TIE_RELATIVE
        records = np.zeros(max(1, n), uniforms.OBJECT_DTYPE)
        models = np.zeros((max(1, n), 4, 4))
        #: Per record: what its shading draw is (the rows of render/shading.shaded_parts after the scene's
        #: objects, in this table's order), for the slots' choices (render/shading.shading_spec).
        self.parts = shaded_parts(scene)[len(scene.objects):]
        for r, part in enumerate(self.parts):
            models[r] = part.transform
            uniforms.pack_object(records[r], part.material, part.transform, scene.objects[part.index].object_id,
                                 len(scene.objects) + r)
            records[r]["emissive"][3] = tie[r]  # csg_clip.wgsl's tie-break
        self.models = models[:n]
        world = np.einsum("rij,rkj->rki", self.models[:, :3, :3], self.local_corners) + self.models[:, None, :3, 3] if n else np.zeros((0, 8, 3))
        self.world_corners = world
        self.world_boxes = np.stack([world.min(axis=1), world.max(axis=1)], axis=1) if n else np.zeros((0, 2, 3))
        # World vertices and a bounding sphere per primitive, for SCS's screen footprints and overlap tests.
        self.world_points, self.spheres = [], np.zeros((n, 4))
        for r, p in enumerate(self.prims):
            w = p.mesh.vertices @ self.models[r, :3, :3].T + self.models[r, :3, 3]
            self.world_points.append(w)
            c = self.world_boxes[r].mean(axis=0)
            self.spheres[r] = (*c, float(np.sqrt(((w - c) ** 2).sum(axis=1).max())))
        table = np.zeros((len(records), OBJECT_STRIDE), np.uint8)
        table[:, :records.dtype.itemsize] = records.view(np.uint8).reshape(len(records), -1)
        self.gpu.queue.write_buffer(self.buffer, 0, table.tobytes())

    def forward_groups(self, sg) -> list:
        """Per record, its group 1 of the forward module (SceneGpu.object_group: its material's textures, its
        record in this table by dynamic offset), per SceneGpu; checked once per scene version, and rebuilt
        only for the records whose material, mesh or table changed (moving a primitive rebuilds none)."""
        per_sg = self._forward_groups.setdefault(sg, {})
        if per_sg.get("version") != self.version or per_sg.get("records") != len(self.parts):
            old = per_sg.get("groups", [])
            groups = []
            for r, (part, mesh) in enumerate(zip(self.parts, self.meshes)):
                key = (part.material, mesh, self.buffer)
                if r < len(old) and all(a is b for a, b in zip(old[r][0], key)):
                    groups.append(old[r])
                else:
                    groups.append((key, sg.object_group(part.material, mesh, self.buffer)))
            per_sg.update(version=self.version, records=len(self.parts), groups=groups)
        return [g for _, g in per_sg["groups"]]


def primitive_group(gpu, table, listed):
    """Group 1 of the CSG depth passes: the primitive table and a list of merged draws' codes."""
    return gpu.device.create_bind_group(
        layout=bind_group_layout(gpu, PRIMITIVE_LAYOUT),
        entries=[{"binding": 0, "resource": {"buffer": table, "offset": 0, "size": table.size}},
                 {"binding": 1, "resource": {"buffer": listed, "offset": 0, "size": listed.size}}])


class DrawList:
    """The draw codes (4 · record + bias) of a plan's merged draws in one storage buffer, and the group 1 that
    binds them beside the primitive table: a merged draw of k records is one draw_indexed of k instances
    whose first instance is LISTED + the entry of its first code (csg.wgsl's draw_code)."""

    def __init__(self, tables, merged):
        codes, self.first = [], {}
        for records, bias in merged:
            self.first[(records, bias)] = len(codes)
            codes += [4 * r + bias for r in records]
        self.buffer = tables.gpu.device.create_buffer_with_data(data=np.array(codes or [0], np.uint32).tobytes(),
                                                                usage=BU.STORAGE)
        self.group = primitive_group(tables.gpu, tables.buffer, self.buffer)


def _shade_boxes(products) -> dict:
    """Per shading draw, the bounding box of its boxes in the products that shade it (scs.sample_boxes: None
    where a product's draw shades nothing); a draw that some product has no box for (not counted, or
    Goldfeather) is left out: it is drawn unscissored."""
    boxes: dict = {}
    unknown = object()
    for p in products:
        own = p.detail.get("shade_boxes") or {}
        for d in shade_draws([p]):
            boxes.setdefault(d, []).append(own.get(d, unknown))
    return {d: _union([b for b in bs if b is not None]) for d, bs in boxes.items()
            if unknown not in bs and any(b is not None for b in bs)}


def _merged_draws(tables, products) -> list:
    """(records, bias) of every draw that merges the solids of one SCS step (they share one mesh): its marks
    (towards the eye) and its pushes (away), as scs.encode_product draws them."""
    merged = set()
    for p in products:
        for step in p.detail.get("sequence", ()) if p.algorithm == "scs" else ():
            if len(step) > 1 and all(tables.meshes[r] is tables.meshes[step[0]] for r in step):
                merged |= {(tuple(step), BIAS_TOWARD), (tuple(step), BIAS_AWAY)}
    return sorted(merged)


def _corners(bounds):
    lo, hi = bounds
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


_TABLES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def scene_tables(gpu, scene, algorithm: str = "auto") -> SceneTables:
    per_gpu = _TABLES.setdefault(scene, {})
    t = per_gpu.get(id(gpu))
    if t is None:
        t = per_gpu[id(gpu)] = SceneTables(gpu, scene)
    return t.sync(algorithm)


# --------------------------------------------------------------------------- per-frame plan


@dataclass
class ProductPlan:
    algorithm: str  # "scs" | "goldfeather"
    intersected: list
    subtracted: list
    rect: tuple  # x0, y0, x1, y1 (pixels, x1/y1 exclusive)
    general: bool = False  # Goldfeather's camera-inside form: both faces of every primitive are candidates
    detail: dict = field(default_factory=dict)


@dataclass
class FramePlan:
    products: list
    shade_draws: list  # (record, side "front"/"back", bias)
    rects: np.ndarray
    width: int
    height: int
    #: The SCS sequences were shortened by sampling (scs.sample_sequence).
    sampled: bool = False
    #: Per primitive, the triangles a draw culling one side keeps in this view (facing.FacingIndices), from the
    #: plan's second use; None: every draw reads its mesh's whole index buffer.
    facing: FacingIndices | None = None
    #: The merged draws of the plan's SCS steps (DrawList), from its second use (with MERGE_DRAWS); None: one
    #: draw per solid.
    draws: DrawList | None = None
    #: Per shading draw, the pixel box it shades in (scs.sample_boxes), from the plan's second use: the shading
    #: pass scissors it there.  A draw missing here is drawn unscissored.
    shade_boxes: dict = field(default_factory=dict)
    #: The depth passes' commands as recorded once the plan is sampled (`_replayed`): pass key -> (frame group, ops).
    recorded: dict = field(default_factory=dict)
    #: The farthest primitive corner's distance from the eye (an orthographic view's projection depth range if
    #: larger; grown under far_epsilon): the scale of the depth bias's move in world units (inside_indices).
    reach: float = 0.0

    @property
    def union_rect(self):
        return _union([p.rect for p in self.products])


def _union(rects):
    if not rects:
        return None
    r = np.array(rects)
    return (int(r[:, 0].min()), int(r[:, 1].min()), int(r[:, 2].max()), int(r[:, 3].max()))


def _area(rect) -> int:
    return (rect[2] - rect[0]) * (rect[3] - rect[1])


def _overlaps(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _intersect(a, b):
    r = (max(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), min(a[3], b[3]))
    return r if r[0] < r[2] and r[1] < r[3] else None


def screen_boxes(tables: SceneTables, camera, width, height):
    """Per primitive: pixel rectangle, whether its box crosses the near plane (may hold the camera),
    whether it is invisible, and whether it crosses a finite far plane (its far faces are clipped)."""
    n = len(tables.prims)
    vp = camera.view_projection(width, height)
    corners = np.concatenate([tables.world_corners, np.ones((n, 8, 1))], axis=2)
    clip = corners @ vp.T
    w = clip[..., 3]
    before_near, beyond_far = math3d.clip_depth_sides(clip)
    near = before_near.any(axis=1)
    behind = before_near.all(axis=1) | beyond_far.all(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ndc = clip[..., :2] / w[..., None]
    px = (ndc[..., 0] + 1) * 0.5 * width
    py = (1 - ndc[..., 1]) * 0.5 * height
    rects = np.zeros((n, 4), np.int64)
    rects[:, 0] = np.floor(px.min(axis=1)) - 1
    rects[:, 1] = np.floor(py.min(axis=1)) - 1
    rects[:, 2] = np.ceil(px.max(axis=1)) + 2
    rects[:, 3] = np.ceil(py.max(axis=1)) + 2
    rects[near] = (0, 0, width, height)
    rects[:, [0, 2]] = np.clip(rects[:, [0, 2]], 0, width)
    rects[:, [1, 3]] = np.clip(rects[:, [1, 3]], 0, height)
    empty = (rects[:, 0] >= rects[:, 2]) | (rects[:, 1] >= rects[:, 3]) | behind
    far = beyond_far.any(axis=1)
    return rects, near, empty, far


def plan_frame(tables: SceneTables, camera, width, height, algorithm: str, sampler=None) -> FramePlan:
    """The frame's products, algorithms, candidates and sequences (cached per view and scene version).

    `sampler(product, shaded draws)`, when given, shortens an SCS product's subtraction sequence by sampling it on the
    GPU (scs.sample_sequence) — the second time a plan is used, so frames that are drawn once (an edit, a
    moving camera) never pay for the sampling and still views get the short sequence from then on; the same
    sampling pass counts what each shading draw shades, and the draws that shade nothing are dropped.  At
    that second use the plan also gets its merged draws (DrawList, with MERGE_DRAWS) and its CPU back-face
    culling (facing.FacingIndices, with CULL_ON_CPU)."""
    key = (camera.view_projection(width, height).tobytes(), width, height, algorithm)
    plan = tables.plans.get(key)
    if plan is not None:
        tables.plans.move_to_end(key)
        # A product whose first frame's discovery did not finish (a later stage raised before Renderer.render
        # ran before_submit) has no sequence yet: encode_depth finds it again; sample at the next use.
        if sampler is not None and not plan.sampled and all(
                p.detail.get("sequence") is not None for p in plan.products if p.algorithm == "scs"):
            plan.sampled = True
            # Shading draws that shade nothing on any sampled product's depth are dropped (scs.sample_sequence);
            # a product that was not sampled (Goldfeather) or not counted keeps all of its own.
            kept = set()
            for p in plan.products:
                seen = sampler(p, shade_draws([p])) if p.algorithm == "scs" else None
                kept |= shade_draws([p]) if seen is None else seen
            plan.shade_draws = [d for d in plan.shade_draws if d in kept]
            plan.shade_boxes = _shade_boxes(plan.products)
            merged = _merged_draws(tables, plan.products) if MERGE_DRAWS else []
            if merged:
                plan.draws = DrawList(tables, merged)
            if CULL_ON_CPU:
                records = [r for p in plan.products for r in p.intersected + p.subtracted]
                vp = camera.view_projection(width, height)
                plan.facing = FacingIndices(tables.gpu, tables, vp, (width, height), records,
                                            [records for records, _ in merged], _shaded_triangles(tables, plan, vp),
                                            _boxed_draws(plan.products))
        return plan
    from . import goldfeather, scs

    rects, near, empty, far = screen_boxes(tables, camera, width, height)
    products = []
    for obj in tables.objects:
        algo = obj.algorithm if algorithm == "auto" else algorithm
        for prod in obj.normalized.products:
            ints = [obj.base + i for i in prod.intersected]
            if any(empty[i] for i in ints):
                continue
            rect = tuple(int(v) for v in rects[ints[0]])
            for i in ints[1:]:
                rect = _intersect(rect, tuple(int(v) for v in rects[i]))
                if rect is None:
                    break
            if rect is None:
                continue
            subs = [obj.base + s for s in prod.subtracted if not empty[obj.base + s] and _overlaps(rects[obj.base + s], rect)]
            general = bool(near[ints].any() or (len(subs) and near[subs].any()))
            clipped_far = bool(far[ints].any() or (len(subs) and far[subs].any()))
            use = "goldfeather" if (algo == "goldfeather" or general or clipped_far) else "scs"
            p = ProductPlan(use, ints, subs, rect, general)
            p.detail["far"] = {r for r in ints + subs if far[r] and not near[r]}
            if use == "scs" and algorithm == "auto":
                p = _cheaper_plan(p, tables, rects, camera, width, height)
            elif use == "scs":
                scs.plan_product(p, tables, rects, camera, width, height, bound=None)
            else:
                goldfeather.plan_product(p, tables, rects)
            products.append(p)
    # SCS products worth it (scs.worth_discovering: many overlapping subtracted solids), up to one per scratch
    # layer, find their sequences in their first frame on the GPU (scs.discover_sequence, in submissions of their
    # own, one layer each: encode_depth); every other SCS product gets the planned bound now.
    discovering = 0
    for p in products:
        if p.algorithm != "scs" or not p.subtracted:
            continue
        if discovering < MERGE_LAYERS and scs.worth_discovering(p, tables, rects):
            p.detail["sequence"] = None
            discovering += 1
        elif p.detail["bound"] != "lens":
            scs.plan_product(p, tables, rects, camera, width, height)
    plan = FramePlan(products, sorted(shade_draws(products), key=lambda d: (d[1], d[0], d[2])), rects, width, height)
    if len(tables.prims):
        plan.reach = float(np.linalg.norm(tables.world_corners.reshape(-1, 3) - camera.eye, axis=1).max())
        if camera.orthographic:  # the projection's depth range (far None / inf: Camera.linear_far's 1e4)
            plan.reach = max(plan.reach, float(camera.linear_far - camera.near))
        elif camera.far_epsilon:  # depth eps + (1 - eps) n/d...: a relative step moves d by δd(1 + eps d/((1-eps) n))
            eps = camera.far_epsilon
            plan.reach *= 1.0 + eps * plan.reach / ((1.0 - eps) * camera.near)
    tables.plans[key] = plan
    while len(tables.plans) > PLANS_KEPT:
        tables.plans.popitem(last=False)  # the least recently used view
    return plan


def _boxed_draws(products) -> set:
    """(record, box) of every mark and push drawn in a push box of its own (scs.encode_product's draw_many)."""
    out = set()
    for p in products:
        boxes = p.detail.get("push_boxes") if p.algorithm == "scs" else None
        if boxes is None:
            continue
        records = [r for step in p.detail["sequence"] for r in step]
        out |= {(r, tuple(b)) for r, b in zip(records, boxes) if b is not None}
    return out


def _shaded_triangles(tables, plan, view_projection) -> list:
    """((record, cull), triangles kept) of the plan's shading draws whose product's depth was read back after
    its sampling (detail["depth"], _stage_depth's sampler): the triangles that may pass `equal` on that depth
    (facing.may_pass_equal), as the sampling's own shading counts are taken on it, within the box the draw is
    scissored to (plan.shade_boxes).  A record that two products
    shade, or one shades from both sides, keeps its whole range."""
    from .facing import depth_quantum, depth_tiles, may_pass_equal, meets_box, screen_boxes

    quantum = depth_quantum(tables.gpu.depth_stencil_format)
    uses: dict = {}
    for p in plan.products:
        for draw in shade_draws([p]):
            uses.setdefault(draw[0], []).append((p, draw))
    kept = set(plan.shade_draws)
    out, tiles = [], {}
    for record, [(p, draw)] in ((r, u) for r, u in uses.items() if len(u) == 1):
        if p.detail.get("depth") is None or draw not in kept:
            continue
        if id(p) not in tiles:
            tiles[id(p)] = depth_tiles(p.detail["depth"])
        arrays = tables.prims[record].mesh.render
        keep = may_pass_equal(arrays.positions, arrays.indices, tables.models[record], view_projection,
                              (plan.width, plan.height), tiles[id(p)], quantum)
        box = plan.shade_boxes.get(draw)
        if box is not None:  # and meet the box the draw is scissored to
            keep &= meets_box(screen_boxes(arrays.positions, arrays.indices, tables.models[record], view_projection,
                                           (plan.width, plan.height)), box)
        out.append(((record, (SHADE_FRONT if draw[1] == "front" else SHADE_BACK).cull), keep))
    for p in plan.products:
        p.detail.pop("depth", None)  # 4 bytes a pixel: not kept with the plan
    return out


def shade_draws(products) -> set:
    """The shading pass's draws (record, side, bias) for these products: intersected solids by their front
    faces, subtracted ones by their back faces; both faces of every solid in the general (camera-inside) form."""
    shade = set()
    for p in products:
        for i in p.intersected:
            shade.add((i, "front", BIAS_NONE))
            if p.general:
                shade.add((i, "back", BIAS_NONE))
        for s in p.subtracted:
            shade.add((s, "back", BIAS_AWAY))
            if p.general:
                shade.add((s, "front", BIAS_TOWARD))
    return shade


def _goldfeather_draws(product) -> int:
    """Primitive draws and screen quads of a Goldfeather plan (goldfeather.encode_candidate), per candidate."""
    return sum(len(c.members) + len(c.classify) + 1 for c in product.detail["candidates"])


def _cheaper_plan(product, tables, rects, camera, width, height) -> ProductPlan:
    """csg="auto" on a convex product: plan both algorithms (each plan is bounded) and keep the one with fewer
    draws; SCS is not planned at all when even one sweep over its classes costs more than Goldfeather."""
    from . import goldfeather, scs

    gold = ProductPlan("goldfeather", product.intersected, product.subtracted, product.rect, product.general,
                       dict(product.detail))
    goldfeather.plan_product(gold, tables, rects)
    gold.detail["draws"] = _goldfeather_draws(gold)
    if scs.draws_at_least(product) >= gold.detail["draws"]:
        return gold
    # A product that found its sequence on the GPU in an earlier view: its SCS draws estimated by the draws that
    # took, without a bound (plan_frame plans one if the product does not find its own again).
    drawn = tables.discovered_draws.get(tuple(product.intersected + product.subtracted)) if scs.DISCOVER else None
    if drawn is not None:
        scs.plan_product(product, tables, rects, camera, width, height, bound=None)
        product.detail["draws"] = drawn
        return product if drawn <= gold.detail["draws"] else gold
    # The coarse bound first: when even its plan draws no more than Goldfeather, the tighter one would not either,
    # and SCS is kept without the lens search (plan_frame plans the lens bound later if the product needs it).
    scs.plan_product(product, tables, rects, camera, width, height, warn=False, bound="coarse")
    if scs.draws(product) <= gold.detail["draws"]:
        product.detail["draws"] = scs.draws(product)
        return product
    scs.plan_product(product, tables, rects, camera, width, height, warn=False)
    product.detail["draws"] = scs.draws(product)
    keep = product if product.detail["draws"] <= gold.detail["draws"] else gold
    if product.detail["fallback"]:
        warnings.warn(scs.CsgPlanWarning(
            f"{product.detail['fallback']}; csg='auto' then kept {keep.algorithm} ({product.detail['draws']} SCS draws "
            f"against {gold.detail['draws']} Goldfeather draws)"), stacklevel=3)
    return keep


# --------------------------------------------------------------------------- encoding helpers


class PassWriter:
    """Draws into one render pass: primitives through vs_csg, full-screen quads through vs_screen."""

    def __init__(self, gpu, rp, tables, frame_group, width, height, color_formats=(), plan=None):
        self.gpu, self.rp, self.tables = gpu, rp, tables
        self.width, self.height = width, height
        self.color_formats = tuple(color_formats)
        self.depth_format = gpu.depth_stencil_format
        self.layouts = (FRAME_LAYOUT, PRIMITIVE_LAYOUT)
        self._pipeline = None
        self._mesh = None
        self._ref = None
        self._cull = Cull.NONE  # the cull mode of the last use(): which facing range a draw reads
        self._indices = IndexSource(rp, plan.facing if plan is not None else None)
        self._listed = plan.draws if plan is not None else None
        rp.set_bind_group(0, frame_group)
        rp.set_bind_group(1, tables.group if self._listed is None else self._listed.group)

    def _set(self, pipeline):
        if pipeline is not self._pipeline:
            self.rp.set_pipeline(pipeline)
            self._pipeline = pipeline

    def use(self, state: PassState, fragment=None, constants=()):
        self._cull = state.cull
        self._set(render_pipeline(self.gpu, SHADER, state, self.color_formats, self.depth_format, self.layouts,
                                  vertex_layouts=(MESH_VERTEX,), vertex_entry="vs_csg", fragment_entry=fragment,
                                  constants=constants))

    def draw(self, record: int, bias: int = BIAS_NONE, box=None):
        """One record's draw; `box`: the scissor box it is drawn in (draw_many), whose own index range (the plan's
        facing ranges, FacingIndices `boxed`) leaves out the triangles outside it."""
        facing = self._indices.facing
        key = ("box", record, box) if box is not None and facing is not None and ("box", record, box) in facing.ranges else record
        first, count = self._bind(key, self.tables.meshes[record])
        if count:
            self.rp.draw_indexed(count, 1, first, 0, 4 * record + bias)

    @property
    def cull(self) -> Cull:
        """The cull mode of the last use(): which side the next draw keeps."""
        return self._cull

    def draw_range(self, record: int, bias: int, buffer, first: int, count: int):
        """One record's draw of `count` indices from `first` in `buffer` (facing.TileIndices), not its own."""
        mesh = self.tables.meshes[record]
        if mesh is not self._mesh:
            self.rp.set_vertex_buffer(0, mesh.vertex_buffer)
            self._mesh = mesh
        if buffer is not self._indices.bound:
            self.rp.set_index_buffer(buffer, "uint32")
            self._indices.bound = buffer
        if count:
            self.rp.draw_indexed(count, 1, first, 0, 4 * record + bias)

    def _bind(self, key, mesh):
        """Bind `mesh`'s vertices (unless bound) and the indices a draw of `key` (a record or a merged tuple)
        reads under the current cull: (first index, index count)."""
        if mesh is not self._mesh:
            self.rp.set_vertex_buffer(0, mesh.vertex_buffer)
            self._mesh = mesh
        return self._indices.bind(key, mesh, self._cull)

    def draw_many(self, records, bias: int = BIAS_NONE, boxes=None):
        """Draw the records in order (one SCS step's solids), as one instanced draw when the plan merged them
        (DrawList): instances rasterise in order, so the pixels are those of the separate draws.  With `boxes`
        (scs.sample_boxes, one per record, None: the record is not drawn) each draw is scissored to its box, a
        merged one to the boxes' bounding box when that covers at most MERGED_AREA times their area."""
        if boxes is not None:
            kept = [(r, b) for r, b in zip(records, boxes) if b is not None]
            records, boxes = [r for r, _ in kept], [b for _, b in kept]
        key = tuple(records)
        first = self._listed.first.get((key, bias)) if self._listed is not None and key else None
        if first is not None and boxes is not None:
            union = _union(boxes)
            if _area(union) > MERGED_AREA * sum(map(_area, boxes)):
                first = None
            else:
                self.scissor(union)
        if first is None:
            for k, record in enumerate(records):
                if boxes is not None:
                    self.scissor(boxes[k])
                self.draw(record, bias, boxes[k] if boxes is not None else None)
            return
        first_index, count = self._bind(key, self.tables.meshes[key[0]])
        self.rp.draw_indexed(count, len(key), first_index, 0, LISTED + first)

    def ref(self, value: int):
        if value != self._ref:
            self.rp.set_stencil_reference(int(value))
            self._ref = value

    def scissor(self, rect):
        x0, y0, x1, y1 = rect
        self.rp.set_scissor_rect(x0, y0, x1 - x0, y1 - y0)

    def screen(self, state: PassState, depth: str | None = None):
        """One full-screen triangle (clipped by the scissor); `depth` "near" or "far" collapses the viewport
        to that plane's depth (gpu/state.py's NEAR_DEPTH / FAR_DEPTH)."""
        self._set(render_pipeline(self.gpu, SCREEN_SHADER, state, self.color_formats, self.depth_format, self.layouts,
                                  vertex_layouts=(), vertex_entry="vs_screen", fragment_entry=None))
        if depth is not None:
            value = {"near": NEAR_DEPTH, "far": FAR_DEPTH}[depth]
            self.rp.set_viewport(0, 0, self.width, self.height, value, value)
        self.rp.draw(3)
        if depth is not None:
            self.rp.set_viewport(0, 0, self.width, self.height, 0.0, 1.0)


def _depth_attachment(view, clear: bool, clear_stencil: bool = True) -> dict:
    return {"view": view, "depth_load_op": "clear" if clear else "load", "depth_store_op": "store", "depth_clear_value": CLEAR_DEPTH,
            "stencil_load_op": "clear" if (clear or clear_stencil) else "load", "stencil_store_op": "store",
            "stencil_clear_value": 0}


class Scratch:
    """MERGE_LAYERS depth-stencil layers for the products, and the bind group the merge samples them by."""

    def __init__(self, gpu, width, height):
        self.texture = gpu.device.create_texture(
            label="csg product layers", size=(width, height, MERGE_LAYERS), format=gpu.depth_stencil_format,
            usage=TU.RENDER_ATTACHMENT | TU.TEXTURE_BINDING)
        self.layer_views = [self.texture.create_view(dimension="2d", base_array_layer=i, array_layer_count=1)
                            for i in range(MERGE_LAYERS)]
        fmt = "depth32float" if gpu.depth_stencil_format.startswith("depth32") else "depth24plus"
        self.sample_view = self.texture.create_view(format=fmt, aspect="depth-only", dimension="2d-array")
        self.group = gpu.device.create_bind_group(layout=bind_group_layout(gpu, LAYERS_LAYOUT),
                                                  entries=[{"binding": 0, "resource": self.sample_view}])


_SCRATCH: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def scratch_for(renderer) -> Scratch:
    s = _SCRATCH.get(renderer)
    if s is None:
        s = _SCRATCH[renderer] = Scratch(renderer.gpu, renderer.width, renderer.height)
    return s


def encode_depth(gpu, begin, tables, frame_group, plan: FramePlan, scratch: Scratch, target, own_pass=None, defer=None):
    """Record the CSG depth of `plan` into the target depth.

    begin(name, depth_attachment) opens a render pass; `target()` returns the
    target's depth attachment dict (its load op says whether it is still
    fresh this frame).  One SCS product into a fresh target is drawn straight
    into it; everything else goes through scratch layers and the merge.  Products
    whose sequence is still to be found (a view's first frame: scs.discover_sequence)
    find it in submissions of their own into scratch layers 0, 1, … (`own_pass(name)`:
    their passes' timestamp_writes), then are clipped and merged here; `defer`: a list their waits for the
    queries are appended to, to run before the encoder is submitted (scs.discover_sequence), or None.
    """
    from . import goldfeather, scs

    w, h = plan.width, plan.height
    if not plan.products:
        return
    first = target()
    # Products still to find their sequence (at most MERGE_LAYERS: plan_frame) do so now, in submissions of their
    # own into layers 0, 1, …, which run before anything this frame's encoder holds; here each is clipped in its
    # layer, and those layers are the first merge's.
    finding = [p for p in plan.products if p.algorithm == "scs" and p.detail.get("sequence") is None]
    for j, product in enumerate(finding):
        scs.discover_sequence(gpu, tables, frame_group, scratch.layer_views[j], product, w, h, own_pass, defer)
    for j, product in enumerate(finding):
        rp = begin("csg scs", _depth_attachment(scratch.layer_views[j], False, False))
        scs.encode_clip(PassWriter(gpu, rp, tables, frame_group, w, h), product)
        rp.end()
    if not finding and first["depth_load_op"] == "clear" and len(plan.products) == 1 and plan.products[0].algorithm == "scs":
        rp = begin("csg scs", first)
        _replayed(plan, "scs", (frame_group,), rp,
                  lambda rp: scs.encode_product(PassWriter(gpu, rp, tables, frame_group, w, h, plan=plan), plan.products[0]))
        rp.end()
        return
    pending: list = [p.rect for p in finding]
    spare = [first]  # the attachment already asked for is used by the first merge

    def merge():
        if not pending:
            return
        _merge_layers(gpu, begin, scratch, spare.pop() if spare else target(), pending)
        pending.clear()

    for p, product in enumerate(plan.products):
        if any(product is f for f in finding):
            continue
        module = scs if product.algorithm == "scs" else goldfeather
        for j, job in enumerate(module.scratch_jobs(product)):
            if len(pending) == MERGE_LAYERS:
                merge()
            rp = begin(f"csg {product.algorithm}", _depth_attachment(scratch.layer_views[len(pending)], True))
            _replayed(plan, (p, j), (frame_group,), rp, lambda rp: job(PassWriter(gpu, rp, tables, frame_group, w, h, plan=plan)))
            rp.end()
            pending.append(product.rect)
    merge()


def _merge_layers(gpu, begin, scratch: Scratch, attachment, rects):
    """Pass "csg merge": scratch layers 0 … len(rects) − 1 z-tested into the target (fs_merge), in their rects' union."""
    rp = begin("csg merge", attachment)
    pipeline = render_pipeline(gpu, SCREEN_SHADER, MERGE, (), gpu.depth_stencil_format, (LAYERS_LAYOUT,),
                               vertex_layouts=(), vertex_entry="vs_screen", fragment_entry="fs_merge")
    rp.set_pipeline(pipeline)
    rp.set_bind_group(0, scratch.group)
    x0, y0, x1, y1 = _union(rects)
    rp.set_scissor_rect(x0, y0, x1 - x0, y1 - y0)
    rp.draw(3, 1, 0, len(rects))
    rp.end()


def _replayed(plan: FramePlan, key, inputs: tuple, rp, encode):
    """encode(rp) records a pass's draws (pipelines, groups, buffers, scissors, stencil references: the plan's, the
    scene tables' and `inputs`'); once the plan is sampled (its draws final), the calls are kept with the plan
    under `key` and later frames of the view repeat them as they were, without planning a draw again.  Other
    `inputs` (compared by ==: the frame group, the slot choices) record afresh.  The replay calls wgpu-native directly (gpu/pass_calls.py)."""
    if not plan.sampled:
        encode(rp)
        return
    kept = plan.recorded.get(key)
    if kept is not None and kept[0] == inputs:
        kept[1].replay(rp)
        return
    recording = PassRecording(rp)
    encode(recording)
    recording.detach()
    plan.recorded[key] = (inputs, recording)


#: The CSG primitives' vertex entries (csg_forward.wgsl): vs_csg_forward + the suffix of the forward pass's
#: vertex entry the draw's slots chose (render/varyings.py).
register_generated("techniques/csg/csg_forward_entries.wgsl", "// Generated by techniques/csg/stage.py with render/varyings.py.\n\n"
                   + vertex_entries("vs_csg_forward", "csg_vertex(v, bias_code)", "@builtin(instance_index) bias_code: u32") + "\n")


def csg_vertex_entry(forward_vertex: str) -> str:
    """The CSG primitives' vertex entry matching the forward pass's `forward_vertex` (vs_forward<suffix>)."""
    return "vs_csg_forward" + forward_vertex[len("vs_forward"):]


def encode_shading(gpu, rp, tables, sg, plan: FramePlan, color_formats, fragment, spec_of=None, constants=(),
                   extra_groups=()):
    """Re-draw every primitive with depth `equal` through the forward module (vs_csg_forward + `fragment` of
    render/forward.wgsl): `spec_of(record)` -> (assembled shader, slot constants, group 3 or None, (forward vertex
    entry, fragment entry)) of its slot choices (None: the default slots with `fragment`); `extra_groups` bound at 2, …; the normal turned to the viewer.
    A sampled plan's draws are recorded once per set of inputs and replayed (`_replayed`)."""
    groups = tables.forward_groups(sg)
    specs = tuple(spec_of(record) for record, _, _ in plan.shade_draws) if spec_of else None
    inputs = (sg.frame_group, tuple(groups), specs, tuple(constants), tuple(g for _, g in extra_groups))
    _replayed(plan, ("shade", tuple(color_formats), fragment), inputs, rp,
              lambda rp: _shading_draws(gpu, rp, tables, sg, plan, color_formats, fragment, spec_of, constants,
                                        extra_groups, groups))


#: A view's shading draws before its depth is read back submit only the triangles that meet their products'
#: intersection boxes (facing.InsideIndices).  False for A/B runs.
INSIDE_BOXES = True


def inside_indices(gpu, tables, plan):
    """The plan's facing.InsideIndices, kept with the tables per set of products and margin step: the margin is
    4e-5 of plan.reach (twice csg_clip.wgsl's DEPTH_BIAS of the distance the bias can move a face), rounded up
    to a power of two, so a moving camera reuses one buffer."""
    if not INSIDE_BOXES or not plan.products:
        return None
    reach = plan.reach
    step = int(np.ceil(np.log2(max(4e-5 * reach, 1e-30))))
    key = (tuple((p.algorithm, p.general, tuple(p.intersected), tuple(p.subtracted)) for p in plan.products), step)
    found = tables.inside.get(key)
    if found is None:
        if len(tables.inside) > 16:
            tables.inside.clear()
        found = tables.inside[key] = InsideIndices(gpu, tables, plan.products, 2.0 ** step)
    return found


def _shading_draws(gpu, rp, tables, sg, plan, color_formats, fragment, spec_of, constants, extra_groups, groups):
    layouts = (FRAME_LAYOUT, OBJECT_LAYOUT) + tuple(layout for layout, _ in extra_groups)
    rp.set_bind_group(0, sg.frame_group)
    for g, (_, group) in enumerate(extra_groups, start=2):
        rp.set_bind_group(g, group)
    current = bound = mesh = None
    pipelines: dict = {}  # this pass's pipelines by (spec, side, material constants): most draws share one
    indices = IndexSource(rp, plan.facing, inside_indices(gpu, tables, plan) if plan.facing is None else None)
    everywhere = (0, 0, plan.width, plan.height)
    scissor = everywhere
    for record, side, bias in plan.shade_draws:
        part = tables.parts[record]
        spec = spec_of(record) if spec_of else (DEFAULT_SHADER, (), None, (DEFAULT_ENTRIES[0], fragment))
        shader, own_constants, own_group, (forward_vertex, own_fragment) = spec
        if own_group is not None and own_group[1] is not bound:
            rp.set_bind_group(len(layouts), own_group[1])
            bound = own_group[1]
        own = material_constants(part)
        key = (id(spec), side, own)
        pipeline = pipelines.get(key)
        if pipeline is None:
            own_layouts = layouts if own_group is None else layouts + (own_group[0],)
            pipeline = pipelines[key] = render_pipeline(
                gpu, shader + (FORWARD_VERTEX,), SHADE_FRONT if side == "front" else SHADE_BACK, tuple(color_formats),
                gpu.depth_stencil_format, own_layouts, vertex_layouts=(MESH_VERTEX,),
                vertex_entry=csg_vertex_entry(forward_vertex), fragment_entry=own_fragment,
                constants=constants + own_constants + own)
        if pipeline is not current:
            rp.set_pipeline(pipeline)
            current = pipeline
        rp.set_bind_group(1, groups[record], [record * OBJECT_STRIDE])
        if tables.meshes[record] is not mesh:
            mesh = tables.meshes[record]
            rp.set_vertex_buffer(0, mesh.vertex_buffer)
        box = plan.shade_boxes.get((record, side, bias), everywhere)
        if box != scissor:
            rp.set_scissor_rect(box[0], box[1], box[2] - box[0], box[3] - box[1])
            scissor = box
        cull = (SHADE_FRONT if side == "front" else SHADE_BACK).cull
        own = ("shade", record) if plan.facing is not None and plan.facing.range(("shade", record), cull) else record
        first, count = indices.bind(own, mesh, cull)
        if count:
            rp.draw_indexed(count, 1, first, 0, bias)  # first_instance = the bias code (csg_clip.wgsl)


# --------------------------------------------------------------------------- the stages


def _csg_indices(scene):
    return [i for i, o in enumerate(scene.objects) if getattr(o, "csg", None) is not None]


def check_recipe(recipe, scene):
    """csg="scs" needs convex primitives: say which primitive is not."""
    if recipe.csg != "scs":
        return
    for i in _csg_indices(scene):
        node = scene.objects[i].csg
        for p in node.primitives:
            if not p.convex:
                raise InputError(
                    f"csg='scs' needs convex primitives, but {p.label} in object {scene.objects[i].name!r} is not convex "
                    f"(convexity {p.convexity}); use csg='goldfeather' or csg='auto'")


def _stage_skip(ctx):
    ctx.skip_objects.update(_csg_indices(ctx.scene))


def _stage_depth(ctx, shared):
    tables = scene_tables(ctx.gpu, ctx.scene, ctx.recipe.csg)
    scratch = scratch_for(ctx.renderer)
    from . import scs

    def sampler(product, shaded):
        seen = scs.sample_sequence(ctx.gpu, tables, ctx.scene_gpu.frame_group, scratch.layer_views[0], product,
                                   ctx.width, ctx.height, shaded,
                                   ctx.camera.view_projection(ctx.width, ctx.height) if CULL_ON_CPU else None)
        if seen is not None and CULL_SHADING and CULL_ON_CPU:
            # The product's depth as the sampling passes left it in layer 0 (the depth its shading draws were
            # counted on): _shaded_triangles keeps the triangles that may pass `equal` there.
            product.detail["depth"] = Readback(ctx.gpu).depth(scratch.texture, layer=0)
        return seen

    plan = plan_frame(tables, ctx.camera, ctx.width, ctx.height, ctx.recipe.csg, sampler)
    shared["plan"] = plan
    at = {}  # where the stage's own passes go in each list: after the last one, also for those a deferred wait adds

    def own_pass(name):  # a pass in a submission of the stage's own (scs.discover_sequence), listed and timed
        for names in (ctx.passes, ctx.steps):
            k = at.get(id(names), len(names))
            names.insert(k, name)
            at[id(names)] = k + 1
        return ctx.timer.pass_timestamps(name)

    encode_depth(ctx.gpu, lambda name, att: ctx.begin_render_pass(name, color=False, depth_stencil_attachment=att),
                 tables, ctx.scene_gpu.frame_group, plan, scratch, ctx.depth_attachment, own_pass, ctx.before_submit)
    renderer, scene, camera = ctx.renderer, ctx.scene, ctx.camera
    algorithm = ctx.recipe.csg
    ctx.aov_hooks.append(_aov_hook(tables, plan, scene, camera, algorithm))
    ctx.extra_aovs["csg_depth_complexity"] = lambda: depth_complexity(renderer, scene, camera, algorithm)


def _stage_shade(ctx, shared):
    plan = shared.get("plan")
    if plan is None or not plan.shade_draws:
        return
    tables = scene_tables(ctx.gpu, ctx.scene, ctx.recipe.csg)
    rp = ctx.begin_render_pass("csg shade")
    formats = (ctx.targets.color_format,)
    display = display_constants(ctx.recipe, ctx.targets.color_format)  # a direct frame's display transform, else none
    if ctx.recipe.shading == "unlit":
        encode_shading(ctx.gpu, rp, tables, ctx.scene_gpu, plan, formats, "fs_unlit", constants=display)
    else:
        # The same slot choices the forward pass makes for an object with the primitive's material (providers
        # see the CSG object's index and the part: primitives of one object and material share the choices).
        specs = {}

        def spec_of(record):
            part = tables.parts[record]
            key = (part.index, id(part.material))
            if key not in specs:
                spec = shading_spec(ctx, part.index, part)
                if writes_depth(spec):
                    raise InputError(f"CSG object {part.name!r}: a surface that writes its own depth (distance-map "
                                     "displacement) cannot be a CSG primitive; the CSG passes find depth from the meshes")
                specs[key] = spec[:3] + spec[4:5]
            return specs[key]

        constants = (("LIGHT_COUNT", len(ctx.scene.lights)), ("SHADOWED_LIGHTS", ctx.shadowed_lights)) \
            + light_kind_constants(ctx.scene) + display
        encode_shading(ctx.gpu, rp, tables, ctx.scene_gpu, plan, formats, DEFAULT_ENTRIES[1], spec_of, constants,
                       ((VISIBILITY_LAYOUT, ctx.masks_group()),))
    rp.end()


def _aov_hook(tables, plan, scene, camera, algorithm):
    def hook(renderer, encoder, color_views, depth_view):
        gpu = renderer.gpu
        tables.sync(algorithm)
        sg = renderer.scene_gpu(scene)

        def begin(name, att):
            return encoder.begin_render_pass(color_attachments=[], depth_stencil_attachment=att)

        encode_depth(gpu, begin, tables, sg.frame_group, plan, scratch_for(renderer),
                     lambda: _depth_attachment(depth_view, False))
        rp = encoder.begin_render_pass(
            color_attachments=[{"view": v, "load_op": "load", "store_op": "store"} for v in color_views],
            depth_stencil_attachment=_depth_attachment(depth_view, False, clear_stencil=False))
        encode_shading(gpu, rp, tables, sg, plan, AOV_FORMATS, "fs_aov")
        rp.end()

    return hook


def depth_complexity(renderer, scene, camera, algorithm: str = "auto") -> np.ndarray:
    """H×W float32: how many faces of CSG primitives lie under each pixel (the depth-complexity debug view)."""
    from ...gpu.readback import Readback
    from ...gpu.targets import color_texture

    gpu = renderer.gpu
    tables = scene_tables(gpu, scene, algorithm)
    sg = renderer.scene_gpu(scene)
    sg.sync()
    sg.write_frame(camera, renderer.width, renderer.height)
    target = color_texture(gpu, renderer.width, renderer.height, COUNT_FORMAT, "csg depth complexity")
    encoder = gpu.device.create_command_encoder(label="csg depth complexity")
    rp = encoder.begin_render_pass(color_attachments=[{"view": target.create_view(), "load_op": "clear", "store_op": "store",
                                                       "clear_value": (0, 0, 0, 0)}])
    writer = PassWriter(gpu, rp, tables, sg.frame_group, renderer.width, renderer.height, (COUNT_FORMAT,))
    writer.depth_format = None
    for record in range(len(tables.prims)):
        writer.use(COUNT_FACES, "fs_count")
        writer.draw(record)
    rp.end()
    gpu.queue.submit([encoder.finish()])
    return Readback(gpu).texture(target)[..., 0].copy()


def csg_stages(recipe, scene):
    if not _csg_indices(scene):
        return []
    check_recipe(recipe, scene)
    shared: dict = {}  # this frame's plan, from the depth stage to the shading stage
    return [Stage("csg skip", LIGHT_SPACE - 1, _stage_skip, direct=True),
            Stage("csg", DEPTH, lambda ctx: _stage_depth(ctx, shared), direct=True),
            Stage("csg shade", SHADE, lambda ctx: _stage_shade(ctx, shared), direct=True)]
