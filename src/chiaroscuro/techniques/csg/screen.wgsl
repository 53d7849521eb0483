// Full-screen passes of image-space CSG (scissored to a product's screen box):
//  - depth resets: vs_screen without a fragment stage, drawn with the
//    viewport's depth range collapsed to one value (FAR_DEPTH for "far",
//    NEAR_DEPTH for "near", depth_convention.wgsl), WebGPU's form of
//    OpenCSG's glDepthRange(1, 1) trick;
//  - stencil clears (the same triangle, stencil `zero`, depth untouched);
//  - fs_merge: the z-test merge of product depth layers into the target depth.
// instance_index carries the merge's first layer (bits 8+) and layer count (bits 0–7).
#include "fullscreen.wgsl"
#include "depth_convention.wgsl"

@group(0) @binding(0) var layers: texture_depth_2d_array;

struct ScreenOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) range: u32,
};

@vertex
fn vs_screen(@builtin(vertex_index) i: u32, @builtin(instance_index) range: u32) -> ScreenOut {
    var out: ScreenOut;
    out.clip = vec4<f32>(fullscreen_ndc(i), 0.5, 1.0);
    out.range = range;
    return out;
}

@fragment
fn fs_merge(in: ScreenOut) -> @builtin(frag_depth) f32 {
    let pixel = vec2<i32>(in.clip.xy);
    let first = in.range >> 8u;
    let count = in.range & 255u;
    var depth = FAR_DEPTH;
    for (var l = 0u; l < count; l++) {
        depth = nearer_depth(depth, textureLoad(layers, pixel, i32(first + l), 0));
    }
    if (is_cleared_depth(depth)) {
        discard;
    }
    return depth;
}
