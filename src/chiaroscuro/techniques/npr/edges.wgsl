// Image-space edges (the lecture's "image processing contours"; TECHNIQUES.md §11 Sobel).
//   vs_main / fs_npr_input   every drawn surface again, depth `equal` on the camera's finished depth:
//                            its world normal (xyz) and linear view depth (w) -> an rgba32float input
//   (sobel.wgsl) fs_sobel    Gx = [[-1,0,1],[-2,0,2],[-1,0,1]], Gy = Gxᵀ (row 0 = the top row: y down) on
//                            the input's depth and on each normal component, neighbours 1 px apart,
//                            clamped at the borders; strength = max(|G_depth| / depth, |G_normal|),
//                            edge = strength > threshold
//   (sobel.wgsl) fs_edge_rows, fs_edge_lines  line = an edge within width − 1 px (disk, row then
//                            column); the colour × (1 − line)
// The full-screen passes are sobel.wgsl (their own group 0).
#include "forward_shading.wgsl"

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    return forward_vertex(v);
}

@fragment
fn fs_npr_input(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let view_depth = -(frame.view * vec4<f32>(in.world, 1.0)).z;
    return vec4<f32>(toward_viewer(in.normal, front), view_depth);
}
