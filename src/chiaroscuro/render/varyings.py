"""The forward pass's vertex outputs and entry points, declared once and written out as WGSL.

lavapipe interpolates every vertex output, read or not (four unused vec4 cost a pixel-bound frame about
6 %), and WGSL's entry-point structs cannot nest, so each combination of slots with per-vertex data
(Slot.per_vertex: the surface slot's tangent frame, the ambient slot's baked records, the visibility slot's
light-space positions) needs its own vertex output struct and entry points.  Rather than write the eight
combinations (and their depth-writing fragment variants) by hand, they are generated here from one list of
fields, like gpu/layout.py's structs: the text is registered as the include "render/shaders/forward_io.wgsl"
(no template, no slot text: the slots stay files, render/shading.py).

For each subset K of PER_VERTEX's kinds (in that order), with suffix "_" + "_".join(K) ("" for none):
    struct Varyings<Suffix>        the core fields + each kind's fields, at fixed locations
    vs_forward<suffix>             forward_vertex + each kind's vertex function
    fs_forward<suffix>             shade(...).color
    fs_forward_depth<suffix>       + @builtin(frag_depth) from the surface's position (K has "surface":
                                   a surface slot that writes depth, e.g. distance-map displacement)
and, for the passes that only need the surface (render/renderer.py): fs_aov_surface[_depth] and
fs_depth_surface (the depth pre-pass of depth-writing surfaces); and for draws that read neither uv nor
vertex colours, struct VaryingsPlain and PLAIN_ENTRIES' entries (vs_forward_plain, fs_forward_plain, fs_aov_plain);
for unlit draws that read neither, struct VaryingsClip and vs_clip (UNLIT_PLAIN_ENTRIES).  `vertex_entries(prefix, core, params)`
writes the vertex entries of another core vertex function (the CSG primitives', techniques/csg),
`fragment_entries(prefix, function, returns)` the fragment entries of another pass through the slots (the
texture-space diffusion's light map, techniques/subsurface).
"""

from __future__ import annotations

from itertools import combinations
from typing import NamedTuple

from ..gpu.layout import register_generated


class Field(NamedTuple):
    name: str  # in the vertex output struct
    wgsl: str
    location: int


class PerVertex(NamedTuple):
    """One slot kind's per-vertex data: its struct (slot_interface.wgsl), the vertex output fields that carry
    it, how the vertex stage computes it (`d` the struct value) and how the fragment rebuilds it (`in`)."""

    kind: str
    fields: tuple
    compute: str  # WGSL expression in `v` (VertexIn), `t` (TangentIn), `world` (vec4 world position)
    pack: tuple  # per field: expression in `d`
    unpack: str  # WGSL expression in `in`
    none: str  # the value when the draw's slot of this kind has no per-vertex data


#: The core fields every forward vertex output carries (VertexOut, forward_shading.wgsl's forward_vertex).
CORE = (Field("world", "vec3<f32>", 0), Field("normal", "vec3<f32>", 1), Field("uv", "vec2<f32>", 2),
        Field("color", "vec3<f32>", 3))

PER_VERTEX = (
    PerVertex("surface", (Field("tangent", "vec4<f32>", 10),), "surface_vertex(v, t.tangent)", ("d.tangent",),
              "SurfaceVarying(in.tangent)", "SurfaceVarying(vec4<f32>(0.0))"),
    PerVertex("ambient", (Field("ambient_front", "vec4<f32>", 4), Field("ambient_back", "vec4<f32>", 5)),
              "ambient_vertex(v)", ("d.front", "d.back"), "AmbientVarying(in.ambient_front, in.ambient_back)",
              "AmbientVarying(vec4<f32>(0.0), vec4<f32>(0.0))"),
    PerVertex("visibility", tuple(Field(f"light_space_{i}", "vec4<f32>", 6 + i) for i in range(4)),
              "visibility_vertex(world)", tuple(f"d.light_space[{i}]" for i in range(4)),
              "VisibilityVarying(array<vec4<f32>, 4>(in.light_space_0, in.light_space_1, in.light_space_2, in.light_space_3))",
              "VisibilityVarying(array<vec4<f32>, 4>(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0)))"),
)
#: The core of the draws that read neither uv nor vertex colours (shading.trimmed_entries decides): lavapipe's
#: vertex stage pays per output component, declared and unread alike (the five of uv and colour cost
#: a 204k-triangle frame 9-10 % of its geometry time), so these draws' outputs carry only what they read;
#: the fragment sees uv 0 and colour 1 (a mesh without colours: HAS_VERTEX_COLORS = 0).
PLAIN = tuple(f for f in CORE if f.name in ("world", "normal"))
PLAIN_STRUCT = "VaryingsPlain"
#: Each forward entry without per-vertex data -> its twin with the plain core.
PLAIN_ENTRIES = {"vs_forward": "vs_forward_plain", "fs_forward": "fs_forward_plain", "vs_position": "vs_forward_plain",
                 "fs_aov": "fs_aov_plain", None: None}
#: The unlit fragment reads only uv and vertex colour (forward.wgsl's fs_unlit: albedo × texture + emissive), so an
#: unlit draw with no texture and no vertex colours carries the clip position alone (shading.unlit_entries): the
#: eleven components of world, normal, uv and colour are all unread there.
CLIP_STRUCT = "VaryingsClip"
UNLIT_ENTRIES, UNLIT_PLAIN_ENTRIES = ("vs_position", "fs_unlit"), ("vs_clip", "fs_unlit_plain")
KINDS = tuple(p.kind for p in PER_VERTEX)
_BY_KIND = {p.kind: p for p in PER_VERTEX}
#: The mesh's tangent frame (xyz, w = handedness; gpu/pipelines.MESH_VERTEX location 3), read only by the
#: entries whose surface slot has per-vertex data: the others do not declare it, so the vertex fetch skips it.
TANGENT_IN = "struct TangentIn {\n    @location(3) tangent: vec4<f32>,\n};"


def suffix(kinds) -> str:
    return "".join("_" + k for k in kinds)


def _struct_name(kinds) -> str:
    return "Varyings" + "".join(k.capitalize() for k in kinds) if kinds else "VertexOut"


def subsets():
    for n in range(len(KINDS) + 1):
        yield from combinations(KINDS, n)


def entry_points(kinds, writes_depth: bool = False) -> tuple:
    """(vertex entry, fragment entry) of the forward pass for the slot kinds with per-vertex data `kinds`
    (any order); `writes_depth`: the surface slot writes the fragment's depth."""
    kinds = tuple(k for k in KINDS if k in kinds)
    if writes_depth and "surface" not in kinds:
        raise ValueError("a surface slot that writes depth has per-vertex data (the tangent frame)")
    return f"vs_forward{suffix(kinds)}", f"fs_forward{'_depth' if writes_depth else ''}{suffix(kinds)}"


def _struct(kinds) -> str:
    fields = CORE + tuple(f for k in kinds for f in _BY_KIND[k].fields)
    lines = ["    @invariant @builtin(position) clip: vec4<f32>,"]
    lines += [f"    @location({f.location}) {f.name}: {f.wgsl}," for f in fields]
    return f"struct {_struct_name(kinds)} {{\n" + "\n".join(lines) + "\n};"


def vertex_entries(prefix: str, core: str, params: str = "") -> str:
    """The vertex entries `prefix` + suffix(K) for every subset K: `core` (a WGSL call in `v` returning
    VertexOut) plus each kind's per-vertex data.  `params`: more entry parameters `core` uses."""
    out = []
    for kinds in subsets():
        args = ["v: VertexIn"] + (["t: TangentIn"] if "surface" in kinds else []) + ([params] if params else [])
        body = [f"    let b = {core};"]
        if "visibility" in kinds:
            body.append("    let world = object.model * vec4<f32>(v.position, 1.0);")
        values = ["b.clip"] + [f"b.{f.name}" for f in CORE]
        for k in kinds:
            p = _BY_KIND[k]
            body.append(f"    let d_{k} = {p.compute};")
            values += [e.replace("d.", f"d_{k}.") for e in p.pack]
        body.append(f"    return {_struct_name(kinds)}({', '.join(values)});")
        out.append(f"@vertex\nfn {prefix}{suffix(kinds)}({', '.join(args)}) -> {_struct_name(kinds)} {{\n"
                   + "\n".join(body) + "\n}")
    return "\n\n".join(out)


def _core_of(kinds) -> str:
    return "VertexOut(in.clip, " + ", ".join(f"in.{f.name}" for f in CORE) + ")"


def _slot_data(kinds) -> str:
    return ", ".join(_BY_KIND[k].unpack if k in kinds else _BY_KIND[k].none for k in KINDS)


def _fragment_entries(kinds) -> str:
    s = _struct_name(kinds)
    call = f"shade({_core_of(kinds)}, {_slot_data(kinds)}, front)"
    text = (f"@fragment\nfn fs_forward{suffix(kinds)}(in: {s}, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {{\n"
            f"    return {call}.color;\n}}")
    if "surface" in kinds:
        text += (f"\n\n@fragment\nfn fs_forward_depth{suffix(kinds)}(in: {s}, @builtin(front_facing) front: bool) -> ShadedFragment {{\n"
                 f"    let shaded = {call};\n"
                 f"    return ShadedFragment(shaded.color, depth_at(shaded.position));\n}}")
    return text


def fragment_entries(prefix: str, function: str, returns: str) -> str:
    """The fragment entries `prefix` + suffix(K) for every subset K, each returning `function`(VertexOut,
    SurfaceVarying, AmbientVarying, VisibilityVarying, front) of type `returns`: another pass through the
    forward varyings and slots (vertex_entries' outputs; techniques/subsurface/diffusion.py's light map)."""
    return "\n\n".join(f"@fragment\nfn {prefix}{suffix(k)}(in: {_struct_name(k)}, @builtin(front_facing) front: bool) -> {returns} {{\n"
                       f"    return {function}({_core_of(k)}, {_slot_data(k)}, front);\n}}" for k in subsets())


def _surface_passes() -> str:
    """The AOV pass and the depth pre-pass through the surface slot (vs_forward_surface's varyings)."""
    s = _struct_name(("surface",))
    sample = f"surface_sample({_core_of(('surface',))}, SurfaceVarying(in.tangent), front)"
    return (f"@fragment\nfn fs_aov_surface(in: {s}, @builtin(front_facing) front: bool) -> AovOut {{\n"
            f"    return aov_of({sample});\n}}\n\n"
            f"@fragment\nfn fs_aov_surface_depth(in: {s}, @builtin(front_facing) front: bool) -> AovDepthOut {{\n"
            f"    let s = {sample};\n"
            f"    let aov = aov_of(s);\n"
            f"    return AovDepthOut(aov.normal, aov.position, aov.object, depth_at(s.position));\n}}\n\n"
            f"@fragment\nfn fs_depth_surface(in: {s}, @builtin(front_facing) front: bool) -> @builtin(frag_depth) f32 {{\n"
            f"    return surface_depth({sample}.position);\n}}")


def _forward_io() -> str:
    core = ("// The core vertex output of every forward draw (forward_shading.wgsl's forward_vertex).\n"
            "struct VertexOut {\n    @invariant @builtin(position) clip: vec4<f32>,\n"
            + "\n".join(f"    @location({f.location}) {f.name}: {f.wgsl}," for f in CORE) + "\n};")
    parts = [f"// Generated by render/varyings.py from its declarations: edit those.\n\n{core}", TANGENT_IN]
    parts += [_struct(k) for k in subsets() if k]
    plain = ", ".join(f"in.{f.name}" if f in PLAIN else none for f, none in zip(CORE, _PLAIN_NONE))
    parts.append(f"struct {PLAIN_STRUCT} {{\n    @invariant @builtin(position) clip: vec4<f32>,\n"
                 + "\n".join(f"    @location({f.location}) {f.name}: {f.wgsl}," for f in PLAIN) + "\n};\n\n"
                 f"// The core as the slots read it: uv 0, colour 1 (what forward_vertex gives a mesh without colours).\n"
                 f"fn vertex_out_plain(in: {PLAIN_STRUCT}) -> VertexOut {{\n    return VertexOut(in.clip, {plain});\n}}")
    parts.append(f"struct {CLIP_STRUCT} {{\n    @invariant @builtin(position) clip: vec4<f32>,\n}};")
    return "\n\n".join(parts) + "\n"


#: What the plain core's fragment sees for each CORE field it does not carry.
_PLAIN_NONE = ("", "", "vec2<f32>(0.0)", "vec3<f32>(1.0)")


def _plain_entries() -> str:
    """vs_forward_plain (also the depth pre-pass's), fs_forward_plain and fs_aov_plain: PLAIN_ENTRIES; vs_clip
    (UNLIT_PLAIN_ENTRIES; its fragment, fs_unlit_plain, is forward.wgsl's)."""
    s, core = PLAIN_STRUCT, "vertex_out_plain(in)"
    values = ", ".join(["b.clip"] + [f"b.{f.name}" for f in PLAIN])
    return (f"@vertex\nfn vs_forward_plain(v: VertexIn) -> {s} {{\n    let b = forward_vertex(v);\n    return {s}({values});\n}}\n\n"
            f"@fragment\nfn fs_forward_plain(in: {s}, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {{\n"
            f"    return shade({core}, {_slot_data(())}, front).color;\n}}\n\n"
            f"@fragment\nfn fs_aov_plain(in: {s}, @builtin(front_facing) front: bool) -> AovOut {{\n"
            f"    return aov_of(surface_sample({core}, SurfaceVarying(vec4<f32>(0.0)), front));\n}}\n\n"
            f"@vertex\nfn {UNLIT_PLAIN_ENTRIES[0]}(v: VertexIn) -> {CLIP_STRUCT} {{\n    return {CLIP_STRUCT}(forward_vertex(v).clip);\n}}")


def _forward_entries() -> str:
    parts = ["// Generated by render/varyings.py from its declarations: edit those.",
             vertex_entries("vs_forward", "forward_vertex(v)")]
    parts += [_fragment_entries(k) for k in subsets()]
    parts.append(_surface_passes())
    parts.append(_plain_entries())
    return "\n\n".join(parts) + "\n"


register_generated("render/shaders/forward_io.wgsl", _forward_io())
register_generated("render/shaders/forward_entries.wgsl", _forward_entries())
