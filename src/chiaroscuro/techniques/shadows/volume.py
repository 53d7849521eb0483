"""Stencil shadow volumes: `Recipe(shadows="volumes")` (z-fail with caps, "Carmack's reverse") and
`Recipe(shadows="volumes-zpass")` — Everitt & Kilgard 2002; McGuire, GPU Gems 1 ch. 9; the
lecture's "Shadow volumes I / II"; TECHNIQUES.md §3.

Geometry, per light and caster (in the caster's model space, light L homogeneous):
a triangle with plane P_t = (n, −n·p0) faces the light iff P_t·L > 0; silhouette edges
separate facing and non-facing triangles (the mesh's edge adjacency, `Mesh.edges`).
Front cap = the light-facing triangles as they are; back cap = the others, as they are,
at infinity; side quad for a silhouette edge a -> b (as it runs in its light-facing
triangle) = (b, a, a∞, b∞), with v∞ = (v·L.w − L.xyz, 0).  For a directional light every
v∞ is the same point (McGuire): the sides are triangles (b, a, a∞) and the back cap
vanishes, so it is not drawn.  Silhouettes are found in one of three places
(`Recipe.volume_silhouettes`):
- "cpu": vectorised numpy (`shadow_volume_triangles`), an index list over the caster's
  [N vertices; the same N at infinity], rebuilt only when the light moves in the caster's
  model space (or the mesh changes), never per frame;
- "gpu": the lecture's trick in the vertex shader — four vertices per edge and three per
  triangle, each deciding from the two face planes whether its primitive is on the volume
  and moving it outside the view volume ([2, 0, 0, 1]) when it is not; no CPU work per light,
  but every edge and triangle goes through the vertex pipeline every frame;
- "compute": a compute pass ("shadow volume silhouettes", silhouette.wgsl) appends the same
  triangles as the CPU to an index list with atomics and draws it with draw_indexed_indirect.
All three give the same triangles (the tests compare their stencils bit for bit).  Mirrored
transforms (det < 0) draw the same volume with `front_face="cw"`.

Casters: every drawn object.  A closed mesh gives the volume above.  A *flat* open mesh
(a ground plane, a card: all vertices within 1e-5 × its size of one plane, consistently
wound) is a documented fallback: its volume is the region swept behind it — its triangles
turned towards the light as front cap, the same reversed at infinity as back cap, quads on
its boundary edges.  Any other open or non-manifold mesh raises InputError naming the
technique and the number of open (or non-manifold) edges.  A point or spot light inside a
closed caster would shadow everything outside that caster (the z-fail counts are right:
every ray to the light crosses the caster); that is almost always a misplaced light (a
bulb mesh around it), so it raises InputError rather than silently darkening the scene.
An orthographic camera raises too: its points at infinity do not land on a far plane.

Depth: the volumes need P∞ — with the camera's finite far plane the caps at infinity are
clipped away, and depth clamping (`unclipped_depth`) is not available on lavapipe.  Rather
than changing the frame's camera, this technique renders its own depth pre-pass of every
drawn object into a private depth-stencil target (one per frame target set) with the
camera's view and P∞ with the Everitt–Kilgard epsilon in reversed-Z WebGPU form (`Camera(far=None,
far_epsilon=EPSILON)`: z = ε + (1 − ε)·n/d, so w = 0 lands at ε, not on the clip
plane).  Rows x, y and w of P∞ are the camera's own (jitter included), so the pre-pass
covers exactly the pixels the forward pass shades and keeps the nearest surface (depth is
monotone in distance in both); and because every vertex of the depth pass, the caps and the
sides goes through one WGSL function (`volume_clip`, @invariant), a front-cap fragment has
bit for bit the depth of the caster's surface: `nearer` fails on it, so z-fail counts it as
behind, and lit caster surfaces get count 0.  The camera's own depth-stencil is not touched
(the forward pass needs no `equal` pre-pass for this technique).

Passes (state table below, bgfx `s_renderStates` style):
1. "shadow volume depth": private P∞ depth of every drawn object (VOLUME_DEPTH).
   (With "compute" silhouettes, each light's "shadow volume silhouettes" compute pass first.)
2. per volume light, "shadow volumes": stencil cleared, caps + sides of every caster in ONE
   pass with two-sided stencil and wrap arithmetic (SHADOW_VOLUME_ZFAIL: front faces
   decrement-wrap, back faces increment-wrap on depth fail; SHADOW_VOLUME_ZPASS: front
   increment-wrap, back decrement-wrap on depth pass, no caps — wrong when the near plane
   cuts a volume, i.e. the eye is in a shadow).  The stencil is then the number of volumes
   containing the visible point.
3. per volume light, "shadow volume mask": a full-screen triangle where the stencil is not 0
   writes 0 into that light's visibility mask (`ctx.visibility_layer(i)`, cleared to 1)
   (SHADOW_VOLUME_MASK).
The lecture adds one lit pass per light where stencil == 0 on top of an ambient pass;
here the single forward pass adds ambient + Σ_i light_i × mask_i instead — the same sum,
with one geometry pass for shading.

Fills: the visibility masks of the volume lights; Frame.aov("shadow_volume_count"), the
stencil count (uint8, wrap arithmetic: 255 = −1) of the lowest-numbered volume light
(lights are processed in reverse order so that its count is what the stencil holds at the
end).  Destroys nothing of the camera's targets.  Objects in `ctx.skip_objects` (drawn by
another technique) neither cast nor receive — except CSG objects (obj.csg), which cast and
receive by their exact solid (`render.scene_gpu.caster_mesh`, the Boolean mesh computed once
per edit of the tree): it goes into the private depth pre-pass and its volume is built from it,
so the CSG surfaces the camera sees (image-space, equal to it away from silhouettes) are counted.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from ... import math3d
from ...errors import ChiaroscuroError, InputError
from ...reference import checks
from ...gpu.flags import BU, SS
from ...gpu.pipelines import MESH_POSITION_ONLY, VertexLayout, bind_group_layout, compute_pipeline, render_pipeline
from ...gpu.state import CLEAR_DEPTH, ColorMask, Cull, Depth, PassState, Stencil, StencilFace
from ...gpu.targets import depth_stencil_texture
from ...render import uniforms
from ...render.context import VISIBILITY, VISIBILITY_FORMAT, Stage
from ...render.recipe import Recipe
from ...render.registry import Card
from ...render.renderer import Renderer, wound
from ...render.scene_gpu import FRAME_LAYOUT, OBJECT_LAYOUT, caster_mesh
from ...scene.camera import Camera
from ...scene.demos import Demo, checker_texture
from ...scene.lights import DirectionalLight, PointLight
from ...scene.material import Material
from ...scene.mesh import Mesh
from ...scene.scene import Scene

SHADER = "techniques/shadows/volume.wgsl"
#: The compute pass that builds the volume's index list (volume_silhouettes="compute").
COMPUTE_SHADER = "techniques/shadows/silhouette.wgsl"
#: Everitt & Kilgard's round-off nudge: points at infinity land at depth EPSILON (reversed-Z), inside the depth
#: range and still behind every finite point (their depth is EPSILON + (1 − EPSILON)·n/d).
EPSILON = 2.4e-7
#: A mesh is flat (a sheet caster) when its vertices lie within this fraction of its size of one plane.
FLATNESS = 1e-5
#: Recipe shadow technique name -> stencil counting variant.
VARIANTS = {"volumes": "zfail", "volumes-zpass": "zpass"}
#: Name of the stencil-count debug view in Frame.aov.
COUNT_AOV = "shadow_volume_count"

RECORD_STRIDE = 256
#: One VolumeLight record per (light, object), bound with a dynamic offset.
LIGHT_LAYOUT = ((0, SS.VERTEX | SS.COMPUTE, "uniform", True),)
#: GPU silhouettes: a caster's positions, faces, face planes and edges (read in the vertex shader).
SILHOUETTE_LAYOUT = tuple((k, SS.VERTEX, "read-only-storage", False) for k in range(4))
#: CPU silhouettes: [N vertices (w = 1); the same N at infinity (w = 0)], indexed per light.
VOLUME_VERTEX = VertexLayout(16, ((0, "float32x4", 0),))
#: Compute silhouettes: a caster's faces, planes, edges and counts; the indirect draw's arguments and indices.
COMPUTE_MESH_LAYOUT = tuple((k, SS.COMPUTE, "read-only-storage", False) for k in range(3)) + \
    ((3, SS.COMPUTE, "uniform", False),)
COMPUTE_OUTPUT_LAYOUT = ((0, SS.COMPUTE, "storage", False), (1, SS.COMPUTE, "storage", False))
WORKGROUP = 64
NO_FACE = 0xFFFFFFFF

# -- pass states (bgfx s_renderStates style) ---------------------------------------------------
#: The technique's own P∞ depth pre-pass: nearest surface, depth only, culled like the forward pass
#: (closed single-sided meshes cull back faces) so it keeps the surface the forward pass shades.
VOLUME_DEPTH = PassState(depth=Depth("nearer", write=True), cull=Cull.BACK, color_mask=ColorMask.NONE)
VOLUME_DEPTH_TWO_SIDED = PassState(depth=Depth("nearer", write=True), cull=Cull.NONE, color_mask=ColorMask.NONE)
#: z-fail ("Carmack's reverse"): count the volume faces BEHIND the visible surface, both windings in one
#: pass (cull none), front decrement-wrap / back increment-wrap on depth fail; depth tested, never written.
SHADOW_VOLUME_ZFAIL = PassState(
    depth=Depth("nearer", write=False),
    stencil=Stencil(front=StencilFace(depth_fail="decrement-wrap"), back=StencilFace(depth_fail="increment-wrap")),
    cull=Cull.NONE, color_mask=ColorMask.NONE)
#: z-pass: count the faces IN FRONT of the visible surface, front increment-wrap / back decrement-wrap on pass.
SHADOW_VOLUME_ZPASS = PassState(
    depth=Depth("nearer", write=False),
    stencil=Stencil(front=StencilFace(pass_op="increment-wrap"), back=StencilFace(pass_op="decrement-wrap")),
    cull=Cull.NONE, color_mask=ColorMask.NONE)
#: Mirrored objects (det < 0): the same volumes with their winding read the other way round.
VOLUME_STATES = {
    ("zfail", False): SHADOW_VOLUME_ZFAIL, ("zfail", True): replace(SHADOW_VOLUME_ZFAIL, front_face="cw"),
    ("zpass", False): SHADOW_VOLUME_ZPASS, ("zpass", True): replace(SHADOW_VOLUME_ZPASS, front_face="cw"),
}
#: The light's mask: full screen, no depth, only where the count is not 0 (ref 0), stencil kept; writes 0.
SHADOW_VOLUME_MASK = PassState(depth=None, stencil=Stencil.both(StencilFace("not-equal"), write_mask=0), cull=Cull.NONE)


# -- caster topology (CPU, cached on the immutable Mesh) ----------------------------------------
@dataclass(frozen=True, eq=False)
class CasterTopology:
    """What a mesh's shadow volume is built from (model space)."""

    sheet: bool  # a flat open mesh (see the module docstring)
    positions: np.ndarray  # N×3 float32, bit-identical to the render positions
    faces: np.ndarray  # M×3 int64
    planes: np.ndarray  # M×4 float32 (unit n, −n·p0); a sheet's faces all carry the sheet's plane
    edge_vertices: np.ndarray  # E×2 (a, b) as the edge runs in face f0
    edge_faces: np.ndarray  # E×2 (f0, f1), f1 = −1 on a sheet's boundary
    bounds: np.ndarray  # 2×3


def _sheet_plane(mesh):
    """(unit normal, point) when the mesh is flat and consistently wound, else None."""
    v = np.asarray(mesh.vertices, np.float64)
    areas = np.asarray(mesh.face_areas)
    normal = (np.asarray(mesh.face_normals) * areas[:, None]).sum(axis=0)
    length = np.linalg.norm(normal)
    if length == 0.0:
        return None
    normal /= length
    centre = v.mean(axis=0)
    if np.abs((v - centre) @ normal).max() > FLATNESS * max(mesh.scale, 1e-30):
        return None
    real = areas > 0
    if np.any(np.asarray(mesh.face_normals)[real] @ normal < 1.0 - 1e-6):
        return None
    return normal, centre


def caster_topology(mesh, what: str = "mesh") -> CasterTopology:
    """The mesh's volume topology; InputError for meshes that cannot bound a shadow volume."""
    store = mesh.__dict__.setdefault("_shadow_volume_topology", {})
    if "topology" not in store:
        edges = mesh.edges
        sheet_plane = None
        if not mesh.is_closed:
            sheet_plane = _sheet_plane(mesh) if edges.nonmanifold_edge_count == 0 else None
            if sheet_plane is None:
                store["topology"] = None
                store["error"] = (edges.open_edge_count, edges.nonmanifold_edge_count)
        if "error" not in store:
            positions = np.asarray(mesh.vertices, np.float64)
            faces = np.asarray(mesh.faces, np.int64)
            if sheet_plane is not None:
                normal, centre = sheet_plane
                planes = np.tile(np.append(normal, -normal @ centre), (len(faces), 1))
            else:
                normals = np.asarray(mesh.face_normals, np.float64)
                planes = np.concatenate([normals, -np.einsum("ij,ij->i", normals, positions[faces[:, 0]])[:, None]], 1)
            store["topology"] = CasterTopology(
                sheet=sheet_plane is not None,
                positions=positions.astype(np.float32),
                faces=faces,
                planes=planes.astype(np.float32),
                edge_vertices=np.asarray(edges.vertices, np.int64),
                edge_faces=np.asarray(edges.faces, np.int64),
                bounds=np.asarray(mesh.bounds, np.float64),
            )
    topology = store["topology"]
    if topology is None:
        open_edges, nonmanifold = store["error"]
        if open_edges:
            problem = f"{open_edges} open edge{'s' if open_edges != 1 else ''}"
        else:
            problem = f"{nonmanifold} non-manifold edge{'s' if nonmanifold != 1 else ''}"
        raise InputError(
            f"shadow volumes (shadows='volumes' / 'volumes-zpass') need closed meshes (or flat open ones): "
            f"{what!r} has {problem}; close the mesh (e.g. trimesh.repair.fill_holes) or give the lights "
            f"another shadow technique")
    return topology


def object_light(light, transform) -> np.ndarray:
    """The light in an object's model space, homogeneous (xyz, 1) or (−direction, 0), float32."""
    transform = np.asarray(transform, np.float64)
    if isinstance(light, DirectionalLight):
        world = np.append(-np.asarray(light.direction, np.float64), 0.0)
    else:
        world = np.append(np.asarray(light.position, np.float64), 1.0)
    local = np.linalg.solve(transform, world)
    if world[3] == 0.0:
        local[3] = 0.0
    else:
        local /= local[3]
    return local.astype(np.float32)


def light_side(topology: CasterTopology, light_object) -> np.ndarray:
    """P_t · L per triangle (float32, the shader's formula): > 0 where the triangle faces the light."""
    pl = topology.planes
    L = np.asarray(light_object, np.float32)
    return (pl[:, 0] * L[0] + pl[:, 1] * L[1] + pl[:, 2] * L[2]) + pl[:, 3] * L[3]


def silhouette_edges(topology: CasterTopology, light_object) -> np.ndarray:
    """K×2 vertex pairs (p, q): each silhouette edge as the side quad (p, q, q∞, p∞) starts,
    i.e. against its direction in the light-facing triangle."""
    s = light_side(topology, light_object)
    facing = s > 0
    a, b = topology.edge_vertices[:, 0], topology.edge_vertices[:, 1]
    f0, f1 = topology.edge_faces[:, 0], topology.edge_faces[:, 1]
    facing0 = facing[f0]
    boundary = f1 < 0
    facing1 = np.where(boundary, ~facing0, facing[np.maximum(f1, 0)])
    on = (facing0 != facing1) & ~(boundary & (s[f0] == 0))
    p = np.where(facing0, b, a)[on]
    q = np.where(facing0, a, b)[on]
    return np.stack([p, q], axis=1)


def shadow_volume_triangles(topology: CasterTopology, light_object, zpass: bool = False) -> np.ndarray:
    """K×3 vertex indices of the volume's triangles; index v + N is vertex v at infinity.

    z-fail: front cap, back cap (not for directional lights: it collapses to a point) and sides;
    z-pass: sides only.
    """
    n = len(topology.positions)
    directional = float(light_object[3]) == 0.0
    p, q = silhouette_edges(topology, light_object).T
    sides = [np.stack([p, q, q + n], 1)]
    if not directional:
        sides.append(np.stack([p, q + n, p + n], 1))
    if zpass:
        return np.concatenate(sides).astype(np.int64)
    s = light_side(topology, light_object)
    faces = topology.faces
    if topology.sheet:
        front = faces[s != 0].copy()
        away = s[s != 0] < 0
        front[away] = front[away][:, ::-1]
        back = front[:, ::-1] + n
    else:
        front = faces[s > 0]
        back = faces[~(s > 0)] + n
    parts = [front] + ([] if directional else [back]) + sides
    return np.concatenate(parts).astype(np.int64)


def light_inside(topology: CasterTopology, light_object) -> bool:
    """Whether a point light (model space) is inside a closed caster: generalised winding number > 1/2
    (Van Oosterom & Strackee solid angles), after a bounding-box test."""
    if topology.sheet or float(light_object[3]) == 0.0:
        return False
    point = np.asarray(light_object[:3], np.float64)
    lo, hi = topology.bounds
    if np.any(point < lo) or np.any(point > hi):
        return False
    corners = topology.positions.astype(np.float64)[topology.faces] - point
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    den = la * lb * lc + np.einsum("ij,ij->i", a, b) * lc + np.einsum("ij,ij->i", b, c) * la \
        + np.einsum("ij,ij->i", c, a) * lb
    winding = np.arctan2(det, den).sum() / (2.0 * np.pi)
    return abs(winding) > 0.5


# -- GPU data ------------------------------------------------------------------------------------
class _MeshVolumeGpu:
    """Per mesh and device: the CPU path's vertex buffer and the GPU path's storage buffers."""

    def __init__(self, gpu, topology: CasterTopology):
        device = gpu.device
        n = len(topology.positions)
        vertices = np.zeros((2 * n, 4), np.float32)
        vertices[:n, :3] = topology.positions
        vertices[:n, 3] = 1.0
        vertices[n:, :3] = topology.positions
        self.vertex_buffer = gpu.buffer(vertices, BU.VERTEX)
        faces = np.zeros((len(topology.faces), 4), np.uint32)
        faces[:, :3] = topology.faces
        edges = np.zeros((len(topology.edge_vertices), 4), np.uint32)
        edges[:, :2] = topology.edge_vertices
        edges[:, 2:] = np.where(topology.edge_faces < 0, NO_FACE, topology.edge_faces)
        buffers = [gpu.buffer(a, BU.STORAGE)
                   for a in (vertices[:n], faces, topology.planes, edges)]
        self.storage = buffers
        self.group = device.create_bind_group(
            layout=bind_group_layout(gpu, SILHOUETTE_LAYOUT),
            entries=[{"binding": k, "resource": {"buffer": b, "offset": 0, "size": b.size}} for k, b in enumerate(buffers)])
        self.face_count = len(topology.faces)
        self.edge_count = len(topology.edge_vertices)
        self.sheet = topology.sheet
        counts = np.array([n, self.face_count, self.edge_count, int(topology.sheet)], np.uint32)
        self.counts = gpu.buffer(counts, BU.UNIFORM)
        self.compute_group = device.create_bind_group(
            layout=bind_group_layout(gpu, COMPUTE_MESH_LAYOUT),
            entries=[{"binding": k, "resource": {"buffer": b, "offset": 0, "size": b.size}}
                     for k, b in enumerate(buffers[1:] + [self.counts])])
        # Most indices the compute pass can append: caps (both, for a sheet) and a quad per edge.
        self.index_capacity = 3 * self.face_count * (2 if topology.sheet else 1) + 6 * self.edge_count


def _mesh_gpu(gpu, mesh, topology) -> _MeshVolumeGpu:
    store = mesh.__dict__.setdefault("_shadow_volume_gpu", {})
    g = store.get(id(gpu))
    if g is None:
        g = store[id(gpu)] = _MeshVolumeGpu(gpu, topology)
    return g


def _edge_indices(gpu, edge_count: int, directional: bool):
    """Shared index buffer: per edge 4e + (0 1 2, 0 2 3) — or (0 1 2) for a directional light's triangle."""
    cache = gpu.cache("shadow_volumes")
    key = "edge_triangles" if directional else "edge_quads"
    have = cache.get(key)
    if have is None or have[1] < edge_count:
        count = max(edge_count, 1024, 2 * (have[1] if have else 0))
        pattern = np.array([0, 1, 2] if directional else [0, 1, 2, 0, 2, 3], np.uint32)
        indices = (4 * np.arange(count, dtype=np.uint32)[:, None] + pattern[None, :]).ravel()
        have = cache[key] = (gpu.buffer(indices, BU.INDEX), count)
    return have[0]


class _SceneVolumes:
    """Per scene and renderer: P∞ frame uniforms, light records, CPU index buffers, recorded bundles."""

    def __init__(self, gpu):
        self.gpu = gpu
        self.frame_buffer = gpu.device.create_buffer(size=uniforms.FRAME_DTYPE.itemsize, usage=BU.UNIFORM | BU.COPY_DST)
        self.frame_group = gpu.device.create_bind_group(
            layout=bind_group_layout(gpu, FRAME_LAYOUT),
            entries=[{"binding": 0, "resource": {"buffer": self.frame_buffer, "offset": 0, "size": self.frame_buffer.size}}])
        self.light_buffer = None
        self.light_group = None
        self.light_key = None
        self.object_lights: dict = {}  # (light, object) -> model-space light, float32 (4,)
        self.inside_checked: dict = {}  # (light, object) -> key checked
        self.indices: dict = {}  # (light, object) -> [key, buffer, count]
        self.compute_outputs: dict = {}  # (light, object) -> (mesh data, draw arguments, indices, bind group)
        self.bundles: dict = {}  # (kind, light) -> (key, bundle)

    def write_frame(self, camera, width, height, scene):
        infinite = replace(camera, far=None, far_epsilon=EPSILON)
        self.gpu.queue.write_buffer(self.frame_buffer, 0, uniforms.pack_frame(infinite, width, height, scene).tobytes())

    def update_lights(self, scene):
        key = (scene.version, len(scene.objects), len(scene.lights))
        if key == self.light_key:
            return
        n_obj, n_light = max(1, len(scene.objects)), max(1, len(scene.lights))
        records = np.zeros((n_light * n_obj, RECORD_STRIDE // 4), np.float32)
        self.object_lights = {}
        for i, light in enumerate(scene.lights):
            for j, obj in enumerate(scene.objects):
                local = object_light(light, obj.transform)
                self.object_lights[(i, j)] = local
                records[i * n_obj + j, :4] = local
        size = records.nbytes
        if self.light_buffer is None or self.light_buffer.size < size:
            self.light_buffer = self.gpu.device.create_buffer(size=size, usage=BU.UNIFORM | BU.COPY_DST)
            self.light_group = self.gpu.device.create_bind_group(
                layout=bind_group_layout(self.gpu, LIGHT_LAYOUT),
                entries=[{"binding": 0, "resource": {"buffer": self.light_buffer, "offset": 0, "size": 16}}])
        self.gpu.queue.write_buffer(self.light_buffer, 0, records.tobytes())
        self.light_stride_objects = n_obj
        self.light_key = key

    def record_offset(self, light_index, object_index) -> int:
        return (light_index * self.light_stride_objects + object_index) * RECORD_STRIDE

    def cpu_indices(self, light_index, object_index, topology, zpass):
        """(index buffer, count) of one caster's volume for one light, rebuilt only when the light moves
        in the caster's model space (or the mesh changes)."""
        local = self.object_lights[(light_index, object_index)]
        key = (topology, local.tobytes(), zpass)
        slot = self.indices.get((light_index, object_index))
        if slot is not None and slot[0] == key:
            return slot[1], slot[2]
        triangles = shadow_volume_triangles(topology, local, zpass).astype(np.uint32).ravel()
        data = triangles.tobytes() if len(triangles) else b"\0\0\0\0"
        size = (len(data) + 3) // 4 * 4
        buffer = slot[1] if slot is not None and slot[1].size >= size else None
        if buffer is None:
            buffer = self.gpu.device.create_buffer(size=max(size, 256), usage=BU.INDEX | BU.COPY_DST)
        self.gpu.queue.write_buffer(buffer, 0, data)
        self.indices[(light_index, object_index)] = [key, buffer, len(triangles)]
        return buffer, len(triangles)


    def compute_output(self, light_index, object_index, mesh_gpu):
        """The indirect-draw arguments and index list the compute pass fills for one (light, caster)."""
        have = self.compute_outputs.get((light_index, object_index))
        if have is not None and have[0] is mesh_gpu:
            return have
        device = self.gpu.device
        # (index_count, instance_count = 1, first_index, base_vertex, first_instance)
        args = self.gpu.buffer(np.array([0, 1, 0, 0, 0], np.uint32), BU.STORAGE | BU.INDIRECT | BU.COPY_DST | BU.COPY_SRC)
        indices = device.create_buffer(size=4 * max(mesh_gpu.index_capacity, 1), usage=BU.STORAGE | BU.INDEX)
        group = device.create_bind_group(layout=bind_group_layout(self.gpu, COMPUTE_OUTPUT_LAYOUT), entries=[
            {"binding": 0, "resource": {"buffer": args, "offset": 0, "size": args.size}},
            {"binding": 1, "resource": {"buffer": indices, "offset": 0, "size": indices.size}}])
        have = self.compute_outputs[(light_index, object_index)] = (mesh_gpu, args, indices, group)
        return have


def _scene_state(ctx) -> _SceneVolumes:
    sg = ctx.scene_gpu
    state = sg.__dict__.get("_shadow_volumes")
    if state is None:
        state = sg.__dict__["_shadow_volumes"] = _SceneVolumes(ctx.gpu)
    return state


def _private_depth(ctx):
    """The technique's P∞ depth-stencil, one per frame target set: [texture, view, generation]."""
    entry = ctx.targets.__dict__.get("_shadow_volume_depth")
    if entry is None:
        texture = depth_stencil_texture(ctx.gpu, ctx.targets.width, ctx.targets.height, "shadow volume depth-stencil")
        entry = ctx.targets.__dict__["_shadow_volume_depth"] = [texture, texture.create_view(), 0]
    entry[2] += 1
    return entry


# -- the stage -------------------------------------------------------------------------------------
def volume_lights(recipe, scene) -> list[int]:
    """Indices of the lights whose technique is a shadow-volume variant."""
    return [i for i in range(len(scene.lights)) if recipe.shadow_technique(i) in VARIANTS]


def volume_casters(scene, skip_objects) -> tuple:
    """Indices of the objects that cast and receive: all but the skipped ones, CSG objects included (by
    their exact solid, skipped only by the camera passes) unless that solid is empty."""
    return tuple(j for j, obj in enumerate(scene.objects)
                 if (j not in skip_objects or obj.csg is not None) and caster_mesh(obj) is not None)


def _depth_bundle(ctx, state, objects):
    sg, gpu = ctx.scene_gpu, ctx.gpu
    fmt = gpu.depth_stencil_format
    key = (sg.structure_version, objects, id(sg.object_groups[0]) if objects else 0)
    have = state.bundles.get(("depth",))
    if have is not None and have[0] == key:
        return have[1]
    enc = gpu.device.create_render_bundle_encoder(color_formats=[], depth_stencil_format=fmt)
    enc.set_bind_group(0, state.frame_group)
    for j in objects:
        obj = ctx.scene.objects[j]
        mesh = caster_mesh(obj)
        pass_state = wound(VOLUME_DEPTH if (mesh.is_closed and not obj.material.two_sided) else VOLUME_DEPTH_TWO_SIDED, obj)
        enc.set_pipeline(render_pipeline(gpu, SHADER, pass_state, (), fmt, (FRAME_LAYOUT, OBJECT_LAYOUT),
                                         vertex_layouts=(MESH_POSITION_ONLY,), vertex_entry="vs_depth", fragment_entry=None))
        mesh = sg.caster_mesh(j)
        enc.set_bind_group(1, sg.object_groups[j], [j * sg.stride])
        enc.set_vertex_buffer(0, mesh.vertex_buffer)
        enc.set_index_buffer(mesh.index_buffer, "uint32")
        enc.draw_indexed(mesh.index_count)
    bundle = enc.finish()
    state.bundles[("depth",)] = (key, bundle)
    return bundle


def _volume_bundle(ctx, state, light_index, variant, objects):
    """Caps and sides of every caster for one light, recorded once per (structure, silhouettes)."""
    sg, gpu, scene = ctx.scene_gpu, ctx.gpu, ctx.scene
    fmt = gpu.depth_stencil_format
    light = scene.lights[light_index]
    directional = isinstance(light, DirectionalLight)
    path = ctx.recipe.volume_silhouettes
    zpass = variant == "zpass"
    draws = []  # (object, topology, mesh data, index buffer, index count or indirect-argument buffer)
    for j in objects:
        obj = scene.objects[j]
        mesh = caster_mesh(obj)
        topology = caster_topology(mesh, obj.name)
        mesh_gpu = _mesh_gpu(gpu, mesh, topology)
        if path == "gpu":
            draws.append((j, topology, mesh_gpu, None, None))
        elif path == "compute":
            _, args, indices, _ = state.compute_output(light_index, j, mesh_gpu)
            draws.append((j, topology, mesh_gpu, indices, args))
        else:
            buffer, count = state.cpu_indices(light_index, j, topology, zpass)
            if count:
                draws.append((j, topology, mesh_gpu, buffer, count))
    key = (sg.structure_version, objects, variant, path, directional, id(state.light_group),
           tuple((j, id(buf), count if isinstance(count, int) else id(count)) for j, _, _, buf, count in draws))
    have = state.bundles.get(("volume", light_index))
    if have is not None and have[0] == key:
        return have[1]
    enc = gpu.device.create_render_bundle_encoder(color_formats=[], depth_stencil_format=fmt)
    enc.set_bind_group(0, state.frame_group)
    layouts = (FRAME_LAYOUT, OBJECT_LAYOUT, LIGHT_LAYOUT)
    for j, topology, mesh_gpu, buffer, count in draws:
        obj = scene.objects[j]
        pass_state = VOLUME_STATES[(variant, obj.mirrored)]
        enc.set_bind_group(1, sg.object_groups[j], [j * sg.stride])
        enc.set_bind_group(2, state.light_group, [state.record_offset(light_index, j)])
        if path != "gpu":
            enc.set_pipeline(render_pipeline(gpu, SHADER, pass_state, (), fmt, layouts, vertex_layouts=(VOLUME_VERTEX,),
                                             vertex_entry="vs_volume", fragment_entry=None))
            enc.set_vertex_buffer(0, mesh_gpu.vertex_buffer)
            enc.set_index_buffer(buffer, "uint32")
            if path == "compute":
                enc.draw_indexed_indirect(count, 0)
            else:
                enc.draw_indexed(count)
            continue
        constants = (("SHEET", 1 if topology.sheet else 0),)
        enc.set_bind_group(3, mesh_gpu.group)
        if not zpass:
            enc.set_pipeline(render_pipeline(gpu, SHADER, pass_state, (), fmt, layouts + (SILHOUETTE_LAYOUT,),
                                             vertex_layouts=(), vertex_entry="vs_cap", fragment_entry=None,
                                             constants=constants))
            enc.draw(3 * mesh_gpu.face_count, 2 if (topology.sheet and not directional) else 1)
        enc.set_pipeline(render_pipeline(gpu, SHADER, pass_state, (), fmt, layouts + (SILHOUETTE_LAYOUT,),
                                         vertex_layouts=(), vertex_entry="vs_silhouette", fragment_entry=None,
                                         constants=constants))
        enc.set_index_buffer(_edge_indices(gpu, mesh_gpu.edge_count, directional), "uint32")
        enc.draw_indexed((3 if directional else 6) * mesh_gpu.edge_count)
    bundle = enc.finish()
    state.bundles[("volume", light_index)] = (key, bundle)
    return bundle


def _dispatch(cp, items: int):
    groups = max(1, -(-items // WORKGROUP))
    x = min(groups, 65535)
    cp.dispatch_workgroups(x, -(-groups // x), 1)


def _silhouette_work(gpu, state, scene, light_index, objects, encoder):
    """(object, mesh data, output group) per caster, each indirect count cleared to 0 on `encoder`."""
    work = []
    for j in objects:
        obj = scene.objects[j]
        mesh = caster_mesh(obj)
        mesh_gpu = _mesh_gpu(gpu, mesh, caster_topology(mesh, obj.name))
        _, args, _, group = state.compute_output(light_index, j, mesh_gpu)
        encoder.clear_buffer(args, 0, 4)  # index_count = 0
        work.append((j, mesh_gpu, group))
    return work


def _record_silhouette_dispatches(gpu, cp, state, light_index, variant, work):
    layouts = (LIGHT_LAYOUT, COMPUTE_MESH_LAYOUT, COMPUTE_OUTPUT_LAYOUT)
    caps = compute_pipeline(gpu, COMPUTE_SHADER, "build_caps", layouts)
    sides = compute_pipeline(gpu, COMPUTE_SHADER, "build_sides", layouts)
    for j, mesh_gpu, group in work:
        cp.set_bind_group(0, state.light_group, [state.record_offset(light_index, j)])
        cp.set_bind_group(1, mesh_gpu.compute_group)
        cp.set_bind_group(2, group)
        if variant == "zfail":
            cp.set_pipeline(caps)
            _dispatch(cp, mesh_gpu.face_count)
        cp.set_pipeline(sides)
        _dispatch(cp, mesh_gpu.edge_count)


def _encode_compute_silhouettes(ctx, state, light_index, variant, objects):
    """Compute pass "shadow volume silhouettes": every caster's index list and indirect count for one light."""
    work = _silhouette_work(ctx.gpu, state, ctx.scene, light_index, objects, ctx.encoder)
    cp = ctx.begin_compute_pass("shadow volume silhouettes")
    _record_silhouette_dispatches(ctx.gpu, cp, state, light_index, variant, work)
    cp.end()


def _check_light_outside(state, scene, light_index, objects):
    light = scene.lights[light_index]
    if isinstance(light, DirectionalLight):
        return
    for j in objects:
        obj = scene.objects[j]
        topology = caster_topology(caster_mesh(obj), obj.name)
        local = state.object_lights[(light_index, j)]
        key = (topology, local.tobytes())
        if state.inside_checked.get((light_index, j)) == key:
            continue
        if light_inside(topology, local):
            raise InputError(
                f"shadow volumes: light {light_index} at {tuple(round(x, 4) for x in light.position)} is inside the "
                f"closed mesh of {obj.name!r}, so it would shadow everything outside it; move the light out of "
                f"the mesh or give that light another shadow technique (Recipe(shadows=(...)) per light)")
        state.inside_checked[(light_index, j)] = key


def _encode(ctx):
    scene, recipe, gpu = ctx.scene, ctx.recipe, ctx.gpu
    if ctx.camera.orthographic:
        raise InputError("shadow volumes need a perspective camera (their caps at infinity need the infinite "
                         "far plane); use shadows='map' with an orthographic camera")
    lights = volume_lights(recipe, scene)
    state = _scene_state(ctx)
    state.write_frame(ctx.camera, ctx.width, ctx.height, scene)
    state.update_lights(scene)
    objects = volume_casters(scene, ctx.skip_objects)
    for i in lights:
        _check_light_outside(state, scene, i, objects)
    texture, view, generation = entry = _private_depth(ctx)
    fmt = gpu.depth_stencil_format

    rp = ctx.begin_render_pass("shadow volume depth", color_attachments=[], depth_stencil_attachment={
        "view": view, "depth_load_op": "clear", "depth_store_op": "store", "depth_clear_value": CLEAR_DEPTH,
        "stencil_load_op": "clear", "stencil_store_op": "store", "stencil_clear_value": 0})
    if objects:
        rp.execute_bundles([_depth_bundle(ctx, state, objects)])
    rp.end()

    mask_pipeline = render_pipeline(gpu, SHADER, SHADOW_VOLUME_MASK, (VISIBILITY_FORMAT,), fmt, (),
                                    vertex_layouts=(), vertex_entry="vs_fullscreen", fragment_entry="fs_shadowed")
    # Reverse order: the lowest-numbered volume light's count is what the stencil holds at the end.
    for i in reversed(lights):
        variant = VARIANTS[recipe.shadow_technique(i)]
        if recipe.volume_silhouettes == "compute" and objects:
            _encode_compute_silhouettes(ctx, state, i, variant, objects)
        rp = ctx.begin_render_pass("shadow volumes", color_attachments=[], depth_stencil_attachment={
            "view": view, "depth_load_op": "load", "depth_store_op": "store",
            "stencil_load_op": "clear", "stencil_store_op": "store", "stencil_clear_value": 0})
        if objects:
            rp.execute_bundles([_volume_bundle(ctx, state, i, variant, objects)])
        rp.end()
        rp = ctx.begin_render_pass("shadow volume mask", color_attachments=[ctx.visibility_layer(i)],
                                   depth_stencil_attachment={
                                       "view": view, "depth_load_op": "load", "depth_store_op": "store",
                                       "stencil_load_op": "load", "stencil_store_op": "store"})
        rp.set_pipeline(mask_pipeline)
        rp.set_stencil_reference(0)
        rp.draw(3)
        rp.end()

    def stencil_count():
        if entry[2] != generation:
            raise ChiaroscuroError(f"{COUNT_AOV}: a later frame has reused this frame's targets; read the AOV "
                                   f"before rendering two more frames")
        return ctx.read_stencil(texture)

    if lights:
        ctx.extra_aovs[COUNT_AOV] = stencil_count


def provider(recipe, scene):
    if not volume_lights(recipe, scene):
        return []
    for j in volume_casters(scene, ()):  # InputError before any GPU work
        caster_topology(caster_mesh(scene.objects[j]), scene.objects[j].name)
    return [Stage("shadow volumes", VISIBILITY, _encode, direct=True)]


# -- bench, gallery, demo ----------------------------------------------------------------------------
def count_view(frame) -> np.ndarray:
    """The stencil-count debug view: 0 grey, 1 blue, 2 green, 3 yellow, 4+ red, wrapped negatives magenta,
    over a faint copy of the frame's luminance; background black."""
    count = frame.aov(COUNT_AOV).astype(np.int8).astype(np.int64)
    palette = np.array([[0.45, 0.45, 0.45], [0.2, 0.4, 1.0], [0.2, 0.85, 0.3], [1.0, 0.85, 0.1], [1.0, 0.2, 0.15],
                        [1.0, 0.1, 0.9]])
    colour = palette[np.where(count < 0, 5, np.minimum(count, 4))]
    luma = (frame.image_array()[..., :3].astype(np.float64) / 255.0).mean(axis=-1, keepdims=True)
    return np.where(frame.coverage[..., None], 0.7 * colour + 0.3 * luma, 0.0)


def eye_in_shadow_scene() -> Scene:
    scene = Scene(background=(0.03, 0.035, 0.05), ambient=(0.12, 0.12, 0.14))
    scene.add(Mesh.plane((16, 16), (4, 4), name="ground"),
              material=Material(diffuse=(0.9, 0.9, 0.9), texture=checker_texture(256, 16), specular=(0.05, 0.05, 0.05)))
    scene.add(Mesh.box((3.2, 0.2, 3.2), name="slab"), material=Material(diffuse=(0.75, 0.6, 0.4)),
              transform=math3d.translate((0.0, 2.6, 0.0)))
    for k, (x, z) in enumerate(((2.6, 3.2), (4.4, 1.6), (1.2, 4.6))):
        scene.add(Mesh.cylinder(0.25, 1.4, 32, name=f"post {k}"), material=Material(diffuse=(0.3, 0.55, 0.8), specular=(0.3, 0.3, 0.3)),
                  transform=math3d.translate((x, 0.7, z)))
    scene.add_light(PointLight(position=(0.2, 6.5, 0.1), intensity=1.2, attenuation=(1, 0.02, 0.01)))
    scene.camera = Camera.look_at(eye=(0.3, 1.3, 0.2), target=(3.0, 0.2, 2.8), fov_y=70.0, near=0.1, far=100.0)
    return scene


@lru_cache(maxsize=None)
def bench_silhouette_extraction(segments: int = 1000, sides: int = 50, repeats: int = 10) -> dict:
    """CPU vs GPU silhouette extraction for a (segments × sides × 2 =) 100k-triangle torus knot, point light.

    - cpu_ms: numpy facing test, silhouette edges, z-fail index list and its upload (wall ms; the light
      moves every time, so nothing is cached);
    - compute_ms: the compute pass building the same index list (wall ms per build: `repeats` builds in
      one submission, waited for by reading the count back);
    - gpu_pass_ms / indexed_pass_ms: the "shadow volumes" pass (GPU timestamps, 64×64, so its few
      fragments cost next to nothing) with the vertex-shader trick deciding every edge and triangle,
      and the same pass drawing a prebuilt index list; the difference is the trick's per-frame work.
    """
    knot = Mesh.torus_knot(2, 3, radius=1.0, tube=0.3, segments=segments, sides=sides, name="torus knot")
    topology = caster_topology(knot)
    scene = Scene()
    scene.add(knot)
    scene.add_light(PointLight(position=(2.0, 3.0, 1.5)))
    camera = Camera.look_at((0.0, 1.5, 4.5), (0.0, 0.0, 0.0))
    renderer = Renderer(64, 64)
    gpu = renderer.gpu
    cpu_ms = []
    buffer = gpu.device.create_buffer(size=4 * 3 * (len(topology.faces) + 2 * len(topology.edge_vertices)),
                                      usage=BU.INDEX | BU.COPY_DST)
    for k in range(repeats):
        t0 = time.perf_counter()
        triangles = shadow_volume_triangles(topology, np.array([2.0 + 1e-3 * k, 3.0, 1.5, 1.0], np.float32))
        gpu.queue.write_buffer(buffer, 0, triangles.astype(np.uint32).tobytes())
        cpu_ms.append((time.perf_counter() - t0) * 1e3)
    pass_ms = {}
    for silhouettes in ("gpu", "compute"):
        recipe = Recipe(shadows="volumes", volume_silhouettes=silhouettes)
        times = []
        for k in range(repeats + 3):
            frame = renderer.render(scene, camera, recipe)
            if k >= 3:
                times.append(frame.timings["passes"].get("shadow volumes", float("nan")))
        pass_ms[silhouettes] = float(np.median(times))
    state = renderer.scene_gpu(scene).__dict__["_shadow_volumes"]
    args = state.compute_output(0, 0, _mesh_gpu(gpu, knot, topology))[1]
    staging = gpu.device.create_buffer(size=4, usage=BU.MAP_READ | BU.COPY_DST)
    compute_ms = []
    for attempt in range(3):
        encoder = gpu.device.create_command_encoder(label="silhouette bench")
        for _ in range(repeats):
            work = _silhouette_work(gpu, state, scene, 0, (0,), encoder)
            cp = encoder.begin_compute_pass()
            _record_silhouette_dispatches(gpu, cp, state, 0, "zfail", work)
            cp.end()
        encoder.copy_buffer_to_buffer(args, 0, staging, 0, 4)
        t0 = time.perf_counter()
        gpu.queue.submit([encoder.finish()])
        index_count = int(np.frombuffer(gpu.read_mapped(staging, 4), np.uint32)[0])
        compute_ms.append((time.perf_counter() - t0) * 1e3 / repeats)
    expected = shadow_volume_triangles(topology, state.object_lights[(0, 0)]).size
    if index_count != expected:  # the two builds must agree (the tests check it triangle by triangle)
        raise ChiaroscuroError(f"compute silhouettes built {index_count} indices, the CPU {expected}")
    return {"triangles": int(len(topology.faces)), "edges": int(len(topology.edge_vertices)),
            "volume_indices": int(expected), "cpu_ms": float(np.median(cpu_ms)),
            "compute_ms": float(np.median(compute_ms)), "gpu_pass_ms": pass_ms["gpu"],
            "indexed_pass_ms": pass_ms["compute"]}


def _extraction_figure(which: str) -> dict:
    r = bench_silhouette_extraction()
    label = {"cpu_ms": "CPU (numpy + upload, wall)", "compute_ms": "GPU compute pass (wall per build)",
             "gpu_pass_ms": "GPU vertex-shader trick: volume pass at 64×64 (prebuilt index list: "
                            f"{r['indexed_pass_ms']:.1f} ms)"}[which]
    return {"name": f"shadow-volume silhouettes, {r['triangles']:,}-triangle torus knot, {label}",
            "value": r[which], "unit": "ms"}


# What this module adds to the shadows record (techniques/shadows/__init__.py).
CLI_NAMES = {
    "volumes": ("stencil shadow volumes, z-fail with caps at infinity (P∞), for every light", {"shadows": "volumes"}),
    "volumes-zpass": ("stencil shadow volumes, z-pass (no caps; wrong with the eye in a shadow)", {"shadows": "volumes-zpass"}),
    "gpu-silhouettes": ("shadow-volume silhouettes found in the vertex shader (four vertices per edge)",
                        {"volume_silhouettes": "gpu"}),
    "compute-silhouettes": ("shadow-volume silhouettes built by a compute pass (indirect draw)", {"volume_silhouettes": "compute"}),
}
DEMOS = (Demo("volumes-eye-in-shadow", "the camera inside a slab's shadow volume, looking out over the ground "
                                       "(z-fail stays right, z-pass inverts)", eye_in_shadow_scene),)
DEBUG_VIEWS = {COUNT_AOV: count_view}
CARDS = (
    Card("shadow-volumes", "Shadow volumes: z-fail (Carmack's reverse)", "shadows", ("blinn-phong", "volumes"),
         "Silhouettes per light from the edge adjacency, extruded to w = 0 through P∞ (ε = 2.4e-7); caps and "
         "sides in one two-sided stencil pass with wrap ops (decrement front / increment back on depth fail); "
         "each light's mask where the count is 0.", check=checks.visibility()),
    Card("shadow-volumes-zpass", "Shadow volumes: z-pass", "shadows", ("blinn-phong", "volumes-zpass"),
         "Sides only, counted in front of the surface (increment front / decrement back on depth pass): "
         "identical here, where the eye is in no shadow.", check=checks.visibility()),
    Card("shadow-volume-count", "Shadow volumes: stencil count", "shadows",
         ("blinn-phong", "volumes", "gpu-silhouettes"),
         "Frame.aov('shadow_volume_count') for the directional light (GPU silhouettes): volumes containing "
         "each visible point, 0 grey, 1 blue, 2 green, 3 yellow, 4+ red.", COUNT_AOV, check=checks.visibility()),
    Card("shadow-volumes-eye-inside", "Shadow volumes: eye in a shadow, z-fail", "volumes-eye-in-shadow",
         ("blinn-phong", "volumes"), "The camera stands in the slab's shadow: z-fail is still right.", check=checks.visibility()),
    Card("shadow-volumes-eye-inside-zpass", "Shadow volumes: eye in a shadow, z-pass fails",
         "volumes-eye-in-shadow", ("blinn-phong", "volumes-zpass"),
         "The near plane cuts the volume the eye is in, so every z-pass count is one short: lit and shadowed swap.", check=checks.visibility(expect_wrong=True)),
)
BENCH_ROWS = (
    ("peer", ("volumes", "gpu-silhouettes")),
    ("peer", ("volumes", "compute-silhouettes")),
    ("shadows", ("volumes", "gpu-silhouettes")),
    ("shadows", ("volumes", "compute-silhouettes")),
    ("shadows", ("volumes",)),
    ("shadows", ("volumes-zpass", "compute-silhouettes")),
)
BENCH_FIGURES = (lambda: _extraction_figure("cpu_ms"), lambda: _extraction_figure("compute_ms"),
                 lambda: _extraction_figure("gpu_pass_ms"))
