// Surface slot "distance-map" (Donnelly, GPU Gems 2 ch. 8; the lecture's displacement mapping and distance
// volume slides; TECHNIQUES.md §12): the height field carved `depth` into the mesh (h = 1 on the mesh, h = 0
// depth below), found per fragment by sphere tracing the baked distance volume (distance_map.py) for
// ITERATIONS fixed steps p += dir · dist(p) from where the view ray meets the mesh. The traced point is the
// surface's position (the core writes its depth: fs_forward_depth_*, fs_depth_surface), shaded with the
// height field's (or the normal map's) normal at its uv. No self-shadowing: surface_light returns 1.
// The march's space is the volume's: x = u·W, y = v·H, z up from the carved floor, all in texels of the
// height map along u (one texel = 1, as the distances are stored).
#include "tangent_frame.wgsl"
#include "distance_march.wgsl"

// Every fragment runs all ITERATIONS steps, with no early stop once converged: on lavapipe the stop's test
// and lane mask cost every step more than the few blocks whose lanes all stop early save (the bench plane
// at 16: 0.94x the frame with the stop). A step from a converged point moves it closer still (d never
// exceeds the distance to the surface), so the result can only gain.
override ITERATIONS: u32 = 16u;

@group(3) @binding(4) var distance_pairs: texture_2d_array<f32>;  // layer k: slices k and k + 1 (r, g)
@group(3) @binding(6) var<uniform> march: DistanceMarch;

fn surface_vertex(v: VertexIn, tangent: vec4<f32>) -> SurfaceVarying {
    return tangent_vertex(v, tangent);
}

// The distance (texels) from a march point q to the carved solid, trilinear between voxel centres: q.xy are
// texture coordinates (texture_uv's: rows down the image), q.z slices up from the lowest slice's centre
// (march_point). Bilinear in the layer holding the two slices either side, then linear between them. Above
// the top slice's centre and below the bottom one the read clamps to that slice, which overstates the
// distance (the march would pass through the floor): less the distance to that centre, a bound by the
// 1-Lipschitz property, exact over a flat floor. In these units an iteration is the read and a few
// multiply-adds: no division, no coordinate change per step.
fn distance_at(q: vec3<f32>) -> f32 {
    let s = clamp(q.z, 0.0, march.slices.y);
    let k = min(floor(s), march.slices.y - 1.0);
    let pair = textureSampleLevel(distance_pairs, detail_sampler, q.xy, i32(k), 0.0).rg;
    return max(mix(pair.r, pair.g, s - k) - abs(q.z - s) * march.slices.z, 0.0);
}

// A point of the volume's metric (x = u·W, y = v·H, z up from the carved floor, texels) as a march point,
// and the factors that take a step there (texels) to the march's units.
fn march_point(p: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(p.x, detail.texel.w - p.y, p.z) * march_units() - vec3<f32>(0.0, 0.0, 0.5);
}

fn march_units() -> vec3<f32> {
    return vec3<f32>(1.0 / detail.texel.z, 1.0 / detail.texel.w, march.slices.w);
}

// World length of one texel along T, along B and along N (= along T: the volume's z unit is a u texel):
// the mesh's units per texel (Mesh.uv_scale over the map's size) times the model's scale (taken uniform).
fn texel_lengths(f: TangentFrame) -> vec3<f32> {
    let along_u = f.scale * detail.texel.x / detail.texel.z;
    return vec3<f32>(along_u, f.scale * detail.texel.y / detail.texel.w, along_u);
}

// The direction of the viewer's ray through a world point (unit, away from the viewer): from the eye in
// perspective, along the view axis for an orthographic camera or a directional light (frame.eye.w = 0).
fn view_ray(world: vec3<f32>) -> vec3<f32> {
    return -toward_eye(world);
}

fn surface_sample(in: VertexOut, sv: SurfaceVarying, front: bool) -> Surface {
    let f = tangent_frame(in, sv);
    let view = to_tangent(f, view_ray(in.world));
    // By geometry, not front_facing: a shadow map's cube faces mirror the view (their winding flips).
    if (view.z >= 0.0) {
        // Seen from behind the carved side: the mesh itself.
        return detail_surface(f, in.world, detail_normal(f, in.uv), in.uv, 1.0, front);
    }
    // The view ray in the volume's metric, unit there (TECHNIQUES.md's pitfall: unit in world or uv space
    // would make the steps too long or too short for the stored distances).
    let lengths = texel_lengths(f);
    let dir = normalize(view / lengths);
    let start = vec3<f32>(in.uv * detail.texel.zw, detail.scale.z);
    let units = march_units();
    let step = dir * vec3<f32>(units.x, -units.y, units.z);  // a texel along dir, in march units (v runs up)
    var q = march_point(start);
    for (var i = 0u; i < ITERATIONS; i++) {
        q += step * distance_at(q);
    }
    // Back to the volume's metric for the position, uv and height.
    let p = vec3<f32>(q.x * detail.texel.z, detail.texel.w - q.y * detail.texel.w, (q.z + 0.5) * march.slices.z);
    // A ray still short of the surface after ITERATIONS steps (grazing ones) is shaded where it stopped, as
    // in the chapter: the surface lies further along it, so discarding it would open holes.
    let uv = p.xy / detail.texel.zw;
    if (any(uv < march.uv_bounds.xy) || any(uv > march.uv_bounds.zw)) {
        discard;  // the ray left the hull through its open side before it met the carved surface
    }
    let position = in.world + from_tangent(f, (p - start) * lengths);
    let h = clamp(p.z / detail.scale.z, 0.0, 1.0);
    return detail_surface(f, position, detail_normal(f, uv), uv, h, front);
}

fn surface_light(s: Surface, wi: vec3<f32>) -> f32 {
    return 1.0;
}
