// BRDF slot "lafortune" (the lecture's "example of more complex BRDF", "Lafortune model", "implementation"
// slides; Lafortune et al. 1997, McAllister, GPU Gems ch. 18; scene/lafortune.py):
//   f(wi, wo) = ρd/π + Σ_j ρs,j · max(0, Ct·wi.t·wo.t + Cn·wi.n·wo.n + Cb·wi.b·wo.b)^n      (per channel)
//   brdf_cos  = f · max(wi.n, 0)
// in the tangent frame [t, n, b]: the surface slot's (Surface.tangent / bitangent) re-orthogonalised against
// the shading normal, or any frame about n where the surface has none (isotropic lobes do not see it).
// Spatially varying (McAllister's SBRDF, the implementation slide): ρd is the material's diffuse × its texture;
// per lobe, ρs × an albedo texture layer and [Ct, Cn, Cb, n] from a parameter texture layer (the same in
// every channel), where LAFORTUNE_TEXTURES says.
// Environment (brdf_environment): per lobe and channel, the prefiltered radiance P_n (the environment slot's
// environment_radiance) along the lobe's axis û = normalize(C ⊙ wo), weighted by the lobe's integral
//   W(wo) = ∫_{wi.n > 0} max(0, (C ⊙ wo)·wi)^n (wi.n) dwi,
// analytic: the whole sphere's |C⊙wo|^n · 2π/(n + 2) · max(û.n, 0) (Funk–Hecke; exact when the lobe lies
// above the horizon), or read from a cube map tabulating W per lobe (LAFORTUNE_TABLE: the lecture's cube
// map as a function table; cube direction (wo.t, wo.b, wo.n)); diffuse: ρd · A · P_1(B).
#include "forward_shading.wgsl"
#include "lafortune_lobes.wgsl"

const PI: f32 = 3.14159265358979;

// How many lobes (1–3) the material has.
override LAFORTUNE_LOBES: u32 = 1u;
// 1: every lobe has the same C and n in every channel (one environment lookup per lobe, not three).
override LAFORTUNE_GREY: u32 = 0u;
// 1: every lobe has Ct = Cb (isotropic, on its parameter map too): brdf_cos needs no tangent frame, since
// Ct·(wi.t·wo.t + wi.b·wo.b) = Ct·(wi·wo − wi.n·wo.n) (measured 7–9 % of a blue-paint frame on lavapipe).
override LAFORTUNE_ISOTROPIC: u32 = 0u;
// 1: every lobe's ρs is 1 and unmapped (the published fits fold it into C): lobe_value leaves the product out.
override LAFORTUNE_UNIT_ALBEDO: u32 = 0u;
// 1: the environment weights are read from the lobe table (binding 10), 0: analytic.
override LAFORTUNE_TABLE: u32 = 0u;
// Bits: 2 = the lobes' albedo textures (binding 12), 4 = their parameter textures (binding 13).
override LAFORTUNE_TEXTURES: u32 = 0u;

@group(3) @binding(8) var<uniform> lafortune: LafortuneLobes;
@group(3) @binding(9) var lafortune_table_sampler: sampler;       // linear, clamped
@group(3) @binding(10) var lafortune_table: texture_cube_array<f32>;  // layer j: W of lobe j (rgb)
@group(3) @binding(11) var lafortune_texture_sampler: sampler;    // linear, repeating: the maps tile
@group(3) @binding(12) var lafortune_albedo: texture_2d_array<f32>;   // layer j: ρs of lobe j (× its uniform ρs)
@group(3) @binding(13) var lafortune_parameters: texture_2d_array<f32>; // layer j: (Ct, Cn, Cb, n) of lobe j

struct LobeFrame {
    t: vec3<f32>,
    n: vec3<f32>,
    b: vec3<f32>,
};

// The surface's tangent frame about its shading normal (Gram–Schmidt, keeping B's side), or any
// orthonormal frame about it where the surface slot has no tangent.
fn lobe_frame(s: Surface) -> LobeFrame {
    let n = s.normal;
    if (dot(s.tangent, s.tangent) > 0.0) {
        let t = normalize(s.tangent - n * dot(n, s.tangent));
        let b = cross(n, t) * select(-1.0, 1.0, dot(cross(n, t), s.bitangent) >= 0.0);
        return LobeFrame(t, n, b);
    }
    let helper = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), abs(n.x) > 0.9);
    let t = normalize(cross(helper, n));
    return LobeFrame(t, n, cross(n, t));
}

// A world direction in the frame, as (t, n, b).
fn to_lobe_frame(f: LobeFrame, w: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(w, f.t), dot(w, f.n), dot(w, f.b));
}

// One lobe's parameters at the surface point: rows (Ct, Cn, Cb) and n per channel, ρs.
struct Lobe {
    ct: vec3<f32>,
    cn: vec3<f32>,
    cb: vec3<f32>,
    n: vec3<f32>,
    albedo: vec3<f32>,
};

fn lobe_at(j: u32, uv: vec2<f32>) -> Lobe {
    let u = lafortune.lobes[j];
    var lobe = Lobe(u.ct.rgb, u.cn.rgb, u.cb.rgb, u.exponent.rgb, u.albedo.rgb);
    let tuv = texture_uv(uv);
    // The maps have one mip level (spatial.py): level 0 explicitly, so reads inside brdf_cos's per-light branch
    // need no derivatives.
    if ((LAFORTUNE_TEXTURES & 2u) != 0u) {
        lobe.albedo *= textureSampleLevel(lafortune_albedo, lafortune_texture_sampler, tuv, j, 0.0).rgb;
    }
    if ((LAFORTUNE_TEXTURES & 4u) != 0u) {
        let q = textureSampleLevel(lafortune_parameters, lafortune_texture_sampler, tuv, j, 0.0);
        lobe.ct = vec3<f32>(q.x);
        lobe.cn = vec3<f32>(q.y);
        lobe.cb = vec3<f32>(q.z);
        lobe.n = vec3<f32>(q.w);
    }
    return lobe;
}

// max(0, x)^n per channel, 0 where x ≤ 0 (pow of 0 is undefined in WGSL).
fn clamped_pow(x: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    return select(vec3<f32>(0.0), pow(max(x, vec3<f32>(1e-30)), n), x > vec3<f32>(0.0));
}

fn brdf_cos(s: Surface, p: Params, wi: vec3<f32>, wo: vec3<f32>) -> vec3<f32> {
    let cos_i = dot(wi, s.normal);
    if (cos_i <= 0.0) {
        return vec3<f32>(0.0);
    }
    var io: vec3<f32>;
    if (LAFORTUNE_ISOTROPIC == 1u) {
        let nn = cos_i * dot(wo, s.normal);
        io = vec3<f32>(dot(wi, wo) - nn, nn, 0.0);  // (wi.t·wo.t + wi.b·wo.b, wi.n·wo.n, unused)
    } else {
        let f = lobe_frame(s);
        io = to_lobe_frame(f, wi) * to_lobe_frame(f, wo);
    }
    // The lobes summed apart from ρd/π: grey lobes of unit ρs then add one number per lobe, not three.
    var lobes = vec3<f32>(0.0);
    for (var j = 0u; j < LAFORTUNE_LOBES; j++) {
        lobes += lobe_value(lobe_at(j, s.uv), io);
    }
    return (p.albedo / PI + lobes) * cos_i;
}

// ρs · max(0, Ct·io.t + Cn·io.n + Cb·io.b)^n of one lobe (io = wi ⊙ wo in the frame; isotropic lobes:
// Ct·io.x + Cn·io.y, brdf_cos's sum); grey lobes take one pow, not three (the same value: every channel's
// base and exponent are the red one's).
fn lobe_value(lobe: Lobe, io: vec3<f32>) -> vec3<f32> {
    var x = lobe.ct * io.x + lobe.cn * io.y;
    if (LAFORTUNE_ISOTROPIC == 0u) {
        x += lobe.cb * io.z;
    }
    var value: vec3<f32>;
    if (LAFORTUNE_GREY == 1u) {
        value = vec3<f32>(select(0.0, pow(max(x.r, 1e-30), lobe.n.r), x.r > 0.0));
    } else {
        value = clamped_pow(x, lobe.n);
    }
    if (LAFORTUNE_UNIT_ALBEDO == 1u) {
        return value;
    }
    return lobe.albedo * value;
}

// W of one channel of a lobe (the header): C the channel's (Ct, Cn, Cb), o = wo in the frame; and its axis.
fn analytic_weight(c: vec3<f32>, n: f32, o: vec3<f32>) -> f32 {
    let u = c * o;
    let len = length(u);
    if (len <= 0.0) {
        return 0.0;
    }
    return pow(len, n) * 2.0 * PI / (n + 2.0) * max(u.y / len, 0.0);
}

fn lobe_axis(f: LobeFrame, c: vec3<f32>, o: vec3<f32>) -> vec3<f32> {
    let u = c * o;
    return normalize(u.x * f.t + u.y * f.n + u.z * f.b + vec3<f32>(0.0, 1e-30, 0.0));
}

fn brdf_environment(s: Surface, p: Params, wo: vec3<f32>, a: Ambient) -> vec3<f32> {
    let f = lobe_frame(s);
    let o = to_lobe_frame(f, wo);
    var light = p.albedo * a.accessibility * environment_radiance(a.bent_normal, 1.0);
    for (var j = 0u; j < LAFORTUNE_LOBES; j++) {
        let lobe = lobe_at(j, s.uv);
        var w: vec3<f32>;
        if (LAFORTUNE_TABLE == 1u) {
            w = textureSampleLevel(lafortune_table, lafortune_table_sampler, vec3<f32>(o.x, o.z, o.y), j, 0.0).rgb;
        } else {
            w = vec3<f32>(analytic_weight(vec3<f32>(lobe.ct.r, lobe.cn.r, lobe.cb.r), lobe.n.r, o),
                          analytic_weight(vec3<f32>(lobe.ct.g, lobe.cn.g, lobe.cb.g), lobe.n.g, o),
                          analytic_weight(vec3<f32>(lobe.ct.b, lobe.cn.b, lobe.cb.b), lobe.n.b, o));
        }
        let red = environment_radiance(lobe_axis(f, vec3<f32>(lobe.ct.r, lobe.cn.r, lobe.cb.r), o), lobe.n.r);
        var seen = red;
        if (LAFORTUNE_GREY == 0u) {
            seen.g = environment_radiance(lobe_axis(f, vec3<f32>(lobe.ct.g, lobe.cn.g, lobe.cb.g), o), lobe.n.g).g;
            seen.b = environment_radiance(lobe_axis(f, vec3<f32>(lobe.ct.b, lobe.cn.b, lobe.cb.b), o), lobe.n.b).b;
        }
        light += lobe.albedo * w * seen;
    }
    return light;
}
