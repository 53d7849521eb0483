// Subsurface slot "none": an opaque surface (no light scattered inside the solid).
#include "forward_shading.wgsl"

fn subsurface_params(i: u32, s: Surface, p: Params) -> Params {
    return p;
}

fn subsurface_light(s: Surface, p: Params) -> vec3<f32> {
    return vec3<f32>(0.0);
}

fn subsurface_transmitted(i: u32, s: Surface, p: Params, l: LightSample, wo: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(0.0);
}
