// Surface slot "vertex-frame": the interpolated vertex normal, as "vertex-normal", with the mesh's tangent
// frame (T = +u, B = +v, re-orthogonalised per fragment; tangent_frame.wgsl) for BRDFs defined in it: the
// Lafortune lobes' [t, n, b] (anisotropic lobes, spatial BRDFs). No map, no self-shadowing.
#include "tangent_frame.wgsl"

fn surface_vertex(v: VertexIn, tangent: vec4<f32>) -> SurfaceVarying {
    return tangent_vertex(v, tangent);
}

fn surface_sample(in: VertexOut, sv: SurfaceVarying, front: bool) -> Surface {
    let f = tangent_frame(in, sv);
    return detail_surface(f, in.world, f.n, in.uv, 1.0, front);
}

fn surface_light(s: Surface, wi: vec3<f32>) -> f32 {
    return 1.0;
}
