// What the mesh draws of the forward pass and of the CSG passes read, and what their AOV passes write,
// shared by render/shaders/forward_shading.wgsl (render/forward.wgsl) and techniques/csg/csg.wgsl.
//   VertexIn: the interleaved vertex buffer (gpu/pipelines.MESH_VERTEX, render/scene_gpu.GpuMesh).
//   AovOut:   the AOV targets (renderer.AOV_FORMATS): world normal, world position, object id.

// The mesh buffer also holds the tangent frame (location 3); these passes do not declare what they
// do not use, so the vertex fetch skips it.
struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    // Indexed draws with base vertex 0: the render vertex's own index, for per-vertex storage records
    // (vertex colours, baked ambient occlusion).
    @builtin(vertex_index) index: u32,
};

struct AovOut {
    @location(0) normal: vec4<f32>,
    @location(1) position: vec4<f32>,
    @location(2) object: i32,
};

// An interpolated normal renormalised and turned towards the viewer on back faces (two-sided sheets,
// the inside of a subtracted solid seen through the cut).
fn toward_viewer(n: vec3<f32>, front: bool) -> vec3<f32> {
    let u = normalize(n);
    return select(-u, u, front);
}
