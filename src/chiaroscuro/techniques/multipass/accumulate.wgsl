// Accumulation-buffer emulation (TECHNIQUES.md §14): each sub-frame's linear colour is added into an
// rgba32float target with blend src = constant (1/N), dst = one; "resolve" copies the sum into the frame's
// colour target at the end.

@group(0) @binding(0) var source: texture_2d<f32>;

#include "fullscreen_pass.wgsl"

@fragment
fn fs_copy(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(source, vec2<i32>(p.xy), 0);
}
