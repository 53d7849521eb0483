// The forward pass ("scene") composed from its slots, the depth pre-pass's vertex stage, the AOV pass
// (world normal, world position, object id for Frame.aov()) and unlit shading.
// The slot functions come from the slot files render/shading.py assembles with this file, one per kind
// (slot_interface.wgsl lists them); the composition below is the only place that combines them.
#include "forward_shading.wgsl"

// Four vertex/fragment entry pairs, one per combination of slots with per-vertex data (forward_io.wgsl;
// render/shading.py ENTRY_POINTS picks one per draw): vs_main/fs_main (none), vs_ambient/fs_ambient (the
// ambient slot's), vs_mapped/fs_mapped (the visibility slot's), vs_slots/fs_slots (both). Each only carries
// its data to shade(), the composition.

fn world_of(v: VertexIn) -> vec4<f32> {
    return object.model * vec4<f32>(v.position, 1.0);
}

fn no_light_space() -> VisibilityVarying {
    let none = vec4<f32>(0.0);
    return VisibilityVarying(array<vec4<f32>, 4>(none, none, none, none));
}

fn no_ambient_data() -> AmbientVarying {
    return AmbientVarying(vec4<f32>(0.0), vec4<f32>(0.0));
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    return forward_vertex(v);
}

@vertex
fn vs_ambient(v: VertexIn) -> AmbientVertexOut {
    let b = forward_vertex(v);
    let a = ambient_vertex(v);
    return AmbientVertexOut(b.clip, b.world, b.normal, b.uv, b.color, a.front, a.back);
}

@vertex
fn vs_mapped(v: VertexIn) -> MappedVertexOut {
    let b = forward_vertex(v);
    let q = visibility_vertex(world_of(v));
    return MappedVertexOut(b.clip, b.world, b.normal, b.uv, b.color,
                           q.light_space[0], q.light_space[1], q.light_space[2], q.light_space[3]);
}

@vertex
fn vs_slots(v: VertexIn) -> SlotVertexOut {
    let b = forward_vertex(v);
    let a = ambient_vertex(v);
    let q = visibility_vertex(world_of(v));
    return SlotVertexOut(b.clip, b.world, b.normal, b.uv, b.color, a.front, a.back,
                         q.light_space[0], q.light_space[1], q.light_space[2], q.light_space[3]);
}

// Position only (depth pre-pass, AOV pass): the same forward_vertex, so depth `equal` holds.
@vertex
fn vs_position(v: VertexIn) -> VertexOut {
    return forward_vertex(v);
}

// The composition (slot_interface.wgsl): the only place that combines the slots.
fn shade(in: VertexOut, per_vertex: AmbientVarying, q: VisibilityVarying, front: bool) -> vec4<f32> {
    let s = surface_sample(in, front);
    let p = material_params(s, in.color);
    let a = ambient_term(s, per_vertex, front);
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
    return shade(in, no_ambient_data(), no_light_space(), front);
}

@fragment
fn fs_ambient(in: AmbientVertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let core = VertexOut(in.clip, in.world, in.normal, in.uv, in.color);
    return shade(core, AmbientVarying(in.ambient_front, in.ambient_back), no_light_space(), front);
}

@fragment
fn fs_mapped(in: MappedVertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let core = VertexOut(in.clip, in.world, in.normal, in.uv, in.color);
    let q = VisibilityVarying(array<vec4<f32>, 4>(in.light_space_0, in.light_space_1, in.light_space_2, in.light_space_3));
    return shade(core, no_ambient_data(), q, front);
}

@fragment
fn fs_slots(in: SlotVertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let core = VertexOut(in.clip, in.world, in.normal, in.uv, in.color);
    let q = VisibilityVarying(array<vec4<f32>, 4>(in.light_space_0, in.light_space_1, in.light_space_2, in.light_space_3));
    return shade(core, AmbientVarying(in.ambient_front, in.ambient_back), q, front);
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
