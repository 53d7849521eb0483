// The clip position of a CSG primitive's vertex, shared by every pass that draws one: the CSG depth passes
// (csg.wgsl vs_csg) and the shading / AOV passes through the forward fragment (csg_forward.wgsl
// vs_csg_forward), so the depth tested `equal` is bit-identical to the depth the CSG passes wrote.
// bias code (from instance_index, see csg.wgsl): 0 none, 1 towards the eye, 2 away from the eye;
// tie: the record's tie-break offset (ObjectData.emissive.w of a primitive, relative, positive = away).

override DEPTH_BIAS: f32 = 2.0e-5;

fn csg_clip(view_proj: mat4x4<f32>, world: vec4<f32>, bias_code: u32, tie: f32) -> vec4<f32> {
    var clip = view_proj * world;
    let side = f32((bias_code >> 1u) & 1u) - f32(bias_code & 1u);  // +1 away, −1 towards the eye
    // Reversed-Z (depth_convention.wgsl): away from the eye is a smaller z, by a fraction of z itself.
    clip.z = clip.z * (1.0 - (side * DEPTH_BIAS + tie));
    return clip;
}
