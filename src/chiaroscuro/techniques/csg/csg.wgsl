// Image-space CSG: every draw of a CSG primitive goes through csg_clip (csg_clip.wgsl): the depth passes
// (SCS, Goldfeather) and the depth-complexity view through vs_csg here, the shading and AOV passes through
// vs_csg_forward (csg_forward.wgsl, assembled with the forward fragment), so depth written by a CSG pass and
// depth tested `equal` by the shading pass come from the same @invariant vertex math.
//
// One storage table holds every primitive's record (model matrix, normal
// matrix, material, object id); a draw names its record and its depth bias
// through first_instance: instance_index = 4 · record + bias code (or, for a merged draw, its entry in
// `listed`, which holds those codes).
//   bias code 0: none; 1: towards the eye; 2: away from the eye.
// Subtracted solids are drawn slightly enlarged (front faces towards, back
// faces away), so faces coplanar with an intersected solid are cut cleanly
// instead of speckling (OpenSCAD's z-fighting); the classification draws of
// Goldfeather use code 1 for the same reason.  The bias is relative to the
// reversed-Z depth (z' = z·(1 ∓ DEPTH_BIAS) in clip space, z = n/d·(…)): about
// a fixed fraction DEPTH_BIAS of the distance whatever the distance and the
// near plane, because float depth near 0 resolves relative, not absolute, steps.
// Coplanar faces of two primitives with the *same* role (a union's shared
// plane, A ∩ B sharing a face) are split by a smaller tie-break, 3 ulps ·
// (rank mod 3) (stage.TIE_RELATIVE), so one primitive wins the whole face on
// every frame instead of speckling.  The offset (record.emissive.w, relative
// like the bias, positive = away) points away from the eye for Goldfeather objects (nearest wins)
// and towards it for SCS objects (SCS keeps the furthest intersected front
// face), so the lower record always wins and A ∩ A stays bit-identical to A.
// Shared with the forward pass: VertexIn (render/shaders/mesh_io.wgsl); the clip position with the
// shading pass's vs_csg_forward (csg_clip.wgsl).
#include "common.wgsl"
#include "mesh_io.wgsl"
#include "csg_clip.wgsl"

@group(0) @binding(0) var<uniform> frame: FrameUniforms;
// One record per 256 bytes (render/scene_gpu.OBJECT_STRIDE): the same table is bound as the forward
// fragment's `object` uniform (dynamic offset) when the primitives are shaded (csg_forward.wgsl).
struct PrimitiveRecord {
    data: ObjectData,
    padding: array<vec4<f32>, 3>,
};
@group(1) @binding(0) var<storage, read> primitives: array<PrimitiveRecord>;
// A merged draw (the solids of one SCS step, one mesh: stage.DrawList) is one draw of k instances whose
// first instance is LISTED + the entry of its first draw code here; any other draw's instance_index is its code.
@group(1) @binding(1) var<storage, read> listed: array<u32>;
const LISTED: u32 = 0x40000000u;  // stage.LISTED

fn draw_code(instance: u32) -> u32 {
    if instance >= LISTED {
        return listed[instance - LISTED];
    }
    return instance;
}

struct VertexOut {
    @invariant @builtin(position) clip: vec4<f32>,
};

@vertex
fn vs_csg(v: VertexIn, @builtin(instance_index) instance: u32) -> VertexOut {
    let draw = draw_code(instance);
    let p = primitives[draw >> 2u].data;
    var out: VertexOut;
    out.clip = csg_clip(frame.view_proj, p.model * vec4<f32>(v.position, 1.0), draw & 3u, p.emissive.w);
    return out;
}

// Depth-complexity view: every face of every primitive adds 1 (additive blending).
@fragment
fn fs_count(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(1.0, 0.0, 0.0, 1.0);
}
