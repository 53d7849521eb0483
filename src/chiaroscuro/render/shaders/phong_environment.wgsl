// brdf_environment of the BRDFs whose response is a diffuse term and one Phong lobe about the mirror
// direction (blinn_phong.wgsl, techniques/npr/toon.wgsl; the lecture's "enhanced lighting" slides):
//   albedo · A · P_1(B) + specular · P_shininess(reflect(−wo, N))
// P_n: the environment slot's environment_radiance; P_1 is the irradiance / π, read along the ambient
// slot's bent normal B and scaled by its accessibility A (N and 1 without ambient occlusion). The Blinn
// exponent is used as the Phong lobe's (the prefiltered lobe is about the mirror direction).
#include "forward_shading.wgsl"

fn phong_environment(s: Surface, p: Params, wo: vec3<f32>, a: Ambient) -> vec3<f32> {
    return p.albedo * a.accessibility * environment_radiance(a.bent_normal, 1.0)
         + p.specular * environment_radiance(reflect(-wo, s.normal), p.exponent);
}
