// A cube-map function table being built (cube_table.py): one compute invocation per texel of a cube array
// (layer 6k + f: face f of cube k), the texel's direction by the cube-map convention of WebGPU / Vulkan /
// OpenGL (cube_faces.wgsl), so a sampler looking along d reads fn(d).
#include "cube_faces.wgsl"

// Texels along a face's edge.
override CUBE_TABLE_SIZE: u32 = 64u;

@group(0) @binding(0) var cube_table: texture_storage_2d_array<rgba16float, write>;

// Whether invocation `id` (x, y: the texel, z: the layer) lies inside the table.
fn in_cube_table(id: vec3<u32>) -> bool {
    return id.x < CUBE_TABLE_SIZE && id.y < CUBE_TABLE_SIZE;
}

fn store_cube_texel(id: vec3<u32>, value: vec3<f32>) {
    textureStore(cube_table, vec2<i32>(id.xy), i32(id.z), vec4<f32>(value, 1.0));
}
