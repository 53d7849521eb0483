// BRDF slot "wrap" (the lecture's "wrap lighting" slides; Green, GPU Gems 1 ch. 16.2; TECHNIQUES.md §6a):
// the diffuse cos α replaced by a cosine wrapped past the terminator, light bleeding into the shadow side
// as if scattered inside the solid, plus the chapter's tint around the wrapped terminator:
//   d        = max(0, N·L + w) / (1 + w)          (WRAP_NORMALISED: / (1 + w)², whose sphere integral is π)
//   scatter  = smoothstep(0, sw, d) · (1 − smoothstep(sw, 2·sw, d))
//   brdf_cos = kd · d + scatter · scatter_color + ks · max(N·H, 0)^shininess [N·L > 0]
// numpy twin: reference/subsurface.py wrap_diffuse, wrap_scatter (the test oracle).
#include "forward_shading.wgsl"
#include "phong_environment.wgsl"

// Wrap.wrap, Wrap.scatter_width, Wrap.scatter_color, Wrap.normalised: per-pipeline constants (a material
// has one Wrap; lavapipe folds them, no uniform read per light).
override WRAP_W: f32 = 0.2;
override WRAP_SCATTER_WIDTH: f32 = 0.3;
override WRAP_SCATTER_R: f32 = 0.0;
override WRAP_SCATTER_G: f32 = 0.0;
override WRAP_SCATTER_B: f32 = 0.0;
override WRAP_NORMALISED: u32 = 0u;

fn wrap_diffuse(n_dot_l: f32) -> f32 {
    let spread = select(1.0 + WRAP_W, (1.0 + WRAP_W) * (1.0 + WRAP_W), WRAP_NORMALISED != 0u);
    return max(0.0, n_dot_l + WRAP_W) / spread;
}

fn wrap_scatter(d: f32) -> f32 {
    return smoothstep(0.0, WRAP_SCATTER_WIDTH, d) * (1.0 - smoothstep(WRAP_SCATTER_WIDTH, 2.0 * WRAP_SCATTER_WIDTH, d));
}

fn brdf_cos(s: Surface, p: Params, wi: vec3<f32>, wo: vec3<f32>) -> vec3<f32> {
    let d = wrap_diffuse(dot(s.normal, wi));
    let tint = vec3<f32>(WRAP_SCATTER_R, WRAP_SCATTER_G, WRAP_SCATTER_B);
    // lighting.wgsl's Blinn-Phong with no diffuse: the material's specular lobe, 0 where N·L ≤ 0.
    let specular = blinn_phong(s.normal, wo, wi, vec3<f32>(0.0), p.specular, p.exponent);
    return p.albedo * d + wrap_scatter(d) * tint + specular;
}

fn brdf_environment(s: Surface, p: Params, wo: vec3<f32>, a: Ambient) -> vec3<f32> {
    return phong_environment(s, p, wo, a);
}
