// Surface slot "bump-map" (Blinn 1978; the lecture's bump-map slides): the normal tilted by the height
// field's gradient (tangent_frame.wgsl height_normal), the surface raised BumpMap.scale × h. Composes like
// every surface: the environment slot reflects and refracts about the tilted normal (bump + environment map).
#include "tangent_frame.wgsl"

fn surface_vertex(v: VertexIn, tangent: vec4<f32>) -> SurfaceVarying {
    return tangent_vertex(v, tangent);
}

fn surface_sample(in: VertexOut, sv: SurfaceVarying, front: bool) -> Surface {
    let f = tangent_frame(in, sv);
    // false: as the normal map (normal_map.wgsl).
    return detail_surface(f, in.world, height_normal(f, in.uv, detail.scale.y, false), in.uv, 1.0, front);
}

fn surface_light(s: Surface, wi: vec3<f32>) -> f32 {
    return 1.0;
}
