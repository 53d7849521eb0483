// Visibility slot "masks": light i × layer i of the visibility masks (visibility.wgsl), written by the
// shadow techniques' passes before shading.
#include "forward_shading.wgsl"

fn visibility_vertex(world: vec4<f32>) -> VisibilityVarying {
    return VisibilityVarying(array<vec4<f32>, 4>(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0)));
}

fn light_visibility_at(i: u32, pixel: vec2<f32>, per_vertex: VisibilityVarying, s: Surface, lit: bool) -> f32 {
    return light_visibility(i, pixel);
}
