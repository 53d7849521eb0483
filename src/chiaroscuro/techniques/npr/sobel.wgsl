// The Sobel pass of the image-space edges (edges.wgsl's header; TECHNIQUES.md §11).

struct Sobel {
    params: vec4<f32>,  // x = threshold, y = kernel spacing in pixels
};
@group(0) @binding(0) var npr_input: texture_2d<f32>;
@group(0) @binding(1) var<uniform> sobel: Sobel;

#include "fullscreen_pass.wgsl"

struct SobelOut {
    @location(0) darken: vec4<f32>,  // multiplies the colour
    @location(1) edges: vec4<f32>,   // x = Gx, y = Gy of depth, z = |G| of the normals, w = edge (0 or 1)
};

@fragment
fn fs_sobel(@builtin(position) frag: vec4<f32>) -> SobelOut {
    let size = vec2<i32>(textureDimensions(npr_input));
    let p = vec2<i32>(frag.xy);
    let k = i32(sobel.params.y);
    var gx = vec4<f32>(0.0);
    var gy = vec4<f32>(0.0);
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let wx = f32(dx) * select(1.0, 2.0, dy == 0);
            let wy = f32(dy) * select(1.0, 2.0, dx == 0);
            if (wx == 0.0 && wy == 0.0) {
                continue;
            }
            let q = clamp(p + vec2<i32>(dx, dy) * k, vec2<i32>(0), size - 1);
            let v = textureLoad(npr_input, q, 0);
            gx += wx * v;
            gy += wy * v;
        }
    }
    let depth = textureLoad(npr_input, p, 0).w;
    let g_depth = sqrt(gx.w * gx.w + gy.w * gy.w);
    let g_normal = sqrt(dot(gx.xyz, gx.xyz) + dot(gy.xyz, gy.xyz));
    let edge = select(0.0, 1.0, max(g_depth / max(depth, 1e-6), g_normal) > sobel.params.x);
    var out: SobelOut;
    out.darken = vec4<f32>(vec3<f32>(1.0 - edge), 1.0);
    out.edges = vec4<f32>(gx.w, gy.w, g_normal, edge);
    return out;
}
