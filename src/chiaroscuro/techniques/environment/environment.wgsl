// Environment slot "environment" (TECHNIQUES.md §0.4 and the lecture's environment-map chapter;
// render/shading.py): world-space cube-map lookups at the visible surface.
//   light = e · brdf_environment(s, p, wo, a)   the BRDF slot's response to the environment, written with
//           environment_radiance(d, n) below: the cos^n-prefiltered glossy mip chain (cubemap.py), n = 1
//           the irradiance map (Blinn-Phong: albedo · A · irradiance(B) + specular · glossy(R, h), A, B: the
//           ambient slot's accessibility and bent normal, 1 and N without ambient occlusion)
//   seen  = w_r · env(reflect(I, N)) + w_t · env(refract(I, N, η))   η = 1/ior entering, ior leaving;
//   keep  = 1 − w_r − w_t                  (the composition: colour = keep · (local + light) + seen)
//   w_r = r, w_t = t; with Fresnel F per channel at cos θ = N·V (fresnel() below: Schlick or exact dielectric):
//   w_r = (r + t) · F, w_t = t · (1 − F).
//   refract() = 0 (total internal reflection) falls back to env(R); three iors: one refraction per channel.
// One refraction at the visible surface (the lecture's single-interface approximation).
#include "forward_shading.wgsl"

// EnvObject: per object (indexed by object.ids.y, its row: render/shading.shaded_parts), declared in stage.py (ENV_OBJECT) with its numpy layout.
#include "env_object.wgsl"

@group(3) @binding(24) var<storage, read> env_objects: array<EnvObject>;
@group(3) @binding(25) var environment: texture_cube<f32>;
@group(3) @binding(26) var env_sampler: sampler;        // linear (rgba16float) or nearest (rgba32float)
@group(3) @binding(27) var irradiance_map: texture_cube<f32>;
@group(3) @binding(28) var glossy_map: texture_cube<f32>;
@group(3) @binding(29) var map_sampler: sampler;        // linear, trilinear across the glossy levels
@group(3) @binding(30) var dynamic_map: texture_cube<f32>;  // the scene seen from the dynamic object's centre

var<private> use_dynamic: bool;

fn env(d: vec3<f32>) -> vec3<f32> {
    if (use_dynamic) {
        return textureSampleLevel(dynamic_map, map_sampler, d, 0.0).rgb;
    }
    return textureSampleLevel(environment, env_sampler, d, 0.0).rgb;
}

// The refracted direction for one index of refraction, the mirror direction on total internal reflection.
fn refracted(incident: vec3<f32>, n: vec3<f32>, ior: f32, front: bool, mirror: vec3<f32>) -> vec3<f32> {
    let eta = select(ior, 1.0 / ior, front);
    let t = refract(incident, n, eta);
    if (dot(t, t) == 0.0) {
        return mirror;
    }
    return t;
}

// Schlick's Fresnel reflectance per channel at cos θ between the normal and the viewer.
fn schlick(ior: vec3<f32>, cos_theta: f32) -> vec3<f32> {
    let r = (ior - 1.0) / (ior + 1.0);
    let f0 = r * r;
    return f0 + (1.0 - f0) * pow(1.0 - clamp(cos_theta, 0.0, 1.0), 5.0);
}

// The exact unpolarised dielectric reflectance ½(r_s² + r_p²) per channel, with η = n1/n2 on the side the ray
// comes from (as refracted(): air → ior in front, ior → air behind); 1 under total internal reflection.
//   r_s = (η cos θi − cos θt) / (η cos θi + cos θt),  r_p = (cos θi − η cos θt) / (cos θi + η cos θt)
fn dielectric_fresnel(ior: vec3<f32>, cos_theta: f32, front: bool) -> vec3<f32> {
    let eta = select(ior, 1.0 / ior, front);
    let cos_i = clamp(cos_theta, 0.0, 1.0);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    let cos_t = sqrt(max(1.0 - sin2_t, vec3<f32>(0.0)));
    let r_s = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_p = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return select(0.5 * (r_s * r_s + r_p * r_p), vec3<f32>(1.0), sin2_t >= vec3<f32>(1.0));
}

// The Fresnel model EnvObject.flags.y picks (stage.FRESNEL_FLAGS): 1 Schlick, 2 exact dielectric.
fn fresnel(e: EnvObject, cos_theta: f32, front: bool) -> vec3<f32> {
    if (e.flags.y > 1.5) {
        return dielectric_fresnel(e.ior.rgb, cos_theta, front);
    }
    return schlick(e.ior.rgb, cos_theta);
}

// The exponent of the glossy map's level 0 and the ratio between levels (cubemap.GLOSSY_EXPONENTS).
const GLOSSY_TOP: f32 = 1024.0;
const GLOSSY_LEVELS: f32 = 6.0;

// P_n(d) (slot_interface.wgsl): n = 1 reads the irradiance map (cosine-convolved, / π); else the glossy
// chain at level log4(GLOSSY_TOP / n), trilinear between levels, clamped to the chain.
fn environment_radiance(direction: vec3<f32>, exponent: f32) -> vec3<f32> {
    if (exponent <= 1.0) {
        return textureSampleLevel(irradiance_map, map_sampler, direction, 0.0).rgb;
    }
    let level = clamp(log2(GLOSSY_TOP / exponent) * 0.5, 0.0, GLOSSY_LEVELS - 1.0);
    return textureSampleLevel(glossy_map, map_sampler, direction, level).rgb;
}

fn environment_light(s: Surface, p: Params, wo: vec3<f32>, a: Ambient, front: bool) -> EnvironmentLight {
    let e = env_objects[object.ids.y];
    use_dynamic = e.flags.x > 0.0;
    let incident = -wo;
    let r = reflect(incident, s.normal);
    var out = EnvironmentLight(vec3<f32>(0.0), vec3<f32>(1.0), vec3<f32>(0.0));
    if (e.mix.z > 0.0) {
        out.light = e.mix.z * brdf_environment(s, p, wo, a);
    }
    var w_r = vec3<f32>(e.mix.x);
    var w_t = vec3<f32>(e.mix.y);
    if (e.flags.y > 0.0) {
        let f = fresnel(e, dot(s.normal, wo), front);
        w_r = (e.mix.x + e.mix.y) * f;
        w_t = e.mix.y * (1.0 - f);
    }
    out.keep = 1.0 - w_r - w_t;
    if (e.mix.x > 0.0 || (e.flags.y > 0.0 && e.mix.y > 0.0)) {
        out.seen += w_r * env(r);
    }
    if (e.mix.y > 0.0) {
        let tr = refracted(incident, s.normal, e.ior.r, front, r);
        var seen = env(tr);
        if (e.ior.w > 0.0) {
            seen.g = env(refracted(incident, s.normal, e.ior.g, front, r)).g;
            seen.b = env(refracted(incident, s.normal, e.ior.b, front, r)).b;
        }
        out.seen += w_t * seen;
    }
    return out;
}
