// Presentation: linear colour -> the display transform (display.wgsl: exposure, tone mapping, clip) -> the
// rgba8unorm-srgb target that image() reads (the hardware applies the sRGB curve on store).  Frame.color
// stays the linear scene-referred colour; only the 8-bit image (and a window) sees exposure and tone mapping.
// A direct frame's source is its 8-bit image itself (exposure 1, no tone mapping: a copy to a window).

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
#include "display.wgsl"

@fragment
fn fs_present(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let c = display_color(textureLoad(hdr, vec2<i32>(p.xy), 0).rgb);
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
