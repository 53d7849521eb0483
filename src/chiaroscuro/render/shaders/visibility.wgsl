// The light loop's switches and the per-light visibility masks, shared by every pass that shades with
// the masks: the forward pass (forward_shading.wgsl, so render/forward.wgsl and the shadow-map variant)
// and the CSG shading pass (techniques/csg/csg.wgsl). Light i's contribution × light_visibility(i, pixel).
// Binding: group 2, binding 0 — the masks, one r32float layer per light (renderer.VISIBILITY_LAYOUT).

// The scene's number of lights, fixed per pipeline so the light loop has a constant trip count.
override LIGHT_COUNT: u32 = 1u;
// Bit i set: light i is multiplied by layer i of the visibility masks (written by a shadow technique).
override SHADOWED_LIGHTS: u32 = 0u;

// A read-only storage texture: its textureLoad costs less than a sampled texture's on lavapipe.
@group(2) @binding(0) var visibility_masks: texture_storage_2d_array<r32float, read>;

fn light_visibility(i: u32, pixel: vec2<f32>) -> f32 {
    if ((SHADOWED_LIGHTS & (1u << i)) == 0u) {
        return 1.0;
    }
    return textureLoad(visibility_masks, vec2<i32>(pixel), i32(i)).r;
}
