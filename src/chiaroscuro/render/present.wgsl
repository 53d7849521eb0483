// Presentation: linear colour -> the display transform (display.wgsl: exposure, tone mapping, clip) -> the
// rgba8unorm-srgb target that image() reads (the hardware applies the sRGB curve on store).  Frame.color
// stays the linear scene-referred colour; only the 8-bit image (and a window) sees exposure and tone mapping.
// A direct frame's source is its 8-bit image itself (exposure 1, no tone mapping: a copy to a window).

// The source: a direct frame's 8-bit image is sampled (an -srgb format cannot be a storage texture); the linear
// colour is read as a read-only storage texture, whose textureLoad costs less than a sampled one on lavapipe.
// One binding per source and an entry point each (renderer.py PRESENT_SOURCES): a storage type names its format.
@group(0) @binding(0) var image: texture_2d<f32>;
@group(0) @binding(1) var hdr_half: texture_storage_2d<rgba16float, read>;
@group(0) @binding(2) var hdr_float: texture_storage_2d<rgba32float, read>;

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

fn presented(linear: vec4<f32>) -> vec4<f32> {
    let c = display_color(linear.rgb);
    if (ENCODE_SRGB == 1u) {
        return vec4<f32>(srgb_encode(c), 1.0);
    }
    return vec4<f32>(c, 1.0);
}

@fragment
fn fs_present(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return presented(textureLoad(image, vec2<i32>(p.xy), 0));
}

@fragment
fn fs_present_rgba16float(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return presented(textureLoad(hdr_half, vec2<i32>(p.xy)));
}

@fragment
fn fs_present_rgba32float(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return presented(textureLoad(hdr_float, vec2<i32>(p.xy)));
}

@fragment
fn fs_floor() -> @location(0) vec4<f32> {
    // The bench's floor: the cheapest possible full-screen pass.
    return vec4<f32>(0.5, 0.5, 0.5, 1.0);
}
