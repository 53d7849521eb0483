// Accumulation-buffer emulation (TECHNIQUES.md §14), a group of sub-frames at a time: GROUP_SIZE sub-frames'
// linear colours, each in its own layer of `sub_frames`, summed in one fragment.  "accumulate" adds that sum
// into the rgba32float sum (additive blend); "resolve" writes (the groups before + the last group's sum) / N
// (N = all sub-frames of the frame) into the frame's colour.  Divided by N once, at the end: where every
// sub-frame holds c, (N·c) / N is c, while (N·c) × fl(1/N) can fall one ulp short, and the half-float store
// truncates that to one half-float step dark (flat backgrounds, alpha 1).
// Both inputs are read-only storage textures: on lavapipe a storage textureLoad costs about half a sampled one.
// `sub_frames` (texture_storage_2d_array<colour format, read>) is declared by the generated file accumulate.py
// puts before this one (a storage texture's type names its format).

@group(0) @binding(1) var earlier_groups: texture_storage_2d<rgba32float, read>;  // bound for fs_last_group only

override GROUP_SIZE: u32 = 1u;
override SAMPLES: f32 = 1.0;  // N

#include "fullscreen_pass.wgsl"

// Σ_j c_j over this group's layers, summed in layer (= sub-frame) order.
fn group_sum(p: vec4<f32>) -> vec4<f32> {
    let texel = vec2<i32>(p.xy);
    var sum = vec4<f32>(0.0);
    for (var j = 0u; j < GROUP_SIZE; j = j + 1u) {
        sum = sum + textureLoad(sub_frames, texel, j);
    }
    return sum;
}

@fragment
fn fs_sum(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return group_sum(p);
}

@fragment
fn fs_group(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return group_sum(p) / SAMPLES;
}

@fragment
fn fs_last_group(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return (textureLoad(earlier_groups, vec2<i32>(p.xy)) + group_sum(p)) / SAMPLES;
}
