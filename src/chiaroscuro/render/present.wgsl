// Presentation: linear colour -> exposure -> tone mapping -> the rgba8unorm-srgb target that image()
// reads (the hardware applies the sRGB curve on store).  Frame.color stays the linear scene-referred
// colour; only the 8-bit image (and a window) sees exposure and tone mapping.

@group(0) @binding(0) var hdr: texture_2d<f32>;

// 1 when the target is a plain unorm format (a window surface without an -srgb
// variant): the shader applies the sRGB curve itself.
override ENCODE_SRGB: u32 = 0u;
// Recipe.exposure: the linear colour is multiplied by it first (per pipeline: a frame's choice).
override EXPOSURE: f32 = 1.0;
// Recipe.tone_mapping: 0 "none" (clip at 1), 1 "reinhard" (c / (1 + c) per channel), 2 "aces"
// (Narkowicz's fit of the ACES filmic curve).
override TONE_MAPPING: u32 = 0u;

fn tone_map(c: vec3<f32>) -> vec3<f32> {
    if (TONE_MAPPING == 1u) {
        return c / (vec3<f32>(1.0) + c);
    }
    if (TONE_MAPPING == 2u) {
        return (c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14);
    }
    return c;
}

fn srgb_encode(c: vec3<f32>) -> vec3<f32> {
    let lo = c * 12.92;
    let hi = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(hi, lo, c <= vec3<f32>(0.0031308));
}

#include "fullscreen_pass.wgsl"

@fragment
fn fs_present(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let linear = max(textureLoad(hdr, vec2<i32>(p.xy), 0).rgb * EXPOSURE, vec3<f32>(0.0));
    let c = clamp(tone_map(linear), vec3<f32>(0.0), vec3<f32>(1.0));
    if (ENCODE_SRGB == 1u) {
        return vec4<f32>(srgb_encode(c), 1.0);
    }
    return vec4<f32>(c, 1.0);
}

@fragment
fn fs_floor() -> @location(0) vec4<f32> {
    // The bench's floor: the cheapest possible full-screen pass.
    return vec4<f32>(0.5, 0.5, 0.5, 1.0);
}
