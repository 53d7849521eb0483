// Planar projected shadows (Blinn 1988; TECHNIQUES.md §1): casters flattened
// onto a receiver plane by M = (P·L)I − L Pᵀ, drawn into one light's
// visibility mask where the receiver set the stencil.
#include "common.wgsl"

@group(0) @binding(0) var<uniform> frame: FrameUniforms;
@group(1) @binding(0) var<uniform> object: ObjectData;

#include "planar_shadow.wgsl"
@group(2) @binding(0) var<uniform> shadow: PlanarShadow;

// Clip z = this × P·X: the z >= 0 clip plane then removes exactly the caster parts below the receiver
// plane (P·X < 0), and the parts beyond a point light (P·X > P·L) already have clip w < 0. The depth
// test is off, so z serves nothing else; the factor is small enough that z <= w clips nothing real.
const HEIGHT_TO_CLIP_Z: f32 = 1e-6;

@vertex
fn vs_flatten(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    let world = object.model * vec4<f32>(position, 1.0);
    var clip = frame.view_proj * (shadow.matrix * world);
    // Only caster points between the plane and the light shadow it: 0 < P·X (< P·L for a point light).
    // Clipping does it (no `discard`, so the stencil test can run before the fragment shader):
    // z is linear in the homogeneous caster point, so the cut lies exactly on P·X = 0.
    clip.z = HEIGHT_TO_CLIP_Z * dot(shadow.plane, world);
    return clip;
}

@fragment
fn fs_shadow() -> @location(0) vec4<f32> {
    let opacity = shadow.params.x;
    // Blended (mask × (1 − alpha)) where r32float can blend; written as is otherwise.
    return vec4<f32>(1.0 - opacity, 0.0, 0.0, opacity);
}
