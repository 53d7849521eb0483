// Image-space edges (the lecture's "image processing contours"; TECHNIQUES.md §11 Sobel).
//   fs_npr_input[_surface[_depth]]   every drawn surface again over the camera's finished depth, through
//                            its surface slot (assembled after render/forward.wgsl and the object's slot
//                            files, like the AOV pass: a normal map's or a displaced surface's normal and
//                            depth): its shading normal (xyz) and linear view depth (w) -> an rgba32float input
//   (sobel.wgsl) fs_sobel    Gx = [[-1,0,1],[-2,0,2],[-1,0,1]], Gy = Gxᵀ (row 0 = the top row: y down) on
//                            the input's depth and on each normal component, neighbours 1 px apart,
//                            clamped at the borders; strength = max(|G_depth| / depth, |G_normal|),
//                            edge = strength > threshold
//   (sobel.wgsl) fs_edge_rows, fs_edge_lines  line = an edge within width − 1 px (disk, row then
//                            column); the colour × (1 − line)
// The full-screen passes are sobel.wgsl (their own group 0). The vertex entries are the forward pass's
// (vs_position, vs_forward_surface), so depth `equal` finds the pre-pass surface.

fn npr_input(s: Surface) -> vec4<f32> {
    return vec4<f32>(s.normal, -(frame.view * vec4<f32>(s.position, 1.0)).z);
}

@fragment
fn fs_npr_input(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    return npr_input(surface_sample(in, SurfaceVarying(vec4<f32>(0.0)), front));
}

@fragment
fn fs_npr_input_surface(in: VaryingsSurface, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let core = VertexOut(in.clip, in.world, in.normal, in.uv, in.color);
    return npr_input(surface_sample(core, SurfaceVarying(in.tangent), front));
}

@fragment
fn fs_npr_input_surface_depth(in: VaryingsSurface, @builtin(front_facing) front: bool) -> ShadedFragment {
    let core = VertexOut(in.clip, in.world, in.normal, in.uv, in.color);
    let s = surface_sample(core, SurfaceVarying(in.tangent), front);
    return ShadedFragment(npr_input(s), depth_at(s.position));
}
