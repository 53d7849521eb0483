// Image-space CSG: every draw of a CSG primitive, in every pass (SCS,
// Goldfeather, shading, AOVs, depth-complexity view), goes through vs_csg,
// so depth written by a CSG pass and depth tested `equal` by the shading pass
// come from the same @invariant vertex math.
//
// One storage table holds every primitive's record (model matrix, normal
// matrix, material, object id); a draw names its record and its depth bias
// through first_instance: instance_index = 4 · record + bias code.
//   bias code 0: none; 1: towards the eye; 2: away from the eye.
// Subtracted solids are drawn slightly enlarged (front faces towards, back
// faces away), so faces coplanar with an intersected solid are cut cleanly
// instead of speckling (OpenSCAD's z-fighting); the classification draws of
// Goldfeather use code 1 for the same reason.  The bias is relative to the
// reversed-Z depth (z' = z·(1 ∓ DEPTH_BIAS) in clip space, z = n/d·(…)): about
// a fixed fraction DEPTH_BIAS of the distance whatever the distance and the
// near plane, because float depth near 0 resolves relative, not absolute, steps.
// Coplanar faces of two primitives with the *same* role (a union's shared
// plane, A ∩ B sharing a face) are split by a smaller tie-break, 3 ulps ·
// (rank mod 3) (stage.TIE_RELATIVE), so one primitive wins the whole face on
// every frame instead of speckling.  The offset (record.emissive.w, relative
// like the bias, positive = away) points away from the eye for Goldfeather objects (nearest wins)
// and towards it for SCS objects (SCS keeps the furthest intersected front
// face), so the lower record always wins and A ∩ A stays bit-identical to A.
// Shared with the forward pass: the light loop's overrides LIGHT_COUNT / SHADOWED_LIGHTS and the
// visibility masks at group 2 (render/shaders/visibility.wgsl), VertexIn, AovOut and toward_viewer
// (render/shaders/mesh_io.wgsl).
#include "lighting.wgsl"
#include "visibility.wgsl"
#include "mesh_io.wgsl"

override DEPTH_BIAS: f32 = 2.0e-5;

@group(0) @binding(0) var<uniform> frame: FrameUniforms;
@group(1) @binding(0) var<storage, read> primitives: array<ObjectData>;

struct VertexOut {
    @invariant @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    // The primitive's material and id, read once per vertex (flat): software rasterisers
    // pay for a storage read per fragment, not per vertex.
    @location(2) @interpolate(flat) base: vec3<f32>,     // emissive + ambient × scene ambient
    @location(3) @interpolate(flat) diffuse: vec3<f32>,
    @location(4) @interpolate(flat) specular: vec4<f32>, // rgb, shininess
    @location(5) @interpolate(flat) object: i32,
    @location(6) @interpolate(flat) emissive: vec3<f32>,
};

@vertex
fn vs_csg(v: VertexIn, @builtin(instance_index) draw: u32) -> VertexOut {
    let record = draw >> 2u;
    let p = primitives[record];
    let world = p.model * vec4<f32>(v.position, 1.0);
    var clip = frame.view_proj * world;
    let side = f32((draw >> 1u) & 1u) - f32(draw & 1u);  // +1 away, −1 towards the eye
    // Reversed-Z (depth_convention.wgsl): away from the eye is a smaller z, by a fraction of z itself.
    clip.z = clip.z * (1.0 - (side * DEPTH_BIAS + p.emissive.w));
    var out: VertexOut;
    out.clip = clip;
    out.world = world.xyz / world.w;
    out.normal = (p.normal_matrix * vec4<f32>(v.normal, 0.0)).xyz;
    out.base = p.emissive.rgb + p.ambient.rgb * frame.ambient.rgb;
    out.diffuse = p.diffuse.rgb;
    out.specular = p.specular;
    out.object = i32(p.ids.x);
    out.emissive = p.emissive.rgb;
    return out;
}

// Blinn-Phong of the primitive's own material, each light × its visibility mask. Front faces keep
// their normal; back faces (the inside of a subtracted solid, seen through the cut) turn theirs around.
@fragment
fn fs_shade(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let n = toward_viewer(in.normal, front);
    let v = normalize(frame.eye.xyz - in.world);
    var color = in.base;
    for (var i = 0u; i < LIGHT_COUNT; i++) {
        let s = sample_light(frame.lights[i], in.world);
        let lit = blinn_phong(n, v, s.to_light, in.diffuse, in.specular.rgb, in.specular.w);
        color += s.radiance * lit * light_visibility(i, in.clip.xy);
    }
    return vec4<f32>(color, 1.0);
}

@fragment
fn fs_unlit(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(in.diffuse + in.emissive, 1.0);
}

@fragment
fn fs_aov(in: VertexOut, @builtin(front_facing) front: bool) -> AovOut {
    var out: AovOut;
    out.normal = vec4<f32>(toward_viewer(in.normal, front), 1.0);
    out.position = vec4<f32>(in.world, 1.0);
    out.object = in.object;
    return out;
}

// Depth-complexity view: every face of every primitive adds 1 (additive blending).
@fragment
fn fs_count(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(1.0, 0.0, 0.0, 1.0);
}
