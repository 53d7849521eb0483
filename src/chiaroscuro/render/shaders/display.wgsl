// The display transform: linear colour -> exposure -> tone mapping -> clip to [0, 1], the values an
// rgba8unorm-srgb target then sRGB-encodes on store.  The present pass applies it to the HDR target; a
// direct 8-bit frame's passes apply it to what they draw (display_output), so both give one image.

// Recipe.exposure: the linear colour is multiplied by it first (per pipeline: a frame's choice).
override EXPOSURE: f32 = 1.0;
// Recipe.tone_mapping: 0 "none" (clip at 1), 1 "reinhard" (c / (1 + c) per channel), 2 "aces"
// (Narkowicz's fit of the ACES filmic curve).
override TONE_MAPPING: u32 = 0u;
// 1: this pipeline draws into the 8-bit sRGB target of a direct frame, so its colour leaves display-referred.
override DISPLAY_OUTPUT: u32 = 0u;

fn tone_map(c: vec3<f32>) -> vec3<f32> {
    if (TONE_MAPPING == 1u) {
        return c / (vec3<f32>(1.0) + c);
    }
    if (TONE_MAPPING == 2u) {
        return (c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14);
    }
    return c;
}

fn display_color(linear: vec3<f32>) -> vec3<f32> {
    return clamp(tone_map(max(linear * EXPOSURE, vec3<f32>(0.0))), vec3<f32>(0.0), vec3<f32>(1.0));
}

// What a pass drawing the frame's colour writes: linear for the HDR target, the display transform's result
// for a direct frame's 8-bit target.
fn display_output(linear: vec3<f32>) -> vec3<f32> {
    if (DISPLAY_OUTPUT == 1u) {
        return display_color(linear);
    }
    return linear;
}
