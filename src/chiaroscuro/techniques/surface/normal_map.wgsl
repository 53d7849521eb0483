// Surface slot "normal-map" (the lecture's "normal map in tangent space" slides): the shading normal read
// from the material's normal map through the re-orthogonalised tangent frame (tangent_frame.wgsl), lit in
// world space (the lecture's vertex-shader variant, L and V moved into tangent space per vertex, is
// tangent_space.wgsl, a debug view; the two agree). Object-space maps through the normal matrix.
#include "tangent_frame.wgsl"

fn surface_vertex(v: VertexIn, tangent: vec4<f32>) -> SurfaceVarying {
    return tangent_vertex(v, tangent);
}

fn surface_sample(in: VertexOut, sv: SurfaceVarying, front: bool) -> Surface {
    let f = tangent_frame(in, sv);
    // false: Blinn-Phong reads no t, b (a BRDF that does, Lafortune, computes both forms).
    let n = mapped_normal(f, in.uv, false);
    return detail_surface(f, in.world, n, in.uv, 1.0, front);
}

fn surface_light(s: Surface, wi: vec3<f32>) -> f32 {
    return 1.0;
}
