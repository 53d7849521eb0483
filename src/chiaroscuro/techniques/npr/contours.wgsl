// Silhouette contours (the lecture's "contours, silhouettes": edges between a front- and a back-facing
// face), drawn as screen-space quads `width` pixels wide (WebGPU lines are 1 px).
// One instance per manifold edge of a mesh (contours.py edge_records), six vertices (two triangles):
// the vertex stage projects both faces, and where one faces the camera and the other does not it
// spans the edge with a quad; elsewhere the quad collapses to a point outside the clip volume.
// Facing: the sign of the projected triangle's area, as the rasteriser decides it (frontFace ccw).
// Placement (the lecture's thick back-face lines that "stick out"): the quad reaches `inner` px over the
// front face (half the width, at most INNER_PX) and the rest of the width outwards, over what lies
// behind the silhouette; it runs `outer` px past each end and the fragment stage rounds it off there
// (fs_contour), so that consecutive edges join without gaps or spikes.
// Depth: the outer corners at the edge's own depth; the inner corners on the front face's plane at
// their distance inside (never past its third corner).  So the quad lies on or in front of its own
// face and at most one face's depth within `inner` px in front of the silhouette, whatever the width;
// a nearer surface hides it by the ordinary depth test (contours.py CONTOUR_STATE).
#include "common.wgsl"
#include "display.wgsl"

@group(0) @binding(0) var<uniform> frame: FrameUniforms;
@group(1) @binding(0) var<uniform> object: ObjectData;

struct Edge {
    a: vec4<f32>,   // the edge a -> b as it runs in face 0 (object space, w = 1)
    b: vec4<f32>,
    c0: vec4<f32>,  // face 0 = (a, b, c0)
    c1: vec4<f32>,  // face 1 = (b, a, c1)
};

struct Contour {
    params: vec4<f32>,  // x = width (px), y = INNER_PX: the most the quad reaches over the front face (px)
    color: vec4<f32>,
};

@group(2) @binding(0) var<storage, read> edges: array<Edge>;
@group(2) @binding(1) var<uniform> contour: Contour;

fn ndc(p: vec4<f32>) -> vec2<f32> {
    return p.xy / p.w;
}

// Twice the signed area of a projected triangle (positive: counter-clockwise, front-facing).
fn facing(p0: vec4<f32>, p1: vec4<f32>, p2: vec4<f32>) -> f32 {
    let u = ndc(p1) - ndc(p0);
    let v = ndc(p2) - ndc(p0);
    return u.x * v.y - u.y * v.x;
}

struct ContourVertex {
    @builtin(position) position: vec4<f32>,
    // pixels in the edge's frame: x along from a, y across (> 0 outwards, < 0 over the front face);
    // z = the edge's length.  Screen-linear, as the quad's corners are placed in screen space.
    @location(0) @interpolate(linear) local: vec3<f32>,
};

@vertex
fn vs_contour(@builtin(vertex_index) vi: u32, @builtin(instance_index) ei: u32) -> ContourVertex {
    let e = edges[ei];
    let m = object.model;
    let pa = frame.view_proj * (m * e.a);
    let pb = frame.view_proj * (m * e.b);
    let p0 = frame.view_proj * (m * e.c0);
    let p1 = frame.view_proj * (m * e.c1);
    let outside = ContourVertex(vec4<f32>(2.0, 2.0, 2.0, 1.0), vec3<f32>(0.0));
    if (pa.w <= 0.0 || pb.w <= 0.0 || p0.w <= 0.0 || p1.w <= 0.0) {
        return outside;  // behind the eye: not drawn (clipping a silhouette quad there is not worth it)
    }
    let f0 = facing(pa, pb, p0);
    let f1 = facing(pb, pa, p1);
    if (!((f0 > 0.0 && f1 <= 0.0) || (f0 <= 0.0 && f1 > 0.0))) {
        return outside;
    }
    // Quad corner: along (0 = a, 1 = b) and across (−1 = outwards, +1 = over the front face).
    var alongs = array<f32, 6>(0.0, 1.0, 1.0, 0.0, 1.0, 0.0);
    var acrosses = array<f32, 6>(-1.0, -1.0, 1.0, -1.0, 1.0, 1.0);
    let along = alongs[vi];
    let across = acrosses[vi];
    let size = vec2<f32>(f32(frame.counts.y), f32(frame.counts.z));
    let sa = ndc(pa) * size * 0.5;  // pixels (y up)
    let sb = ndc(pb) * size * 0.5;
    let front_corner = select(p1, p0, f0 > 0.0);
    let sc = ndc(front_corner) * size * 0.5;
    var d = sb - sa;
    let len = length(d);
    d = select(vec2<f32>(1.0, 0.0), d / len, len > 1e-6);
    var n = vec2<f32>(-d.y, d.x);
    n = select(-n, n, dot(sc - sa, n) >= 0.0);  // towards the front face
    let height = dot(sc - sa, n);              // of the front face over the edge, pixels
    let width = contour.params.x;
    let inner = min(contour.params.y, 0.5 * width);
    let outer = width - inner;
    let za = pa.z / pa.w;
    let zb = pb.z / pb.w;
    let end_depth = select(za, zb, along > 0.5);
    var depth = end_depth;
    if (across > 0.0) {
        // NDC depth is affine in screen position on a plane: the face's depth change from the edge to
        // its third corner, times the fraction of that height the quad reaches (at most all of it).
        let t = select(0.0, dot(sc - sa, d) / len, len > 1e-6);
        let rise = front_corner.z / front_corner.w - mix(za, zb, t);
        depth = end_depth + rise * select(1.0, min(inner / height, 1.0), height > 1e-6);
    }
    let end = select(sa, sb, along > 0.5);
    let offset = n * select(-outer, inner, across > 0.0) + d * select(-outer, outer, along > 0.5);
    let screen = (end + offset) / (size * 0.5);
    let w = select(pa.w, pb.w, along > 0.5);
    let local = vec3<f32>(select(0.0, len, along > 0.5) + select(-outer, outer, along > 0.5), select(outer, -inner, across > 0.0), len);
    return ContourVertex(vec4<f32>(screen * w, depth * w, w), local);
}

// Round joins and ends: outwards, only what lies within `outer` px of the edge (the quad's corners past
// the ends would stick out of a curved outline as spikes); over the front face, within `inner` px.
@fragment
fn fs_contour(in: ContourVertex) -> @location(0) vec4<f32> {
    let width = contour.params.x;
    let inner = min(contour.params.y, 0.5 * width);
    let reach = select(inner, width - inner, in.local.y >= 0.0);
    let nearest = vec2<f32>(in.local.x - clamp(in.local.x, 0.0, in.local.z), in.local.y);
    if (length(nearest) > reach) {
        discard;
    }
    return vec4<f32>(display_output(contour.color.rgb), contour.color.a);  // a direct frame: display-referred
}
