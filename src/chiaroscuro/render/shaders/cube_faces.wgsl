// The cube-map convention of WebGPU / Vulkan / OpenGL (render/cube_tables.py FACE_AXES, its numpy twin): the
// unit direction through the centre of texel (column x, row y) of face f (+X, −X, +Y, −Y, +Z, −Z) of a cube
// `size` texels wide — what a sampler looking along it reads. Shared by every shader writing cube texels.
fn cube_texel_direction(face: u32, x: u32, y: u32, size: u32) -> vec3<f32> {
    let s = 2.0 * (f32(x) + 0.5) / f32(size) - 1.0;
    let t = 2.0 * (f32(y) + 0.5) / f32(size) - 1.0;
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
