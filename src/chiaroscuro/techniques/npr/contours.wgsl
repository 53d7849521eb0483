// Silhouette contours (the lecture's "contours, silhouettes": edges between a front- and a back-facing
// face), drawn as screen-space quads `width` pixels wide (WebGPU lines are 1 px).
// One instance per manifold edge of a mesh (contours.py edge_records), six vertices (two triangles):
// the vertex stage projects both faces, and where one faces the camera and the other does not it
// spans the edge with a quad, half a width on either side and half a width past each end (so that
// consecutive edges join); elsewhere the quad collapses to a point outside the clip volume.
// Facing: the sign of the projected triangle's area, as the rasteriser decides it (frontFace ccw).
// Depth bias: each quad vertex moves `bias` line widths towards the camera in view space (the surface
// beside a silhouette turns away steeply, so a constant bias would hide the inner half of the line).
#include "common.wgsl"

@group(0) @binding(0) var<uniform> frame: FrameUniforms;
@group(1) @binding(0) var<uniform> object: ObjectData;

struct Edge {
    a: vec4<f32>,   // the edge a -> b as it runs in face 0 (object space, w = 1)
    b: vec4<f32>,
    c0: vec4<f32>,  // face 0 = (a, b, c0)
    c1: vec4<f32>,  // face 1 = (b, a, c1)
};

struct Contour {
    projection: mat4x4<f32>,  // the camera's view -> clip
    params: vec4<f32>,        // x = width (px), y = depth bias (line widths), z = world size of a pixel per
                              // unit of view depth (perspective), w = world size of a pixel (orthographic)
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

@vertex
fn vs_contour(@builtin(vertex_index) vi: u32, @builtin(instance_index) ei: u32) -> @builtin(position) vec4<f32> {
    let e = edges[ei];
    let m = object.model;
    let wa = m * e.a;
    let wb = m * e.b;
    let pa = frame.view_proj * wa;
    let pb = frame.view_proj * wb;
    let p0 = frame.view_proj * (m * e.c0);
    let p1 = frame.view_proj * (m * e.c1);
    let outside = vec4<f32>(2.0, 2.0, 2.0, 1.0);
    if (pa.w <= 0.0 || pb.w <= 0.0 || p0.w <= 0.0 || p1.w <= 0.0) {
        return outside;  // behind the eye: not drawn (clipping a silhouette quad there is not worth it)
    }
    let f0 = facing(pa, pb, p0);
    let f1 = facing(pb, pa, p1);
    if (!((f0 > 0.0 && f1 <= 0.0) || (f0 <= 0.0 && f1 > 0.0))) {
        return outside;
    }
    // Quad corner: along (0 = a, 1 = b) and across (−1, +1).
    var alongs = array<f32, 6>(0.0, 1.0, 1.0, 0.0, 1.0, 0.0);
    var acrosses = array<f32, 6>(-1.0, -1.0, 1.0, -1.0, 1.0, 1.0);
    let along = alongs[vi];
    let across = acrosses[vi];
    let size = vec2<f32>(f32(frame.counts.y), f32(frame.counts.z));
    let sa = ndc(pa) * size * 0.5;  // pixels (y up)
    let sb = ndc(pb) * size * 0.5;
    var d = sb - sa;
    let len = length(d);
    d = select(vec2<f32>(1.0, 0.0), d / len, len > 1e-6);
    let n = vec2<f32>(-d.y, d.x);
    let half_width = 0.5 * contour.params.x;
    let world = select(wa, wb, along > 0.5);
    var view = frame.view * world;
    let pixel = contour.params.z * max(-view.z, 0.0) + contour.params.w;
    view.z += contour.params.y * contour.params.x * pixel;
    let clip = contour.projection * view;
    let end = select(sa, sb, along > 0.5);
    let offset = n * (across * half_width) + d * (select(-half_width, half_width, along > 0.5));
    let screen = (end + offset) / (size * 0.5);
    return vec4<f32>(screen * clip.w, clip.z, clip.w);
}

@fragment
fn fs_contour() -> @location(0) vec4<f32> {
    return contour.color;
}
