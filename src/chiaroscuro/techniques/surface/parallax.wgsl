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
override SKIP_EMPTY: bool = true;     // false: the plain linear search (the skipping's test reference)
override CEILING_LEVELS: i32 = 4;     // detail.py ceiling_level_count of the height field

// detail.py height_ceiling_levels: level l's texel bounds every bilinear height read within 2^l texels of
// a point in its cell (2^l texels square), so one read can prove a stretch of the search above the field.
// The levels lie side by side (detail.py ceiling_atlas).
@group(3) @binding(5) var height_ceiling: texture_2d<f32>;

// Where level l starts in the atlas (detail.py ceiling_origin): level 0 at the origin, the others right of
// it, level l at row H − floor(H / 2^(l − 1)).
fn ceiling_origin(level: i32, size: vec2<i32>) -> vec2<i32> {
    return select(vec2<i32>(0), vec2<i32>(size.x, size.y - (size.y >> u32(max(level - 1, 0)))), level > 0);
}

// Rays closer than this to the tangent plane (|V.z|) are treated as this steep: the search's uv step is
// depth/V.z, unbounded at grazing angles.
const MIN_COS: f32 = 1.0e-3;
// A point counts as hidden from the light only when the field rises this far (carve fraction) above the
// shadow ray: the linear search's own error must not shadow the surface it found (0.02 visibly shrank
// shadows: test_self_shadow_darkens_what_the_field_hides).
const SHADOW_BIAS: f32 = 0.005;
// Ceiling reads before the POM search reads heights (occlusion_carve): on the bench plane at 32 steps 3 cut the
// heights read per fragment from 18.2 to 6.7 (8–32 steps by angle: 8.3 to 4.2); more found little more.
const SKIP_TESTS: i32 = 3;

fn surface_vertex(v: VertexIn, tangent: vec4<f32>) -> SurfaceVarying {
    return tangent_vertex(v, tangent);
}

// The uv shift per unit of carve fraction along a tangent-space ray d leaving the carved volume upwards
// (d.z > 0): depth·d.xy/d.z in the mesh's units, over the mesh's units per unit uv.
fn uv_per_carve(d: vec3<f32>) -> vec2<f32> {
    return detail.scale.y * d.xy / max(d.z, MIN_COS) / detail.texel.xy;
}

// Steps of a march along a tangent-space ray: many at grazing angles, few head-on.
// Step counts and indices are i32, not u32: AVX2 has no unsigned compare nor u32 ↔ f32 conversion, which
// lavapipe emulates (u32 counters cost POM 32 a median 0.075× a plain frame more, twelve pairs, bench plane).
fn march_steps(cos_theta: f32) -> i32 {
    return max(1, i32(round(mix(f32(MAX_STEPS), f32(MIN_STEPS), clamp(cos_theta, 0.0, 1.0)))));
}

// gap(h, c) = (1 − h) − c: > 0 while the ray at carve c is above a field of height h. One expression for
// the reads and the ceilings' bound: it falls as h and c rise, so a ceiling's gap at the deepest sample of
// a stretch is below every read gap of that stretch, rounding included.
fn gap_of(h: f32, c: f32) -> f32 {
    return 1.0 - h - c;
}

// The gap along the POM ray from uv with uv shift `step` per unit carve.
fn gap_at(uv: vec2<f32>, step: vec2<f32>, c: f32) -> f32 {
    return gap_of(height_at(uv + c * step), c);
}

// Where the segment from carve c − dc (gap_before > 0) to c (gap ≤ 0) crosses the field's chord (gap = 0):
// sample j's crossing, or 1 (the floor) where j lies past the plain search's last sample, `last`.
fn chord_crossing(j: i32, last: i32, c: f32, dc: f32, gap_before: f32, gap: f32) -> f32 {
    return select(c - dc + dc * gap_before / (gap_before - gap), 1.0, j > last);
}

// How many samples from sample i on (carve i·dc) one level of the ceiling pyramid proves above the field.
// `per_span`: 1 / the texels (the larger of u, v) between two samples. The level reaches 2^l texels from
// sample i's cell, so it covers the samples within that; of those, the ones before the ray sinks below the
// ceiling (carve 1 − ceiling), the last one checked with the reads' own expression.
fn empty_samples(uv: vec2<f32>, step: vec2<f32>, i: i32, dc: f32, n: i32, per_span: f32, level: i32) -> i32 {
    let size = vec2<i32>(detail.texel.zw);
    let texel = vec2<i32>(fract(texture_uv(uv + f32(i) * dc * step)) * detail.texel.zw) >> vec2<u32>(u32(level));
    let cells = max(size >> vec2<u32>(u32(level)), vec2<i32>(1));  // floor(W / 2^l) × floor(H / 2^l), at least 1
    let ceiling = textureLoad(height_ceiling, ceiling_origin(level, size) + min(texel, cells - 1), 0).r;
    let reach = min(f32(1 << u32(level)) * per_span, 1024.0) + 1.0;
    let room = (1.0 - ceiling) * f32(n) - f32(i) + 1.0;
    let count = min(i32(max(min(reach, room), 0.0)), n + 1 - i);
    if (count > 0 && gap_of(ceiling, f32(i + count - 1) * dc) > 0.0) {
        return count;
    }
    return 0;
}

// POM: the carve fraction where the ray from uv down along −v (v: towards the viewer) first meets the
// field, sampled every 1/n of the carve and refined between the last two samples.
fn occlusion_carve(uv: vec2<f32>, v: vec3<f32>) -> f32 {
    let n = march_steps(v.z);
    let dc = 1.0 / f32(n);
    let step = -uv_per_carve(v);
    // Sample 0 is the mesh's own uv: a crossing there is the mesh itself (carve 0, no chord). The plain search
    // reads it apart, before its passes from sample 1; a skipping one reads it in its first pass, so a lane its
    // ceilings moved on never reads it (bench plane, against reading it apart: POM 32 a median 0.06× plain
    // cheaper, 8–32 by angle 0.05–0.11; without skipping, 4 steps 0.02–0.03 dearer).
    var gap_before = 1.0;  // the gap at the sample before the next pass: read where a crossing can use it
    var i = 0;  // the first sample of the next pass
    if (!SKIP_EMPTY) {
        gap_before = gap_at(uv, step, 0.0);
        if (gap_before <= 0.0) {
            return 0.0;
        }
        i = 1;
    }
    // Two samples per pass, both read before either is tested: on lavapipe a pass's own cost (the lanes' exit
    // masks, the loop test) rivals a sample's (one per pass: POM 32 0.13–0.16× plain slower), but most lanes
    // cross within a few samples of where they start (past the skipping, or head-on), and passes of four read
    // more than they saved (bench plane, four per pass against two: POM 32 a median 0.03× plain slower, 4
    // steps 0.07–0.11, 12 steps 0.03–0.06, 8–32 by angle a median 0.03 faster). The first crossing in a pass
    // is the one-at-a-time loop's, so the result is the same. The search reads up to sample `last`,
    // 4·ceil(n / 4) (what passes of four read: the same crossings, the same pictures), and returns the floor
    // (1) if none crosses there. Samples n … last need not cross:
    // f32(n)·(1/n) can fall an ulp short of 1, so over a height of exactly 0 the gap at n is +ulp and the
    // crossing is at n + 1. A skipping search lands its passes elsewhere, so it too reads up to `last`, not n.
    let last = (n + 3) & ~3;  // 4·ceil(n / 4)
    if (SKIP_EMPTY) {
        // From the top, where the ray starts above the field: SKIP_TESTS ceiling reads, from the finest level
        // that reaches the whole search down, each from where the one before left off, landing on the last
        // sample proven above the field (the next pass reads it: no crossing there, and the gap before the
        // next sample is its). A fixed count, not a loop until nothing skips, nor a read between passes: on
        // lavapipe a loop's lanes pay for every branch any of them takes, and those cost more than the reads
        // they saved.
        let per_span = 1.0 / max(max(abs(step.x) * detail.texel.z, abs(step.y) * detail.texel.w) * dc, 1.0e-6);
        let top = clamp(i32(ceil(log2(f32(n) / per_span))), 0, CEILING_LEVELS - 1);
        for (var k = 0; k < SKIP_TESTS; k++) {
            if (top - k >= 0) {
                i += max(empty_samples(uv, step, i, dc, n, per_span, top - k), 1) - 1;
            }
        }
    }
    while (i <= last) {
        let c = (f32(i) + vec2<f32>(0.0, 1.0)) * dc;
        let gap = vec2<f32>(gap_at(uv, step, c.x), gap_at(uv, step, c.y));
        if (any(gap <= vec2<f32>(0.0))) {
            if (gap.x <= 0.0) {
                return select(chord_crossing(i, last, c.x, dc, gap_before, gap.x), 0.0, i == 0);
            }
            return chord_crossing(i + 1, last, c.y, dc, gap.x, gap.y);
        }
        gap_before = gap.y;
        i += 2;
    }
    return 1.0;  // no crossing by sample `last` (the floor, as the plain search)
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
    for (var i = 1; i < n; i++) {
        let k = f32(i) * dc;
        if (height_at(s.uv + k * step) > 1.0 - (c0 - k) + SHADOW_BIAS) {
            return 0.0;
        }
    }
    return 1.0;
}
