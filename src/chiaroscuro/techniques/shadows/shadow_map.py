"""Shadow maps, `Recipe(shadows="map")` — Williams 1978, PCF after Reeves et al. 1987; TECHNIQUES.md §2.

Passes:

1. LIGHT_SPACE, "shadow map i" (one per face): the depth of every object
   seen from light i with the slope-scaled depth bias `Recipe.shadow_bias`
   (constant, in depth-format units, rounded to a whole number) and
   `Recipe.shadow_slope_bias` (per unit of depth slope; plus (k − 3)/2 for a
   k×k PCF wider than 3, kernel_slope_bias) — LIGHT_DEPTH — into
   `Recipe.shadow_map_size`² depth32float texels, reversed-Z like the camera
   (gpu/state.py: one convention, so one compare table and one bias sign;
   the light's near plane is far/1000, where reversed float depth keeps
   ~1e-7 relative precision at every distance instead of 6e-5 at the far end).  Directional lights: an
   orthographic view fitted to the scene's bounds; spot lights: a perspective
   view covering the cone — both one layer of a 2D-array texture shared by
   all such lights, so one binding serves them all; point lights: the six 90°
   faces of a cube map (Vulkan/WebGPU cube face convention).
   Closed casters seen from outside (caster_windings: a directional light, or a spot / point light outside the
   object's world box) are drawn with their back faces culled (LIGHT_DEPTH_OUTSIDE), everything else with
   none: the nearest surface from outside a closed mesh is a front face, so the depth image is the same except
   where the slope-scaled bias pushes a grazing front face beside a silhouette further than the cull-none map's
   back face behind it (a farther depth there, at few texels: tests/shadows/test_shadow_map_culling.py), and
   float rounding where a front and a back face meet at a silhouette.
   A map is re-rendered only when the scene (its version), the light or the
   map settings change; a static scene reuses it from frame to frame.
   A CSG object (obj.csg) is drawn by its exact solid
   (`render.scene_gpu.caster_mesh`, the Boolean mesh computed once per edit of
   its tree), not by its stand-in box.
2. The lookup: each surface point in light space, compared with the map: PCF
   is the mean of `Recipe.shadow_pcf`² 2×2 bilinear comparisons one texel
   apart (`nearer-or-equal`: ref at or in front of stored is lit).  Points outside the light's
   frustum are lit.  2D maps read the (k+1)² texels as ((k+1)/2)² gathered
   comparison blocks, weighted in the shader in float precision (exact, not
   the sampler's sub-texel bits); cube maps take k² bilinear taps of a linear
   comparison sampler, one face texel apart.
   - Directional and spot lights (up to SHADED_MAPS of them): inside the
     shading pass, the visibility slot "maps" (visibility_maps.wgsl, filling
     render/shading.py's visibility slot whatever the other slots are): the
     light-space position is interpolated from the vertices, so no depth
     pre-pass and no full-screen pass are needed.  Frame.steps lists
     "shadow lookup i" for that step inside "scene".  The light's visibility
     layer is filled only when read (Frame.aov("visibility"), or before the
     frame's targets or maps are reused) by the lookup pass below from the
     frame's own depth: the same PCF of the same surface points, equal to what
     the shading used up to float rounding of the positions.
   - Point lights, more than SHADED_MAPS 2D maps, frames where a technique
     draws some objects itself (ctx.skip_objects, e.g. CSG, shaded outside
     the forward pass), or LOOKUP_IN_SHADING off: VISIBILITY, "shadow lookup
     i" every frame (LOOKUP), a full-screen pass over a depth pre-pass that
     rebuilds each pixel's position from the camera's depth (linearised
     without cancellation, so distant points keep their precision) — which
     holds the CSG surfaces too, so CSG pixels receive their shadows.
   - Objects whose shading another technique made heavy (FrameContext.masked_objects: depth-map
     absorption's absorbers) read the in-pass lights' visibility from the masks instead: VISIBILITY,
     "shadow lookup masked objects", one full-screen pass for all those lights (a mask each) over the
     depth pre-pass, scissored to the screen rectangles of those objects' bounding boxes.

Fills: light i's visibility layer (on demand for the lights looked up in the
shading pass).  Debug view: `Frame.aov("shadow_map{i}")`, the map's raw depth
(S×S, or 6×S×S for a point light in the order +x, −x, +y, −y, +z, −z;
0 = nothing: reversed-Z), read when asked.

A light inside a closed caster needs no special case here beyond drawing that caster unculled: every
direction from it meets the caster's back faces, so everything outside is correctly in shadow.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, replace

import numpy as np

from ... import math3d
from ...errors import InputError
from ...gpu.flags import BU, SS, TU
from ...gpu.layout import Struct, generated_include
from ...gpu.pipelines import MESH_POSITION_ONLY, bind_group_layout, render_pipeline, sampler
from ...gpu.state import CLEAR_DEPTH, FULLSCREEN, ColorMask, Cull, Depth, PassState, depth_compare
from ...gpu.targets import depth_view
from ...render.shading import Slot, SlotFill
from ...render.uniforms import FRAME_DTYPE
from ...render.context import LIGHT_SPACE, VISIBILITY, VISIBILITY_FORMAT, Stage
from ...render.scene_gpu import FRAME_LAYOUT, OBJECT_LAYOUT, caster_mesh
from ...scene.lights import MAX_LIGHTS, DirectionalLight, SpotLight

SHADER = "techniques/shadows/shadow_map.wgsl"
#: The owner of the shadow technique's maps (map_state): other owners' maps live beside them.
SHADOWS = "shadows"
MAP_FORMAT = "depth32float"
RECORD_STRIDE = 256
LIGHT_VIEW_LAYOUT = ((0, SS.VERTEX, "uniform", True),)
LOOKUP_LAYOUT_2D = (
    (0, SS.VERTEX | SS.FRAGMENT, "uniform", False),
    (1, SS.FRAGMENT, "depth-texture", "2d"),
    (2, SS.FRAGMENT, "depth-texture", "2d-array"),
    (3, SS.FRAGMENT, "comparison-sampler", None),
)
LOOKUP_LAYOUT_CUBE = LOOKUP_LAYOUT_2D[:2] + ((3, SS.FRAGMENT, "comparison-sampler", None),
                                             (4, SS.FRAGMENT, "depth-texture", "cube"))
#: The visibility slot "maps" (inside the shading pass): every light's MapLookup, the 2D maps, the comparison
#: sampler, at the visibility range of group 3.
MAPS_SLOT = Slot("visibility", "maps", "techniques/shadows/visibility_maps.wgsl", layout=(
    (32, SS.VERTEX | SS.FRAGMENT, "uniform", False),
    (33, SS.FRAGMENT, "depth-texture", "2d-array"),
    (34, SS.FRAGMENT, "comparison-sampler", None),
), per_vertex=True)
CUBE_FACES = ("+x", "-x", "+y", "-y", "+z", "-z")
#: Directional and spot lights' maps are looked up by the shading pass itself (no depth pre-pass and no
#: full-screen lookup pass per frame; the visibility layer is filled when read). False: the lookup pass
#: every frame, as point lights' cube maps always have — switchable so tests and benchmarks compare both.
LOOKUP_IN_SHADING = True
#: At most this many lights are looked up inside the shading pass (one varying each); more use the lookup pass.
SHADED_MAPS = 4

# -- pass states (bgfx s_renderStates style) -------------------------------------------------
#: The light's depth image: nearest surface wins whichever way it faces (a light inside a closed caster sees
#: its back faces; open meshes have no outside), no colour, and the recipe's slope-scaled bias added
#: (light_depth_state) so lit surfaces do not shadow themselves (acne).  Closed casters from outside: below.
LIGHT_DEPTH = PassState(depth=Depth("nearer", write=True), cull=Cull.NONE, color_mask=ColorMask.NONE)
#: A closed, outward-wound caster seen from a light outside its box: the nearest surface along every light ray is
#: a front face, so its back faces are culled — the same depth image for about half the triangles rasterised.
LIGHT_DEPTH_OUTSIDE = replace(LIGHT_DEPTH, cull=Cull.BACK)
#: Cull closed casters' back faces in the light pass (caster_windings); False draws every caster under
#: LIGHT_DEPTH — switchable so tests compare the maps of both.
CULL_CLOSED_CASTERS = True
#: The lookup: one full-screen triangle, every camera pixel once, no depth attachment (the depth is read as a texture).
#: (The lookup inside the shading pass runs under that pass's own states, renderer.object_state.)
LOOKUP = FULLSCREEN

#: shadow_map.wgsl's MapLookup (the generated include map_lookup.wgsl) and its numpy layout LOOKUP_DTYPE,
#: matrices column-major; exactly RECORD_STRIDE bytes.
MAP_LOOKUP = Struct("MapLookup", (
    ("world_to_light", "mat4x4<f32>", "world -> light space (the shading pass's vertices)"),
    ("to_light", "mat4x4<f32>", "camera view space -> light space (the lookup pass). Light space: the light's clip space\n"
                                "(orthographic maps), its view space (spot lights), or world − light position (cube maps)"),
    ("inverse_projection", "mat4x4<f32>", "the camera's clip -> view space"),
    ("camera", "vec4<f32>", "x = near, y = far-plane epsilon, z = 1 for a perspective camera\n(0 orthographic), w = 1 / (1 − epsilon)"),
    ("linearise", "vec4<f32>", "a, b, c of light_point's depth linearisation"),
    ("params", "vec4<f32>", "x = near, y = far of the light's perspective (spot, cube); z = 1 / map size;\n"
                            "w = the light's layer in the array of 2D maps"),
    ("projection", "vec4<f32>", "spot lights: x, y = focal lengths, z = 1; orthographic maps: z = 0"),
))
generated_include("techniques/shadows/map_lookup.wgsl", (MAP_LOOKUP,), __name__)
LOOKUP_DTYPE = MAP_LOOKUP.dtype
#: The comparison sampler of every lookup: bilinear (cube taps), clamp-to-edge (texels beyond the border repeat it).
COMPARISON_SAMPLER = dict(mag_filter="linear", min_filter="linear", compare=depth_compare("nearer-or-equal"),
                          address_mode_u="clamp-to-edge", address_mode_v="clamp-to-edge", address_mode_w="clamp-to-edge")


def depth_linearisation(camera) -> tuple:
    """(a, b, c) with view distance − near = (1 − z)·a / (b·z + c·(1 − z)) for the camera's reversed-Z depth z
    (see the WGSL)."""
    n = camera.near
    if camera.orthographic:
        return (camera.linear_far - n, 1.0, 1.0)
    if camera.infinite:
        return (n, 1.0, 0.0)
    f = camera.far
    return (n * (f - n), f, n)


def kernel_slope_bias(slope: float, pcf: int) -> float:
    """The light pass's slope-scaled bias for a `pcf`×`pcf` lookup: `slope` (the recipe's, tuned for the default
    3×3, whose texels lie within 2 texels of the looked-up point) plus one unit per texel a wider kernel reaches
    further, (pcf − 3)/2: a lit plane's stored depths differ from the point's by its depth slope per texel of
    distance, so a 5×5 or 7×7 kernel at the 3×3's bias reads acne rings on every sloped receiver."""
    return slope + max(0, (pcf - 3) // 2)


def light_depth_state(bias: float, slope: float) -> PassState:
    """LIGHT_DEPTH with a constant bias (rounded to whole depth-format units) and a slope-scaled one."""
    return replace(LIGHT_DEPTH, depth=replace(LIGHT_DEPTH.depth, bias=int(round(bias)), bias_slope_scale=float(slope)))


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


def light_projection(scene, light, size: int, casters=None) -> LightProjection:
    """The fitted light view of `light` for a map of `size`² texels (see the module docstring), fitted to the
    objects of the indices `casters` (None: the whole scene).  A directional light's near plane holds the whole
    scene whatever the fit, so a map of the same view with every caster sees what lies between the light and
    the fitted objects (depth-map absorption's occluders)."""
    bounds = scene.bounds(None if casters is None else sorted(casters))
    corners = _corners(bounds)
    centre = bounds.mean(axis=0)
    radius = max(float(np.linalg.norm(bounds[1] - bounds[0])) / 2.0, 1e-6)
    if isinstance(light, DirectionalLight):
        d = np.asarray(light.direction, np.float64)
        whole = scene.bounds() if casters is not None else bounds
        reach = max(float(np.linalg.norm(whole[1] - whole[0])) / 2.0, radius)
        view = math3d.look_at(centre - 2.0 * reach * d, centre, _up_for(d))
        v = corners @ view[:3, :3].T + view[:3, 3]
        lo, hi = v.min(axis=0), v.max(axis=0)
        nearest = float((_corners(whole) @ view[:3, :3].T + view[:3, 3])[:, 2].max())
        pad = 1e-3 * radius + 2.0 * float(max(hi[0] - lo[0], hi[1] - lo[1])) / size
        near, far = max(-nearest - pad, 1e-6), -lo[2] + pad
        proj = math3d.reverse_depth(math3d.orthographic(lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad, near, far))
        vp = proj @ view
        return LightProjection(False, (vp,), vp, near, far, 0.0)
    position = np.asarray(light.position, np.float64)
    far = float(np.linalg.norm(corners - position, axis=1).max()) * 1.01 + 1e-6
    near = far * 1e-3
    if isinstance(light, SpotLight):
        fov = min(2.0 * light.outer_angle + 2.0, 170.0)
        d = np.asarray(light.direction, np.float64)
        view = math3d.look_at(position, position + d, _up_for(d))
        vp = math3d.reverse_depth(math3d.perspective(fov, 1.0, near, far)) @ view
        focal = 1.0 / np.tan(np.radians(fov) / 2)
        return LightProjection(False, (vp,), view, near, far, focal)
    to_light = math3d.translate(-position)
    faces = tuple(math3d.reverse_depth(_cube_face_matrix(k, near, far)) @ to_light for k in range(6))
    return LightProjection(True, faces, to_light, near, far, 0.0)


# -- which casters the light pass culls ---------------------------------------------------------
def outward_winding(mesh) -> int:
    """+1 when `mesh` is closed and every shell of it encloses a positive volume (its outside winds
    counter-clockwise), −1 when every shell encloses a negative one (inside out: clockwise), 0 otherwise (open,
    or shells wound both ways).  Self-intersecting shells are taken at their word."""
    if not mesh.is_closed or mesh.triangle_count == 0:
        return 0
    volumes = mesh.shell_volumes  # computed once per mesh (meshes are immutable)
    return 1 if np.all(volumes > 0.0) else -1 if np.all(volumes < 0.0) else 0


def _nearest_depth_factor(light) -> float:
    """The least cosine between the light's map axis and a ray inside its frustum (the frustum's corner): a point
    at distance r from the light lies at least r times this deep, in front of a near plane nearer than that."""
    if isinstance(light, SpotLight):
        half = np.radians(min(2.0 * light.outer_angle + 2.0, 170.0)) / 2.0  # light_projection's fov
        return float(1.0 / np.sqrt(1.0 + 2.0 * np.tan(half) ** 2))
    return float(1.0 / np.sqrt(3.0))  # a cube face: 90° across


def caster_windings(scene, light, projection: LightProjection, shutter: float = 0.0) -> dict:
    """{object index: the front face's winding in the light's image} of the casters whose back faces the light
    pass culls (LIGHT_DEPTH_OUTSIDE): closed, outward- (or wholly inward-) wound meshes seen from outside.
    A directional light is outside everything (its near plane holds the whole scene); a spot or point light
    is outside an object when the object's world box, swept over `shutter` seconds of its velocity (motion
    blur draws the map with the objects moved), lies beyond both the light and its near plane (anything the
    near plane clipped would show its inside).  Mirrored transforms and cube faces (the face matrices mirror
    the view, see _cube_face_matrix) turn the winding round."""
    outward = [0 if (mesh := caster_mesh(obj)) is None else outward_winding(mesh) for obj in scene.objects]
    outside = np.ones(len(outward), bool)
    if not isinstance(light, DirectionalLight) and any(outward):
        position = np.asarray(light.position, np.float64)
        lo, hi = scene.object_boxes(shutter=shutter)
        gap = np.linalg.norm(np.maximum(0.0, np.maximum(lo - position, position - hi)), axis=1)
        outside = gap * _nearest_depth_factor(light) > projection.near
    windings = {}
    for i, obj in enumerate(scene.objects):
        if outward[i] and outside[i]:
            clockwise = (outward[i] < 0) ^ obj.mirrored ^ projection.cube
            windings[i] = "cw" if clockwise else "ccw"
    return windings


# -- GPU side -------------------------------------------------------------------------------
class LightMap:
    """One light's depth map: a layer of the shared 2D-array texture, or the six layers of its own cube."""

    def __init__(self, texture, first_layer: int, size: int, cube: bool, array_view=None):
        self.texture, self.first_layer, self.size, self.cube = texture, first_layer, size, cube
        self.layer_views = [texture.create_view(dimension="2d", base_array_layer=first_layer + k, array_layer_count=1)
                            for k in range(6 if cube else 1)]
        #: What the lookups sample: the cube, or the whole 2D-array (this map is layer first_layer of it).
        self.sample_view = (texture.create_view(dimension="cube", base_array_layer=first_layer, array_layer_count=6)
                            if cube else array_view)
        self.rendered = None  # key of what the layers hold
        #: Lookup-pass bind groups: TargetSet (camera depth) -> bind group.
        self.lookup_groups: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


class ShadowMapGpu:
    """Per (renderer, scene) and owner: maps, light-view records, lookup records, bundles and bind groups."""

    def __init__(self, gpu, owner: str = SHADOWS):
        self.owner = owner
        self.maps: dict = {}
        #: The 2D maps (directional, spot lights) as layers of one texture: (lights, size) it was made for.
        self.flat_texture = self.flat_view = self.flat_key = None
        self.views_buffer = None
        self.views_group = None
        #: Light i's MapLookup at RECORD_STRIDE·i, rewritten every frame (the camera moves): bound one record
        #: at a time by the lookup pass, whole by the shading pass (shading_resources, MAPS_SLOT).
        self.lookup_buffer = gpu.device.create_buffer(size=RECORD_STRIDE * MAX_LIGHTS, usage=BU.UNIFORM | BU.COPY_DST)
        self.shading_resources = None
        self.bundles: dict = {}
        #: Light-pass record -> (FrameUniforms buffer, group 0) for the surfaces tracing their own depth.
        self.face_frames: dict = {}
        self.structure_version = -1
        self.depth_views: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()  # TargetSet -> depth view
        #: TargetSet -> (the 2D maps' view, lookup_masked_objects's bind group over it).
        self.masked_groups: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
        self.projections_key = None
        self.projections: dict = {}
        #: Targets of earlier frames whose on-demand visibility layers read these maps: filled before a map
        #: is drawn over while their frame lives, so they stay what that frame's shading saw.
        self.deferred: "weakref.WeakSet" = weakref.WeakSet()
        #: Counts the times any of these maps was drawn: what a cache of something the maps shadow keys by
        #: (a texture-space diffusion's light map), since a redrawn map keeps its texture and views.
        self.generation = 0


#: SceneGpu -> {owner: ShadowMapGpu}: each owner of light-space depth maps (the shadow technique, depth-map
#: absorption) keeps maps of its own size, bias and casters, so one never redraws or resizes another's.
_GPU_STATE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def map_state(ctx, owner: str = SHADOWS) -> ShadowMapGpu:
    """The light-space depth maps of `owner` for this frame's scene."""
    owners = _GPU_STATE.get(ctx.scene_gpu)
    if owners is None:
        owners = _GPU_STATE[ctx.scene_gpu] = {}
    st = owners.get(owner)
    if st is None:
        st = owners[owner] = ShadowMapGpu(ctx.gpu, owner)
    if st.structure_version != ctx.scene.structure_version:
        st.bundles.clear()
        st.structure_version = ctx.scene.structure_version
    return st


def generation(ctx, owner: str = SHADOWS) -> int:
    """How many times `owner`'s maps of this frame's scene have been drawn (0: never)."""
    st = _GPU_STATE.get(ctx.scene_gpu, {}).get(owner)
    return 0 if st is None else st.generation


def _projections(ctx, st: ShadowMapGpu, lights, size, casters=None) -> dict:
    """Fitted light views (cached on the scene version) and their face records on the GPU."""
    key = (ctx.scene.version, ctx.scene.structure_version, lights, size, casters)
    if st.projections_key == key:
        return st.projections
    st.projections = {i: light_projection(ctx.scene, ctx.scene.lights[i], size, casters) for i in lights}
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


def _allocate_maps(ctx, st: ShadowMapGpu, lights, projections, size, one_texture: bool = False):
    """The lights' map textures: one 2D-array layer per directional/spot light, a cube per point light (or,
    `one_texture`, its six faces as layers of the same 2D array: one binding holds every map)."""
    device = ctx.gpu.device
    in_array = tuple(i for i in lights if one_texture or not projections[i].cube)
    first = {}
    for i in in_array:
        first[i] = sum(6 if projections[j].cube else 1 for j in first)
    layers = sum(6 if projections[i].cube else 1 for i in in_array)
    flat_key = (in_array, tuple(projections[i].cube for i in in_array), size)
    # The key follows the lights even when none is in the array (all point lights), so a light that comes back
    # into it later gets a LightMap of the array again, not the cube it had meanwhile.
    if st.flat_key != flat_key and not in_array:
        st.flat_key = flat_key
    elif st.flat_key != flat_key:
        if st.flat_texture is None or st.flat_texture.size != (size, size, layers):
            st.flat_texture = device.create_texture(
                label=f"{st.owner} light maps (2D)", size=(size, size, layers), format=MAP_FORMAT,
                usage=TU.RENDER_ATTACHMENT | TU.TEXTURE_BINDING | TU.COPY_SRC)
            st.flat_view = st.flat_texture.create_view(dimension="2d-array")
            st.shading_resources = (
                (32, {"buffer": st.lookup_buffer, "offset": 0, "size": st.lookup_buffer.size}), (33, st.flat_view),
                (34, sampler(ctx.gpu, **COMPARISON_SAMPLER)))
        for i in in_array:  # new LightMaps: their layers are drawn again
            st.maps[i] = LightMap(st.flat_texture, first[i], size, cube=projections[i].cube, array_view=st.flat_view)
        st.flat_key = flat_key
    if one_texture:
        return
    for i in lights:
        m = st.maps.get(i)
        if projections[i].cube and (m is None or not m.cube or m.size != size):
            texture = device.create_texture(label="shadow map (cube)", size=(size, size, 6), format=MAP_FORMAT,
                                            usage=TU.RENDER_ATTACHMENT | TU.TEXTURE_BINDING | TU.COPY_SRC)
            st.maps[i] = LightMap(texture, 0, size, cube=True)


#: How many map texels (at the scene's extent) a surface tracing its own depth is pushed away from the light
#: in the light pass at least (the depth bias of LIGHT_DEPTH does not apply to a depth the fragment writes);
#: more where the slot's trace is less exact than that (SurfaceDetail.depth_tolerance).
TRACED_OFFSET_TEXELS = 2.0


def _face_frame_group(ctx, st: ShadowMapGpu, record: int, light, face_matrix):
    """Group 0 of a light-pass draw through a surface slot: the face's world -> clip and where the light is
    (eye: position, w = 1; a directional light: the direction towards it, w = 0)."""
    frames = st.face_frames
    u = np.zeros((), FRAME_DTYPE)
    u["view_proj"] = np.asarray(face_matrix, np.float32).T
    if isinstance(light, DirectionalLight):
        d = np.asarray(light.direction, np.float64)
        u["eye"] = (*(-d / np.linalg.norm(d)), 0.0)
    else:
        u["eye"] = (*light.position, 1.0)
    buffer, group = frames.get(record, (None, None))
    if buffer is None:
        buffer = ctx.gpu.buffer(size=FRAME_DTYPE.itemsize, usage=BU.UNIFORM | BU.COPY_DST, label="light face frame")
        group = ctx.gpu.device.create_bind_group(layout=bind_group_layout(ctx.gpu, FRAME_LAYOUT),
                                                 entries=[{"binding": 0, "resource": {"buffer": buffer}}])
        frames[record] = (buffer, group)
    ctx.gpu.queue.write_buffer(buffer, 0, u.tobytes())
    return group


def _traced_offset(ctx, size: int) -> float:
    bounds = ctx.scene.bounds()
    return TRACED_OFFSET_TEXELS * float(np.linalg.norm(bounds[1] - bounds[0])) / size


def _traced_offsets(ctx, traced, size: int) -> dict:
    """{object index: SURFACE_DEPTH_OFFSET} of the traced surfaces in a map of `size` texels."""
    offsets = {}
    for i in traced:
        obj = ctx.scene.objects[i]
        scale = float(np.abs(np.linalg.det(obj.transform[:3, :3]))) ** (1.0 / 3.0)
        offsets[i] = max(_traced_offset(ctx, size), scale * obj.material.surface.depth_tolerance(obj.mesh))
    return offsets


def _face_bundle(ctx, st: ShadowMapGpu, record: int, light, face_matrix, size: int, traced: dict, state: PassState,
                 casters=None, windings=None):
    """The light's depth image of one face: every caster's triangles (`casters`: only these object indices;
    those in `windings`, {index: front-face winding}, with their back faces culled), and the surfaces that
    trace their own depth (`traced`: distance maps, render/shading.writes_depth) through their surface slot
    seen from the light, pushed their offset away from it."""
    windings = windings or {}
    offsets = _traced_offsets(ctx, traced, size)
    key = (("light", record, state, casters, tuple(sorted(windings.items())))
           + tuple((i, spec[3], offsets[i]) for i, spec in sorted(traced.items())))
    bundle = st.bundles.get(key)
    if bundle is None:
        gpu, sg = ctx.gpu, ctx.scene_gpu
        enc = gpu.device.create_render_bundle_encoder(color_formats=[], depth_stencil_format=MAP_FORMAT)
        enc.set_bind_group(0, sg.frame_group)
        enc.set_bind_group(2, st.views_group, [record * RECORD_STRIDE])
        bound = None
        for i in range(len(ctx.scene.objects)):
            mesh = sg.caster_mesh(i)  # a CSG object's exact solid, not its stand-in box
            if mesh is None or i in traced or (casters is not None and i not in casters):
                continue
            winding = windings.get(i)
            object_state = state if winding is None else replace(
                state, cull=LIGHT_DEPTH_OUTSIDE.cull, front_face=winding)
            if object_state != bound:
                enc.set_pipeline(render_pipeline(gpu, SHADER, object_state, (), MAP_FORMAT,
                                                 (FRAME_LAYOUT, OBJECT_LAYOUT, LIGHT_VIEW_LAYOUT),
                                                 vertex_layouts=(MESH_POSITION_ONLY,), vertex_entry="vs_light",
                                                 fragment_entry=None))
                bound = object_state
            enc.set_bind_group(1, sg.object_groups[i], [i * sg.stride])
            enc.set_vertex_buffer(0, mesh.vertex_buffer)
            enc.set_index_buffer(mesh.index_buffer, "uint32")
            enc.draw_indexed(mesh.index_count)
        if traced:
            enc.set_bind_group(0, _face_frame_group(ctx, st, record, light, face_matrix))
            ((masks_layout, masks_group),) = ctx.unshadowed_groups()
            enc.set_bind_group(2, masks_group)
            for i, (shader, constants, group, _, (vertex, fragment), _) in sorted(traced.items()):
                offset = (("SURFACE_DEPTH_OFFSET", offsets[i]),)
                layouts = (FRAME_LAYOUT, OBJECT_LAYOUT, masks_layout) + ((group[0],) if group else ())
                enc.set_pipeline(render_pipeline(gpu, shader, state, (), MAP_FORMAT, layouts, vertex_entry=vertex,
                                                 fragment_entry=fragment, constants=constants + offset))
                if group:
                    enc.set_bind_group(3, group[1])
                enc.set_bind_group(1, sg.object_groups[i], [i * sg.stride])
                mesh = sg.meshes[i]
                enc.set_vertex_buffer(0, mesh.vertex_buffer)
                enc.set_index_buffer(mesh.index_buffer, "uint32")
                enc.draw_indexed(mesh.index_count)
        bundle = st.bundles[key] = enc.finish()
    elif traced:  # the light may have moved: the face's frame uniforms follow (the bundle reads them)
        _face_frame_group(ctx, st, record, light, face_matrix)
    return bundle


def check_map_size(gpu, size: int, option: str = "shadow_map_size"):
    """Refuse a map bigger than the device's textures, naming the `option` the size came from."""
    limit = gpu.max_texture_size
    if size > limit:
        raise InputError(f"{option} {size} exceeds this device's largest texture ({limit} texels per side); "
                         f"choose a {option} of at most {limit}")


def encode_maps(ctx, lights: tuple, size: int | None = None, bias: float | None = None, slope: float | None = None,
                owner: str = SHADOWS, casters: frozenset | None = None, one_texture: bool = False,
                fit: frozenset | None = None, size_option: str = "shadow_map_size") -> ShadowMapGpu:
    """LIGHT_SPACE: render `owner`'s depth maps of `lights` that are out of date (size, constant and slope
    bias: the recipe's shadow-map settings unless given; `casters`: the object indices drawn, and the views
    fitted to them, None: every caster and the whole scene; `fit`: the objects the views are fitted to when
    they are not the casters (another owner's maps of the same views); `one_texture`: cube faces as layers of
    the 2D array too; `size_option`: what the size is called in the error for one too big).  Returns the
    owner's state."""
    recipe = ctx.recipe
    size = recipe.shadow_map_size if size is None else size
    bias = recipe.shadow_bias if bias is None else bias
    slope = kernel_slope_bias(recipe.shadow_slope_bias, recipe.shadow_pcf) if slope is None else slope
    check_map_size(ctx.gpu, size, size_option)
    st = map_state(ctx, owner)
    projections = _projections(ctx, st, lights, size, casters if fit is None else fit)
    _allocate_maps(ctx, st, lights, projections, size, one_texture)
    state = light_depth_state(bias, slope)
    # Motion blur draws the maps in the first sub-frame, with the objects moved by velocity × t_0 (t_0 =
    # shutter / 2N): the same scene version under another shutter is another map.
    shutter = getattr(recipe, "shutter", 0.0)
    motion = (shutter, recipe.samples) if shutter > 0.0 else None
    key = (ctx.scene.version, ctx.scene.structure_version, size, state, casters, fit, CULL_CLOSED_CASTERS, motion)
    stale = [i for i in lights if st.maps[i].rendered != key]
    if stale:
        for targets in list(st.deferred):  # live earlier frames' on-demand layers, before their maps change
            if targets.owner is not None and targets.owner() is not None and targets.masks is not None:
                targets.masks.fill_pending(ctx.encoder)
        st.deferred = weakref.WeakSet()
    traced = ctx.traced_surfaces() if stale else {}
    if casters is not None:
        traced = {i: spec for i, spec in traced.items() if i in casters}
    for i in stale:
        proj, m = projections[i], st.maps[i]
        windings = caster_windings(ctx.scene, ctx.scene.lights[i], proj, shutter=shutter) if CULL_CLOSED_CASTERS else {}
        if casters is not None:  # only the drawn casters' windings key the recorded draws
            windings = {j: w for j, w in windings.items() if j in casters}
        for k in range(len(proj.faces)):
            name = ("shadow map" if owner == SHADOWS else f"{owner} map") + f" {i}" + (f" {CUBE_FACES[k]}" if proj.cube else "")
            rp = ctx.begin_render_pass(name, color=False, depth_stencil_attachment={
                "view": m.layer_views[k], "depth_load_op": "clear", "depth_store_op": "store", "depth_clear_value": CLEAR_DEPTH})
            rp.execute_bundles([_face_bundle(ctx, st, st.record_of[(i, k)], ctx.scene.lights[i], proj.faces[k], size,
                                             traced, state, casters, windings)])
            rp.end()
        m.rendered = key
    st.generation += len(stale)
    prefix = "shadow_map" if owner == SHADOWS else f"{owner}_map"
    for i in lights:
        ctx.extra_aovs[f"{prefix}{i}"] = lambda gpu=ctx.gpu, m=st.maps[i]: read_map(gpu, m)
    return st


def lookup_records(ctx, st: ShadowMapGpu, lights) -> np.ndarray:
    """MAX_LIGHTS × RECORD_STRIDE bytes: light i's MapLookup for this frame's camera at row i."""
    camera = ctx.camera
    inverse_view = np.linalg.inv(camera.view)
    perspective = not camera.orthographic
    records = np.zeros(MAX_LIGHTS, LOOKUP_DTYPE)
    records["inverse_projection"] = np.linalg.inv(camera.projection(ctx.width, ctx.height)).T  # column-major
    epsilon = camera.far_epsilon if perspective else 0.0
    records["camera"] = (camera.near, epsilon, float(perspective), 1.0 / (1.0 - epsilon))
    records["linearise"] = (*depth_linearisation(camera), 0.0)
    for i in lights:
        proj, m = st.projections[i], st.maps[i]
        records[i]["world_to_light"] = proj.lookup.T
        records[i]["to_light"] = (proj.lookup @ inverse_view).T  # float64 product
        records[i]["params"] = (proj.near, proj.far, 1.0 / m.size, m.first_layer)
        records[i]["projection"] = (proj.focal, proj.focal, 1.0 if proj.focal else 0.0, 0.0)
    return records.view(np.uint8).reshape(MAX_LIGHTS, RECORD_STRIDE)


def _camera_depth(st: ShadowMapGpu, targets):
    view = st.depth_views.get(targets)
    if view is None:
        view = st.depth_views[targets] = depth_view(targets.depth)
    return view


def _lookup_pipeline(gpu, m: LightMap, pcf: int):
    layout = LOOKUP_LAYOUT_CUBE if m.cube else LOOKUP_LAYOUT_2D
    return render_pipeline(gpu, SHADER, LOOKUP, (VISIBILITY_FORMAT,), None, (layout,), vertex_layouts=(),
                           vertex_entry="vs_fullscreen", fragment_entry="fs_lookup_cube" if m.cube else "fs_lookup_2d",
                           constants=(("PCF", pcf),))


def _lookup_group(gpu, m: LightMap, record, camera_depth):
    """The lookup pass's bind group: light i's record (buffer, offset), the camera depth, its map."""
    buffer, offset = record
    entries = [
        {"binding": 0, "resource": {"buffer": buffer, "offset": offset, "size": LOOKUP_DTYPE.itemsize}},
        {"binding": 1, "resource": camera_depth},
        {"binding": 4 if m.cube else 2, "resource": m.sample_view},
        {"binding": 3, "resource": sampler(gpu, **COMPARISON_SAMPLER)},
    ]
    layout = LOOKUP_LAYOUT_CUBE if m.cube else LOOKUP_LAYOUT_2D
    return gpu.device.create_bind_group(layout=bind_group_layout(gpu, layout), entries=entries)


def _on_demand_lookup(ctx, st: ShadowMapGpu, i: int, record: bytes):
    """fill(encoder, attachment) of light i's visibility layer: the lookup pass from this frame's depth, with a
    copy of this frame's record (the shared buffer holds later frames' by then)."""
    gpu, m = ctx.gpu, st.maps[i]
    camera_depth = _camera_depth(st, ctx.targets)
    pipeline = _lookup_pipeline(gpu, m, ctx.recipe.shadow_pcf)

    def fill(encoder, attachment):
        buffer = gpu.device.create_buffer_with_data(data=record, usage=BU.UNIFORM)
        rp = encoder.begin_render_pass(color_attachments=[attachment])
        rp.set_pipeline(pipeline)
        rp.set_bind_group(0, _lookup_group(gpu, m, (buffer, 0), camera_depth))
        rp.draw(3)
        rp.end()

    return fill


def screen_rects(ctx, objects) -> tuple:
    """(x, y, width, height) pixel rectangles holding the objects of the indices `objects` on this frame's screen:
    each bounding box (with motion blur swept over the shutter: the sub-frames draw it moved by velocity * t,
    0 <= t <= shutter) clipped to the camera's near plane and projected, a pixel of margin; ones wholly
    behind the near plane or off-screen left out."""
    camera = ctx.camera
    view_proj = camera.view_projection(ctx.width, ctx.height)
    w_min = 0.0 if camera.orthographic else camera.near * (1.0 - 1e-6)  # clip w: the view distance (1 orthographic)
    shutter = getattr(getattr(ctx, "recipe", None), "shutter", 0.0)
    rects = []
    for i in objects:
        box = _corners(ctx.scene.bounds([i]))
        if shutter > 0.0:
            box = np.concatenate([box, box + np.asarray(ctx.scene.objects[i].velocity, np.float64) * shutter])
        c = np.concatenate([box, np.ones((len(box), 1))], axis=1) @ view_proj.T
        d = c[:, 3] - w_min
        # The clipped hull's corners: those in front, and where a segment between two corners crosses the plane
        # (every edge of the hull is such a segment; the others' crossings lie inside it).
        a, b = np.nonzero((d[:, None] >= 0.0) & (d[None, :] < 0.0))
        points = np.concatenate([c[d >= 0.0], c[a] + (c[b] - c[a]) * (d[a] / (d[a] - d[b]))[:, None]])
        if not len(points):
            continue  # wholly behind the near plane
        ndc = points[:, :2] / np.maximum(points[:, 3:], 1e-30)
        x = np.clip((ndc[:, 0] + 1.0) * 0.5 * ctx.width, -1.0, ctx.width + 1.0)
        y = np.clip((1.0 - ndc[:, 1]) * 0.5 * ctx.height, -1.0, ctx.height + 1.0)
        x0, y0 = max(int(np.floor(x.min())) - 1, 0), max(int(np.floor(y.min())) - 1, 0)
        x1, y1 = min(int(np.ceil(x.max())) + 1, ctx.width), min(int(np.ceil(y.max())) + 1, ctx.height)
        if x1 > x0 and y1 > y0:
            rects.append((x0, y0, x1 - x0, y1 - y0))
    return tuple(rects)


def lookup_masked_objects(ctx, st: ShadowMapGpu, mapped: int, objects):
    """The visibility layers of the lights of `mapped` (bit i: light i, 2D maps looked up in the shading pass)
    where `objects` (indices) may be seen, for those objects' shading to read from the masks: one lookup pass for
    all those lights (a mask each), over the screen rectangles holding the objects.  Elsewhere the layers hold 1
    (lit), read by nobody: the on-demand fill (visibility_on_demand) writes the whole layers for Frame.aov."""
    lights = [i for i in range(MAX_LIGHTS) if mapped >> i & 1]
    assert len(lights) <= SHADED_MAPS  # the entry point's four slots
    ctx.require_depth()
    camera_depth = _camera_depth(st, ctx.targets)
    cached = st.masked_groups.get(ctx.targets)
    if cached is None or cached[0] is not st.flat_view:
        group = ctx.gpu.device.create_bind_group(layout=bind_group_layout(ctx.gpu, LOOKUP_LAYOUT_2D), entries=[
            {"binding": 0, "resource": {"buffer": st.lookup_buffer, "offset": 0, "size": st.lookup_buffer.size}},
            {"binding": 1, "resource": camera_depth},
            {"binding": 2, "resource": st.flat_view},
            {"binding": 3, "resource": sampler(ctx.gpu, **COMPARISON_SAMPLER)}])
        cached = st.masked_groups[ctx.targets] = (st.flat_view, group)
    slots = tuple((f"LOOKUP_LIGHT_{k}", lights[k] if k < len(lights) else MAX_LIGHTS) for k in range(SHADED_MAPS))
    pipeline = render_pipeline(ctx.gpu, SHADER, LOOKUP, (VISIBILITY_FORMAT,) * len(lights), None, (LOOKUP_LAYOUT_2D,),
                               vertex_layouts=(), vertex_entry="vs_fullscreen_lights", fragment_entry="fs_lookup_2d_lights",
                               constants=(("PCF", ctx.recipe.shadow_pcf),) + slots)
    rp = ctx.begin_render_pass("shadow lookup masked objects", color_attachments=[ctx.visibility_layer(i) for i in lights],
                               depth=False)
    rp.set_pipeline(pipeline)
    rp.set_bind_group(0, cached[1])
    for rect in screen_rects(ctx, sorted(objects)):
        rp.set_scissor_rect(*rect)
        rp.draw(3)
    rp.end()


def encode_lookup(ctx, lights: tuple):
    """VISIBILITY: light i's lookup inside the shading pass (2D maps), or the lookup pass -> its visibility layer."""
    st = map_state(ctx)
    table = lookup_records(ctx, st, lights)
    ctx.gpu.queue.write_buffer(st.lookup_buffer, 0, table.tobytes())
    # Objects a technique draws itself (CSG) are shaded outside the shading pass: they need the masks.
    in_shading = LOOKUP_IN_SHADING and not ctx.skip_objects
    # Objects whose shading fragment another technique made heavy (ctx.masked_objects) read the masks instead,
    # written for them alone (lookup_masked_objects); every other object keeps the lookup in the shading pass.
    masked = frozenset(ctx.masked_objects) if in_shading else frozenset()
    mapped = 0
    for i in lights:
        m = st.maps[i]
        if in_shading and not m.cube and bin(mapped).count("1") < SHADED_MAPS:
            mapped |= 1 << i
            ctx.note_inline_step(f"shadow lookup {i}")
            ctx.visibility_on_demand(i, _on_demand_lookup(ctx, st, i, table[i].tobytes()))
            continue
        ctx.require_depth()
        group = m.lookup_groups.get(ctx.targets)
        if group is None:
            group = m.lookup_groups[ctx.targets] = _lookup_group(
                ctx.gpu, m, (st.lookup_buffer, i * RECORD_STRIDE), _camera_depth(st, ctx.targets))
        rp = ctx.begin_render_pass(f"shadow lookup {i}", color_attachments=[ctx.visibility_layer(i)], depth=False)
        rp.set_pipeline(_lookup_pipeline(ctx.gpu, m, ctx.recipe.shadow_pcf))
        rp.set_bind_group(0, group)
        rp.draw(3)
        rp.end()
    if mapped and masked:
        lookup_masked_objects(ctx, st, mapped, masked)
    if mapped:
        # Only the surfaces the light pass traced (_face_bundle) are in the maps where their slot moved them;
        # the others (parallax: the flat mesh in the map, the carved point below it) look up the mesh's point.
        traced = set(ctx.traced_surfaces())
        fills = {in_map: SlotFill(MAPS_SLOT, (("MAPPED_LIGHTS", mapped), ("PCF", ctx.recipe.shadow_pcf), ("TRACED_SURFACE", in_map)),
                                  st.shading_resources, key=(st.lookup_buffer, st.flat_view))
                 for in_map in (False, True)}
        ctx.fill_slot("visibility", lambda index, obj: None if index in masked else fills[index in traced], "shadow maps")
        st.deferred.add(ctx.targets)


def read_map(gpu, m: LightMap) -> np.ndarray:
    """The raw (reversed-Z) depth of a light's map: S×S, or 6×S×S for a cube (0 where nothing was drawn)."""
    s = m.size
    row = (s * 4 + 255) // 256 * 256
    layers = len(m.layer_views)
    staging = gpu.device.create_buffer(size=row * s * layers, usage=BU.MAP_READ | BU.COPY_DST)
    enc = gpu.device.create_command_encoder(label="shadow map readback")
    for k in range(layers):
        enc.copy_texture_to_buffer({"texture": m.texture, "mip_level": 0, "origin": (0, 0, m.first_layer + k),
                                    "aspect": "depth-only"},
                                   {"buffer": staging, "offset": k * row * s, "bytes_per_row": row, "rows_per_image": s},
                                   (s, s, 1))
    gpu.queue.submit([enc.finish()])
    raw = np.frombuffer(gpu.read_mapped(staging), np.uint8)
    depth = raw.reshape(layers, s, row)[:, :, : s * 4].copy().view(np.float32).reshape(layers, s, s)
    return depth if m.cube else depth[0]


def shadow_map_stages(recipe, scene) -> list:
    lights = tuple(i for i in range(len(scene.lights)) if recipe.shadow_technique(i) == "map")
    if not lights:
        return []
    # The camera depth first for the lookup pass: point lights' cubes always, 2D maps unless the shading
    # pass looks them up (encode_lookup asks for it itself if it finds it needs the pass after all).
    cube = any(not isinstance(scene.lights[i], (DirectionalLight, SpotLight)) for i in lights)
    return [Stage("shadow maps", LIGHT_SPACE, lambda ctx: encode_maps(ctx, lights), direct=True),
            Stage("shadow lookup", VISIBILITY, lambda ctx: encode_lookup(ctx, lights),
                  needs_depth=cube or not LOOKUP_IN_SHADING, direct=True)]
