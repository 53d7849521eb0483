// Texture-space diffusion's passes over the light map (diffusion.py), one fragment per texel they write: the
// gutter dilation and the separable blurs of the sum-of-Gaussians profile.  Fragment passes, not compute:
// lavapipe writes render targets a tile at a time, storage textures one texel at a time (a blur pass costs about
// half).  Every map is rgba32float read with textureLoad (exact texels); reads past the map's edge clamp to it
// (scipy.ndimage's mode "nearest").  The maps read at many texels per fragment (the sources, the coarser sum) are
// bound as read-only storage textures: lavapipe loads their texels at half the cost of a sampled texture's
// (9 taps over 1024²: 7.1 vs 15.0 ms a pass); the stretch map and the sum so far, one texel each, stay sampled.

// The texels a pass writes, as rectangles of whole texels, two triangles each (diffusion.map_regions: the gutter,
// or the charts and their gutter; outside them the maps stay 0), in NDC from the CPU.
@vertex
fn vs_region(@location(0) ndc: vec2<f32>) -> @builtin(position) vec4<f32> {
    return vec4<f32>(ndc, 0.0, 1.0);
}

struct BlurPass {
    sigma: vec4<f32>,   // x: the pass's standard deviation in world units; yz: world units per texel along
                        // u, v where the stretch map is not read (STRETCH false); w: texels² of this level
                        // taken off the variance (what the resampling to and from a coarser level adds, diffusion.py
                        // blur_plan; 0 at full resolution)
    weight: vec4<f32>,  // rgb: this Gaussian's weight in the profile (the pass along v adds weight · blurred)
    pair: vec4<f32>,    // x: a pair's second Gaussian (fs_blur_u_pair): its whole standard deviation in world units
    pair_weight: vec4<f32>,  // rgb: the pair's second Gaussian's weight in the profile
};

// Taps each side of a blur pass.
override TAPS: i32 = 4;
// The blur's width per texel from the stretch map (binding 2), else the uniform figure.
override STRETCH: bool = true;
// A coarser level's pass: below σ = 0.8 texels the kernel's ratio is solved so the sampled taps have variance σ²
// (a narrow increment there would fall short). A constant, not the uniform's level: lavapipe runs an if's body
// on every lane, masked, even where no lane takes it, and the full-resolution passes would pay for the loop.
override FIT_KERNEL: bool = false;
// The pass along v: 0: its sum target blends weight · blurred into itself (diffusion.SUM_PASS: devices with
// float32-blendable, from the second Gaussian on); 1: sum = weight · blurred (the first Gaussian: written, no clear
// to blend onto); 2: sum = sum so far (binding 3) + weight · blurred; 3: the term weight · blurred (+ the coarser
// sum) blended onto the sum as it is (diffusion.TERM_PASS).
override ACCUMULATE: u32 = 0u;
// A level's last pass along v: its sum also gains the coarser level's (binding 4), upsampled (coarser_at), at the
// texels covered here.  A constant, as FIT_KERNEL.
override ADD_COARSER: bool = false;
// The first Gaussian of a coarser level (blur_pass.sigma.w > 0: the resampling's variance taken off). A constant,
// as FIT_KERNEL: lavapipe would run the branch's body, masked, in every full-resolution pass.
override TAKES_OFF: bool = false;
// A tap whose weight (the centre's is 1) is below NEGLIGIBLE (diffusion.py: 2⁻²⁵) is left out with all beyond it:
// the weights' total, ≥ 1, is then bit-identical (two such taps add less than half its unit in the last place),
// and the sum moves by less than 2⁻²⁴ of the largest texel read.  d'Eon's narrowest Gaussian at 1024² (σ 0.19
// texels) needs 3 taps.
override NEGLIGIBLE: f32 = 2.9802322e-8;
// Taps each side the pass reads (diffusion.py taps_read, ≤ TAPS): beyond them every texel it draws weighs its taps
// under NEGLIGIBLE.  A loop of constant length, a tap weighted 0 from the first negligible one on: the same sum as
// leaving the loop there (the weights only fall), without the exit test lavapipe runs on every lane and tap.
override TAPS_READ: i32 = 4;
// A pair's pass along v: the taps each side its second Gaussian reads (diffusion.py taps_read; TAPS_READ: the first's).
override TAPS_READ_SECOND: i32 = 4;

@group(0) @binding(0) var<uniform> blur_pass: BlurPass;
@group(0) @binding(1) var source: texture_storage_2d<rgba32float, read>;
@group(0) @binding(2) var stretch_map: texture_2d<f32>;
@group(0) @binding(3) var sum_so_far: texture_2d<f32>;
@group(0) @binding(4) var coarser_sum: texture_storage_2d<rgba32float, read>;
@group(0) @binding(5) var second_source: texture_storage_2d<rgba32float, read>;
@group(0) @binding(6) var gutter_source: texture_2d<u32>;

// Two maps written by one pass: the dilation's irradiance and stretch, a pass along v's sum and blurred map.
struct TwoMaps {
    @location(0) first: vec4<f32>,
    @location(1) second: vec4<f32>,
};

// Gutter dilation: a texel the light-map pass left empty (a < ½) takes the value of the texel `gutter_source`
// names (its nearest chart texel, diffusion.gutter_sources; itself beyond the gutter): the texel read.
fn dilated_from(p: vec2<i32>) -> vec2<i32> {
    let size = vec2<i32>(textureDimensions(source));
    if (textureLoad(source, p).a < 0.5) {
        let i = i32(textureLoad(gutter_source, p, 0).r);
        let q = vec2<i32>(i % size.x, i / size.x);
        if (textureLoad(source, q).a >= 0.5) {  // not a centre on a chart's edge the rasteriser left out
            return q;
        }
    }
    return p;
}

// The irradiance and the stretch dilated.
@fragment
fn fs_dilate(@builtin(position) at: vec4<f32>) -> TwoMaps {
    let p = dilated_from(vec2<i32>(at.xy));
    return TwoMaps(textureLoad(source, p), textureLoad(stretch_map, p, 0));
}

// The irradiance alone (the dilated stretch kept from before).
@fragment
fn fs_dilate_light(@builtin(position) at: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(source, dilated_from(vec2<i32>(at.xy)));
}

// World units per texel along u and v at texel p, at least 1e-20 (> 0: inside the charts it marks coverage).
fn per_texel_at(p: vec2<i32>) -> vec2<f32> {
    var per_texel = blur_pass.sigma.yz;
    if (STRETCH) {
        per_texel = textureLoad(stretch_map, p, 0).xy;
    }
    return max(per_texel, vec2<f32>(1e-20));
}

// Texel p moved by `offset` texels along v or u, clamped to the map.
fn tap(p: vec2<i32>, offset: i32, along_v: bool, size: vec2<i32>) -> vec2<i32> {
    if (along_v) {
        return vec2<i32>(p.x, clamp(p.y + offset, 0, size.y - 1));
    }
    return vec2<i32>(clamp(p.x + offset, 0, size.x - 1), p.y);
}

// One axis of one Gaussian at a covered texel (a > 0: a chart or its gutter; the others stay empty, a = 0):
// Σ_k w_k·a_k·source(p + k·h·axis) / Σ_k w_k·a_k over the covered taps, k = −TAPS…TAPS,
// w_k = exp(−(k·h)²/(2σ²)), h = max(1, ⌈3σ/TAPS⌉) whole texels (one texel apart while σ ≤ TAPS/3: where every
// tap is covered, a plain discrete correlation).  Normalised over the covered taps, so a chart's border does
// not darken with the empty texels beyond it.  w_k = r^(k²), r = exp(−h²/(2σ²)): one exp per texel, the
// rest by the recurrence w_(k+1) = w_k · r^(2k+1).  `along_v` is a constant of each entry point (inlined: the
// axis costs nothing per tap).  The pass along u writes the world units per texel along v as its coverage
// (alpha), so the pass along v reads no stretch map; the pass along v writes a = 1.
fn blurred_texel(p: vec2<i32>, along_v: bool) -> vec4<f32> {
    return blurred_on(source, p, along_v, blur_pass.sigma.x, TAPS_READ);
}

// blurred_texel of `map` by σ `sigma_world` world units, reading `taps` taps each side (a constant once inlined).
fn blurred_on(map: texture_storage_2d<rgba32float, read>, p: vec2<i32>, along_v: bool, sigma_world: f32, taps: i32) -> vec4<f32> {
    let size = vec2<i32>(textureDimensions(map));
    let centre = textureLoad(map, p);
    if (centre.a <= 0.0) {
        return vec4<f32>(0.0);
    }
    var per_texel = centre.a;
    var coverage_out = 1.0;
    if (!along_v) {
        let both = per_texel_at(p);
        per_texel = both.x;
        coverage_out = both.y;
    }
    var sigma = sigma_world / per_texel;
    if (TAKES_OFF) {  // a coarser level's first Gaussian
        // σ·√(1 − w/σ²): no inf − w (σ² overflows where the stretch is ~0: NaN otherwise)
        sigma = sigma * sqrt(max(1.0 - blur_pass.sigma.w / (sigma * sigma), 0.0));
    }
    sigma = max(sigma, 1e-4);
    let spacing = max(1.0, ceil(3.0 * sigma / f32(TAPS)));
    var r = exp(-0.5 * (spacing / sigma) * (spacing / sigma));
    if (FIT_KERNEL && sigma < 0.8) {
        // a coarser level: the sampled kernel's variance (taps ±1..±3, r^(k²)) made σ² (Newton on r)
        let s = sigma * sigma;
        for (var i = 0; i < 6; i++) {
            let r4 = r * r * r * r;
            let r9 = r4 * r4 * r;
            let n = 2.0 * r + 8.0 * r4 + 18.0 * r9;
            let d = 1.0 + 2.0 * r + 2.0 * r4 + 2.0 * r9;
            let dn = 2.0 + 32.0 * r * r * r + 162.0 * r4 * r4;
            let dd = 2.0 + 8.0 * r * r * r + 18.0 * r4 * r4;
            r = clamp(r - (n / d - s) / ((dn * d - n * dd) / (d * d)), 0.0, 0.99);
        }
    }
    let h = i32(spacing);
    var sum = centre.rgb;
    var total = 1.0;
    var w = 1.0;
    var ratio = r;  // r^(2k+1) for the next k
    for (var k = 1; k <= taps; k++) {
        w *= ratio;
        ratio *= r * r;
        let before = textureLoad(map, tap(p, -h * k, along_v, size));
        let after = textureLoad(map, tap(p, h * k, along_v, size));
        let weighs = w >= NEGLIGIBLE;  // false from the first negligible tap on
        let wb = select(0.0, w, weighs && before.a > 0.0);
        let wa = select(0.0, w, weighs && after.a > 0.0);
        sum += wb * before.rgb + wa * after.rgb;
        total += wb + wa;
    }
    return vec4<f32>(sum / total, coverage_out);
}

// The pass along u: the blurred map only.
@fragment
fn fs_blur_u(@builtin(position) at: vec4<f32>) -> @location(0) vec4<f32> {
    return blurred_texel(vec2<i32>(at.xy), false);
}

// The pass along v: the profile's sum so far (target 0: the one a blend can add to) and the blurred map (the
// next Gaussian's source; a level's last Gaussian has no target 1: no later pass reads it, and the unused output
// costs nothing).
@fragment
fn fs_blur_v(@builtin(position) at: vec4<f32>) -> TwoMaps {
    let p = vec2<i32>(at.xy);
    return with_sum(p, blurred_texel(p, true));
}

// A pair (diffusion.py encode_blurs: a level's first two Gaussians, both directly from its source, where both are
// narrow enough for taps one texel apart everywhere): along u, both Gaussians from the same taps, each read once;
// as blurred_texel with h = 1 (target 0: the first, target 1: the second, by its whole σ).
@fragment
fn fs_blur_u_pair(@builtin(position) at: vec4<f32>) -> TwoMaps {
    let p = vec2<i32>(at.xy);
    let size = vec2<i32>(textureDimensions(source));
    let centre = textureLoad(source, p);
    if (centre.a <= 0.0) {
        return TwoMaps(vec4<f32>(0.0), vec4<f32>(0.0));
    }
    let per_texel = per_texel_at(p);
    let inverse = vec2<f32>(per_texel.x) / max(vec2<f32>(blur_pass.sigma.x, blur_pass.pair.x), vec2<f32>(1e-4 * per_texel.x));
    let r = exp(-0.5 * inverse * inverse);
    var first = centre.rgb;
    var second = centre.rgb;
    var total = vec2<f32>(1.0);
    var w = vec2<f32>(1.0);
    var ratio = r;  // r^(2k+1) for the next k, per Gaussian
    for (var k = 1; k <= TAPS_READ; k++) {
        w *= ratio;
        ratio *= r * r;
        let before = textureLoad(source, tap(p, -k, false, size));
        let after = textureLoad(source, tap(p, k, false, size));
        let weighs = w >= vec2<f32>(NEGLIGIBLE);
        let wb = select(vec2<f32>(0.0), w, weighs & vec2<bool>(before.a > 0.0));
        let wa = select(vec2<f32>(0.0), w, weighs & vec2<bool>(after.a > 0.0));
        first += wb.x * before.rgb + wa.x * after.rgb;
        second += wb.y * before.rgb + wa.y * after.rgb;
        total += wb + wa;
    }
    return TwoMaps(vec4<f32>(first / total.x, per_texel.y), vec4<f32>(second / total.y, per_texel.y));
}

// A pair along v: each Gaussian from its own map along u (binding 1: the first's, 5: the second's), its own taps.
@fragment
fn fs_blur_v_pair(@builtin(position) at: vec4<f32>) -> TwoMaps {
    let p = vec2<i32>(at.xy);
    return pair_sum(p, blurred_on(source, p, true, blur_pass.sigma.x, TAPS_READ),
                    blurred_on(second_source, p, true, blur_pass.pair.x, TAPS_READ_SECOND));
}

// A pair's two maps: the level's sum begun, weight · first + pair_weight · second (+ the coarser sum, ADD_COARSER),
// and the second (the next Gaussian's source; no target where none follows).
fn pair_sum(p: vec2<i32>, first: vec4<f32>, second: vec4<f32>) -> TwoMaps {
    var sum = blur_pass.weight.rgb * first.rgb + blur_pass.pair_weight.rgb * second.rgb;
    if (ADD_COARSER && second.a > 0.0) {
        sum += coarser_at(p).rgb;
    }
    return TwoMaps(vec4<f32>(sum, second.a), second);
}

// A pass along v's two maps at texel p from its blurred texel (ACCUMULATE, ADD_COARSER).
fn with_sum(p: vec2<i32>, blurred: vec4<f32>) -> TwoMaps {
    if (ACCUMULATE == 0u) {
        return TwoMaps(blurred, blurred);
    }
    var so_far = vec3<f32>(0.0);
    if (ACCUMULATE == 2u) {
        so_far = textureLoad(sum_so_far, p, 0).rgb;
    }
    if (ADD_COARSER && blurred.a > 0.0) {
        so_far += coarser_at(p).rgb;
    }
    return TwoMaps(vec4<f32>(so_far + blur_pass.weight.rgb * blurred.rgb, blurred.a), blurred);
}

// The bench's floor (diffusion.py blurs_as_copies): each blur pass drawn over the same texels into the same
// targets, its source texel copied (nothing read around it, nothing weighed; the sums as before): what the passes
// cost without the blur.
@fragment
fn fs_copy_u(@builtin(position) at: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(source, vec2<i32>(at.xy));
}

@fragment
fn fs_copy_v(@builtin(position) at: vec4<f32>) -> TwoMaps {
    let p = vec2<i32>(at.xy);
    return with_sum(p, textureLoad(source, p));
}

@fragment
fn fs_copy_u_pair(@builtin(position) at: vec4<f32>) -> TwoMaps {
    let texel = textureLoad(source, vec2<i32>(at.xy));
    return TwoMaps(texel, texel);
}

@fragment
fn fs_copy_v_pair(@builtin(position) at: vec4<f32>) -> TwoMaps {
    let p = vec2<i32>(at.xy);
    return pair_sum(p, textureLoad(source, p), textureLoad(second_source, p));
}

// Coarser levels (diffusion.py blur_plan): wide Gaussians are blurred on the irradiance downsampled 2× or 4×.  Both
// resamplings are the same tent (linear interpolation and its transpose), so each spreads any delta by the same
// variance (3/4 of a fine texel² per axis) about its own position (a 2×2 box would move a delta on an even
// texel by half a texel): weights 1/8, 3/8, 3/8, 1/8 down, 1/4, 3/4 up.  Both normalise over covered texels
// (a > 0), so a chart's border does not darken with the empty texels beyond it.

// The source at texel p of the level below `source`'s, and (`with_stretch`) its stretch map's (world units per
// texel, doubled: the texels are twice as wide).
fn downsampled(p: vec2<i32>, with_stretch: bool) -> TwoMaps {
    let size = vec2<i32>(textureDimensions(source));
    let tent = array<f32, 4>(0.125, 0.375, 0.375, 0.125);
    var map = vec3<f32>(0.0);
    var stretch = vec2<f32>(0.0);
    var total = 0.0;
    for (var j = 0; j < 4; j++) {
        for (var i = 0; i < 4; i++) {
            let q = clamp(2 * p + vec2<i32>(i - 1, j - 1), vec2<i32>(0), size - 1);
            let texel = textureLoad(source, q);
            let w = select(0.0, tent[i] * tent[j], texel.a > 0.0);
            map += w * texel.rgb;
            if (with_stretch) {
                stretch += w * textureLoad(stretch_map, q, 0).xy;
            }
            total += w;
        }
    }
    if (total <= 0.0) {
        return TwoMaps(vec4<f32>(0.0), vec4<f32>(0.0));
    }
    return TwoMaps(vec4<f32>(map / total, 1.0), vec4<f32>(2.0 * stretch / total, 0.0, 1.0));
}

// The map and the stretch (a new stretch map: diffusion.py encode_blurs).
@fragment
fn fs_downsample(@builtin(position) at: vec4<f32>) -> TwoMaps {
    return downsampled(vec2<i32>(at.xy), true);
}

// The map alone (the level's stretch kept from before, or not read).
@fragment
fn fs_downsample_map(@builtin(position) at: vec4<f32>) -> @location(0) vec4<f32> {
    return downsampled(vec2<i32>(at.xy), false).first;
}

// The coarser level's sum (binding 4) at texel p of this level: bilinear between the four nearest coarse
// texel centres (p's centre lies ¼ of a coarse texel from the nearer along each axis, ¾ from the other).
fn coarser_at(p: vec2<i32>) -> vec4<f32> {
    let size = vec2<i32>(textureDimensions(coarser_sum));
    let base = vec2<i32>(floor((vec2<f32>(p) - 1.0) * 0.5));  // the nearest coarse texel at or before p's centre
    let f = select(vec2<f32>(0.25), vec2<f32>(0.75), (p % 2) == vec2<i32>(0));  // base + 1's weight
    var sum = vec3<f32>(0.0);
    var total = 0.0;
    for (var j = 0; j < 2; j++) {
        for (var i = 0; i < 2; i++) {
            let texel = textureLoad(coarser_sum, clamp(base + vec2<i32>(i, j), vec2<i32>(0), size - 1));
            let w = select(0.0, select(1.0 - f.x, f.x, i == 1) * select(1.0 - f.y, f.y, j == 1), texel.a > 0.0);
            sum += w * texel.rgb;
            total += w;
        }
    }
    if (total <= 0.0) {
        return vec4<f32>(0.0);
    }
    return vec4<f32>(sum / total, 1.0);
}

// This level's sum gains the coarser level's, upsampled (ACCUMULATE as in fs_blur_v; blended with weight 1), at
// the texels covered on this level (`source`: a map of it); the others stay 0, as the blurs leave them.
@fragment
fn fs_add_coarser(@builtin(position) at: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<i32>(at.xy);
    if (textureLoad(source, p).a <= 0.0) {
        return vec4<f32>(0.0);
    }
    let coarse = coarser_at(p);
    if (ACCUMULATE == 2u) {
        return vec4<f32>(textureLoad(sum_so_far, p, 0).rgb + coarse.rgb, coarse.a);
    }
    return coarse;
}
