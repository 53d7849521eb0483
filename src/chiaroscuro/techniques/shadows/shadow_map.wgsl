// Shadow mapping (Williams 1978; PCF: Reeves, Salesin & Cook 1987; TECHNIQUES.md §2).
//   vs_light                        the light's depth image (one view per face)
//   fs_lookup_2d / fs_lookup_cube   camera pixel -> world (from the camera's depth) -> light space,
//                                   PCF of depth comparisons -> the light's visibility mask
//   vs_main / fs_shade              the forward pass (render/forward.wgsl's, from forward_shading.wgsl)
//                                   with the 2D-map lookups of the MAPPED_LIGHTS inside
// fs_lookup_2d and fs_shade share map_visibility_2d. One module, entry points with different bind groups:
// a binding slot used by one entry point may mean something else to another.
#include "forward_shading.wgsl"
#include "fullscreen.wgsl"
#include "depth_convention.wgsl"

// PCF: the mean of PCF×PCF bilinear depth comparisons one texel apart (odd kernel sizes).
override PCF: u32 = 3u;

// MapLookup: everything the lookups need for one light, declared in shadow_map.py (MAP_LOOKUP) with its
// numpy layout. 256 bytes, the uniform-offset alignment: the lookup pass binds light i's record alone,
// the shading pass all of them.
#include "map_lookup.wgsl"

// -- light pass --------------------------------------------------------------------------
struct LightView {
    view_proj: mat4x4<f32>,  // world -> the light's clip space for one face
};
@group(2) @binding(0) var<uniform> light_view: LightView;

@vertex
fn vs_light(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return light_view.view_proj * (object.model * vec4<f32>(position, 1.0));
}

// -- PCF of the 2D maps, for both lookups ---------------------------------------------------
// Weight of texel `m` (relative to the base texel) in the sum of the k×k bilinear comparisons at
// offsets −h…h (k = 2h + 1): 1 − f as the first texel of the leftmost tap, f as the second of the
// rightmost, 1 in between (both); f is the sub-texel fraction.
fn pcf_axis_weight(m: i32, h: i32, f: f32) -> f32 {
    return select(0.0, 1.0 - f, m <= h) + select(0.0, f, m > -h);
}

// PCF over layer `layer` of `maps` at `uv` for the depth `reference` (ref at or nearer than stored: lit,
// shadow_map.COMPARISON_SAMPLER; the comparisons,
// not the depths, are filtered). The k + 1 texels per axis the k×k bilinear comparisons touch are read
// as ((k+1)/2)² gathered 2×2 comparison blocks (4 for 3×3) and weighted here in float precision rather
// than with the sampler's sub-texel bits. Clamp-to-edge sampler: texels beyond the border repeat it.
fn pcf_2d(maps: texture_depth_2d_array, comparison: sampler_comparison, layer: i32, uv: vec2<f32>,
          reference: f32, texel_size: f32) -> f32 {
    let texel = uv / texel_size - 0.5;  // texel-centre coordinates
    let base = floor(texel);
    let f = texel - base;
    let h = i32(PCF / 2u);
    var sum = 0.0;
    for (var my = -h; my <= h; my += 2) {
        let wy = vec2<f32>(pcf_axis_weight(my, h, f.y), pcf_axis_weight(my + 1, h, f.y));
        for (var mx = -h; mx <= h; mx += 2) {
            let wx = vec2<f32>(pcf_axis_weight(mx, h, f.x), pcf_axis_weight(mx + 1, h, f.x));
            // Gathered at the block's shared corner, half a texel from every texel boundary.
            let at = (base + vec2<f32>(f32(mx + 1), f32(my + 1))) * texel_size;
            // Components: x = (column 0, row 1), y = (1, 1), z = (1, 0), w = (0, 0) of the 2×2 block.
            let g = textureGatherCompare(maps, comparison, at, layer, reference);
            sum += dot(g, vec4<f32>(wx.x * wy.y, wx.y * wy.y, wx.y * wy.x, wx.x * wy.x));
        }
    }
    return sum / f32(PCF * PCF);
}

// Visibility in [0, 1] of the surface point `q` (in light space, homogeneous) from a directional light
// (`spot` false: orthographic map) or a spot light (perspective map), layers of `maps`. Points outside
// the light's frustum are lit: nothing there casts a shadow.
fn map_visibility_2d(l: MapLookup, q: vec4<f32>, spot: bool, maps: texture_depth_2d_array,
                     comparison: sampler_comparison) -> f32 {
    var p = q.xyz / q.w;
    if (spot) {
        // q is in the light's view space; project as the light pass did (reversed-Z), depth from n, f, distance.
        let distance = -p.z;
        let near = l.params.x;
        let far = l.params.y;
        if (distance <= near || distance >= far) {
            return 1.0;  // behind the light or beyond its far plane
        }
        p = vec3<f32>(l.projection.xy * p.xy / distance, perspective_depth(near, far, distance));
    }
    if (abs(p.x) > 1.0 || abs(p.y) > 1.0 || p.z < 0.0 || p.z > 1.0) {
        return 1.0;
    }
    let uv = vec2<f32>(0.5 * p.x + 0.5, 0.5 - 0.5 * p.y);
    return pcf_2d(maps, comparison, i32(l.params.w), uv, p.z, l.params.z);
}

// -- lookup pass ---------------------------------------------------------------------------
@group(0) @binding(0) var<uniform> lookup: MapLookup;
@group(0) @binding(1) var camera_depth: texture_depth_2d;
@group(0) @binding(2) var shadow_maps: texture_depth_2d_array;
@group(0) @binding(3) var shadow_sampler: sampler_comparison;
@group(0) @binding(4) var shadow_cube: texture_depth_cube;

// The full-screen triangle carries, per pixel, the light-space point of the camera ray's near-plane
// point (`origin`) and the light-space step per unit of view distance beyond the near plane (`step`):
// both are affine in the pixel position, so interpolation is exact and a pixel pays only for its depth.
struct Ray {
    @builtin(position) clip: vec4<f32>,
    @location(0) origin: vec4<f32>,
    @location(1) step: vec4<f32>,
};

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> Ray {
    let ndc = fullscreen_ndc(i);
    let h = lookup.inverse_projection * vec4<f32>(ndc, NEAR_DEPTH, 1.0);
    let near_point = h.xyz / h.w;  // view space, on the camera's near plane
    var direction = vec3<f32>(0.0, 0.0, -1.0);  // orthographic camera
    if (lookup.camera.z > 0.5) {
        direction = near_point / lookup.camera.x;  // perspective: view z = −1 per unit of distance
    }
    var out: Ray;
    out.clip = vec4<f32>(ndc, 0.0, 1.0);
    out.origin = lookup.to_light * vec4<f32>(near_point, 1.0);
    out.step = lookup.to_light * vec4<f32>(direction, 0.0);
    return out;
}

// The light-space point of this pixel's visible surface (w = 0 where nothing was drawn): the camera's
// reversed-Z depth z (less the far-plane epsilon) linearised to the view distance beyond the near plane,
// e = d − n = (1 − z)·a / (b·z + c·(1 − z)): perspective a = n·(f − n), b = f, c = n; infinite far
// a = n, b = 1, c = 0; orthographic a = f − n, b = c = 1. No cancellation: z itself carries the distance.
fn light_point(ray: Ray) -> vec4<f32> {
    let z = textureLoad(camera_depth, vec2<i32>(ray.clip.xy), 0);
    if (is_cleared_depth(z)) {
        return vec4<f32>(0.0);
    }
    let zs = (z - lookup.camera.y) * lookup.camera.w;
    let k = lookup.linearise;
    let beyond_near = (1.0 - zs) * k.x / (k.y * zs + k.z * (1.0 - zs));
    return ray.origin + beyond_near * ray.step;
}

fn lit(v: f32) -> vec4<f32> {
    return vec4<f32>(v, 0.0, 0.0, 1.0);
}

@fragment
fn fs_lookup_2d(ray: Ray) -> @location(0) vec4<f32> {
    let q = light_point(ray);
    if (q.w == 0.0) {
        return lit(1.0);
    }
    return lit(map_visibility_2d(lookup, q, lookup.projection.z > 0.5, shadow_maps, shadow_sampler));
}

@fragment
fn fs_lookup_cube(ray: Ray) -> @location(0) vec4<f32> {
    let q = light_point(ray);
    if (q.w == 0.0) {
        return lit(1.0);
    }
    let d = q.xyz;  // from the light to the point
    let a = abs(d);
    let major = max(a.x, max(a.y, a.z));
    let near = lookup.params.x;
    let far = lookup.params.y;
    if (major <= near || major >= far) {
        return lit(1.0);
    }
    var u = vec3<f32>(1.0, 0.0, 0.0);
    var v = vec3<f32>(0.0, 1.0, 0.0);
    if (a.x >= a.y && a.x >= a.z) {
        u = vec3<f32>(0.0, 0.0, 1.0);
    } else if (a.y >= a.z) {
        v = vec3<f32>(0.0, 0.0, 1.0);
    }
    let step = 2.0 * major * lookup.params.z;  // one texel of the face at this distance
    let half_kernel = i32(PCF / 2u);
    // Each face stores distance along its own axis. Near a seam the taps (and the bilinear footprints)
    // also read the neighbouring face, whose axis component of this point is smaller: compare with the
    // smallest component the kernel can reach, or the seam would shadow lit surfaces.
    let reach = major - (f32(half_kernel) + 1.5) * step;
    var distance = major;
    if (a.x >= reach) { distance = min(distance, a.x); }
    if (a.y >= reach) { distance = min(distance, a.y); }
    if (a.z >= reach) { distance = min(distance, a.z); }
    // The depth the face's (reversed-Z) perspective projection stored for this distance.
    let ref_depth = perspective_depth(near, far, distance);
    // k×k bilinear comparisons (linear comparison sampler) one face texel apart.
    var sum = 0.0;
    for (var j = -half_kernel; j <= half_kernel; j++) {
        for (var i = -half_kernel; i <= half_kernel; i++) {
            let dir = d + (f32(i) * u + f32(j) * v) * step;
            sum += textureSampleCompareLevel(shadow_cube, shadow_sampler, dir, ref_depth);
        }
    }
    return lit(sum / f32(PCF * PCF));
}

// -- the forward pass with the lookups inside ----------------------------------------------------
// Bit i set: light i's 2D map is looked up here, from its light-space position interpolated from the
// vertices (exact: affine in the world position; cheaper on software rasterisers than a per-fragment
// matrix). At most four such lights (one varying each, shadow_map.SHADED_MAPS); others use masks.
override MAPPED_LIGHTS: u32 = 0u;
@group(3) @binding(0) var<uniform> map_lookups: array<MapLookup, 16>;
@group(3) @binding(1) var light_maps: texture_depth_2d_array;
@group(3) @binding(2) var light_map_sampler: sampler_comparison;

struct MappedVertexOut {
    @invariant @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) color: vec3<f32>,
    // The point in the light space of the first … fourth mapped light (MapLookup.world_to_light).
    @location(4) light_space_0: vec4<f32>,
    @location(5) light_space_1: vec4<f32>,
    @location(6) light_space_2: vec4<f32>,
    @location(7) light_space_3: vec4<f32>,
};

fn is_mapped(i: u32) -> bool {
    return (MAPPED_LIGHTS & (1u << i)) != 0u;
}

// Light i's varying: the number of mapped lights before it.
fn mapped_slot(i: u32) -> u32 {
    return countOneBits(MAPPED_LIGHTS & ((1u << i) - 1u));
}

@vertex
fn vs_main(v: VertexIn) -> MappedVertexOut {
    let base = forward_vertex(v);
    var out: MappedVertexOut;
    out.clip = base.clip;
    out.world = base.world;
    out.normal = base.normal;
    out.uv = base.uv;
    out.color = base.color;
    let world = object.model * vec4<f32>(v.position, 1.0);
    for (var i = 0u; i < LIGHT_COUNT; i++) {
        if (is_mapped(i)) {
            let q = map_lookups[i].world_to_light * world;
            switch (mapped_slot(i)) {
                case 0u: { out.light_space_0 = q; }
                case 1u: { out.light_space_1 = q; }
                case 2u: { out.light_space_2 = q; }
                default: { out.light_space_3 = q; }
            }
        }
    }
    return out;
}

fn light_space(in: MappedVertexOut, slot: u32) -> vec4<f32> {
    switch (slot) {
        case 0u: { return in.light_space_0; }
        case 1u: { return in.light_space_1; }
        case 2u: { return in.light_space_2; }
        default: { return in.light_space_3; }
    }
}

@fragment
fn fs_shade(in: MappedVertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let s = surface(VertexOut(in.clip, in.world, in.normal, in.uv, in.color), front);
    var color = unlit_terms();
    for (var i = 0u; i < LIGHT_COUNT; i++) {
        let c = light_contribution(i, s);
        if (!is_mapped(i)) {
            color += c * light_visibility(i, in.clip.xy);
        } else if (any(c > vec3<f32>(0.0))) {  // no lookup where the light adds nothing (facing away)
            color += c * map_visibility_2d(map_lookups[i], light_space(in, mapped_slot(i)), kind_of_light(i) == 2u,
                                           light_maps, light_map_sampler);
        }
    }
    return vec4<f32>(color, 1.0);
}
