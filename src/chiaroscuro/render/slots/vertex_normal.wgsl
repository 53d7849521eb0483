// Surface slot "vertex-normal": the interpolated vertex normal, renormalised and turned towards the
// viewer on back faces; the mesh's own position and uv; no tangent frame, no self-shadowing.
#include "forward_shading.wgsl"

fn surface_vertex(v: VertexIn, tangent: vec4<f32>) -> SurfaceVarying {
    return SurfaceVarying(vec4<f32>(0.0));
}

fn surface_sample(in: VertexOut, per_vertex: SurfaceVarying, front: bool) -> Surface {
    let n = toward_viewer(in.normal, front);
    let none = vec3<f32>(0.0);
    return Surface(in.world, n, in.uv, none, none, n, 1.0);
}

fn surface_light(s: Surface, wi: vec3<f32>) -> f32 {
    return 1.0;
}
