// Ambient occlusion in the forward pass (Pharr & Green, GPU Gems 1 ch. 17): the ambient term of each
// fragment is scaled by the accessibility A baked per render vertex (chiaroscuro.bake.ambient),
// interpolated across the triangle, of the side facing the camera (two-sided surfaces are baked twice).  A shading variant of render/forward.wgsl: same vertex math
// (forward_vertex, so depth `equal` against the pre-pass holds), same light loop.
#include "forward_shading.wgsl"

// Two records per render vertex of every object, in object order: the front side's (A, bent normal xyz),
// then the back side's (about −N; a copy of the front on single-sided objects, whose back is culled).
@group(3) @binding(0) var<storage, read> occlusion: array<vec4<f32>>;
// Per object (by object id): the index of its first vertex record in `occlusion`.
@group(3) @binding(1) var<storage, read> first_record: array<u32>;

struct OccludedVertexOut {
    @invariant @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) color: vec3<f32>,
    @location(4) accessibility: vec2<f32>,  // (front, back)
};

@vertex
fn vs_main(v: VertexIn) -> OccludedVertexOut {
    let f = forward_vertex(v);
    var out: OccludedVertexOut;
    out.clip = f.clip;
    out.world = f.world;
    out.normal = f.normal;
    out.uv = f.uv;
    out.color = f.color;
    // Indexed draws with base vertex 0: vertex_index is the render vertex's own index.
    let record = 2u * (first_record[object.ids.x] + v.index);
    out.accessibility = vec2<f32>(occlusion[record].x, occlusion[record + 1u].x);
    return out;
}

@fragment
fn fs_occluded(in: OccludedVertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let s = surface(VertexOut(in.clip, in.world, in.normal, in.uv, in.color), front);
    // The side the shading normal is turned to (toward_viewer) is the side whose accessibility counts.
    let accessibility = select(in.accessibility.y, in.accessibility.x, front);
    let ambient = accessibility * object.ambient.rgb * frame.ambient.rgb;
    return vec4<f32>(object.emissive.rgb + ambient + masked_lights(s, in.clip.xy), 1.0);
}
