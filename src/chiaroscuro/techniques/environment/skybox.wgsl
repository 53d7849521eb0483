// The environment as the background (pass "skybox"): a full-screen triangle on the far plane tested
// nearer-or-equal against the scene's depth, so it covers only pixels nothing was drawn on; each pixel looks
// the cube up along its camera ray (world space), computed from the inverse view-projection; a direct frame's
// 8-bit target gets it through the display transform (display_output).
#include "fullscreen.wgsl"
#include "depth_convention.wgsl"
#include "display.wgsl"

struct SkyFrame {
    inverse_view_proj: mat4x4<f32>,
    viewport: vec4<f32>,  // x = width, y = height
};

@group(0) @binding(0) var<uniform> sky: SkyFrame;
@group(0) @binding(1) var environment: texture_cube<f32>;
@group(0) @binding(2) var env_sampler: sampler;

@vertex
fn vs_sky(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    return vec4<f32>(fullscreen_ndc(i), FAR_DEPTH, 1.0);  // on the far plane
}

@fragment
fn fs_sky(@builtin(position) pixel: vec4<f32>) -> @location(0) vec4<f32> {
    let ndc = vec2<f32>(pixel.x / sky.viewport.x * 2.0 - 1.0, 1.0 - pixel.y / sky.viewport.y * 2.0);
    // The near plane and a point beyond it (the far plane may be at infinity, w = 0).
    let a = sky.inverse_view_proj * vec4<f32>(ndc, NEAR_DEPTH, 1.0);
    let b = sky.inverse_view_proj * vec4<f32>(ndc, 0.5, 1.0);
    let d = normalize(b.xyz / b.w - a.xyz / a.w);
    return vec4<f32>(display_output(textureSampleLevel(environment, env_sampler, d, 0.0).rgb), 1.0);
}
