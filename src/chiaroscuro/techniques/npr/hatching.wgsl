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

// Ink coverage at target darkness t from the six tones' coverage here (light, dark): the two tones around t blended.
fn tam_darkness(t: f32, light: vec3<f32>, dark: vec3<f32>) -> f32 {
    var stops = array<f32, 8>(0.0, hatching.light_tones.x, hatching.light_tones.y, hatching.light_tones.z,
                              hatching.dark_tones.x, hatching.dark_tones.y, hatching.dark_tones.z, 1.0);
    var ink = array<f32, 8>(0.0, light.x, light.y, light.z, dark.x, dark.y, dark.z, 1.0);
    var k = 0u;
    for (var i = 1u; i < 7u; i++) {
        if (t >= stops[i]) {
            k = i;
        }
    }
    let w = clamp((t - stops[k]) / (stops[k + 1u] - stops[k]), 0.0, 1.0);
    return mix(ink[k], ink[k + 1u], w);
}

fn tone(s: Surface, p: Params, pixel: vec2<f32>, color: vec3<f32>) -> vec3<f32> {
    let t = 1.0 - clamp(dot(color, vec3<f32>(0.2126, 0.7152, 0.0722)), 0.0, 1.0);
    var light: vec3<f32>;
    var dark: vec3<f32>;
    if (HATCH_IN_SCREEN != 0) {
        let at = pixel / (HATCH_SCALE * HATCH_TEXELS);
        light = textureSampleLevel(tam_light, tam_sampler, at, HATCH_SCREEN_LEVEL).rgb;
        dark = textureSampleLevel(tam_dark, tam_sampler, at, HATCH_SCREEN_LEVEL).rgb;
    } else {
        let at = s.uv * vec2<f32>(HATCH_TILES_U, HATCH_TILES_V);
        light = textureSample(tam_light, tam_sampler, at).rgb;
        dark = textureSample(tam_dark, tam_sampler, at).rgb;
    }
    return mix(hatching.paper.rgb, hatching.ink.rgb, tam_darkness(t, light, dark));
}
