"""Shadow maps, `Recipe(shadows="map")` — Williams 1978, PCF after Reeves et al. 1987; TECHNIQUES.md §2.

Passes:

1. LIGHT_SPACE, "shadow map i" (one per face): the depth of every object
   seen from light i into a depth32float map of `Recipe.shadow_map_size`²
   texels, with the slope-scaled depth bias `Recipe.shadow_bias` (constant,
   in depth-format units, rounded to a whole number) and
   `Recipe.shadow_slope_bias` (per unit of depth slope) — LIGHT_DEPTH.
   Directional lights: an orthographic view fitted to the scene's bounds;
   spot lights: a perspective view covering the cone; point lights: the six
   90° faces of a cube map (Vulkan/WebGPU cube face convention).
   The map is re-rendered only when the scene (its version), the light
   or the map settings change; a static scene reuses it from frame to frame.
2. VISIBILITY, "shadow lookup i": a full-screen pass (LOOKUP) that rebuilds
   each pixel's position from the camera's depth (pre-pass; linearised
   without cancellation, so distant points keep their precision) and
   compares its light-space depth with the map: PCF is the mean of
   `Recipe.shadow_pcf`² 2×2 bilinear comparisons one texel apart
   (`textureSampleCompareLevel` with a linear comparison sampler,
   `less-equal`: ref ≤ stored is lit), which 2D maps get exactly from
   ((k+1)/2)² bilinear taps placed between texel pairs.  Points outside the
   light's frustum are lit.

Fills: light i's visibility layer.  Debug view: `Frame.aov("shadow_map{i}")`,
the map's raw depth (S×S, or 6×S×S for a point light in the order
+x, −x, +y, −y, +z, −z; 1 = nothing), read when asked.

A light inside a closed caster needs no special case here: every direction
from it meets the caster, so everything outside is correctly in shadow.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, replace

import numpy as np
import wgpu

from ... import math3d
from ...errors import InputError
from ...gpu.pipelines import MESH_POSITION_ONLY, bind_group_layout, render_pipeline, sampler
from ...gpu.state import FULLSCREEN, ColorMask, Cull, Depth, PassState
from ...gpu.targets import depth_view
from ...render.context import LIGHT_SPACE, VISIBILITY, VISIBILITY_FORMAT, Stage, register_stage_provider
from ...render.scene_gpu import FRAME_LAYOUT, OBJECT_LAYOUT
from ...scene.lights import DirectionalLight, SpotLight

SHADER = "techniques/shadows/shadow_map.wgsl"
MAP_FORMAT = "depth32float"
RECORD_STRIDE = 256
SS = wgpu.ShaderStage
TU = wgpu.TextureUsage
BU = wgpu.BufferUsage
LIGHT_VIEW_LAYOUT = ((0, SS.VERTEX, "uniform", True),)
LOOKUP_LAYOUT_2D = (
    (0, SS.VERTEX | SS.FRAGMENT, "uniform", False),
    (1, SS.FRAGMENT, "depth-texture", "2d"),
    (2, SS.FRAGMENT, "depth-texture", "2d"),
    (3, SS.FRAGMENT, "comparison-sampler", None),
)
LOOKUP_LAYOUT_CUBE = LOOKUP_LAYOUT_2D[:2] + ((3, SS.FRAGMENT, "comparison-sampler", None),
                                             (4, SS.FRAGMENT, "depth-texture", "cube"))
CUBE_FACES = ("+x", "-x", "+y", "-y", "+z", "-z")

# -- pass states (bgfx s_renderStates style) -------------------------------------------------
#: The light's depth image: nearest surface wins whichever way it faces (a light inside a closed caster sees
#: its back faces; open meshes have no outside), no colour, and the recipe's slope-scaled bias added
#: (light_depth_state) so lit surfaces do not shadow themselves (acne).
LIGHT_DEPTH = PassState(depth=Depth("less", write=True), cull=Cull.NONE, color_mask=ColorMask.NONE)
#: The lookup: one full-screen triangle, every camera pixel once, no depth attachment (the depth is read as a texture).
LOOKUP = FULLSCREEN

LOOKUP_DTYPE = np.dtype([("to_light", "<f4", (4, 4)), ("inverse_projection", "<f4", (4, 4)), ("camera", "<f4", 4),
                         ("linearise", "<f4", 4), ("params", "<f4", 4), ("projection", "<f4", 4)])


def depth_linearisation(camera) -> tuple:
    """(a, b, c) with view distance − near = z·a / (b·(1 − z) + c·z) for the camera's depth z (see the WGSL)."""
    n = camera.near
    if camera.orthographic:
        return (camera.linear_far - n, 1.0, 1.0)
    if camera.infinite:
        return (n, 1.0, 0.0)
    f = camera.far
    return (n * (f - n), f, n)


def light_depth_state(recipe) -> PassState:
    """LIGHT_DEPTH with the recipe's bias (constant rounded to whole depth-format units)."""
    return replace(LIGHT_DEPTH, depth=replace(LIGHT_DEPTH.depth, bias=int(round(recipe.shadow_bias)),
                                              bias_slope_scale=float(recipe.shadow_slope_bias)))


# -- light projections -------------------------------------------------------------------------
@dataclass(frozen=True)
class LightProjection:
    """How one light sees the scene: a world -> clip matrix per face, and what the lookup needs."""

    cube: bool
    faces: tuple  # 4×4 world -> clip per face (1 or 6)
    #: 4×4 world -> the light's clip space (orthographic), view space (spot), or world − light position (cube).
    lookup: np.ndarray
    near: float
    far: float
    focal: float  # spot lights: cot(fov / 2) of the light's perspective; 0 for orthographic maps and cubes


def _up_for(direction) -> np.ndarray:
    d = np.asarray(direction, np.float64)
    return np.array([1.0, 0.0, 0.0]) if abs(d[1]) > 0.99 * np.linalg.norm(d) else np.array([0.0, 1.0, 0.0])


def _corners(bounds) -> np.ndarray:
    return np.array([[x, y, z] for x in bounds[:, 0] for y in bounds[:, 1] for z in bounds[:, 2]], np.float64)


def _cube_face_matrix(index: int, near: float, far: float) -> np.ndarray:
    """Light-relative direction d -> clip of cube face `index`: (sc, −tc, depth, ma), ma the major-axis component.

    The face's texel (u, v) = ((sc/ma + 1)/2, (tc/ma + 1)/2) is where cube sampling along d reads (Vulkan's
    table: +x: sc=−z tc=−y; −x: sc=+z tc=−y; +y: sc=+x tc=+z; −y: sc=+x tc=−z; +z: sc=+x tc=−y; −z: sc=−x tc=−y);
    clip y = −tc because texture rows run down while clip y runs up.
    """
    axis, sign = index // 2, 1.0 if index % 2 == 0 else -1.0
    e = np.eye(3)
    ma = sign * e[axis]
    sc, tc = {
        0: (-sign * e[2], -e[1]),
        1: (e[0], sign * e[2]),
        2: (sign * e[0], -e[1]),
    }[axis]
    a, b = far / (far - near), -far * near / (far - near)
    m = np.zeros((4, 4))
    m[0, :3], m[1, :3], m[2, :3], m[2, 3], m[3, :3] = sc, -tc, a * ma, b, ma
    return m


def light_projection(scene, light, size: int) -> LightProjection:
    """The fitted light view of `light` for a map of `size`² texels (see the module docstring)."""
    bounds = scene.bounds()
    corners = _corners(bounds)
    centre = bounds.mean(axis=0)
    radius = max(float(np.linalg.norm(bounds[1] - bounds[0])) / 2.0, 1e-6)
    if isinstance(light, DirectionalLight):
        d = np.asarray(light.direction, np.float64)
        view = math3d.look_at(centre - 2.0 * radius * d, centre, _up_for(d))
        v = corners @ view[:3, :3].T + view[:3, 3]
        lo, hi = v.min(axis=0), v.max(axis=0)
        pad = 1e-3 * radius + 2.0 * float(max(hi[0] - lo[0], hi[1] - lo[1])) / size
        near, far = max(-hi[2] - pad, 1e-6), -lo[2] + pad
        proj = math3d.orthographic(lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad, near, far)
        vp = proj @ view
        return LightProjection(False, (vp,), vp, near, far, 0.0)
    position = np.asarray(light.position, np.float64)
    far = float(np.linalg.norm(corners - position, axis=1).max()) * 1.01 + 1e-6
    near = far * 1e-3
    if isinstance(light, SpotLight):
        fov = min(2.0 * light.outer_angle + 2.0, 170.0)
        d = np.asarray(light.direction, np.float64)
        view = math3d.look_at(position, position + d, _up_for(d))
        vp = math3d.perspective(fov, 1.0, near, far) @ view
        focal = 1.0 / np.tan(np.radians(fov) / 2)
        return LightProjection(False, (vp,), view, near, far, focal)
    to_light = math3d.translate(-position)
    faces = tuple(_cube_face_matrix(k, near, far) @ to_light for k in range(6))
    return LightProjection(True, faces, to_light, near, far, 0.0)


# -- GPU side -------------------------------------------------------------------------------
class LightMap:
    """One light's depth texture (2D, or six layers seen as a cube)."""

    def __init__(self, gpu, size: int, cube: bool):
        self.size, self.cube = size, cube
        layers = 6 if cube else 1
        self.texture = gpu.device.create_texture(
            label="shadow map", size=(size, size, layers), format=MAP_FORMAT,
            usage=TU.RENDER_ATTACHMENT | TU.TEXTURE_BINDING | TU.COPY_SRC)
        self.layer_views = [self.texture.create_view(dimension="2d", base_array_layer=k, array_layer_count=1)
                            for k in range(layers)]
        self.sample_view = self.texture.create_view(dimension="cube") if cube else self.layer_views[0]
        self.rendered = None  # key of what the texture holds
        #: Lookup bind groups: TargetSet (camera depth) -> {uniform slot: bind group}.
        self.lookup_groups: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


class ShadowMapGpu:
    """Per (renderer, scene): maps, light-view records, lookup uniforms, bundles and bind groups."""

    def __init__(self, gpu):
        self.maps: dict = {}
        self.views_buffer = None
        self.views_group = None
        self.lookup_buffer = gpu.device.create_buffer(size=RECORD_STRIDE * 16, usage=BU.UNIFORM | BU.COPY_DST)
        self.bundles: dict = {}
        self.structure_version = -1
        self.depth_views: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()  # TargetSet -> depth view
        self.projections_key = None
        self.projections: dict = {}


_GPU_STATE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _state(ctx) -> ShadowMapGpu:
    st = _GPU_STATE.get(ctx.scene_gpu)
    if st is None:
        st = _GPU_STATE[ctx.scene_gpu] = ShadowMapGpu(ctx.gpu)
    if st.structure_version != ctx.scene.structure_version:
        st.bundles.clear()
        st.structure_version = ctx.scene.structure_version
    return st


def _projections(ctx, st: ShadowMapGpu, lights, size) -> dict:
    """Fitted light views (cached on the scene version) and their face records on the GPU."""
    key = (ctx.scene.version, ctx.scene.structure_version, lights, size)
    if st.projections_key == key:
        return st.projections
    st.projections = {i: light_projection(ctx.scene, ctx.scene.lights[i], size) for i in lights}
    records = [(i, k, m) for i in lights for k, m in enumerate(st.projections[i].faces)]
    nbytes = len(records) * RECORD_STRIDE
    if st.views_buffer is None or st.views_buffer.size < nbytes:
        st.views_buffer = ctx.gpu.device.create_buffer(size=nbytes, usage=BU.UNIFORM | BU.COPY_DST)
        st.views_group = ctx.gpu.device.create_bind_group(
            layout=bind_group_layout(ctx.gpu, LIGHT_VIEW_LAYOUT),
            entries=[{"binding": 0, "resource": {"buffer": st.views_buffer, "offset": 0, "size": 64}}])
        st.bundles.clear()
    table = np.zeros((len(records), RECORD_STRIDE // 4), np.float32)
    st.record_of = {}
    for n, (i, k, m) in enumerate(records):
        table[n, :16] = np.asarray(m, np.float32).T.reshape(-1)  # column-major
        st.record_of[(i, k)] = n
    ctx.gpu.queue.write_buffer(st.views_buffer, 0, table.tobytes())
    st.projections_key = key
    return st.projections


def _face_bundle(ctx, st: ShadowMapGpu, record: int):
    state = light_depth_state(ctx.recipe)
    key = ("light", record, state)
    bundle = st.bundles.get(key)
    if bundle is None:
        gpu, sg = ctx.gpu, ctx.scene_gpu
        enc = gpu.device.create_render_bundle_encoder(color_formats=[], depth_stencil_format=MAP_FORMAT)
        enc.set_pipeline(render_pipeline(gpu, SHADER, state, (), MAP_FORMAT, (FRAME_LAYOUT, OBJECT_LAYOUT, LIGHT_VIEW_LAYOUT),
                                         vertex_layouts=(MESH_POSITION_ONLY,), vertex_entry="vs_light", fragment_entry=None))
        enc.set_bind_group(0, sg.frame_group)
        enc.set_bind_group(2, st.views_group, [record * RECORD_STRIDE])
        for i in range(len(ctx.scene.objects)):
            mesh = sg.meshes[i]
            enc.set_bind_group(1, sg.object_groups[i], [i * sg.stride])
            enc.set_vertex_buffer(0, mesh.vertex_buffer)
            enc.set_index_buffer(mesh.index_buffer, "uint32")
            enc.draw_indexed(mesh.index_count)
        bundle = st.bundles[key] = enc.finish()
    return bundle


def check_map_size(gpu, size: int):
    limit = gpu.max_texture_size
    if size > limit:
        raise InputError(f"shadow_map_size {size} exceeds this device's largest texture ({limit} texels per side); "
                         f"choose Recipe(shadow_map_size=...) of at most {limit}")


def encode_maps(ctx, lights: tuple):
    """LIGHT_SPACE: render the depth maps that are out of date."""
    recipe = ctx.recipe
    size = recipe.shadow_map_size
    check_map_size(ctx.gpu, size)
    st = _state(ctx)
    projections = _projections(ctx, st, lights, size)
    for i in lights:
        proj = projections[i]
        m = st.maps.get(i)
        if m is None or m.size != size or m.cube != proj.cube:
            m = st.maps[i] = LightMap(ctx.gpu, size, proj.cube)
        key = (ctx.scene.version, ctx.scene.structure_version, size, int(round(recipe.shadow_bias)),
               float(recipe.shadow_slope_bias))
        if m.rendered != key:
            for k in range(len(proj.faces)):
                name = f"shadow map {i}" + (f" {CUBE_FACES[k]}" if proj.cube else "")
                rp = ctx.begin_render_pass(name, color=False, depth_stencil_attachment={
                    "view": m.layer_views[k], "depth_load_op": "clear", "depth_store_op": "store", "depth_clear_value": 1.0})
                rp.execute_bundles([_face_bundle(ctx, st, st.record_of[(i, k)])])
                rp.end()
            m.rendered = key
        ctx.extra_aovs[f"shadow_map{i}"] = lambda gpu=ctx.gpu, m=m: read_map(gpu, m)


def _lookup_group(ctx, st: ShadowMapGpu, slot: int, m: LightMap):
    per_targets = m.lookup_groups.setdefault(ctx.targets, {})
    group = per_targets.get(slot)
    if group is None:
        camera_depth = st.depth_views.get(ctx.targets)
        if camera_depth is None:
            camera_depth = st.depth_views[ctx.targets] = depth_view(ctx.targets.depth)
        cmp = sampler(ctx.gpu, mag_filter="linear", min_filter="linear", compare="less-equal",
                      address_mode_u="clamp-to-edge", address_mode_v="clamp-to-edge", address_mode_w="clamp-to-edge")
        entries = [
            {"binding": 0, "resource": {"buffer": st.lookup_buffer, "offset": slot * RECORD_STRIDE, "size": LOOKUP_DTYPE.itemsize}},
            {"binding": 1, "resource": camera_depth},
            {"binding": 4 if m.cube else 2, "resource": m.sample_view},
            {"binding": 3, "resource": cmp},
        ]
        layout = LOOKUP_LAYOUT_CUBE if m.cube else LOOKUP_LAYOUT_2D
        group = per_targets[slot] = ctx.gpu.device.create_bind_group(layout=bind_group_layout(ctx.gpu, layout), entries=entries)
    return group


def encode_lookup(ctx, lights: tuple):
    """VISIBILITY: each pixel's depth comparisons against light i's map -> its visibility layer."""
    st = _state(ctx)
    camera = ctx.camera
    inverse_view = np.linalg.inv(camera.view)
    records = np.zeros(len(lights), LOOKUP_DTYPE)
    records["inverse_projection"] = np.linalg.inv(camera.projection(ctx.width, ctx.height)).T  # column-major
    perspective = not camera.orthographic
    records["camera"] = (camera.near, 0.0, float(perspective), 1.0 / (1.0 - camera.far_epsilon) if perspective else 1.0)
    records["linearise"] = (*depth_linearisation(camera), 0.0)
    for slot, i in enumerate(lights):
        proj = st.projections[i]
        records[slot]["to_light"] = (proj.lookup @ inverse_view).T  # float64 product, column-major for WGSL
        records[slot]["params"] = (proj.near, proj.far, 1.0 / st.maps[i].size, 0.0)
        records[slot]["projection"] = (proj.focal, proj.focal, 1.0 if proj.focal else 0.0, 0.0)
    table = np.zeros((len(lights), RECORD_STRIDE), np.uint8)
    table[:, :LOOKUP_DTYPE.itemsize] = records.view(np.uint8).reshape(len(lights), -1)
    ctx.gpu.queue.write_buffer(st.lookup_buffer, 0, table.tobytes())
    for slot, i in enumerate(lights):
        m = st.maps[i]
        layout = LOOKUP_LAYOUT_CUBE if m.cube else LOOKUP_LAYOUT_2D
        pipeline = render_pipeline(ctx.gpu, SHADER, LOOKUP, (VISIBILITY_FORMAT,), None, (layout,), vertex_layouts=(),
                                   vertex_entry="vs_fullscreen",
                                   fragment_entry="fs_lookup_cube" if m.cube else "fs_lookup_2d",
                                   constants=(("PCF", ctx.recipe.shadow_pcf),))
        rp = ctx.begin_render_pass(f"shadow lookup {i}", color_attachments=[ctx.visibility_layer(i)], depth=False)
        rp.set_pipeline(pipeline)
        rp.set_bind_group(0, _lookup_group(ctx, st, slot, m))
        rp.draw(3)
        rp.end()


def read_map(gpu, m: LightMap) -> np.ndarray:
    """The raw depth of a light's map: S×S, or 6×S×S for a cube (1 where nothing was drawn)."""
    s = m.size
    row = (s * 4 + 255) // 256 * 256
    layers = len(m.layer_views)
    staging = gpu.device.create_buffer(size=row * s * layers, usage=BU.MAP_READ | BU.COPY_DST)
    enc = gpu.device.create_command_encoder(label="shadow map readback")
    for k in range(layers):
        enc.copy_texture_to_buffer({"texture": m.texture, "mip_level": 0, "origin": (0, 0, k), "aspect": "depth-only"},
                                   {"buffer": staging, "offset": k * row * s, "bytes_per_row": row, "rows_per_image": s},
                                   (s, s, 1))
    gpu.queue.submit([enc.finish()])
    staging.map_sync(wgpu.MapMode.READ)
    try:
        raw = np.frombuffer(staging.read_mapped(copy=True), np.uint8)
    finally:
        staging.unmap()
    depth = raw.reshape(layers, s, row)[:, :, : s * 4].copy().view(np.float32).reshape(layers, s, s)
    return depth if m.cube else depth[0]


@register_stage_provider
def shadow_map_stages(recipe, scene) -> list:
    lights = tuple(i for i in range(len(scene.lights)) if recipe.shadow_technique(i) == "map")
    if not lights:
        return []
    return [Stage("shadow maps", LIGHT_SPACE, lambda ctx: encode_maps(ctx, lights)),
            Stage("shadow lookup", VISIBILITY, lambda ctx: encode_lookup(ctx, lights), needs_depth=True)]
