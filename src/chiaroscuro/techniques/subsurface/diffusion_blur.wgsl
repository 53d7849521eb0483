// Texture-space diffusion's passes over the light map (diffusion.py), one invocation per texel: the gutter
// dilation and the separable blurs of the sum-of-Gaussians profile.  Every map is rgba32float read with
// textureLoad (exact texels); reads past the map's edge clamp to it (scipy.ndimage's mode "nearest").

struct BlurPass {
    axis: vec4<f32>,    // xy: (1, 0) along u (the map's x), (0, 1) along v
    sigma: vec4<f32>,   // x: the pass's standard deviation in world units; yz: world units per texel along
                        // u, v where the stretch map is not read (STRETCH false)
    weight: vec4<f32>,  // rgb: this Gaussian's weight in the profile (the pass along v adds weight · blur)
};

// Taps each side of a blur pass.
override TAPS: i32 = 4;
// The blur's width per texel from the stretch map (binding 2), else the uniform figure.
override STRETCH: bool = true;
// 0: only the blurred map (the pass along u); 1: also sum = weight · blurred (the first Gaussian's pass along
// v); 2: sum = sum so far + weight · blurred.
override ACCUMULATE: u32 = 0u;

@group(0) @binding(0) var<uniform> blur_pass: BlurPass;
@group(0) @binding(1) var source: texture_2d<f32>;
@group(0) @binding(2) var stretch_map: texture_2d<f32>;
@group(0) @binding(3) var sum_so_far: texture_2d<f32>;
@group(0) @binding(4) var blurred_out: texture_storage_2d<rgba32float, write>;
@group(0) @binding(5) var second_out: texture_storage_2d<rgba32float, write>;
@group(0) @binding(6) var gutter_source: texture_2d<u32>;

// Gutter dilation: a texel the light-map pass left empty (a < ½) takes the irradiance and stretch of the texel
// `gutter_source` names (its nearest chart texel, diffusion.gutter_sources; itself beyond the gutter).
@compute @workgroup_size(8, 8)
fn dilate(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = vec2<i32>(textureDimensions(source));
    var p = vec2<i32>(id.xy);
    if (any(p >= size)) {
        return;
    }
    let at = p;
    if (textureLoad(source, p, 0).a < 0.5) {
        let i = i32(textureLoad(gutter_source, p, 0).r);
        let q = vec2<i32>(i % size.x, i / size.x);
        if (textureLoad(source, q, 0).a >= 0.5) {  // not a centre on a chart's edge the rasteriser left out
            p = q;
        }
    }
    textureStore(blurred_out, at, textureLoad(source, p, 0));
    textureStore(second_out, at, textureLoad(stretch_map, p, 0));
}

// The pass's standard deviation at texel p, in texels.
fn sigma_texels(p: vec2<i32>) -> f32 {
    var per_texel = blur_pass.sigma.yz;
    if (STRETCH) {
        per_texel = textureLoad(stretch_map, p, 0).xy;
    }
    let w = select(per_texel.y, per_texel.x, blur_pass.axis.x > 0.5);
    return max(blur_pass.sigma.x / max(w, 1e-20), 1e-4);
}

// One axis of one Gaussian at a covered texel (a ≥ ½: a chart or its gutter; the others stay empty, a = 0):
// Σ_k w_k·a_k·source(p + k·h·axis) / Σ_k w_k·a_k over the covered taps, k = −TAPS…TAPS,
// w_k = exp(−(k·h)²/(2σ²)), h = max(1, ⌈3σ/TAPS⌉) whole texels (one texel apart while σ ≤ TAPS/3: where every
// tap is covered, a plain discrete correlation).  Normalised over the covered taps, so a chart's border does
// not darken with the empty texels beyond it.  w_k = r^(k²), r = exp(−h²/(2σ²)): one exp per texel, the
// rest by the recurrence w_(k+1) = w_k · r^(2k+1).
@compute @workgroup_size(8, 8)
fn blur(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = vec2<i32>(textureDimensions(source));
    let p = vec2<i32>(id.xy);
    if (any(p >= size)) {
        return;
    }
    let centre = textureLoad(source, p, 0);
    var blurred = vec4<f32>(0.0);
    if (centre.a >= 0.5) {
        let sigma = sigma_texels(p);
        let spacing = max(1.0, ceil(3.0 * sigma / f32(TAPS)));
        let r = exp(-0.5 * (spacing / sigma) * (spacing / sigma));
        let axis = vec2<i32>(blur_pass.axis.xy) * i32(spacing);
        var sum = centre.rgb;
        var total = 1.0;
        var w = 1.0;
        var ratio = r;  // r^(2k+1) for the next k
        for (var k = 1; k <= TAPS; k++) {
            w *= ratio;
            ratio *= r * r;
            let before = textureLoad(source, clamp(p - axis * k, vec2<i32>(0), size - 1), 0);
            let after = textureLoad(source, clamp(p + axis * k, vec2<i32>(0), size - 1), 0);
            let wb = w * step(0.5, before.a);
            let wa = w * step(0.5, after.a);
            sum += wb * before.rgb + wa * after.rgb;
            total += wb + wa;
        }
        blurred = vec4<f32>(sum / total, 1.0);
    }
    textureStore(blurred_out, p, blurred);
    if (ACCUMULATE == 1u) {
        textureStore(second_out, p, vec4<f32>(blur_pass.weight.rgb * blurred.rgb, blurred.a));
    } else if (ACCUMULATE == 2u) {
        textureStore(second_out, p, vec4<f32>(textureLoad(sum_so_far, p, 0).rgb + blur_pass.weight.rgb * blurred.rgb, blurred.a));
    }
}
