// Tone slot "none": the shaded colour drawn as it is.
#include "forward_shading.wgsl"

fn tone(s: Surface, p: Params, pixel: vec2<f32>, color: vec3<f32>) -> vec3<f32> {
    return color;
}
