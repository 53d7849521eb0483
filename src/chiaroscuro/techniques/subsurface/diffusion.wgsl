// Subsurface slot "texture-space-diffusion" (diffusion.py): the diffuse light comes from the object's diffused
// light map, read at the surface's uv; the BRDF keeps the specular (its albedo zeroed here).
#include "forward_shading.wgsl"

// The sum-of-Gaussians blurred irradiance, rgba32float (texture row t holds v = 1 − t: texture_uv), a read-only
// storage texture: lavapipe loads its texels at half a sampled texture's cost (diffusion_blur.wgsl).
@group(3) @binding(48) var diffused_light: texture_storage_2d<rgba32float, read>;

// Bilinear between the four nearest texel centres, by hand: float32 textures are not filterable on every
// device, and the map's texels are then read exactly as the oracles read them back.
fn diffused_irradiance(uv: vec2<f32>) -> vec3<f32> {
    let size = vec2<i32>(textureDimensions(diffused_light));
    let t = texture_uv(uv) * vec2<f32>(size) - 0.5;
    let base = floor(t);
    let f = t - base;
    let i0 = clamp(vec2<i32>(base), vec2<i32>(0), size - 1);
    let i1 = clamp(vec2<i32>(base) + 1, vec2<i32>(0), size - 1);
    let top = mix(textureLoad(diffused_light, i0).rgb, textureLoad(diffused_light, vec2<i32>(i1.x, i0.y)).rgb, f.x);
    let bottom = mix(textureLoad(diffused_light, vec2<i32>(i0.x, i1.y)).rgb, textureLoad(diffused_light, i1).rgb, f.x);
    return mix(top, bottom, f.y);
}

// The lights the light map holds (diffusion.py: every light but those shadowed by screen-space masks, which
// the uv-space pass cannot read): their diffuse comes from the map, so the BRDF sees no albedo for them; the
// others keep the BRDF's own diffuse, with their shadows.
override DIFFUSED_LIGHTS: u32 = 0xffffu;

fn subsurface_params(i: u32, s: Surface, p: Params) -> Params {
    var q = p;
    if ((DIFFUSED_LIGHTS & (1u << i)) != 0u) {
        q.albedo = vec3<f32>(0.0);
    }
    return q;
}

fn subsurface_light(s: Surface, p: Params) -> vec3<f32> {
    return p.albedo * diffused_irradiance(s.uv);
}

fn subsurface_transmitted(i: u32, s: Surface, p: Params, l: LightSample, wo: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(0.0);
}
