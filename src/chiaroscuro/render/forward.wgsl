// The forward pass ("scene") composed from its slots, the depth pre-pass's vertex stage, the AOV pass
// (world normal, world position, object id for Frame.aov()) and unlit shading.
// The slot functions come from the slot files render/shading.py assembles with this file, one per kind
// (slot_interface.wgsl lists them); the composition below is the only place that combines them.
#include "forward_shading.wgsl"

// `out` with the ambient slot's per-vertex data of vertex `v` (every vertex stage of the assembled module:
// vs_main, vs_mapped, and the CSG primitives' vs_csg_forward).
fn with_slot_varyings(base: VertexOut, v: VertexIn) -> VertexOut {
    var out = base;
    let a = ambient_vertex(v);
    out.ambient_front = a.front;
    out.ambient_back = a.back;
    return out;
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    return with_slot_varyings(forward_vertex(v), v);
}

// For a visibility slot with per-vertex data (Slot.per_vertex: the in-pass shadow-map lookups).
@vertex
fn vs_mapped(v: VertexIn) -> MappedVertexOut {
    let world = object.model * vec4<f32>(v.position, 1.0);
    let base = with_slot_varyings(forward_vertex(v), v);
    let q = visibility_vertex(world);
    return MappedVertexOut(base.clip, base.world, base.normal, base.uv, base.color, base.ambient_front, base.ambient_back,
                           q.light_space[0], q.light_space[1], q.light_space[2], q.light_space[3]);
}

// Position only (depth pre-pass, AOV pass): the same forward_vertex, so depth `equal` holds.
@vertex
fn vs_position(v: VertexIn) -> VertexOut {
    return forward_vertex(v);
}

// The composition (slot_interface.wgsl): the only place that combines the slots.
fn shade(in: VertexOut, q: VisibilityVarying, front: bool) -> vec4<f32> {
    let s = surface_sample(in, front);
    let p = material_params(s, in.color);
    let a = ambient_term(s, AmbientVarying(in.ambient_front, in.ambient_back), front);
    let wo = normalize(frame.eye.xyz - s.position);
    var local = p.emissive + a.accessibility * p.ambient * frame.ambient.rgb;
    for (var i = 0u; i < LIGHT_COUNT; i++) {
        let l = light_at(i, s.position);
        let c = l.radiance * brdf_cos(s, p, l.to_light, wo);
        local += c * light_visibility_at(i, in.clip.xy, q, any(c > vec3<f32>(0.0)));
    }
    let e = environment_light(s, p, wo, a, front);
    return vec4<f32>(e.keep * (local + e.light) + e.seen, 1.0);
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let none = vec4<f32>(0.0);
    return shade(in, VisibilityVarying(array<vec4<f32>, 4>(none, none, none, none)), front);
}

@fragment
fn fs_mapped(in: MappedVertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let core = VertexOut(in.clip, in.world, in.normal, in.uv, in.color, in.ambient_front, in.ambient_back);
    return shade(core, VisibilityVarying(array<vec4<f32>, 4>(in.light_space_0, in.light_space_1, in.light_space_2,
                                                             in.light_space_3)), front);
}

// AovOut: render/shaders/mesh_io.wgsl (shared with the CSG passes).
@fragment
fn fs_aov(in: VertexOut, @builtin(front_facing) front: bool) -> AovOut {
    var out: AovOut;
    out.normal = vec4<f32>(surface_sample(in, front).normal, 1.0);
    out.position = vec4<f32>(in.world, 1.0);
    out.object = i32(object.ids.x);
    return out;
}

// Albedo and emission at the mesh's own uv: no front_facing input (reading it costs unlit frames ~15 % on
// lavapipe) and no surface slot (unlit shading has no normal to perturb).
@fragment
fn fs_unlit(in: VertexOut) -> @location(0) vec4<f32> {
    let p = material_params(Surface(in.world, in.normal, in.uv), in.color);
    return vec4<f32>(p.albedo + p.emissive, 1.0);
}
