// BRDF slot "blinn-phong": kd · max(N·L, 0) + ks · max(N·H, 0)^shininess where N·L > 0 (lighting.wgsl,
// the formula Material documents).
#include "forward_shading.wgsl"
#include "phong_environment.wgsl"

fn brdf_cos(s: Surface, p: Params, wi: vec3<f32>, wo: vec3<f32>) -> vec3<f32> {
    return blinn_phong(s.normal, wo, wi, p.albedo, p.specular, p.exponent);
}

fn brdf_environment(s: Surface, p: Params, wo: vec3<f32>, a: Ambient) -> vec3<f32> {
    return phong_environment(s, p, wo, a);
}
