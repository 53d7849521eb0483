// Subsurface slot "absorption" (absorption.py; Green, GPU Gems 1 ch. 16.3; TECHNIQUES.md §6b): per light,
// the thickness of the solid between where the light enters it (the light's depth map) and this point,
// and color · exp(−σ·thickness) from the material's 1-D table.
#include "forward_shading.wgsl"
#include "depth_convention.wgsl"
#include "absorption_records.wgsl"

@group(3) @binding(48) var<uniform> absorption_lights: AbsorptionLights;
@group(3) @binding(49) var absorption_maps: texture_depth_2d_array;
@group(3) @binding(50) var<uniform> absorption: AbsorptionParams;
@group(3) @binding(51) var absorption_table: texture_2d<f32>;
@group(3) @binding(52) var absorption_table_sampler: sampler;
@group(3) @binding(53) var absorption_map_sampler: sampler;
// The same views with every caster drawn: nearer than the absorber's entry, an opaque object blocks the light.
@group(3) @binding(54) var absorption_occluders: texture_depth_2d_array;

fn subsurface_params(i: u32, s: Surface, p: Params) -> Params {
    return p;
}

fn subsurface_light(s: Surface, p: Params) -> vec3<f32> {
    return vec3<f32>(0.0);
}

// The distance along the map's axis of a stored (reversed-Z) depth z: orthographic maps are linear,
// far − z·(far − near); perspective ones (spot, cube faces) invert perspective_depth: n·f / (n + z·(f − n)).
fn axis_distance(l: AbsorptionLight, z: f32, perspective: bool) -> f32 {
    let n = l.map.x;
    let f = l.map.y;
    if (perspective) {
        return n * f / (n + z * (f - n));
    }
    return f - z * (f - n);
}

// Where the light enters, as a distance along the map's axis: the 2×2 texels around `uv` in `layer` (one
// gather), linearised, then weighted bilinearly over those that hold a surface (a silhouette's empty texels
// would otherwise pull the entry towards the far plane); x negative: no surface there. y: the share of those
// texels where nothing opaque lies nearer the light than the absorber (the occluders' map, the same views).
fn entry_distance(l: AbsorptionLight, layer: i32, uv: vec2<f32>, perspective: bool) -> vec2<f32> {
    let texel = uv / l.map.z - 0.5;  // texel-centre coordinates
    let base = floor(texel);
    let f = texel - base;
    // Gathered at the block's shared corner; components x = (column 0, row 1), y = (1, 1), z = (1, 0), w = (0, 0).
    let z = textureGather(absorption_maps, absorption_map_sampler, (base + 1.0) * l.map.z, layer);
    let nearest = textureGather(absorption_occluders, absorption_map_sampler, (base + 1.0) * l.map.z, layer);
    let w = vec4<f32>((1.0 - f.x) * f.y, f.x * f.y, f.x * (1.0 - f.y), (1.0 - f.x) * (1.0 - f.y));
    // Unrolled with vector selects: a loop indexing the gathered vec4 at run time crashes lavapipe's
    // compiler beside some tone slots (hatching), and costs a spill besides.
    let held = vec4<f32>(select(vec4<bool>(true), vec4<bool>(false), vec4<bool>(is_cleared_depth(z.x), is_cleared_depth(z.y),
                                                                                   is_cleared_depth(z.z), is_cleared_depth(z.w))));
    let d = vec4<f32>(axis_distance(l, z.x, perspective), axis_distance(l, z.y, perspective),
                      axis_distance(l, z.z, perspective), axis_distance(l, z.w, perspective));
    let sum = dot(w * held, d);
    let weight = dot(w, held);
    // Reversed Z: nearer the light is larger. The absorber drawn alone and among every caster rasterises to the
    // same depth, so anything larger is another object in front of it.
    let open = dot(w * held, select(vec4<f32>(0.0), vec4<f32>(1.0), nearest <= z + vec4<f32>(1e-6)));
    if (weight < 1e-6) {
        return vec2<f32>(-1.0, 1.0);
    }
    return vec2<f32>(sum / weight, open / weight);
}

// The path inside the solid from the light's entry to `position`, along the light's ray: the difference of
// the two axis distances, scaled to the ray (a perspective map's axis distance is the ray's times
// axis/length for both points, which lie on one ray); 0 where the light's map holds nothing. y: the share of
// the light that reaches the entry (entry_distance).
fn thickness(i: u32, position: vec3<f32>) -> vec2<f32> {
    let l = absorption_lights.lights[i];
    let q = l.world_to_light * vec4<f32>(position, 1.0);
    let kind = kind_of_light(i);
    var axis: f32;
    var uv: vec2<f32>;
    var layer = i32(l.map.w);
    if (kind == 0u) {  // directional: the orthographic map's clip space, depth linear along the ray
        uv = vec2<f32>(0.5 * q.x + 0.5, 0.5 - 0.5 * q.y);
        axis = axis_distance(l, q.z, false);
    } else if (kind == 2u) {  // spot: the light's view space, perspective along its axis (−z)
        axis = -q.z;
        uv = vec2<f32>(0.5 + 0.5 * l.projection.x * q.x / axis, 0.5 - 0.5 * l.projection.x * q.y / axis);
    } else {  // point: the cube face of the major axis (Vulkan's face table, shadow_map._cube_face_matrix)
        // Selects, not branches, ahead of the gathers: branches there crashed lavapipe's compiler beside a loop
        // in the BRDF (Lafortune's lobes) once the light index was a constant (forward.wgsl's written-out lights).
        let a = abs(q.xyz);
        let on_x = a.x >= a.y && a.x >= a.z;
        let on_y = !on_x && a.y >= a.z;
        axis = select(select(a.z, a.y, on_y), a.x, on_x);
        let face = select(select(select(5, 4, q.z > 0.0), select(3, 2, q.y > 0.0), on_y), select(1, 0, q.x > 0.0), on_x);
        let st = select(select(select(vec2<f32>(-q.x, -q.y), vec2<f32>(q.x, -q.y), q.z > 0.0),
                               select(vec2<f32>(q.x, -q.z), vec2<f32>(q.x, q.z), q.y > 0.0), on_y),
                        select(vec2<f32>(q.z, -q.y), vec2<f32>(-q.z, -q.y), q.x > 0.0), on_x);
        uv = 0.5 * st / axis + 0.5;
        layer += face;
    }
    let perspective = kind != 0u;
    let outside = (perspective && axis <= l.map.x) || any(uv < vec2<f32>(0.0)) || any(uv > vec2<f32>(1.0));
    // Read whatever the point is (clamped into the map), then select: an early return before the read
    // crashes lavapipe's compiler beside the hatching tone slot.
    let entry = entry_distance(l, layer, clamp(uv, vec2<f32>(0.0), vec2<f32>(1.0)), perspective);
    let along_ray = select(1.0, length(q.xyz) / max(axis, 1e-30), perspective);
    let missed = outside || entry.x < 0.0;
    return vec2<f32>(select(max(0.0, axis - entry.x) * along_ray, 0.0, missed), select(entry.y, 1.0, missed));
}

// exp(−σ·d) per channel from the table: texel k holds d = k·D/(N − 1) (D = table.x, N = table.y).
fn transmittance(d: f32) -> vec3<f32> {
    let n = absorption.table.y;
    let u = (clamp(d / absorption.table.x, 0.0, 1.0) * (n - 1.0) + 0.5) / n;
    return textureSampleLevel(absorption_table, absorption_table_sampler, vec2<f32>(u, 0.5), 0.0).rgb;
}

fn subsurface_transmitted(i: u32, s: Surface, p: Params, l: LightSample, wo: vec3<f32>) -> vec3<f32> {
    let color = select(p.albedo, absorption.color.rgb, absorption.color.w > 0.5);
    let t = thickness(i, s.position);
    return color * transmittance(t.x) * t.y;
}
