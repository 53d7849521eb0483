// Environment mapping (TECHNIQUES.md §0.4 and the lecture's environment-map chapter): the forward pass
// (render/forward.wgsl's, from forward_shading.wgsl, direct lights × their visibility masks) with
// world-space cube-map lookups added:
//   colour = (1 − r − t)·(direct + e·(albedo·irradiance(N) + specular·glossy(R, lod(h))))
//            + r·env(reflect(I, N)) + t·env(refract(I, N, η))        η = 1/ior entering, ior leaving;
//   refract() = 0 (total internal reflection) falls back to env(R); three iors: one refraction per channel.
// One refraction at the visible surface (the lecture's single-interface approximation).
// Bindings: groups 0–2 those of forward_shading.wgsl, group 3 below (environment.ENV_LAYOUT).
#include "forward_shading.wgsl"

// Per object (indexed by object.ids.x); numpy twin: environment.ENV_OBJECT_DTYPE.
struct EnvObject {
    mix: vec4<f32>,  // x = reflectivity, y = transmission, z = environment lighting, w = glossy mip level
    ior: vec4<f32>,  // rgb = index of refraction per channel; w = 1 when they differ (dispersion)
    flags: vec4<f32>,  // x = 1: mirror/refraction lookups in the dynamic cube map (dynamic.py) instead
};

@group(3) @binding(0) var<storage, read> env_objects: array<EnvObject>;
@group(3) @binding(1) var environment: texture_cube<f32>;
@group(3) @binding(2) var env_sampler: sampler;        // linear (rgba16float) or nearest (rgba32float)
@group(3) @binding(3) var irradiance_map: texture_cube<f32>;
@group(3) @binding(4) var glossy_map: texture_cube<f32>;
@group(3) @binding(5) var map_sampler: sampler;        // linear, trilinear across the glossy levels
@group(3) @binding(6) var dynamic_map: texture_cube<f32>;  // the scene seen from the dynamic object's centre

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    return forward_vertex(v);
}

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

@fragment
fn fs_env(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let s = surface(in, front);
    var direct = unlit_terms() + masked_lights(s, in.clip.xy);
    let e = env_objects[object.ids.x];
    use_dynamic = e.flags.x > 0.0;
    let incident = -s.to_eye;
    let r = reflect(incident, s.normal);
    if (e.mix.z > 0.0) {
        direct += e.mix.z * (s.diffuse * textureSampleLevel(irradiance_map, map_sampler, s.normal, 0.0).rgb
                             + object.specular.rgb * textureSampleLevel(glossy_map, map_sampler, r, e.mix.w).rgb);
    }
    var color = (1.0 - e.mix.x - e.mix.y) * direct;
    if (e.mix.x > 0.0) {
        color += e.mix.x * env(r);
    }
    if (e.mix.y > 0.0) {
        let tr = refracted(incident, s.normal, e.ior.r, front, r);
        var seen = env(tr);
        if (e.ior.w > 0.0) {
            seen.g = env(refracted(incident, s.normal, e.ior.g, front, r)).g;
            seen.b = env(refracted(incident, s.normal, e.ior.b, front, r)).b;
        }
        color += e.mix.y * seen;
    }
    return vec4<f32>(color, 1.0);
}
