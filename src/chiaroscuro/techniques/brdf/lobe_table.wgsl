// The Lafortune lobe table (lobe_table.py): cube j, texel along d, holds lobe j's environment weight per
// channel c (techniques/brdf/lafortune.wgsl reads it at d = (wo.t, wo.b, wo.n)):
//   W(wo) = ∫_{wi.n > 0} max(0, u·wi)^n (wi.n) dwi,   u = (Ct·wo.t, Cn·wo.n, Cb·wo.b) of channel c.
// In the lobe's own frame (x = û·wi, φ about û, e1 = the normal's part ⟂ û: n = un·û + s·e1),
//   u·wi = |u|·x,   wi.n = x·un + √(1 − x²)·s·cos φ,
// so W = |u|^n · H(un): the lobe's length times a profile of its axis' height un = û.n alone.  H is the
// costly part: the φ integral of max(0, wi.n) is closed-form (ring_integral), only x ≤ r reaches above
// the horizon (r = 1, or s when û is below it), and t = (x / r)^(n+1) moves the narrow lobe's samples to
// where it is:  H(un) = r^(n+1) / (n + 1) · ∫₀¹ ring(r · t^(1/(n+1))) dt, a deterministic midpoint rule of
// LOBE_TABLE_SAMPLES points in t (no sampling noise, no φ samples).
// Two passes: build_lobe_profiles tabulates H per lobe and channel at LOBE_PROFILE_SIZE heights un in
// [−1, 1]; build_lobe_table fills each texel with |u|^n · H(un), H linearly interpolated.
#include "cube_table.wgsl"
#include "lafortune_lobes.wgsl"

const PI: f32 = 3.14159265358979;

// Midpoints of the t rule, heights of the profile (lobe_table.py says how accurate).
override LOBE_TABLE_SAMPLES: u32 = 256u;
override LOBE_PROFILE_SIZE: u32 = 4096u;

@group(0) @binding(1) var<uniform> lafortune: LafortuneLobes;
// H of lobe j, channel c at height k: [(3j + c)·LOBE_PROFILE_SIZE + k].
@group(0) @binding(2) var<storage, read_write> profiles: array<f32>;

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

// H of a lobe of exponent n whose axis has height un above the horizon.
fn lobe_profile(un: f32, n: f32) -> f32 {
    let s = sqrt(max(1.0 - un * un, 0.0));
    let reach = select(1.0, s, un < 0.0);
    var sum = 0.0;
    for (var k = 0u; k < LOBE_TABLE_SAMPLES; k++) {
        let x = reach * pow((f32(k) + 0.5) / f32(LOBE_TABLE_SAMPLES), 1.0 / (n + 1.0));
        sum += ring_integral(x * un, sqrt(max(1.0 - x * x, 0.0)) * s);
    }
    return pow(reach, n + 1.0) / (n + 1.0) * sum / f32(LOBE_TABLE_SAMPLES);
}

fn channel_exponent(lobe: LafortuneLobe, c: u32) -> f32 {
    return lobe.exponent[c];
}

// id.x: the height, id.y: the channel, id.z: the lobe.
@compute @workgroup_size(64, 1, 1)
fn build_lobe_profiles(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= LOBE_PROFILE_SIZE || id.y >= 3u) {
        return;
    }
    let un = -1.0 + 2.0 * f32(id.x) / f32(LOBE_PROFILE_SIZE - 1u);
    profiles[(3u * id.z + id.y) * LOBE_PROFILE_SIZE + id.x] = lobe_profile(un, channel_exponent(lafortune.lobes[id.z], id.y));
}

// W of channel c of lobe j: c3 = (Ct, Cn, Cb), exponent n, wo = (t, n, b).
fn lobe_weight(j: u32, c: u32, c3: vec3<f32>, n: f32, wo: vec3<f32>) -> f32 {
    let u = c3 * wo;
    let len = length(u);
    if (len <= 0.0) {
        return 0.0;
    }
    let at = (clamp(u.y / len, -1.0, 1.0) + 1.0) * 0.5 * f32(LOBE_PROFILE_SIZE - 1u);
    let k = min(u32(at), LOBE_PROFILE_SIZE - 2u);
    let row = (3u * j + c) * LOBE_PROFILE_SIZE;
    let h = mix(profiles[row + k], profiles[row + k + 1u], at - f32(k));
    return pow(len, n) * h;
}

@compute @workgroup_size(8, 8, 1)
fn build_lobe_table(@builtin(global_invocation_id) id: vec3<u32>) {
    if (!in_cube_table(id)) {
        return;
    }
    let d = cube_texel_direction(id.z % 6u, id.x, id.y, CUBE_TABLE_SIZE);
    let wo = vec3<f32>(d.x, d.z, d.y);
    let j = id.z / 6u;
    let lobe = lafortune.lobes[j];
    store_cube_texel(id, vec3<f32>(lobe_weight(j, 0u, vec3<f32>(lobe.ct.r, lobe.cn.r, lobe.cb.r), lobe.exponent.r, wo),
                                   lobe_weight(j, 1u, vec3<f32>(lobe.ct.g, lobe.cn.g, lobe.cb.g), lobe.exponent.g, wo),
                                   lobe_weight(j, 2u, vec3<f32>(lobe.ct.b, lobe.cn.b, lobe.cb.b), lobe.exponent.b, wo)));
}
