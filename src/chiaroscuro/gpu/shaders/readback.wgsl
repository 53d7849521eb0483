// Reads depth and stencil aspects into storage buffers (copy_texture_to_buffer
// ignores the aspect on wgpu-py 0.32, so a compute pass does the copy).
// Depth is linearised to the eye-space distance along the view axis (reversed-Z, see
// depth_convention.wgsl: z = n(f − d)/((f − n)d), n/d for an infinite far plane, (f − d)/(f − n)
// orthographic).
#include "depth_convention.wgsl"

struct Params {
    width: u32,
    height: u32,    // rows in this band (gpu/readback.py reads large textures in bands of rows)
    mode: u32,      // 0 perspective (finite), 1 perspective (infinite far), 2 orthographic, 3 raw z
    first_row: u32, // the band's first texture row; output row 0 is that row
    near: f32,
    far: f32,
    _pad2: vec2<f32>,
};

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var depth_in: texture_depth_2d;
@group(0) @binding(2) var<storage, read_write> depth_out: array<f32>;

@compute @workgroup_size(8, 8)
fn read_depth(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= params.width || id.y >= params.height) { return; }
    let z = textureLoad(depth_in, vec2<i32>(vec2<u32>(id.x, id.y + params.first_row)), 0);
    var d: f32;
    let n = params.near;
    let f = params.far;
    if (params.mode == 3u) {
        d = z;
    } else if (is_cleared_depth(z)) {
        d = bitcast<f32>(0x7f800000u);  // +inf: nothing drawn here
    } else if (params.mode == 0u) {
        d = n * f / (n + z * (f - n));
    } else if (params.mode == 1u) {
        d = n / z;
    } else {
        d = f - z * (f - n);
    }
    depth_out[id.y * params.width + id.x] = d;
}

@group(0) @binding(3) var stencil_in: texture_2d<u32>;
@group(0) @binding(4) var<storage, read_write> stencil_out: array<u32>;

@compute @workgroup_size(8, 8)
fn read_stencil(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= params.width || id.y >= params.height) { return; }
    stencil_out[id.y * params.width + id.x] = textureLoad(stencil_in, vec2<i32>(vec2<u32>(id.x, id.y + params.first_row)), 0).r;
}
