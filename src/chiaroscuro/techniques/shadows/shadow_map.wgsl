// Shadow mapping (Williams 1978; PCF: Reeves, Salesin & Cook 1987; TECHNIQUES.md §2).
//   vs_light                        the light's depth image (one view per face)
//   fs_lookup_2d / fs_lookup_cube   camera pixel -> world (from the camera's depth) -> light space,
//                                   PCF of depth comparisons -> the light's visibility mask
#include "common.wgsl"

// -- light pass --------------------------------------------------------------------------
@group(0) @binding(0) var<uniform> frame: FrameUniforms;
@group(1) @binding(0) var<uniform> object: ObjectData;

struct LightView {
    view_proj: mat4x4<f32>,  // world -> the light's clip space for one face
};
@group(2) @binding(0) var<uniform> light_view: LightView;

@vertex
fn vs_light(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return light_view.view_proj * (object.model * vec4<f32>(position, 1.0));
}

// -- lookup pass ---------------------------------------------------------------------------
// Everything the lookup needs per light is one Lookup record; its numpy twin is shadow_map.LOOKUP_DTYPE.
// PCF: the mean of k×k bilinear comparisons (linear comparison sampler) one texel apart.
override PCF: u32 = 3u;

struct Lookup {
    // Camera view space -> the light's clip space (orthographic maps), its view space (spot lights),
    // or world − light position (cube maps).
    to_light: mat4x4<f32>,
    inverse_projection: mat4x4<f32>,  // the camera's clip -> view space
    camera: vec4<f32>,      // x = near, z = 1 for a perspective camera (0 orthographic),
                            // w = 1 / (1 − far-plane epsilon)
    linearise: vec4<f32>,   // a, b, c of light_point's depth linearisation
    params: vec4<f32>,      // x = near, y = far of the light's perspective (spot, cube); z = 1 / map size
    projection: vec4<f32>,  // spot lights: x, y = focal lengths, z = 1; orthographic maps: z = 0
};
@group(0) @binding(0) var<uniform> lookup: Lookup;
@group(0) @binding(1) var camera_depth: texture_depth_2d;
@group(0) @binding(2) var shadow_map: texture_depth_2d;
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
    let ndc = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u)) * 2.0 - 1.0;
    let h = lookup.inverse_projection * vec4<f32>(ndc, 0.0, 1.0);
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

// The light-space point of this pixel's visible surface (w = 0 where nothing was drawn): the camera
// depth z linearised to the view distance beyond the near plane, e = d − n = z·a / (b·(1 − z) + c·z):
// perspective a = n·(f − n), b = f, c = n; infinite far a = n, b = 1, c = 0; orthographic a = f − n,
// b = c = 1. No cancellation: 1 − z is exact in float32 for z near 1.
fn light_point(ray: Ray) -> vec4<f32> {
    let z = textureLoad(camera_depth, vec2<i32>(ray.clip.xy), 0);
    if (z >= 1.0) {
        return vec4<f32>(0.0);
    }
    let zs = z * lookup.camera.w;
    let k = lookup.linearise;
    let beyond_near = zs * k.x / (k.y * (1.0 - zs) + k.z * zs);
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
    var p = q.xyz / q.w;
    if (lookup.projection.z > 0.5) {
        // Spot light: q is in the light's view space; project as the light pass did, depth as n, f, distance.
        let distance = -p.z;
        let near = lookup.params.x;
        let far = lookup.params.y;
        if (distance <= near || distance >= far) {
            return lit(1.0);  // behind the light or beyond its far plane
        }
        p = vec3<f32>(lookup.projection.xy * p.xy / distance, far / (far - near) * (1.0 - near / distance));
    }
    if (abs(p.x) > 1.0 || abs(p.y) > 1.0 || p.z < 0.0 || p.z > 1.0) {
        return lit(1.0);  // outside the light's frustum: nothing there casts a shadow
    }
    let uv = vec2<f32>(0.5 * p.x + 0.5, 0.5 - 0.5 * p.y);
    return lit(pcf_2d(uv, p.z));
}

// One bilinear tap covering two texels per axis: where it samples (texel units) and its total weight.
struct Tap {
    position: f32,
    weight: f32,
};

// The k×k mean of bilinear comparisons one texel apart (PCF = k²·(taps)) touches k + 1 texels per axis
// with weights 1 − f, 1, …, 1, f (f = the sub-texel fraction). Pairs of them are one bilinear tap each,
// placed where its two weights split as they should: ((k+1)/2)² taps give exactly the same result as
// k² (4 instead of 9 for 3×3).
fn pair_tap(pair: i32, base: f32, f: f32) -> Tap {
    let last = i32(PCF / 2u);
    var first_weight = 1.0;
    var second_weight = 1.0;
    if (pair == 0) {
        first_weight = 1.0 - f;
    }
    if (pair == last) {
        second_weight = f;
    }
    let weight = first_weight + second_weight;
    let first_texel = base - f32(last) + 2.0 * f32(pair);
    return Tap(first_texel + second_weight / max(weight, 1e-6), weight);
}

fn pcf_2d(uv: vec2<f32>, reference: f32) -> f32 {
    let size = 1.0 / lookup.params.z;
    let texel = uv * size - 0.5;  // texel-centre coordinates
    let base = floor(texel);
    let f = texel - base;
    let pairs = i32(PCF / 2u) + 1;
    var sum = 0.0;
    for (var j = 0; j < pairs; j++) {
        let ty = pair_tap(j, base.y, f.y);
        for (var i = 0; i < pairs; i++) {
            let tx = pair_tap(i, base.x, f.x);
            // ref <= stored: lit. The comparisons, not the depths, are filtered (PCF).
            let at = (vec2<f32>(tx.position, ty.position) + 0.5) * lookup.params.z;
            sum += tx.weight * ty.weight * textureSampleCompareLevel(shadow_map, shadow_sampler, at, reference);
        }
    }
    return sum / f32(PCF * PCF);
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
    // The depth the face's perspective projection stored: far/(far − near) · (1 − near/distance).
    let ref_depth = far / (far - near) * (1.0 - near / distance);
    var sum = 0.0;
    for (var j = -half_kernel; j <= half_kernel; j++) {
        for (var i = -half_kernel; i <= half_kernel; i++) {
            let dir = d + (f32(i) * u + f32(j) * v) * step;
            sum += textureSampleCompareLevel(shadow_cube, shadow_sampler, dir, ref_depth);
        }
    }
    return lit(sum / f32(PCF * PCF));
}
