// The full-screen passes of the image-space edges (edges.wgsl's header; TECHNIQUES.md §11).
//   fs_sobel        the edge strength at the pixel scale (neighbours 1 px apart), thresholded
//   fs_edge_rows    per pixel, the distance along its row to the nearest edge pixel (up to width − 1)
//   fs_edge_lines   on a line where some pixel of its column within width − 1 has dx² + dy² ≤ (width − 1)²:
//                   the edge pixels dilated by the disk of radius width − 1, in 2·(2·width − 1) loads
//                   instead of the disk's area; the width thickens the lines and never changes which
//                   pixels are edges at width 1

struct Sobel {
    params: vec4<f32>,  // x = threshold, y = line width in pixels (1 = the Sobel edge pixels themselves)
};
// Each pass reads the one before: fs_sobel the npr input (normal xyz, view depth w), fs_edge_rows
// fs_sobel's output, fs_edge_lines fs_edge_rows' output; a read-only storage texture, whose textureLoad costs
// about half a sampled texture's on lavapipe.
@group(0) @binding(0) var source: texture_storage_2d<rgba32float, read>;
@group(0) @binding(1) var<uniform> sobel: Sobel;

#include "fullscreen_pass.wgsl"

// x = Gx, y = Gy of depth, z = |G| of the normals, w = edge (0 or 1) at the pixel scale
@fragment
fn fs_sobel(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(source));
    let p = vec2<i32>(frag.xy);
    var gx = vec4<f32>(0.0);
    var gy = vec4<f32>(0.0);
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let wx = f32(dx) * select(1.0, 2.0, dy == 0);
            let wy = f32(dy) * select(1.0, 2.0, dx == 0);
            if (wx == 0.0 && wy == 0.0) {
                continue;
            }
            let q = clamp(p + vec2<i32>(dx, dy), vec2<i32>(0), size - 1);
            let v = textureLoad(source, q);
            gx += wx * v;
            gy += wy * v;
        }
    }
    let depth = textureLoad(source, p).w;
    let g_depth = sqrt(gx.w * gx.w + gy.w * gy.w);
    let g_normal = sqrt(dot(gx.xyz, gx.xyz) + dot(gy.xyz, gy.xyz));
    let edge = select(0.0, 1.0, max(g_depth / max(depth, 1e-6), g_normal) > sobel.params.x);
    return vec4<f32>(gx.w, gy.w, g_normal, edge);
}

fn line_radius() -> i32 {
    return i32(sobel.params.y) - 1;
}

// x, y, z = fs_sobel's; w = |dx| of the nearest edge pixel in this row, radius + 1 where none is that near
@fragment
fn fs_edge_rows(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(source));
    let p = vec2<i32>(frag.xy);
    let radius = line_radius();
    var nearest = radius + 1;
    for (var dx = -radius; dx <= radius; dx++) {
        // Clamping keeps |dx| an upper bound of the true offset, so it equals skipping what lies outside.
        let q = vec2<i32>(clamp(p.x + dx, 0, size.x - 1), p.y);
        if (textureLoad(source, q).w > 0.5) {
            nearest = min(nearest, abs(dx));
        }
    }
    return vec4<f32>(textureLoad(source, p).xyz, f32(nearest));
}

struct LinesOut {
    @location(0) darken: vec4<f32>,  // multiplies the colour
    @location(1) edges: vec4<f32>,   // fs_sobel's x, y, z at this pixel; w = on a line (0 or 1)
};

@fragment
fn fs_edge_lines(@builtin(position) frag: vec4<f32>) -> LinesOut {
    let size = vec2<i32>(textureDimensions(source));
    let p = vec2<i32>(frag.xy);
    let radius = line_radius();
    var line = 0.0;
    for (var dy = -radius; dy <= radius; dy++) {
        let q = vec2<i32>(p.x, clamp(p.y + dy, 0, size.y - 1));
        let dx = i32(textureLoad(source, q).w);
        if (dx * dx + dy * dy <= radius * radius) {
            line = 1.0;
        }
    }
    var out: LinesOut;
    out.darken = vec4<f32>(vec3<f32>(1.0 - line), 1.0);
    out.edges = vec4<f32>(textureLoad(source, p).xyz, line);
    return out;
}
