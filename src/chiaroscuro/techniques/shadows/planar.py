"""Planar projected shadows, `Recipe(shadows="planar")` — Blinn 1988, TECHNIQUES.md §1.

Receivers and casters: every object whose mesh is flat (all its vertices
within 1e-5 × its size of one plane, e.g. `Mesh.plane`) is a *receiver*;
every other object is a *caster*.  Only receivers get planar shadows (a
caster's own shading is left unshadowed by this technique); a scene needs at
least one receiver.  A CSG object (obj.csg) is always a caster, flattened
from its exact solid (`render.scene_gpu.caster_mesh`: the Boolean mesh,
computed once per edit of its tree), never from its stand-in box, and never
a receiver (its pixels keep visibility 1, like every caster's).

Passes, per light and per group of up to eight receivers (one stencil bit
each), one render pass on the camera's depth-stencil (depth loaded from the
pre-pass, stencil cleared) and that light's visibility mask:

1. receiver k: drawn with depth `equal` over the pre-pass, so only on its
   visible pixels, setting its stencil bit (RECEIVER, `invert` under a write
   mask of that bit: a flat mesh whose triangles overlap would flip it back);
2. every caster × M_k, M_k = (P·L)I − L Pᵀ (`math3d.planar_shadow_matrix`),
   drawn only where that bit is set and clearing it on the first write, so
   each pixel is darkened once however many caster triangles land on it
   (CASTER_FLATTENED): mask × (1 − planar_opacity).  Caster points count
   only when 0 < P·X < P·L (between the plane and a point light; above the
   plane for a directional light), cut by clipping rather than `discard`
   (see planar.wgsl): no anti-shadows from geometry below the plane or
   beyond the light.

Stencil bits rather than one reference value per receiver: with wgpu-native
0.32, draws recorded in a render bundle see stencil reference 0 whatever the
pass set (found by this module's tests), and the draws are recorded once.

Fills: the light's visibility layer on receiver pixels (1 elsewhere).
Destroys: the stencil (cleared at the start of each pass).

Errors: no receiver in the scene, a light in a receiver's plane, and a point
or spot light inside a closed caster (where the flattened caster would
shadow only part of what it encloses).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, replace

import numpy as np

from ... import math3d
from ...errors import InputError
from ...gpu.flags import BU, SS
from ...gpu.layout import Struct, generated_include
from ...gpu.pipelines import MESH_POSITION_ONLY, bind_group_layout, render_pipeline
from ...gpu.state import Blend, ColorMask, Cull, Depth, PassState, Stencil, StencilFace
from ...render.context import VISIBILITY, VISIBILITY_FORMAT, Stage
from ...render.renderer import over_traced_depth
from ...render.shading import DEFAULT_SHADER
from ...render.scene_gpu import FRAME_LAYOUT, OBJECT_LAYOUT, caster_mesh
from ...scene.lights import DirectionalLight

SHADER = "techniques/shadows/planar.wgsl"
RECORD_STRIDE = 256
#: One PlanarShadow record per (light, receiver), bound with a dynamic offset.
RECORD_LAYOUT = ((0, SS.VERTEX | SS.FRAGMENT, "uniform", True),)
#: Receivers per render pass: one stencil bit each.
RECEIVERS_PER_PASS = 8
#: A mesh is flat when its vertices lie within this fraction of its size from one plane.
FLATNESS = 1e-5

# -- pass states (bgfx s_renderStates style); the stencil masks select receiver k's bit (stencil_bit) ----
#: Receiver: its visible pixels only (depth `equal` over the pre-pass, no depth write) set its stencil bit
#: (`invert` of a cleared bit: inside render bundles the reference is 0); no colour.
RECEIVER = PassState(depth=Depth("equal", write=False), stencil=Stencil.both(StencilFace("always", pass_op="invert")),
                     color_mask=ColorMask.NONE, cull=Cull.NONE)
#: A receiver whose surface slot writes its depth (render.renderer.over_traced_depth).
TRACED_RECEIVER = over_traced_depth(RECEIVER)
#: mask × (1 − alpha): the fragment's alpha is the shadow opacity (darken, never brighten).
DARKEN = Blend("zero", "one-minus-src-alpha", "add", "zero", "one-minus-src-alpha", "add")
#: Flattened casters: no depth test (they lie in the receiver's plane), only where the receiver's bit is set
#: (`not-equal` to the reference 0), cleared on the first write so each pixel darkens exactly once; both
#: windings (flattening may mirror them).
CASTER_FLATTENED = PassState(depth=None, stencil=Stencil.both(StencilFace("not-equal", pass_op="zero")),
                             cull=Cull.NONE, blend=DARKEN)
#: Where r32float cannot blend (no "float32-blendable"): write 1 − opacity; the stencil already makes it one write.
CASTER_FLATTENED_UNBLENDED = replace(CASTER_FLATTENED, blend=None)


def stencil_bit(state: PassState, bit: int) -> PassState:
    """`state` reading and writing only stencil bit `bit` (receiver `bit` of its pass)."""
    return replace(state, stencil=replace(state.stencil, read_mask=1 << bit, write_mask=1 << bit))


#: planar.wgsl's PlanarShadow (the generated include planar_shadow.wgsl) and its numpy layout, RECORD_DTYPE.
PLANAR_SHADOW = Struct("PlanarShadow", (
    ("matrix", "mat4x4<f32>", "M = (P·L)I − L Pᵀ, applied after the model matrix"),
    ("plane", "vec4<f32>", "P = (n, d), |n| = 1, oriented so that P·L > 0"),
    ("params", "vec4<f32>", "x = shadow opacity"),
))
generated_include("techniques/shadows/planar_shadow.wgsl", (PLANAR_SHADOW,), __name__)
RECORD_DTYPE = PLANAR_SHADOW.dtype
_PLANES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()  # Mesh -> its plane, or None


# -- scene analysis (CPU, cached per scene version) ------------------------------------------
def mesh_plane(mesh):
    """(unit normal, offset) of the plane a flat mesh lies in (object space), or None if it is not flat."""
    if mesh not in _PLANES:
        v = np.asarray(mesh.vertices, np.float64)
        plane = None
        if len(v) >= 3:
            centre = v.mean(axis=0)
            _, s, vt = np.linalg.svd(v - centre, full_matrices=False)
            normal = vt[-1]
            if s[1] > 0 and np.abs((v - centre) @ normal).max() <= FLATNESS * max(mesh.scale, 1e-300):
                # Orient like the faces (counter-clockwise = front).
                p = v[mesh.faces]
                face_normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]).sum(axis=0)
                if face_normal @ normal < 0:
                    normal = -normal
                plane = (normal, -float(normal @ centre))
        _PLANES[mesh] = plane
    return _PLANES[mesh]


def world_plane(obj) -> np.ndarray:
    """P = (n, d) in world space, |n| = 1, of a receiver object."""
    normal, offset = mesh_plane(obj.mesh)
    p = np.linalg.inv(obj.transform).T @ np.array([*normal, offset])  # planes transform by M^-T
    return p / np.linalg.norm(p[:3])


def homogeneous_light(light) -> np.ndarray:
    """L for the shadow matrix: (position, 1), or (towards the light, 0) for a directional light."""
    if isinstance(light, DirectionalLight):
        return np.array([*(-np.asarray(light.direction, np.float64)), 0.0])
    return np.array([*light.position, 1.0])


def winding_number(mesh, transform, point) -> float:
    """Generalised winding number of a closed mesh about a world point (1 inside, 0 outside):
    the sum of the triangles' solid angles (van Oosterom & Strackee) over 4π."""
    q = np.linalg.inv(transform) @ np.array([*point, 1.0])
    p = np.asarray(mesh.vertices, np.float64)[mesh.faces] - q[:3] / q[3]
    a, b, c = p[:, 0], p[:, 1], p[:, 2]
    la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
    numerator = np.einsum("ij,ij->i", a, np.cross(b, c))
    denominator = la * lb * lc + np.einsum("ij,ij->i", a, b) * lc + np.einsum("ij,ij->i", a, c) * lb \
        + np.einsum("ij,ij->i", b, c) * la
    return float(2.0 * np.arctan2(numerator, denominator).sum() / (4.0 * np.pi))


@dataclass
class PlanarSetup:
    """What the passes need: receiver and caster object indices, and a record per (light, receiver)."""

    lights: tuple
    receivers: tuple  # object indices
    casters: tuple  # object indices
    records: np.ndarray  # RECORD_DTYPE, len(lights) × len(receivers), light-major


_SETUPS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def planar_setup(scene, lights: tuple, opacity: float) -> PlanarSetup:
    """Receivers, casters and shadow matrices of `scene` for `lights`; raises InputError on a scene planar
    shadows cannot handle.  Cached on the scene's version."""
    key = (scene.version, scene.structure_version, lights, float(opacity))
    cached = _SETUPS.get(scene)
    if cached is not None and cached[0] == key:
        return cached[1]
    # CSG objects: never receivers (obj.mesh is only their stand-in box); casters by their exact solid,
    # and none at all when that solid is empty.
    receivers = tuple(i for i, o in enumerate(scene.objects) if o.csg is None and mesh_plane(o.mesh) is not None)
    casters = tuple(i for i, o in enumerate(scene.objects) if i not in receivers and caster_mesh(o) is not None)
    if not receivers:
        raise InputError("planar shadows need a flat receiver object (e.g. Mesh.plane) in the scene; none of its "
                         "objects is flat — add a ground plane or choose another shadow technique for this light")
    records = np.zeros(len(lights) * len(receivers), RECORD_DTYPE)
    for li, light_index in enumerate(lights):
        light = scene.lights[light_index]
        L = homogeneous_light(light)
        if L[3] == 1.0:
            for c in casters:
                obj = scene.objects[c]
                mesh = caster_mesh(obj)
                if mesh.is_closed and abs(winding_number(mesh, obj.transform, L[:3])) > 0.5:
                    raise InputError(
                        f"planar shadows: light {light_index} is inside the closed caster {obj.name!r}, whose "
                        "flattened shadow would cover only part of what it encloses; move the light out of it "
                        "or use shadows='map' for this light")
        for k, r in enumerate(receivers):
            P = world_plane(scene.objects[r])
            try:
                M = math3d.planar_shadow_matrix(P, L)
            except InputError:
                raise InputError(
                    f"planar shadows: light {light_index} lies in the plane of the receiver "
                    f"{scene.objects[r].name!r} (or shines parallel to it), so it casts no shadow there; "
                    "move the light or use another shadow technique for it") from None
            if P @ L < 0:  # planar_shadow_matrix orients the plane towards the light; do the same
                P = -P
            rec = records[li * len(receivers) + k]
            rec["matrix"] = M.T  # WGSL matrices are column-major
            rec["plane"] = P
            rec["params"] = (float(opacity), 0.0, 0.0, 0.0)
    setup = PlanarSetup(lights, receivers, casters, records)
    _SETUPS[scene] = (key, setup)
    return setup


# -- GPU side -------------------------------------------------------------------------------
def caster_state(gpu) -> PassState:
    return CASTER_FLATTENED if "float32-blendable" in gpu.features else CASTER_FLATTENED_UNBLENDED


class PlanarGpu:
    """Per (renderer, scene): the record buffer and the recorded draws."""

    def __init__(self):
        self.buffer = None
        self.group = None
        self.records_key = None
        self.bundles: dict = {}
        self.structure_version = -1


_GPU_STATE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _bundle(ctx, state: PlanarGpu, setup: PlanarSetup, light_slot: int, first: int, caster_base: PassState):
    """Receivers first..first+7 (stencil bits 0..7) for one light, each followed by its flattened casters."""
    batch = setup.receivers[first:first + RECEIVERS_PER_PASS]
    # A receiver whose surface writes its depth (distance maps) marks its pixels through its surface slot.
    traced = ctx.traced_surfaces(tuple(batch))
    key = (light_slot, first, caster_base) + tuple((i, spec[3]) for i, spec in sorted(traced.items()))
    bundle = state.bundles.get(key)
    if bundle is None:
        gpu, sg = ctx.gpu, ctx.scene_gpu
        layouts = (FRAME_LAYOUT, OBJECT_LAYOUT)
        enc = gpu.device.create_render_bundle_encoder(color_formats=[VISIBILITY_FORMAT],
                                                      depth_stencil_format=gpu.depth_stencil_format)
        enc.set_bind_group(0, sg.frame_group)

        def draw(i, mesh):
            enc.set_bind_group(1, sg.object_groups[i], [i * sg.stride])
            enc.set_vertex_buffer(0, mesh.vertex_buffer)
            enc.set_index_buffer(mesh.index_buffer, "uint32")
            enc.draw_indexed(mesh.index_count)

        for bit, r in enumerate(batch):
            if r in traced:
                shader, constants, group, _, (vertex, fragment), _ = traced[r]
                ((masks_layout, masks_group),) = ctx.unshadowed_groups()
                own = layouts + (masks_layout,) + ((group[0],) if group else ())
                enc.set_pipeline(render_pipeline(gpu, shader, stencil_bit(TRACED_RECEIVER, bit), (VISIBILITY_FORMAT,),
                                                 gpu.depth_stencil_format, own, vertex_entry=vertex, fragment_entry=fragment,
                                                 constants=constants))
                enc.set_bind_group(2, masks_group)
                if group:
                    enc.set_bind_group(3, group[1])
            else:
                # The receiver through the forward pass's own vertex shader: @invariant positions, so `equal` holds.
                enc.set_pipeline(render_pipeline(gpu, DEFAULT_SHADER, stencil_bit(RECEIVER, bit), (VISIBILITY_FORMAT,),
                                                 gpu.depth_stencil_format, layouts, vertex_entry="vs_position",
                                                 fragment_entry="fs_unlit"))
            draw(r, sg.meshes[r])
            if not setup.casters:
                continue
            enc.set_pipeline(render_pipeline(gpu, SHADER, stencil_bit(caster_base, bit), (VISIBILITY_FORMAT,),
                                             gpu.depth_stencil_format, layouts + (RECORD_LAYOUT,),
                                             vertex_layouts=(MESH_POSITION_ONLY,), vertex_entry="vs_flatten",
                                             fragment_entry="fs_shadow"))
            enc.set_bind_group(2, state.group, [(light_slot * len(setup.receivers) + first + bit) * RECORD_STRIDE])
            for c in setup.casters:
                draw(c, sg.caster_mesh(c))  # a CSG object's exact solid, not its stand-in box
        bundle = state.bundles[key] = enc.finish()
    return bundle


def _upload(ctx, state: PlanarGpu, setup: PlanarSetup):
    if state.structure_version != ctx.scene.structure_version:
        state.bundles.clear()
        state.structure_version = ctx.scene.structure_version
    size = max(1, len(setup.records)) * RECORD_STRIDE
    if state.buffer is None or state.buffer.size < size:
        state.buffer = ctx.gpu.buffer(usage=BU.UNIFORM | BU.COPY_DST, size=size)
        state.group = ctx.gpu.device.create_bind_group(
            layout=bind_group_layout(ctx.gpu, RECORD_LAYOUT),
            entries=[{"binding": 0, "resource": {"buffer": state.buffer, "offset": 0, "size": RECORD_DTYPE.itemsize}}])
        state.bundles.clear()
        state.records_key = None
    if state.records_key is not setup:
        table = np.zeros((len(setup.records), RECORD_STRIDE), np.uint8)
        table[:, :RECORD_DTYPE.itemsize] = setup.records.view(np.uint8).reshape(len(setup.records), -1)
        ctx.gpu.queue.write_buffer(state.buffer, 0, table.tobytes())
        state.records_key = setup


def encode_planar(ctx, setup: PlanarSetup):
    """Per planar light and group of eight receivers: receivers set their stencil bits, flattened casters
    darken the light's mask once per pixel."""
    state = _GPU_STATE.get(ctx.scene_gpu)
    if state is None:
        state = _GPU_STATE[ctx.scene_gpu] = PlanarGpu()
    _upload(ctx, state, setup)
    caster_base = caster_state(ctx.gpu)
    for slot, light_index in enumerate(setup.lights):
        for first in range(0, len(setup.receivers), RECEIVERS_PER_PASS):
            rp = ctx.begin_render_pass(f"planar shadows {light_index}", clear_stencil=True,
                                       color_attachments=[ctx.visibility_layer(light_index)])
            rp.execute_bundles([_bundle(ctx, state, setup, slot, first, caster_base)])
            rp.end()


def planar_stages(recipe, scene) -> list:
    lights = tuple(i for i in range(len(scene.lights)) if recipe.shadow_technique(i) == "planar")
    if not lights:
        return []
    setup = planar_setup(scene, lights, recipe.planar_opacity)
    # camera_only: the flattening records are the lights' and planes', the bundles draw over the frame uniforms
    return [Stage("planar shadows", VISIBILITY, lambda ctx: encode_planar(ctx, setup), needs_depth=True, direct=True, camera_only=True)]
