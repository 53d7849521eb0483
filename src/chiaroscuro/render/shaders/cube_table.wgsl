// A cube-map function table being built (cube_table.py): one compute invocation per texel of a cube array
// (layer 6k + f: face f of cube k), the texel's direction by the cube-map convention of WebGPU / Vulkan /
// OpenGL (techniques/environment/cubemap.py FACE_AXES), so a sampler looking along d reads fn(d).

// Texels along a face's edge.
override CUBE_TABLE_SIZE: u32 = 64u;

@group(0) @binding(0) var cube_table: texture_storage_2d_array<rgba16float, write>;

// The unit direction through the centre of texel (column x, row y) of face f (+X, −X, +Y, −Y, +Z, −Z).
fn cube_texel_direction(face: u32, x: u32, y: u32) -> vec3<f32> {
    let s = 2.0 * (f32(x) + 0.5) / f32(CUBE_TABLE_SIZE) - 1.0;
    let t = 2.0 * (f32(y) + 0.5) / f32(CUBE_TABLE_SIZE) - 1.0;
    var d: vec3<f32>;
    switch face {
        case 0u: { d = vec3<f32>(1.0, -t, -s); }
        case 1u: { d = vec3<f32>(-1.0, -t, s); }
        case 2u: { d = vec3<f32>(s, 1.0, t); }
        case 3u: { d = vec3<f32>(s, -1.0, -t); }
        case 4u: { d = vec3<f32>(s, -t, 1.0); }
        default: { d = vec3<f32>(-s, -t, -1.0); }
    }
    return normalize(d);
}

// Whether invocation `id` (x, y: the texel, z: the layer) lies inside the table.
fn in_cube_table(id: vec3<u32>) -> bool {
    return id.x < CUBE_TABLE_SIZE && id.y < CUBE_TABLE_SIZE;
}

fn store_cube_texel(id: vec3<u32>, value: vec3<f32>) {
    textureStore(cube_table, vec2<i32>(id.xy), i32(id.z), vec4<f32>(value, 1.0));
}
