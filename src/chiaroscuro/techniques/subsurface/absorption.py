"""Depth-map absorption (the lecture's "absorption using depth-maps" and "depth-map attenuation" slides; Green,
GPU Gems 1 ch. 16.3; TECHNIQUES.md §6b): the subsurface slot "absorption".

Pass 1 (LIGHT_SPACE, stage "absorption maps"): the shadow-map pass (techniques/shadows/shadow_map.encode_maps)
draws, for every light, the depth of the absorbing objects' first surface seen from it, into maps of this
technique's own (owner "absorption": its size, no depth bias — the map measures a distance rather than
deciding a comparison): an orthographic map per directional light, a perspective one per spot light, six
cube faces per point light, all layers of one 2D-array texture so one binding holds them.  A static scene
reuses the maps frame to frame, as shadows do.

Pass 2 (inside the shading pass, absorption.wgsl): for each light the point's own distance from the light
along its ray and the entry point's (the map's depth read bilinearly and linearised: an orthographic depth
is linear in the distance, a spot map's is perspective along its axis, a cube face's along its major axis;
both are scaled to the distance along the ray), thickness = max(0, d_point − d_entry), and

    subsurface_transmitted = color · T(thickness),  T(d) = exp(−σ·d) per RGB channel  (color: the
                                                    Absorption's, or the material's albedo)

read from a 1-D lookup texture ("can be cached in 1D texture"): `lut_size` texels from 0 to `max_distance`
(longer paths read the last texel).  The composition multiplies it by the light's radiance and adds it to
the surface's own lighting outside the light's shadow (the light reaches the point through the solid).

`cs.Absorption(...)` is a material's own subsurface (`Material(subsurface=cs.Absorption(sigma=...))`) or a
frame-wide choice (`Recipe(cs.Absorption())`, `-t absorption`): every material without a subsurface of its
own on a CLOSED mesh (an open mesh has no inside to measure).  Only absorbing objects are drawn into the
maps, so another object in front of one does not thicken it; two absorbing objects on one light ray count
the gap between them (the map holds the first entry only: the lecture's concave-object pitfall).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ...gpu.flags import BU, SS
from ...gpu.layout import Array, Struct, generated_include
from ...gpu.pipelines import sampler
from ...reference import checks
from ...render.context import LIGHT_SPACE, Stage
from ...render.registry import Card
from ...render.recipe import Options, is_real
from ...render.shading import MaterialSlot, Slot, SlotContext, SlotFill
from ...scene.lights import MAX_LIGHTS
from ...scene.material import Subsurface, _rgb
from ..shadows import shadow_map
from ..shadows.scenes import _shadow_map_view as shadow_map_view

OWNER = "absorption"
#: The owner of the same views drawn with every caster (what may stand between a light and an absorber).
OCCLUDERS = "absorption occluders"
LUT_FORMAT = "rgba16float"  # filterable, 11-bit mantissa: T to ~5e-4 relative

#: One light's map as the slot reads it; 96 bytes (a multiple of 16, the uniform array stride).
ABSORPTION_LIGHT = Struct("AbsorptionLight", (
    ("world_to_light", "mat4x4<f32>", "world -> the light's clip space (orthographic map), its view space (spot\n"
                                      "light), or world − light position (cube map); column-major"),
    ("map", "vec4<f32>", "x = near, y = far of the light's map; z = 1 / map size; w = its (first) layer"),
    ("projection", "vec4<f32>", "x = a spot light's focal length cot(fov / 2)"),
))
#: The material's choice: the scatter colour and the lookup table's range.
ABSORPTION_PARAMS = Struct("AbsorptionParams", (
    ("color", "vec4<f32>", "the scatter colour multiplying the light (rgb); w = 0: the material's albedo instead"),
    ("table", "vec4<f32>", "x = the largest tabulated distance, y = the table's texels"),
))
ABSORPTION_LIGHTS = Struct("AbsorptionLights", (("lights", Array(ABSORPTION_LIGHT, MAX_LIGHTS), "light i's map"),))
generated_include("techniques/subsurface/absorption_records.wgsl", (ABSORPTION_LIGHT, ABSORPTION_LIGHTS, ABSORPTION_PARAMS),
                  __name__)

#: The subsurface range of group 3: every light's map record, the maps, the material's parameters, its
#: 1-D table of exp(−σ·d), the table's bilinear sampler, and the maps' nearest one (gathers of raw depths).
ABSORPTION_SLOT = Slot("subsurface", "absorption", "techniques/subsurface/absorption.wgsl", layout=(
    (48, SS.FRAGMENT, "uniform", False),
    (49, SS.FRAGMENT, "depth-texture", "2d-array"),
    (50, SS.FRAGMENT, "uniform", False),
    (51, SS.FRAGMENT, "texture", "float"),
    (52, SS.FRAGMENT, "sampler", "filtering"),
    (53, SS.FRAGMENT, "sampler", "non-filtering"),
    (54, SS.FRAGMENT, "depth-texture", "2d-array"),
))


def _whole(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


@dataclass(frozen=True)
class Absorption(Options, Subsurface):
    """Light through the solid: color · exp(−σ · thickness) per light, the thickness from a light-space depth map.

    `sigma`: the extinction coefficient per RGB channel, per world unit (≥ 0; one number: all three);
    `color`: the scatter colour multiplying the light (None: the material's diffuse albedo); `map_size`: texels per side of each light's map
    (16–8192); `lut_size`: texels of the 1-D table of exp(−σ·d) (16–4096); `max_distance`: the longest
    tabulated thickness in world units (longer paths read its value; None: the object's bounding-box
    diagonal)."""

    sigma: tuple = (1.0, 2.0, 4.0)
    color: tuple | None = None
    map_size: int = 1024
    lut_size: int = 256
    max_distance: float | None = None

    slot_name = "absorption"

    def __post_init__(self):
        sigma = self.sigma
        if is_real(sigma):
            sigma = (sigma,) * 3
        object.__setattr__(self, "sigma", _rgb(sigma, "Absorption.sigma (extinction per world unit, per channel)"))
        if self.color is not None:
            object.__setattr__(self, "color", _rgb(self.color, "Absorption.color"))
        super().__post_init__()
        object.__setattr__(self, "map_size", int(self.map_size))
        object.__setattr__(self, "lut_size", int(self.lut_size))
        if self.max_distance is not None:
            object.__setattr__(self, "max_distance", float(self.max_distance))

    def check(self, name):
        if not (_whole(self.map_size) and 16 <= self.map_size <= 8192):
            raise InputError(f"{name['map_size']} must be a whole number of texels from 16 to 8192, got {self.map_size!r}")
        if not (_whole(self.lut_size) and 16 <= self.lut_size <= 4096):
            raise InputError(f"{name['lut_size']} must be a whole number of texels from 16 to 4096, got {self.lut_size!r}")
        d = self.max_distance
        if d is not None and not (is_real(d) and 0 < d < 1e6):
            raise InputError(f"{name['max_distance']} must be None (the object's size) or a distance above 0 and "
                             f"below 1e6 world units, got {d!r}")

    def check_mesh(self, mesh, name: str):
        if not mesh.is_closed:
            raise InputError(f"object {name!r} has an open mesh ({mesh.edges.open_edge_count} open edges), which has no "
                             "inside for Absorption to measure: close the mesh or give its material no Absorption")

    def transmittance(self, distance) -> np.ndarray:
        """numpy: exp(−σ·d) per channel (…×3) at distances `distance` (the table's exact values)."""
        return np.exp(-np.multiply.outer(np.asarray(distance, np.float64), np.asarray(self.sigma)))


def object_extent(obj) -> float:
    """The longest path through the object the default table must hold: its mesh's bounding-box diagonal × the
    transform's largest stretch (its largest singular value).  The same at every orientation, so a turning
    object keeps its table, uniform and bundles; never shorter than a chord of the object."""
    b = np.asarray(obj.mesh.bounds, np.float64)
    stretch = float(np.linalg.svd(np.asarray(obj.transform, np.float64)[:3, :3], compute_uv=False)[0])
    # Rounded to 6 digits: a rotation's singular values are 1 only to round-off, and the table is keyed by it.
    return max(float(f"{float(np.linalg.norm(b[1] - b[0])) * stretch:.6g}"), 1e-6)


def _table(gpu, absorption: Absorption, max_distance: float):
    """The 1-D table (N×1 texels): texel k holds exp(−σ · k·D/(N − 1)); cached per device and values."""
    key = (absorption.sigma, absorption.lut_size, max_distance)
    cache = gpu.cache("absorption_tables")
    view = cache.get(key)
    if view is None:
        d = np.linspace(0.0, max_distance, absorption.lut_size)
        rgba = np.concatenate([absorption.transmittance(d), np.ones((len(d), 1))], axis=1)
        view = cache[key] = gpu.texture(rgba[None].astype(np.float16), LUT_FORMAT, label="absorption table")
    return view


def absorbs(obj, style: Absorption | None):
    """The Absorption shading scene object (or part) `obj`: its material's own, else the frame-wide `style` for a
    closed mesh without a subsurface choice of its own (None: it does not absorb)."""
    own = obj.material.subsurface
    if own is not None:
        return own if isinstance(own, Absorption) else None
    if style is None or getattr(obj, "csg", None) is not None or not obj.mesh.is_closed:
        return None
    return style


class _Frame:
    """Per (renderer, scene): the light records' uniform buffer and what was last written to it."""

    def __init__(self, gpu):
        self.records = gpu.device.create_buffer(size=ABSORPTION_LIGHTS.dtype.itemsize, usage=BU.UNIFORM | BU.COPY_DST)
        self.written = None
        self.maps = None  # the owner's ShadowMapGpu after this frame's maps
        self.occluders = None  # every caster's maps in the same views
        self.encoder = None  # the frame they were drawn for (its command encoder)


_FRAMES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def light_records(st, lights) -> np.ndarray:
    """The AbsorptionLights record of the owner's maps `st` (numpy, the slot's uniform)."""
    rec = np.zeros((), ABSORPTION_LIGHTS.dtype)
    for i in lights:
        proj, m = st.projections[i], st.maps[i]
        rec["lights"][i]["world_to_light"] = np.asarray(proj.lookup, np.float32).T
        rec["lights"][i]["map"] = (proj.near, proj.far, 1.0 / m.size, m.first_layer)
        rec["lights"][i]["projection"] = (proj.focal, 0.0, 0.0, 0.0)
    return rec


def map_size(ctx) -> int:
    """The frame's light-map size: the largest asked for by the frame-wide choice or a material's own."""
    style = ctx.recipe.option(Absorption)
    sizes = [a.map_size for a in (absorbs(o, style) for o in ctx.scene.objects) if a is not None]
    return max(sizes, default=Absorption.map_size)


def encode_absorption_maps(ctx):
    """Stage "absorption maps": every light's map of the absorbing objects, then (frame-wide) the slot fills."""
    style = ctx.recipe.option(Absorption)
    casters = frozenset(i for i, o in enumerate(ctx.scene.objects) if absorbs(o, style) is not None)
    # The absorbers' shadow-map lookups in a pass of their own: beside the thickness's depth-map reads in one
    # fragment, lavapipe ran the in-pass lookups at twice the cost of the two apart (absorption + shadow maps
    # 2.1× a shadow-mapped frame). Only the absorbers: the other objects keep theirs inside the shading pass.
    ctx.masked_objects = ctx.masked_objects | casters
    frame = _FRAMES.get(ctx.scene_gpu)
    if frame is None:
        frame = _FRAMES[ctx.scene_gpu] = _Frame(ctx.gpu)
    lights = tuple(range(len(ctx.scene.lights)))
    # No bias: the map measures where the light enters, not whether a point is in front of it.
    size = map_size(ctx)
    st = shadow_map.encode_maps(ctx, lights, size=size, bias=0.0, slope=0.0, owner=OWNER, casters=casters,
                                one_texture=True, size_option="Absorption.map_size")
    # The same views with every caster: where something opaque is nearer the light than the absorber's entry,
    # the light never reaches the solid (a wall between the light and a candle).
    occluders = shadow_map.encode_maps(ctx, lights, size=size, bias=0.0, slope=0.0, owner=OCCLUDERS, one_texture=True,
                                       fit=casters, size_option="Absorption.map_size")
    assert all(occluders.maps[i].first_layer == st.maps[i].first_layer for i in lights)
    data = light_records(st, lights).tobytes()
    if frame.written != data:
        ctx.gpu.queue.write_buffer(frame.records, 0, data)
        frame.written = data
    frame.maps, frame.occluders, frame.encoder = st, occluders, ctx.encoder
    if style is not None:
        def provider(index, obj):
            # A row's scene object (a CSG primitive's: its CSG object, never a caster of the frame-wide choice).
            if obj.material.subsurface is None and getattr(obj, "index", index) in casters and absorbs(obj, style):
                return absorption_fill(ctx, obj, style)
            return None

        ctx.fill_slot("subsurface", provider, "absorption")


def absorption_fill(ctx, obj, absorption: Absorption):
    """The subsurface slot filled with `absorption` for `obj` in this frame (the maps of stage "absorption maps")."""
    if isinstance(ctx, SlotContext):
        return None  # outside a frame (the AOV pass): nothing is shaded, so nothing absorbs
    frame = _FRAMES.get(ctx.scene_gpu)
    if frame is None or frame.encoder is not ctx.encoder:
        return None  # no maps this frame (no lights, unlit shading): nothing is transmitted
    gpu = ctx.gpu
    distance = absorption.max_distance if absorption.max_distance is not None else object_extent(obj)
    # color.w = 0: the shader takes the material's albedo instead.
    color = (*absorption.color, 1.0) if absorption.color is not None else (0.0, 0.0, 0.0, 0.0)
    params = np.array([*color, distance, absorption.lut_size, 0.0, 0.0], np.float32)
    uniform = gpu.uniform(params.tobytes(), label="absorption")
    table = _table(gpu, absorption, distance)
    linear = sampler(gpu, mag_filter="linear", min_filter="linear", address_mode_u="clamp-to-edge",
                     address_mode_v="clamp-to-edge")
    records = {"buffer": frame.records, "offset": 0, "size": frame.records.size}
    view, occluders = frame.maps.flat_view, frame.occluders.flat_view
    nearest = sampler(gpu, address_mode_u="clamp-to-edge", address_mode_v="clamp-to-edge")
    return SlotFill(ABSORPTION_SLOT, (), ((48, records), (49, view), (50, uniform), (51, table), (52, linear),
                                          (53, nearest), (54, occluders)),
                    key=(frame.records, view, uniform["buffer"], table, occluders))


#: A material's own Absorption (Material(subsurface=cs.Absorption(...))) is drawn with the absorption slot.
ABSORPTION_MATERIAL_SLOT = MaterialSlot("subsurface", "absorption", absorption_fill)


def absorption_stages(recipe, scene) -> list:
    style = recipe.option(Absorption)
    absorbing = any(absorbs(o, style) is not None for o in scene.objects)
    if style is not None and not absorbing and scene.objects:
        raise InputError("frame-wide absorption measures the inside of closed meshes, and no object of this scene "
                         "without a subsurface of its own has a closed mesh: close a mesh or drop -t absorption")
    if not scene.lights or not absorbing:
        return []
    if recipe.shading == "unlit":
        if style is not None:
            raise InputError("absorption transmits the lights through the solid; unlit shading has none "
                             "(drop shading='unlit' or the Absorption)")
        return []  # materials' own Absorption: unlit, like the rest of their lighting
    return [Stage("absorption maps", LIGHT_SPACE, encode_absorption_maps, direct=True)]


# -- gallery cards and bench ------------------------------------------------------------------------------
def _absorption_vs_shadow_map(with_shadows: bool, width: int = 1024, height: int = 768, frames: int = 20,
                              warmup: int = 3) -> dict:
    """A bench figure: translucent-opaque with -t absorption (+ shadow maps) against the same scene shadow-mapped,
    frames interleaved (a static scene: both reuse their light maps); value = the median GPU ms ratio (wall
    where the device has no timestamps)."""
    from ...render.comparison import interleaved_medians
    from ...render.recipe import Recipe
    from ...render.registry import demo_scene

    name = "absorption + shadow-map" if with_shadows else "absorption"
    recipes = {name: Recipe(Absorption(), shadows="map" if with_shadows else None), "shadow-map": Recipe(shadows="map")}
    med, timestamps = interleaved_medians({k: demo_scene("translucent-opaque") for k in recipes}, recipes, width, height,
                                          frames, warmup)
    column = 2 if timestamps else 0
    (aw, ac, ag), (sw, sc, sg) = med[name], med["shadow-map"]
    ratio = med[name][column] / med["shadow-map"][column] if med["shadow-map"][column] > 0 else float("nan")
    return {"name": f"subsurface / {name} vs shadow-map, translucent-opaque: {'GPU' if column == 2 else 'wall'} ratio "
                    f"{ratio:.3f} (target ≤ 1.5; {width}x{height}, {frames} frames interleaved, maps reused; wall {aw:.1f} "
                    f"vs {sw:.1f} ms, CPU {ac:.1f} vs {sc:.1f} ms, GPU {ag:.2f} vs {sg:.2f} ms)",
            "value": ratio, "unit": "× shadow-map"}


def without_absorption(frame, scene):
    """(The card's frame rendered again on a float target, it less the same frame of a copy of the scene and
    recipe without any Absorption): the transmitted light alone, for the card oracle checks.transmitted."""
    from dataclasses import replace

    from ...render.renderer import Renderer
    from ...scene.scene import Scene

    plain = Scene(scene.background, scene.ambient, name=scene.name)
    plain.environment = scene.environment
    for o in scene.objects:
        material = replace(o.material, subsurface=None) if isinstance(o.material.subsurface, Absorption) else o.material
        plain.add(o.csg if o.csg is not None else o.mesh, material=material, transform=o.transform, name=o.name)
    for light in scene.lights:
        plain.add_light(light)
    recipe = replace(frame.recipe, color_format="rgba32float")
    renderer = Renderer(frame.width, frame.height)
    both = renderer.render(scene, frame.camera, recipe)
    without = renderer.render(plain, frame.camera,
                              replace(recipe, options=tuple(o for o in recipe.options if not isinstance(o, Absorption))))
    return both, both.color[..., :3] - without.color[..., :3]


TRANSMITTED = checks.transmitted(without_absorption)
CARDS = (
    Card("absorption", "Subsurface: depth-map absorption (frame-wide)", "translucent-opaque", ("blinn-phong", "absorption"),
         "-t absorption: each closed solid's thickness towards every light from a light-space depth map of its own (the "
         "shadow-map pass, no bias), color · exp(−σ·d) per channel from a 1-D table added to the Blinn-Phong lighting; "
         "the colour is each material's own albedo. The ground (open) does not absorb.", check=TRANSMITTED),
    Card("translucent", "Subsurface: wax, marble, jade (own wrap + absorption, shadow maps)", "translucent",
         ("blinn-phong", "shadow-map"),
         "Each material's own Wrap and Absorption (σ per channel: wax lets red through, jade green), lit from behind "
         "by a spot light; shadow maps darken the surface lighting while the light through the solids is added outside "
         "them.", check=checks.combined(checks.visibility(), TRANSMITTED)),
)

PART = {
    "options": (Absorption,),
    "stages": (absorption_stages,),
    "slots": (ABSORPTION_SLOT, ABSORPTION_MATERIAL_SLOT),
    "cli_names": {"absorption": ("depth-map absorption: every closed mesh without its own subsurface transmits "
                                 "color · exp(−σ·thickness) of each light, the thickness from a light-space depth map",
                                 {"options": (Absorption(),)})},
    "cards": CARDS,
    # Frame.aov("absorption_map{i}"): light i's map of the absorbing objects, drawn as the shadow maps are.
    "debug_views": {f"absorption_map{i}": (lambda frame, name=f"absorption_map{i}": shadow_map_view(frame, name))
                    for i in range(MAX_LIGHTS)},
    # translucent-opaque shadow-mapped is the base the issue's ≤ 1.5× compares with (wrap's rows hold it plain).
    "bench_rows": (("translucent-opaque", ("shadow-map",)), ("translucent-opaque", ("absorption",)),
                   ("translucent-opaque", ("absorption", "shadow-map")), ("translucent", ("shadow-map",))),
    # The fair figure first: absorption alone against shadow maps alone, both on the same lights and scene.
    "bench_figures": (lambda: _absorption_vs_shadow_map(False), lambda: _absorption_vs_shadow_map(True)),
}
