// Shadow mapping (Williams 1978; PCF: Reeves, Salesin & Cook 1987; TECHNIQUES.md §2).
//   vs_light                        the light's depth image (one view per face)
//   fs_lookup_2d / fs_lookup_cube   camera pixel -> world (from the camera's depth) -> light space,
//                                   PCF of depth comparisons -> the light's visibility mask
//   fs_lookup_2d_lights             the same for several 2D maps at once, one mask each
// The lookup inside the shading pass is the visibility slot "maps" (visibility_maps.wgsl); both share
// map_visibility_2d (shadow_map_lookup.wgsl). One module, entry points with different bind groups:
// a binding slot used by one entry point may mean something else to another.
#include "forward_shading.wgsl"
#include "fullscreen.wgsl"
#include "shadow_map_lookup.wgsl"

// -- light pass --------------------------------------------------------------------------
struct LightView {
    view_proj: mat4x4<f32>,  // world -> the light's clip space for one face
};
@group(2) @binding(0) var<uniform> light_view: LightView;

@vertex
fn vs_light(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return light_view.view_proj * (object.model * vec4<f32>(position, 1.0));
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

// View space: the camera ray's point on the near plane under NDC `ndc` (w = 1), and its step per unit of view
// distance beyond the near plane (w = 0). The camera's fields are the same in every light's record.
struct ViewRay {
    near_point: vec4<f32>,
    direction: vec4<f32>,
};

fn view_ray(l: MapLookup, ndc: vec2<f32>) -> ViewRay {
    let h = l.inverse_projection * vec4<f32>(ndc, NEAR_DEPTH, 1.0);
    let near_point = h.xyz / h.w;  // view space, on the camera's near plane
    var direction = vec3<f32>(0.0, 0.0, -1.0);  // orthographic camera
    if (l.camera.z > 0.5) {
        direction = near_point / l.camera.x;  // perspective: view z = −1 per unit of distance
    }
    return ViewRay(vec4<f32>(near_point, 1.0), vec4<f32>(direction, 0.0));
}

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> Ray {
    let ndc = fullscreen_ndc(i);
    let r = view_ray(lookup, ndc);
    var out: Ray;
    out.clip = vec4<f32>(ndc, 0.0, 1.0);
    out.origin = lookup.to_light * r.near_point;
    out.step = lookup.to_light * r.direction;
    return out;
}

// The view distance beyond the near plane of the camera's reversed-Z depth z (less the far-plane epsilon),
// e = d − n = (1 − z)·a / (b·z + c·(1 − z)): perspective a = n·(f − n), b = f, c = n; infinite far
// a = n, b = 1, c = 0; orthographic a = f − n, b = c = 1. No cancellation: z itself carries the distance.
fn beyond_near(l: MapLookup, z: f32) -> f32 {
    let zs = (z - l.camera.y) * l.camera.w;
    let k = l.linearise;
    return (1.0 - zs) * k.x / (k.y * zs + k.z * (1.0 - zs));
}

// The light-space point of this pixel's visible surface (w = 0 where nothing was drawn).
fn light_point(ray: Ray) -> vec4<f32> {
    let z = textureLoad(camera_depth, vec2<i32>(ray.clip.xy), 0);
    if (is_cleared_depth(z)) {
        return vec4<f32>(0.0);
    }
    return ray.origin + beyond_near(lookup, z) * ray.step;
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

// -- several 2D maps in one pass (shadow_map.lookup_masked_objects) ---------------------------------------
// Light LOOKUP_LIGHT_k's visibility into colour target k (16: no light in slot k): one camera-depth read per
// pixel for them all, each light's ray interpolated as vs_fullscreen's, so each mask holds what
// fs_lookup_2d writes. Bound at 0: every light's record (the shading pass's array).
override LOOKUP_LIGHT_0: u32 = 16u;
override LOOKUP_LIGHT_1: u32 = 16u;
override LOOKUP_LIGHT_2: u32 = 16u;
override LOOKUP_LIGHT_3: u32 = 16u;
@group(0) @binding(0) var<uniform> lookups: array<MapLookup, 16>;

struct LightRays {
    @builtin(position) clip: vec4<f32>,
    @location(0) origin0: vec4<f32>,
    @location(1) step0: vec4<f32>,
    @location(2) origin1: vec4<f32>,
    @location(3) step1: vec4<f32>,
    @location(4) origin2: vec4<f32>,
    @location(5) step2: vec4<f32>,
    @location(6) origin3: vec4<f32>,
    @location(7) step3: vec4<f32>,
};

struct LightMasks {
    @location(0) light0: vec4<f32>,
    @location(1) light1: vec4<f32>,
    @location(2) light2: vec4<f32>,
    @location(3) light3: vec4<f32>,
};

@vertex
fn vs_fullscreen_lights(@builtin(vertex_index) i: u32) -> LightRays {
    let ndc = fullscreen_ndc(i);
    let r = view_ray(lookups[0], ndc);
    // An empty slot (16) reads the last record: its rays are never used.
    let m0 = lookups[min(LOOKUP_LIGHT_0, 15u)].to_light;
    let m1 = lookups[min(LOOKUP_LIGHT_1, 15u)].to_light;
    let m2 = lookups[min(LOOKUP_LIGHT_2, 15u)].to_light;
    let m3 = lookups[min(LOOKUP_LIGHT_3, 15u)].to_light;
    return LightRays(vec4<f32>(ndc, 0.0, 1.0), m0 * r.near_point, m0 * r.direction, m1 * r.near_point, m1 * r.direction,
                     m2 * r.near_point, m2 * r.direction, m3 * r.near_point, m3 * r.direction);
}

fn visibility_2d_of(i: u32, origin: vec4<f32>, step: vec4<f32>, beyond: f32) -> vec4<f32> {
    let l = lookups[i];
    return lit(map_visibility_2d(l, origin + beyond * step, l.projection.z > 0.5, shadow_maps, shadow_sampler));
}

@fragment
fn fs_lookup_2d_lights(rays: LightRays) -> LightMasks {
    var out = LightMasks(lit(1.0), lit(1.0), lit(1.0), lit(1.0));
    let z = textureLoad(camera_depth, vec2<i32>(rays.clip.xy), 0);
    if (is_cleared_depth(z)) {
        return out;
    }
    let beyond = beyond_near(lookups[0], z);
    // Explicit slots rather than a loop over the lights: no run-time index into the outputs (lavapipe's compiler).
    if (LOOKUP_LIGHT_0 < 16u) {
        out.light0 = visibility_2d_of(LOOKUP_LIGHT_0, rays.origin0, rays.step0, beyond);
    }
    if (LOOKUP_LIGHT_1 < 16u) {
        out.light1 = visibility_2d_of(LOOKUP_LIGHT_1, rays.origin1, rays.step1, beyond);
    }
    if (LOOKUP_LIGHT_2 < 16u) {
        out.light2 = visibility_2d_of(LOOKUP_LIGHT_2, rays.origin2, rays.step2, beyond);
    }
    if (LOOKUP_LIGHT_3 < 16u) {
        out.light3 = visibility_2d_of(LOOKUP_LIGHT_3, rays.origin3, rays.step3, beyond);
    }
    return out;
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
