// Ambient slot "constant": fully open (A = 1), the bent normal is the normal itself.
#include "forward_shading.wgsl"

fn ambient_vertex(v: VertexIn) -> AmbientVarying {
    return AmbientVarying(vec4<f32>(0.0), vec4<f32>(0.0));
}

fn ambient_term(s: Surface, per_vertex: AmbientVarying, front: bool) -> Ambient {
    return Ambient(1.0, s.normal);
}
