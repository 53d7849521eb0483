// Presentation: linear colour -> the rgba8unorm-srgb target that image() reads
// (the hardware applies the sRGB curve on store).

@group(0) @binding(0) var hdr: texture_2d<f32>;

// 1 when the target is a plain unorm format (a window surface without an -srgb
// variant): the shader applies the sRGB curve itself.
override ENCODE_SRGB: u32 = 0u;

fn srgb_encode(c: vec3<f32>) -> vec3<f32> {
    let lo = c * 12.92;
    let hi = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(hi, lo, c <= vec3<f32>(0.0031308));
}

#include "fullscreen_pass.wgsl"

@fragment
fn fs_present(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let c = clamp(textureLoad(hdr, vec2<i32>(p.xy), 0).rgb, vec3<f32>(0.0), vec3<f32>(1.0));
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
