// Tone slot "hatching" (Praun et al. 2001, "Real-time hatching"; TECHNIQUES.md §17): the finished colour drawn
// as pen and ink.  Its target darkness t = 1 − clamp(luminance(colour), 0, 1), Rec. 709 luminance of the linear
// colour (every light, shadow, ambient and environment term of the composition, albedo included), becomes
// ink coverage through the tonal art map (tonal_art_map.py): the two tones whose mean darkness D_k ≤ t ≤ D_k+1
// are blended, darkness = mix(tam_k, tam_k+1, (t − D_k)/(D_k+1 − D_k)), with paper (D = 0) below the lightest
// tone and solid ink (D = 1) above the darkest, so the mean ink over a patch is t: the hatched patch reflects,
// averaged over its area, the light the shaded one did (area averages of linear colour, paper white, ink black).
// The colour drawn is mix(paper, ink, darkness).
#include "forward_shading.wgsl"

// 1: strokes fixed to the screen (pixel / (scale · texels), one level); 0: to the surface (uv · tiles, mip-mapped).
override HATCH_IN_SCREEN: i32 = 0;
// Screen space: pixels per texel of level 0.
override HATCH_SCALE: f32 = 1.0;
// Texture space: map tiles per unit of u and of v (Hatching.scale tiles per unit of length × the mesh's length per uv).
override HATCH_TILES_U: f32 = 1.0;
override HATCH_TILES_V: f32 = 1.0;
// Screen space: the level read (its texels closest to one pixel: strokes keep their pixel width).
override HATCH_SCREEN_LEVEL: f32 = 0.0;
// Level 0's size in texels.
override HATCH_TEXELS: f32 = 256.0;

struct Hatching {
    ink: vec4<f32>,
    paper: vec4<f32>,
    light_tones: vec4<f32>,  // mean darkness D_1..D_3 of the tones in tam_light (xyz)
    dark_tones: vec4<f32>,   // D_4..D_6, tam_dark
};

@group(3) @binding(40) var<uniform> hatching: Hatching;
@group(3) @binding(41) var tam_light: texture_2d<f32>;  // tones 1–3 in rgb, explicit mip levels
@group(3) @binding(42) var tam_dark: texture_2d<f32>;   // tones 4–6
@group(3) @binding(43) var tam_sampler: sampler;        // trilinear, repeating

// Ink coverage at target darkness t from the six tones' coverage here (light, dark): the piecewise-linear
// blend of the two tones around t, written as the sum of each segment's clamped share of its step (no
// arrays indexed at run time: lavapipe spills those to memory), segments paper–1–2–3–4 and 4–5–6–ink.
fn tam_darkness(t: f32, light: vec3<f32>, dark: vec3<f32>) -> f32 {
    let d_light = hatching.light_tones.xyz;
    let d_dark = hatching.dark_tones.xyz;
    let low_start = vec4<f32>(0.0, d_light);
    let low_end = vec4<f32>(d_light, d_dark.x);
    let low_step = vec4<f32>(light, dark.x) - vec4<f32>(0.0, light);
    let high_end = vec3<f32>(d_dark.yz, 1.0);
    let high_step = vec3<f32>(dark.yz, 1.0) - dark;
    let low = clamp((vec4<f32>(t) - low_start) / (low_end - low_start), vec4<f32>(0.0), vec4<f32>(1.0));
    let high = clamp((vec3<f32>(t) - d_dark) / (high_end - d_dark), vec3<f32>(0.0), vec3<f32>(1.0));
    return dot(low, low_step) + dot(high, high_step);
}

fn tone(s: Surface, p: Params, pixel: vec2<f32>, color: vec3<f32>) -> vec3<f32> {
    let t = 1.0 - clamp(dot(color, vec3<f32>(0.2126, 0.7152, 0.0722)), 0.0, 1.0);
    // Where the map is read and its footprint per pixel: the surface's (the mip level follows it), or the
    // screen's with a footprint of one texel of the fixed level.
    var at: vec2<f32>;
    var dx: vec2<f32>;
    var dy: vec2<f32>;
    if (HATCH_IN_SCREEN != 0) {
        at = pixel / (HATCH_SCALE * HATCH_TEXELS);
        dx = vec2<f32>(exp2(HATCH_SCREEN_LEVEL) / HATCH_TEXELS, 0.0);
        dy = dx.yx;
    } else {
        at = s.uv * vec2<f32>(HATCH_TILES_U, HATCH_TILES_V);
        dx = dpdx(at);
        dy = dpdy(at);
    }
    // Only the textures whose tones t lies between are read (tam_darkness's other terms cancel): below tone 4
    // the dark one is not needed, from tone 4 on the light one is not.
    var light = vec3<f32>(0.0);
    var dark = vec3<f32>(0.0);
    if (t < hatching.dark_tones.x) {
        light = textureSampleGrad(tam_light, tam_sampler, at, dx, dy).rgb;
    }
    if (t >= hatching.light_tones.z) {
        dark = textureSampleGrad(tam_dark, tam_sampler, at, dx, dy).rgb;
    }
    return mix(hatching.paper.rgb, hatching.ink.rgb, tam_darkness(t, light, dark));
}
