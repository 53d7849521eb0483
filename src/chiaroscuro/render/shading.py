"""The forward fragment, assembled from slots (DESIGN.md "Shading is composed, never replaced").

Each object is shaded by render/forward.wgsl's fixed composition (slot_interface.wgsl) of one choice per
slot kind:

    surface      how the shading normal (uv, position) is found      vertex-normal
    brdf         light reflected for one light direction             blinn-phong, toon (techniques/npr)
    ambient      the ambient term's accessibility and bent normal     constant, accessibility (techniques/ambient)
    environment  light from the environment                          none, environment (techniques/environment)
    visibility   per-light shadowing                                  masks, in-pass map lookups (techniques/shadows)
    tone         the shaded colour as drawn                           none, hatching (techniques/npr)
    subsurface   light scattered inside the solid                     none, absorption, diffusion (techniques/subsurface)

A slot choice is a WGSL file defining its kind's functions, the group-3 bindings it declares (in its kind's
range of 8, FIRST_BINDING, so the choices of one draw never collide) and, per draw, its override constants
and resources (a `SlotFill`).  The pipeline is built from the chosen files and keyed by them: no text is
generated, a choice is a file.

Who chooses: a frame-wide provider a technique's stage registers on the FrameContext
(`ctx.fill_slot(kind, provider, technique)`: the shadow-map lookups, ambient occlusion, the environment, a
frame-wide toon style), else the material's own choice for that kind (`Material(brdf=cs.Toon(...))`, through
the MaterialSlot a technique's record lists), else the default.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Callable, Mapping, NamedTuple

from ..errors import InputError
from .varyings import PLAIN_ENTRIES, UNLIT_ENTRIES, UNLIT_PLAIN_ENTRIES, entry_points
from ..scene.parts import ShadedPart, shaded_parts  # noqa: F401  (the rows slots index: ObjectData.ids.y)

SLOT_KINDS = ("surface", "brdf", "ambient", "environment", "visibility", "tone", "subsurface")
#: The bind group of the slots' own resources (groups 0–2: frame, object, visibility masks).
SLOT_GROUP = 3
#: First group-3 binding of each kind; a slot's bindings lie in [first, first + 8).
FIRST_BINDING = {"surface": 0, "brdf": 8, "ambient": 16, "environment": 24, "visibility": 32, "tone": 40, "subsurface": 48}
BINDINGS_PER_KIND = 8
#: The composition every slot choice is assembled with.
FORWARD_SHADER = "render/forward.wgsl"
#: The forward pass's entry points with the default slots (no per-vertex data; render/varyings.py).
DEFAULT_ENTRIES = entry_points(())


def _check_kind(kind):
    if kind not in SLOT_KINDS:
        raise ValueError(f"unknown slot kind {kind!r}; the kinds are {', '.join(SLOT_KINDS)}")


@dataclass(frozen=True, eq=False)
class Slot:
    """One choice for one slot kind: its WGSL file and the group-3 layout entries it declares
    ((binding, visibility, kind, detail), as gpu.pipelines.bind_group_layout takes them).  Compared by
    identity (a slot is made once, at import), so cache keys holding it hash fast."""

    kind: str
    name: str
    wgsl: str
    layout: tuple = ()
    #: The slot has per-vertex data (surface_vertex's, ambient_vertex's or visibility_vertex's): drawn with
    #: the entry points whose vertex output carries it (render/varyings.py); draws without such a slot carry none.
    per_vertex: bool = False
    #: A surface slot that moves the surface off the mesh (distance-map displacement): its fragments write
    #: their depth (and may be discarded), so the depth pre-pass and the AOV pass run it too.
    writes_depth: bool = False
    #: The slot's functions may read the surface's uv or the mesh's vertex colour (VertexOut.uv / .color); a
    #: draw none of whose slots, nor its material's textures, nor its mesh's colours need them is drawn with
    #: outputs without them (render/varyings.PLAIN_ENTRIES).  True unless the slot's file is known not to.
    reads_uv: bool = True
    #: What the slot computes follows the viewer (a parallax offset, a distance map's traced ray): a pass that
    #: keeps what it drew from frame to frame (the diffusion light map) keys it on the camera too.
    reads_view: bool = False

    def __post_init__(self):
        _check_kind(self.kind)
        if self.per_vertex and self.kind not in ("surface", "ambient", "visibility"):
            raise ValueError(f"slot {self.name!r}: only surface, ambient and visibility slots carry per-vertex data")
        if self.writes_depth and not (self.kind == "surface" and self.per_vertex):
            raise ValueError(f"slot {self.name!r}: only a surface slot with per-vertex data (its tangent frame) writes depth")
        first = FIRST_BINDING[self.kind]
        for entry in self.layout:
            if not first <= entry[0] < first + BINDINGS_PER_KIND:
                raise ValueError(f"slot {self.name!r} declares binding {entry[0]}, outside the {self.kind} range "
                                 f"{first}..{first + BINDINGS_PER_KIND - 1}")


@dataclass(frozen=True, eq=False)
class SlotFill:
    """A slot choice for one draw: the slot, its override constants and its resources ((binding, resource),
    one per layout entry).  `key` identifies the resources for the caches (bundles, bind groups): two fills
    with equal keys bind the same things; make it the GPU objects themselves (they are held by the caches, so
    their ids are never reused while a cached entry names them)."""

    slot: Slot
    constants: tuple = ()
    resources: tuple = ()
    key: object = None

    def __post_init__(self):
        #: What the caches key a fill by (computed once: slot_spec reads it for every object every frame).
        object.__setattr__(self, "cache_key", (self.slot, self.constants, self.key))


# The defaults read no uv (vertex_normal.wgsl hands it on in Surface.uv, which only the material's textures read).
VERTEX_NORMAL = Slot("surface", "vertex-normal", "render/slots/vertex_normal.wgsl", reads_uv=False)
BLINN_PHONG = Slot("brdf", "blinn-phong", "render/slots/blinn_phong.wgsl", reads_uv=False)
CONSTANT_AMBIENT = Slot("ambient", "constant", "render/slots/constant_ambient.wgsl", reads_uv=False)
NO_ENVIRONMENT = Slot("environment", "none", "render/slots/no_environment.wgsl", reads_uv=False)
VISIBILITY_MASKS = Slot("visibility", "masks", "render/slots/visibility_masks.wgsl", reads_uv=False)
NO_TONE = Slot("tone", "none", "render/slots/no_tone.wgsl", reads_uv=False)
NO_SUBSURFACE = Slot("subsurface", "none", "render/slots/no_subsurface.wgsl", reads_uv=False)
DEFAULT_FILLS = {s.kind: SlotFill(s) for s in (VERTEX_NORMAL, BLINN_PHONG, CONSTANT_AMBIENT, NO_ENVIRONMENT, VISIBILITY_MASKS,
                                               NO_TONE, NO_SUBSURFACE)}


@dataclass(frozen=True)
class MaterialSlot:
    """How a material's own choice for a slot kind is drawn (Material.brdf = cs.Toon(...), whose `slot_name`
    is `name`): `bind(ctx, obj, choice)` -> its SlotFill.  The technique implementing the choice lists it in
    its record's `slots` (render/registry.py)."""

    kind: str
    name: str
    bind: Callable

    def __post_init__(self):
        _check_kind(self.kind)


#: The Material field holding its own choice for a slot kind (scene/material.py).
MATERIAL_CHOICES = {"brdf": "brdf", "surface": "surface", "tone": "tone", "subsurface": "subsurface"}


def material_choice(material, kind):
    """The material's own choice for a slot kind (None: it has none for this kind)."""
    field = MATERIAL_CHOICES.get(kind)
    return getattr(material, field, None) if field else None


class SlotContext(NamedTuple):
    """What a MaterialSlot's bind sees outside a frame (the AOV pass): the device and the scene's GPU state."""

    gpu: object
    scene_gpu: object
    slot_providers: Mapping = MappingProxyType({})  # none: only the material's own choices


def _material_fill(ctx, obj, kind):
    choice = material_choice(obj.material, kind)
    if choice is None:
        return None
    name = getattr(choice, "slot_name", None)
    if name == DEFAULT_FILLS[kind].slot.name:
        return None
    from .registry import material_slot

    binder = material_slot(kind, name)
    if binder is None:
        raise InputError(f"no technique implements the {kind} {name!r} of the material of {obj.name!r}")
    return binder.bind(ctx, obj, choice)


def object_fills(ctx, index: int, obj, providers=None) -> tuple:
    """The slot fill of every kind (SLOT_KINDS order) for scene object `index` in this frame (`providers`:
    {kind: (provider, technique)}, default the frame's, ctx.slot_providers)."""
    providers = ctx.slot_providers if providers is None else providers
    fills = []
    for kind in SLOT_KINDS:
        fill = None
        provider = providers.get(kind)
        if provider is not None:
            fill = provider[0](index, obj)
        if fill is None:
            fill = _material_fill(ctx, obj, kind)
        fills.append(fill or DEFAULT_FILLS[kind])
    return tuple(fills)


def shader_of(fills) -> tuple:
    """The assembled module's files: the composition, then each chosen slot's file."""
    return (FORWARD_SHADER,) + tuple(f.slot.wgsl for f in fills)


#: The forward shader with every default slot (depth pre-pass, AOVs, unlit: no slot resources needed).
DEFAULT_SHADER = shader_of(tuple(DEFAULT_FILLS[k] for k in SLOT_KINDS))


def slot_constants(fills) -> tuple:
    return tuple(c for f in fills for c in f.constants)


def slot_layout(fills) -> tuple:
    """The group-3 layout entries of these fills, by binding."""
    return tuple(sorted((e for f in fills for e in f.slot.layout), key=lambda e: e[0]))


def slot_spec(gpu, fills, cache: dict) -> tuple:
    """(shader files, override constants, (layout entries, bind group) of group 3 or None when the fills bind
    nothing, cache key, (vertex entry, fragment entry) of the forward pass, whether the surface writes its
    depth) of one draw's fills.  Cached in
    `cache` (the scene's SceneGpu.slot_specs: the resources are mostly the scene's own, so they go with it) by
    the fills' keys; the entry keeps the resources alive with their group, so a key's GPU objects are never
    freed and their ids reused."""
    key = tuple(f.cache_key for f in fills)
    hit = cache.get(key)
    if hit is None:
        layout = slot_layout(fills)
        group = None
        if layout:
            from ..gpu.pipelines import bind_group_layout

            entries = [{"binding": b, "resource": r} for f in fills for b, r in f.resources]
            group = (layout, gpu.device.create_bind_group(layout=bind_group_layout(gpu, layout), entries=entries))
        per_vertex = tuple(f.slot.kind for f in fills if f.slot.per_vertex)
        writes_depth = any(f.slot.writes_depth for f in fills)
        hit = cache[key] = (shader_of(fills), slot_constants(fills), group, key, entry_points(per_vertex, writes_depth),
                            writes_depth, tuple(r for f in fills for _, r in f.resources))
    return hit[:6]


def shading_spec(ctx, index: int, obj, providers=None) -> tuple:
    """(assembled shader, slot constants, group 3 or None, cache key, entry points, writes depth) of one draw
    through the forward fragment:
    scene object `index`, or a part drawn for it by a technique (`obj` then anything with the object's
    `material` and `name`, e.g. a ShadedPart); the forward pass and CSG's shading pass both use it."""
    return slot_spec(ctx.gpu, object_fills(ctx, index, obj, providers), ctx.scene_gpu.slot_specs)


#: Whether draws may take the plain outputs (PLAIN_ENTRIES) where nothing reads uv or vertex colour; False
#: draws every object with the full ones (the reference tests/test_trimmed_varyings.py compares with).
TRIM_VARYINGS = True


def _plain(spec, reads_uv: bool) -> tuple:
    """`spec` (shading_spec's or surface_spec's) with its entries' plain twins where `reads_uv` is False."""
    entries = spec[4]
    if reads_uv or not TRIM_VARYINGS or any(e not in PLAIN_ENTRIES for e in entries):
        return spec
    return spec[:4] + (tuple(PLAIN_ENTRIES[e] for e in entries),) + spec[5:]


def trimmed_entries(spec, obj) -> tuple:
    """A forward-pass shading_spec of scene object `obj` drawn with the plain outputs when none of its slots,
    its material's textures or its mesh's vertex colours read uv or colour (the common Blinn-Phong draw).
    For the forward pass's own draws only: a technique with its own vertex entries (CSG) names them itself."""
    reads = any(fill_key[0].reads_uv for fill_key in spec[3]) or _reads_texture_or_colour(obj)
    return _plain(spec, reads)


def _reads_texture_or_colour(obj) -> bool:
    """Whether scene object `obj`'s own draw reads uv or vertex colour: its material has a texture or its mesh
    vertex colours (the slots' reads aside)."""
    from .scene_gpu import texture_terms

    return texture_terms(obj.material) != 0 or obj.mesh.has_colors


def unlit_entries(obj) -> tuple:
    """(vertex entry, fragment entry) of scene object `obj`'s unlit draw: the clip position alone
    (UNLIT_PLAIN_ENTRIES) when its material has no texture and its mesh no vertex colours, else the full outputs."""
    if TRIM_VARYINGS and not _reads_texture_or_colour(obj):
        return UNLIT_PLAIN_ENTRIES
    return UNLIT_ENTRIES


#: The entries of the passes that need only an object's surface (render/varyings.py), by (the surface slot
#: has per-vertex data, it writes depth): the depth pre-pass (fragment None: the rasteriser's depth; its
#: vertex outputs go nowhere, so the plain ones) and the AOV pass (plain where the surface slot reads no uv:
#: surface_spec).  A technique's own surface pass (the NPR edges' input) gives its own, with its WGSL file.
DEPTH_PASS_ENTRIES = {(False, False): ("vs_position", None), (True, False): ("vs_position", None),
                      (True, True): ("vs_forward_surface", "fs_depth_surface")}
AOV_PASS_ENTRIES = {(False, False): ("vs_position", "fs_aov"), (True, False): ("vs_forward_surface", "fs_aov_surface"),
                    (True, True): ("vs_forward_surface", "fs_aov_surface_depth")}


def surface_spec(ctx, index: int, obj, entries: dict, extra_files: tuple = (), providers=None) -> tuple:
    """(shader, slot constants, group 3 or None, cache key, (vertex entry, fragment entry), writes depth) of
    scene object `index` in a pass that needs only its surface (`entries`: DEPTH_PASS_ENTRIES, AOV_PASS_ENTRIES or a
    technique's own, whose fragments live in `extra_files`, assembled after the forward module): its
    surface slot's fill, the defaults for the other kinds."""
    fill = object_fills(ctx, index, obj, providers)[0]
    fills = (fill,) + tuple(DEFAULT_FILLS[k] for k in SLOT_KINDS[1:])
    spec = slot_spec(ctx.gpu, fills, ctx.scene_gpu.slot_specs)
    own = (spec[0] + tuple(extra_files),) + spec[1:4] + (entries[(fill.slot.per_vertex, fill.slot.writes_depth)], spec[5])
    if entries is DEPTH_PASS_ENTRIES or entries is AOV_PASS_ENTRIES:  # a technique's own entries have no plain twins
        return _plain(own, fill.slot.reads_uv and entries is AOV_PASS_ENTRIES)
    return own


def writes_depth(spec) -> bool:
    """Whether a shading_spec's or surface_spec's surface writes its own depth (its fragment moves it: tested
    nearer-or-equal, not `equal`, over a finished depth buffer)."""
    return spec[5]
