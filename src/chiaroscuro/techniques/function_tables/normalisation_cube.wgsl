// Surface slot "vertex-normal-cube": the interpolated vertex normal normalised by a lookup in the
// normalisation cube map (normalisation.py; the lecture's cube map "other utilization: 3D vector
// normalization"): the texel along d holds normalize(d), so one filtered fetch replaces normalize().
// Otherwise as "vertex-normal" (render/slots/vertex_normal.wgsl): turned towards the viewer on back faces,
// the mesh's own position and uv, no tangent frame, no self-shadowing.
#include "forward_shading.wgsl"

@group(3) @binding(0) var normalisation_cube: texture_cube<f32>;
@group(3) @binding(1) var normalisation_sampler: sampler;  // linear, clamped

fn surface_vertex(v: VertexIn, tangent: vec4<f32>) -> SurfaceVarying {
    return SurfaceVarying(vec4<f32>(0.0));
}

fn surface_sample(in: VertexOut, per_vertex: SurfaceVarying, front: bool) -> Surface {
    let u = textureSampleLevel(normalisation_cube, normalisation_sampler, in.normal, 0.0).xyz;
    let n = select(-u, u, front);
    let none = vec3<f32>(0.0);
    return Surface(in.world, n, in.uv, none, none, n, 1.0);
}

fn surface_light(s: Surface, wi: vec3<f32>) -> f32 {
    return 1.0;
}
