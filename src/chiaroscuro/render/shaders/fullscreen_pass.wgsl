// The vertex stage of a plain full-screen pass (depth 0, nothing interpolated).
#include "fullscreen.wgsl"

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    return vec4<f32>(fullscreen_ndc(i), 0.0, 1.0);
}
