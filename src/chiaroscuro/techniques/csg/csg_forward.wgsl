// The CSG primitives' vertex stage in the forward module (OpenCSG's contract: the CSG passes fill the depth,
// then the primitives are drawn through the same assembled fragment with depth `equal`). Assembled after
// render/forward.wgsl and the slot files (stage.py, render/shading.shader_of), so fs_forward* / fs_aov* /
// fs_unlit and every slot are the forward pass's own. `object` is the primitive's record (the CSG table
// bound as a uniform with a dynamic offset); the clip position is csg_clip's, as in the CSG depth passes,
// with the bias code in instance_index (first_instance) and the tie-break in object.emissive.w. (CSG frames
// never use a visibility slot with per-vertex data: the shadow-map lookups take the full-screen pass when
// CSG is drawn.)
#include "forward_shading.wgsl"
#include "csg_clip.wgsl"

fn csg_vertex(v: VertexIn, bias_code: u32) -> VertexOut {
    var out = forward_vertex(v);
    out.clip = csg_clip(frame.view_proj, object.model * vec4<f32>(v.position, 1.0), bias_code, object.emissive.w);
    return out;
}

// The entries vs_csg_forward[_surface][_ambient][_visibility], one per combination of slots with per-vertex
// data like forward.wgsl's vs_forward*, generated from csg_vertex (render/varyings.vertex_entries; stage.py).
#include "csg_forward_entries.wgsl"
