// Occlusion interval maps at run time (Donnelly & Demers, GPU Gems 1 ch. 13; the lecture's
// "Fragment shader for interpolation"): the sun's visibility at t with angular size dt,
//     V(t) = sum_i max(0, min(t + dt/2, F_i) - max(t - dt/2, R_i)) / dt,
// from the texel's four rises R_i and falls F_i, written into the sun's visibility mask.
#include "common.wgsl"

// The lecture's three uniforms, computed on the CPU (bake/intervals.py interval_window).
struct SunWindow {
    start: f32,      // t - dt/2
    end: f32,        // t + dt/2
    inv_width: f32,  // 1 / (end - start)
    unused: f32,
};

@group(0) @binding(0) var<uniform> frame: FrameUniforms;
@group(1) @binding(0) var<uniform> object: ObjectData;
// Read-only storage textures (intervals.py INTERVALS_LAYOUT): their textureLoad costs half a sampled one on lavapipe.
@group(2) @binding(0) var rise_texture: texture_storage_2d<rgba16float, read>;
@group(2) @binding(1) var fall_texture: texture_storage_2d<rgba16float, read>;
@group(2) @binding(2) var<uniform> sun_window: SunWindow;

struct VertexOut {
    // Same inputs and arithmetic as render/forward.wgsl vs_main, so depth `equal` finds the pre-pass surface.
    @invariant @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_main(@location(0) position: vec3<f32>, @location(1) uv: vec2<f32>) -> VertexOut {
    let o = object;
    let world = o.model * vec4<f32>(position, 1.0);
    var out: VertexOut;
    out.clip = frame.view_proj * world;
    out.uv = uv;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    // Nearest texel: interval endpoints of neighbouring texels must not be blended (TECHNIQUES.md §4).
    // Row 0 of the texture is v = 1, as the bake rasterised it.
    let size = vec2<i32>(textureDimensions(rise_texture));
    let texel = clamp(vec2<i32>(floor(vec2<f32>(in.uv.x, 1.0 - in.uv.y) * vec2<f32>(size))), vec2<i32>(0), size - 1);
    let rise = textureLoad(rise_texture, texel);
    let fall = textureLoad(fall_texture, texel);
    let overlap = max(min(fall, vec4<f32>(sun_window.end)) - max(rise, vec4<f32>(sun_window.start)), vec4<f32>(0.0));
    let visibility = (overlap.x + overlap.y + overlap.z + overlap.w) * sun_window.inv_width;
    return vec4<f32>(min(visibility, 1.0), 0.0, 0.0, 1.0);
}
