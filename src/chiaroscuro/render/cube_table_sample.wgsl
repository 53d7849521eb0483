// What a shader reads from a cube-array function table along given directions (cube_table.sample_cube_table):
// the bench's and the tests' view of a table exactly as a slot samples it (linear filtering, seams included).
@group(0) @binding(0) var<storage, read> directions: array<vec4<f32>>;   // xyz: direction, w: the cube (layer)
@group(0) @binding(1) var<storage, read_write> values: array<vec4<f32>>;
@group(0) @binding(2) var table: texture_cube_array<f32>;
@group(0) @binding(3) var table_sampler: sampler;

@compute @workgroup_size(64)
fn sample_table(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= arrayLength(&directions)) {
        return;
    }
    let d = directions[id.x];
    values[id.x] = textureSampleLevel(table, table_sampler, d.xyz, i32(d.w), 0.0);
}
