// Shadow mapping (Williams 1978; PCF: Reeves, Salesin & Cook 1987; TECHNIQUES.md §2).
//   vs_light                        the light's depth image (one view per face)
//   fs_lookup_2d / fs_lookup_cube   camera pixel -> world (from the camera's depth) -> light space,
//                                   PCF of depth comparisons -> the light's visibility mask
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
