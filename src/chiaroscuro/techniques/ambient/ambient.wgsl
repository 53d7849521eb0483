// Ambient slot "accessibility" (Pharr & Green, GPU Gems 1 ch. 17; render/shading.py): the accessibility A
// baked per render vertex (chiaroscuro.bake.ambient), interpolated across the triangle, of the side facing the
// camera (two-sided surfaces are baked twice), and the bent normal B baked with it (world space, the mean
// unoccluded direction). The composition scales the ambient term by A; the environment slot looks the
// irradiance up along B and multiplies it by A (the lecture's accessibility slides).
#include "forward_shading.wgsl"

// Two records per render vertex of every object, in object order: the front side's (A, bent normal xyz),
// then the back side's (about −N; a copy of the front on single-sided objects, whose back is culled).
@group(3) @binding(16) var<storage, read> occlusion: array<vec4<f32>>;
// Per row of render/shading.shaded_parts (object.ids.y: the scene's objects, then the CSG primitives): the
// index of its first vertex record in `occlusion`.
@group(3) @binding(17) var<storage, read> first_record: array<u32>;

fn ambient_vertex(v: VertexIn) -> AmbientVarying {
    // Indexed draws with base vertex 0: vertex_index is the render vertex's own index.
    let record = 2u * (first_record[object.ids.y] + v.index);
    return AmbientVarying(occlusion[record], occlusion[record + 1u]);
}

fn ambient_term(s: Surface, per_vertex: AmbientVarying, front: bool) -> Ambient {
    // The side the shading normal is turned to (toward_viewer) is the side whose record counts.
    let r = select(per_vertex.back, per_vertex.front, front);
    let length_b = length(r.yzw);
    var bent = s.normal;
    if (length_b > 1e-6) {
        bent = r.yzw / length_b;
    }
    return Ambient(r.x, bent);
}
