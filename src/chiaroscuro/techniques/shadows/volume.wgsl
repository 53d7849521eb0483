// Stencil shadow volumes (Everitt & Kilgard 2002; McGuire, GPU Gems 1 ch. 9; TECHNIQUES.md §3).
//
// Every position here goes through the technique's own frame uniforms, whose
// view_proj is the camera's view × P∞ (infinite far plane, reversed-Z with the
// Everitt–Kilgard ε: z = ε + (1 − ε)·n/d): the same x, y and w rows as the camera, so
// the same pixels, and points at infinity (w = 0) land at depth ε, inside the depth range.
#include "common.wgsl"

@group(0) @binding(0) var<uniform> frame: FrameUniforms;
@group(1) @binding(0) var<uniform> object: ObjectData;

struct VolumeLight {
    // The light in the object's model space, homogeneous: (xyz, 1) for a point
    // or spot light, (−direction, 0) for a directional light.
    position: vec4<f32>,
};
@group(2) @binding(0) var<uniform> light: VolumeLight;

// One clip-space formula (`place`) for every vertex of every pass (depth, caps, sides,
// CPU or GPU silhouettes): shared edges get bit-identical positions, so the
// volume is watertight, and a front-cap fragment reproduces the depth of the
// caster's own surface exactly (`nearer` then counts it as behind).
fn place(h: vec4<f32>) -> vec4<f32> {
    return frame.view_proj * (object.model * h);
}

fn volume_clip(p: vec3<f32>, at_infinity: bool) -> vec4<f32> {
    var h = vec4<f32>(p, 1.0);
    if (at_infinity) {
        // v -> (v·L.w − L.xyz, 0): the point at infinity away from the light
        // (all the same point for a directional light, McGuire).
        h = vec4<f32>(p * light.position.w - light.position.xyz, 0.0);
    }
    return place(h);
}

// -- the technique's depth pre-pass (P∞), vertices of the scene's own mesh buffers -------------
@vertex
fn vs_depth(@location(0) position: vec3<f32>) -> @invariant @builtin(position) vec4<f32> {
    return place(vec4<f32>(position, 1.0));
}

// -- CPU silhouettes: an index list over [N vertices at their place; the same N at infinity] ----
@vertex
fn vs_volume(@location(0) vertex: vec4<f32>) -> @invariant @builtin(position) vec4<f32> {
    return volume_clip(vertex.xyz, vertex.w == 0.0);
}

// -- GPU silhouettes: the lecture's trick, decided per vertex ----------------------------------
// Closed meshes; SHEET = a flat open mesh (a ground plane, a card), whose volume is the region
// swept behind it: front cap = its triangles turned towards the light, back cap = the same
// reversed at infinity, sides on its boundary edges.
override SHEET: bool = false;

@group(3) @binding(0) var<storage, read> positions: array<vec4<f32>>;
@group(3) @binding(1) var<storage, read> faces: array<vec4<u32>>;   // a, b, c, unused
@group(3) @binding(2) var<storage, read> planes: array<vec4<f32>>;  // (n, −n·p0), unit n
@group(3) @binding(3) var<storage, read> edges: array<vec4<u32>>;   // a, b (as in face f0), f0, f1

const NO_FACE: u32 = 0xffffffffu;
// The lecture's "[2, 0, 0, 1]": outside the view volume. Every corner of a dropped
// primitive goes there, so the primitive is degenerate and clipped; vertices are never
// shared between primitives, as the lecture requires.
const OUTSIDE: vec4<f32> = vec4<f32>(2.0, 0.0, 0.0, 1.0);

// P_t · L: > 0 when triangle f faces the light.
fn light_side(f: u32) -> f32 {
    let pl = planes[f];
    return dot(pl.xyz, light.position.xyz) + pl.w * light.position.w;
}

// Caps, 3 vertices per triangle (non-indexed).  A closed mesh's triangle is in exactly one
// cap: the front cap (light-facing, at its place) or the back cap (the others, as they are, at
// infinity; none for a directional light, where it collapses to a point).  A sheet's triangle is
// in both: instance 0 = front cap (turned towards the light), instance 1 = back cap (that
// reversed, at infinity).
@vertex
fn vs_cap(@builtin(vertex_index) vi: u32, @builtin(instance_index) cap: u32) -> @invariant @builtin(position) vec4<f32> {
    let f = vi / 3u;
    var k = vi % 3u;
    let s = light_side(f);
    var at_infinity = cap == 1u;
    if (SHEET) {
        if (s == 0.0) {
            return OUTSIDE;
        }
        if ((s < 0.0) != at_infinity) {
            k = 2u - k;
        }
    } else {
        at_infinity = !(s > 0.0);
        if (at_infinity && light.position.w == 0.0) {
            return OUTSIDE;
        }
    }
    return volume_clip(positions[faces[f][k]].xyz, at_infinity);
}

// Sides, four vertices per edge (indexed 0 1 2, 0 2 3 for a quad; 0 1 2 for a directional
// light's triangle): quad (p, q, q∞, p∞) where p -> q runs against the edge's direction in
// its light-facing triangle; non-silhouette edges go OUTSIDE.
@vertex
fn vs_silhouette(@builtin(vertex_index) vi: u32) -> @invariant @builtin(position) vec4<f32> {
    let e = edges[vi / 4u];
    let slot = vi % 4u;
    let s0 = light_side(e.z);
    var facing1: bool;
    if (e.w == NO_FACE) {
        // Only sheets have boundary edges: always on the outline of the swept region.
        if (!SHEET || s0 == 0.0) {
            return OUTSIDE;
        }
        facing1 = !(s0 > 0.0);
    } else {
        facing1 = light_side(e.w) > 0.0;
    }
    let facing0 = s0 > 0.0;
    if (facing0 == facing1) {
        return OUTSIDE;
    }
    var p = e.y;
    var q = e.x;
    if (!facing0) {
        p = e.x;
        q = e.y;
    }
    let corner = select(p, q, slot == 1u || slot == 2u);
    return volume_clip(positions[corner].xyz, slot >= 2u);
}

// -- the visibility mask: one full-screen triangle, kept where the stencil count is not 0 -------
#include "fullscreen_pass.wgsl"

@fragment
fn fs_shadowed() -> @location(0) vec4<f32> {
    return vec4<f32>(0.0, 0.0, 0.0, 0.0);
}
