// Environment slot "none": no light from an environment, the local terms kept whole.
#include "forward_shading.wgsl"

fn environment_light(s: Surface, p: Params, wo: vec3<f32>, a: Ambient, front: bool) -> EnvironmentLight {
    return EnvironmentLight(vec3<f32>(0.0), vec3<f32>(1.0), vec3<f32>(0.0));
}

fn environment_radiance(direction: vec3<f32>, exponent: f32) -> vec3<f32> {
    return vec3<f32>(0.0);
}
