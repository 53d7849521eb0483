// The Lafortune lobe table (lobe_table.py): cube j, texel along d, holds lobe j's environment weight per
// channel c (techniques/brdf/lafortune.wgsl reads it at d = (wo.t, wo.b, wo.n)):
//   W(wo) = ∫_{wi.n > 0} max(0, u·wi)^n (wi.n) dwi,   u = (Ct·wo.t, Cn·wo.n, Cb·wo.b) of channel c.
// In the lobe's own frame (x = û·wi, φ about û, e1 = the normal's part ⟂ û: n = un·û + s·e1),
//   u·wi = |u|·x,   wi.n = x·un + √(1 − x²)·s·cos φ,
// the φ integral of max(0, wi.n) is closed-form (ring_integral), only x ≤ r reaches above the horizon
// (r = 1, or s when û is below it), and t = (x / r)^(n+1) moves the narrow lobe's samples to where it is:
//   W = |u|^n · r^(n+1) / (n + 1) · ∫₀¹ ring(r · t^(1/(n+1))) dt,
// a deterministic midpoint rule of LOBE_TABLE_SAMPLES points in t (no sampling noise, no φ samples).
#include "cube_table.wgsl"
#include "lafortune_lobes.wgsl"

const PI: f32 = 3.14159265358979;

// Midpoints of the t rule (lobe_table.py says how accurate).
override LOBE_TABLE_SAMPLES: u32 = 128u;

@group(0) @binding(1) var<uniform> lafortune: LafortuneLobes;

// ∫₀^{2π} max(0, a + b·cos φ) dφ for b ≥ 0.
fn ring_integral(a: f32, b: f32) -> f32 {
    if (a >= b) {
        return 2.0 * PI * a;
    }
    if (a <= -b) {
        return 0.0;
    }
    let edge = acos(clamp(-a / b, -1.0, 1.0));
    return 2.0 * (a * edge + sqrt(max(b * b - a * a, 0.0)));
}

// W of one channel: c = (Ct, Cn, Cb), exponent n, wo = (t, n, b).
fn lobe_weight(c: vec3<f32>, n: f32, wo: vec3<f32>) -> f32 {
    let u = c * wo;
    let len = length(u);
    if (len <= 0.0) {
        return 0.0;
    }
    let un = u.y / len;
    let s = sqrt(max(1.0 - un * un, 0.0));
    let reach = select(1.0, s, un < 0.0);
    var sum = 0.0;
    for (var k = 0u; k < LOBE_TABLE_SAMPLES; k++) {
        let x = reach * pow((f32(k) + 0.5) / f32(LOBE_TABLE_SAMPLES), 1.0 / (n + 1.0));
        sum += ring_integral(x * un, sqrt(max(1.0 - x * x, 0.0)) * s);
    }
    return pow(len, n) * pow(reach, n + 1.0) / (n + 1.0) * sum / f32(LOBE_TABLE_SAMPLES);
}

@compute @workgroup_size(8, 8, 1)
fn build_lobe_table(@builtin(global_invocation_id) id: vec3<u32>) {
    if (!in_cube_table(id)) {
        return;
    }
    let d = cube_texel_direction(id.z % 6u, id.x, id.y);
    let wo = vec3<f32>(d.x, d.z, d.y);
    let lobe = lafortune.lobes[id.z / 6u];
    store_cube_texel(id, vec3<f32>(lobe_weight(vec3<f32>(lobe.ct.r, lobe.cn.r, lobe.cb.r), lobe.exponent.r, wo),
                                   lobe_weight(vec3<f32>(lobe.ct.g, lobe.cn.g, lobe.cb.g), lobe.exponent.g, wo),
                                   lobe_weight(vec3<f32>(lobe.ct.b, lobe.cn.b, lobe.cb.b), lobe.exponent.b, wo)));
}
