// BRDF slot "toon" (the lecture's "cartoon-style" slide; render/shading.py): the diffuse cos α replaced by
// a 1-D ramp texture read with nearest filtering, and a hard-edged specular highlight:
//   brdf_cos = kd · ramp(t) + ks · [ (N·H)^shininess > highlight ],  t = N·L > 0 (0 where N·L ≤ 0)
// The default ramp (cs.Toon(bands=B)) holds texel k = k/(B − 1): q(t) = min(floor(t · B), B − 1)/(B − 1).
// numpy twin: scene/material.py Toon.at (the test oracle has its own formula).
#include "forward_shading.wgsl"
#include "phong_environment.wgsl"

// (N·H)^shininess above which the highlight is drawn (Toon.highlight).
override TOON_HIGHLIGHT: f32 = 0.5;

@group(3) @binding(8) var toon_ramp: texture_2d<f32>;
@group(3) @binding(9) var toon_sampler: sampler;  // nearest, clamp to edge

fn brdf_cos(s: Surface, p: Params, wi: vec3<f32>, wo: vec3<f32>) -> vec3<f32> {
    let n_dot_l = dot(s.normal, wi);
    if (n_dot_l <= 0.0) {
        return vec3<f32>(0.0);
    }
    let h = normalize(wi + wo);
    let spec = pow(max(dot(s.normal, h), 0.0), p.exponent);
    let ramp = textureSampleLevel(toon_ramp, toon_sampler, vec2<f32>(n_dot_l, 0.5), 0.0).rgb;
    return p.albedo * ramp + p.specular * select(0.0, 1.0, spec > TOON_HIGHLIGHT);
}

fn brdf_environment(s: Surface, p: Params, wo: vec3<f32>, a: Ambient) -> vec3<f32> {
    return phong_environment(s, p, wo, a);
}
