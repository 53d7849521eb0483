// The CSG primitives' vertex stage in the forward module (OpenCSG's contract: the CSG passes fill the depth,
// then the primitives are drawn through the same assembled fragment with depth `equal`). Assembled after
// render/forward.wgsl and the slot files (stage.py, render/shading.shader_of), so fs_main / fs_aov /
// fs_unlit and every slot are the forward pass's own. `object` is the primitive's record (the CSG table
// bound as a uniform with a dynamic offset); the clip position is csg_clip's, as in the CSG depth passes,
// with the bias code in instance_index (first_instance) and the tie-break in object.emissive.w; the slots'
// varyings come from forward.wgsl's with_slot_varyings, as vs_main's do (CSG frames never use a visibility
// slot with per-vertex data: the shadow-map lookups take the full-screen pass when CSG is drawn).
#include "forward_shading.wgsl"
#include "csg_clip.wgsl"

@vertex
fn vs_csg_forward(v: VertexIn, @builtin(instance_index) bias_code: u32) -> VertexOut {
    var out = forward_vertex(v);
    let world = object.model * vec4<f32>(v.position, 1.0);
    out.clip = csg_clip(frame.view_proj, world, bias_code, object.emissive.w);
    return with_slot_varyings(out, v);
}
