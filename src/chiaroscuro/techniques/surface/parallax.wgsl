// Surface slot "parallax" (the lecture's parallax mapping / parallax occlusion slides; TECHNIQUES.md §16):
// the height field carved `depth` into the mesh (h = 1 on the mesh, h = 0 depth below); per fragment the
// uv where the view ray meets it, by offset limiting (Welsh 2004: one lookup) or parallax occlusion mapping
// (Tatarchuk 2006: a linear search along the ray, refined between the last two samples). Silhouettes and
// the depth buffer stay the mesh's: only the shading (uv, normal, position, self-shadowing) moves.
// Lengths: c = the carve fraction (0 on the mesh, 1 at depth below), tangent-space vectors unit.
#include "tangent_frame.wgsl"

// Compile-time switches (Parallax's fields), so lavapipe compiles only the live branch.
override OCCLUSION: bool = true;      // false: offset limiting
override MIN_STEPS: u32 = 8u;         // linear-search steps seen head-on ...
override MAX_STEPS: u32 = 32u;        // ... and at grazing angles
override SELF_SHADOW: bool = false;   // surface_light marches towards the light

// Rays closer than this to the tangent plane (|V.z|) are treated as this steep: the search's uv step is
// depth/V.z, unbounded at grazing angles.
const MIN_COS: f32 = 1.0e-3;
// A point counts as hidden from the light only when the field rises this far (carve fraction) above the
// shadow ray: the linear search's own error must not shadow the surface it found (0.02 visibly shrank
// shadows: test_self_shadow_darkens_what_the_field_hides).
const SHADOW_BIAS: f32 = 0.005;

fn surface_vertex(v: VertexIn, tangent: vec4<f32>) -> SurfaceVarying {
    return tangent_vertex(v, tangent);
}

// The uv shift per unit of carve fraction along a tangent-space ray d leaving the carved volume upwards
// (d.z > 0): depth·d.xy/d.z in the mesh's units, over the mesh's units per unit uv.
fn uv_per_carve(d: vec3<f32>) -> vec2<f32> {
    return detail.scale.y * d.xy / max(d.z, MIN_COS) / detail.texel.xy;
}

// Steps of a march along a tangent-space ray: many at grazing angles, few head-on.
fn march_steps(cos_theta: f32) -> u32 {
    return max(1u, u32(round(mix(f32(MAX_STEPS), f32(MIN_STEPS), clamp(cos_theta, 0.0, 1.0)))));
}

// gap(c) = (1 − h) − c along the POM ray from uv with uv shift `step` per unit carve: > 0 while the ray is
// above the field.
fn gap_at(uv: vec2<f32>, step: vec2<f32>, c: f32) -> f32 {
    return 1.0 - height_at(uv + c * step) - c;
}

// Where the segment from carve c − dc (gap_before > 0) to c (gap ≤ 0) crosses the field's chord (gap = 0).
fn chord_crossing(c: f32, dc: f32, gap_before: f32, gap: f32) -> f32 {
    return c - dc + dc * gap_before / (gap_before - gap);
}

// POM: the carve fraction where the ray from uv down along −v (v: towards the viewer) first meets the
// field, sampled every 1/n of the carve and refined between the last two samples.
fn occlusion_carve(uv: vec2<f32>, v: vec3<f32>) -> f32 {
    let n = march_steps(v.z);
    let dc = 1.0 / f32(n);
    let step = -uv_per_carve(v);
    var gap_before = gap_at(uv, step, 0.0);
    if (gap_before <= 0.0) {
        return 0.0;
    }
    // Four samples per pass, all read before any is tested: on lavapipe a pass's own cost (the lanes' exit
    // masks, the loop test) rivals a sample's. The first crossing among them is the one-at-a-time loop's, so
    // the result is the same; samples past c = 1 are never used (at c = 1 the gap is −h ≤ 0).
    for (var i = 1u; i <= n; i += 4u) {
        let c = vec4<f32>(f32(i), f32(i + 1u), f32(i + 2u), f32(i + 3u)) * dc;
        let gap = vec4<f32>(gap_at(uv, step, c.x), gap_at(uv, step, c.y), gap_at(uv, step, c.z), gap_at(uv, step, c.w));
        if (any(gap <= vec4<f32>(0.0))) {
            if (gap.x <= 0.0) {
                return chord_crossing(c.x, dc, gap_before, gap.x);
            }
            if (gap.y <= 0.0) {
                return chord_crossing(c.y, dc, gap.x, gap.y);
            }
            if (gap.z <= 0.0) {
                return chord_crossing(c.z, dc, gap.y, gap.z);
            }
            return chord_crossing(c.w, dc, gap.z, gap.w);
        }
        gap_before = gap.w;
    }
    return 1.0;  // not reached: at c = 1 the gap is −h ≤ 0
}

fn surface_sample(in: VertexOut, sv: SurfaceVarying, front: bool) -> Surface {
    let f = tangent_frame(in, sv);
    let v = to_tangent(f, toward_eye(in.world));
    var uv = in.uv;
    var c = 0.0;  // seen from behind the carved side (back faces, rays from below): the mesh itself
    if (front && v.z > 0.0) {
        if (OCCLUSION) {
            c = occlusion_carve(in.uv, v);
            uv = in.uv - c * uv_per_carve(v);
        } else {
            // Offset limiting: the shift (1 − h)·depth·V.xy, without the 1/V.z that explodes at grazing angles.
            uv = in.uv - (1.0 - height_at(in.uv)) * detail.scale.y * v.xy / detail.texel.xy;
            c = 1.0 - height_at(uv);
        }
    }
    // The carved point in world space: (uv − in.uv) along T, B and c·depth down N, all × the model's scale.
    let shift = (uv - in.uv) * detail.texel.xy;
    let position = in.world + f.scale * from_tangent(f, vec3<f32>(shift, -c * detail.scale.y));
    return detail_surface(f, position, detail_normal(f, uv), uv, 1.0 - c, front);
}

// Self-shadowing: march from the found point up towards the light; 0 (hard) where the field rises above
// the ray before it leaves the carved volume, 1 elsewhere.
fn surface_light(s: Surface, wi: vec3<f32>) -> f32 {
    if (!SELF_SHADOW) {
        return 1.0;
    }
    // From the field itself at the found uv, not the refined point (s.height): the chord between the last
    // two samples runs below a concave field, and a march from there would shadow its own surface.
    let c0 = 1.0 - height_at(s.uv);
    if (c0 <= 0.0) {
        return 1.0;  // on the mesh: nothing of the field is above it
    }
    let l = vec3<f32>(dot(wi, s.tangent), dot(wi, s.bitangent), dot(wi, s.base_normal));
    if (l.z <= 0.0) {
        return 0.0;  // a light below the mesh's plane reaches no carved point
    }
    let n = march_steps(l.z);
    let dc = c0 / f32(n);
    let step = uv_per_carve(l);
    for (var i = 1u; i < n; i++) {
        let k = f32(i) * dc;
        if (height_at(s.uv + k * step) > 1.0 - (c0 - k) + SHADOW_BIAS) {
            return 0.0;
        }
    }
    return 1.0;
}
