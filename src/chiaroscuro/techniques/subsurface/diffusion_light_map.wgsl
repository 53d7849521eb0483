// Texture-space diffusion, pass 1 (diffusion.py): the object's irradiance drawn into its uv layout.
// Assembled after render/forward.wgsl and the object's surface and visibility slot files (the defaults
// elsewhere), so the light map sees what the shading pass sees: the surface slot's normal (normal maps)
// and the in-pass shadow-map lookups (light-space positions, valid wherever the point is drawn).
#include "forward_shading.wgsl"

// The mesh placed by its uvs: NDC = 2·uv − 1.  NDC y = +1 is the framebuffer's (and the texture's) row 0,
// so v = 1 lands in row 0: the texel row t holds v = 1 − t, where forward_shading's texture_uv reads it.
// World position and normal are forward_vertex's, for the light.
fn uv_space_vertex(v: VertexIn) -> VertexOut {
    var out = forward_vertex(v);
    out.clip = vec4<f32>(v.uv * 2.0 - 1.0, 0.5, 1.0);
    return out;
}

struct LightMapTexel {
    // rgb: E = Σ_i vis_i · radiance_i · max(N·L_i, 0); a = 1 inside a chart (the gutter dilation's coverage).
    @location(0) irradiance: vec4<f32>,
    // xy: world units per texel along u and v (the uv layout's local stretch), a = 1 inside a chart.
    @location(1) stretch: vec4<f32>,
};

// The lights drawn into the light map (diffusion.py): those whose shadows the uv-space pass can see.
override LIGHT_MAP_LIGHTS: u32 = 0xffffu;

// E at a texel.  `front` is not used: a uv-space triangle's winding says nothing of the side the viewer sees,
// and the light map holds the outer side (the mesh normal, not turned towards a viewer).
fn irradiance_at(in: VertexOut, sv: SurfaceVarying, q: VisibilityVarying) -> vec4<f32> {
    let s = surface_sample(in, sv, true);
    var e = vec3<f32>(0.0);
    for (var i = 0u; i < LIGHT_COUNT; i++) {
        if ((LIGHT_MAP_LIGHTS & (1u << i)) == 0u) {
            continue;
        }
        let l = light_at(i, s.position);
        let c = l.radiance * max(dot(s.normal, l.to_light), 0.0) * surface_light(s, l.to_light);
        e += c * light_visibility_at(i, in.clip.xy, q, s, any(c > vec3<f32>(0.0)));
    }
    return vec4<f32>(e, 1.0);
}

// The irradiance and the stretch (a new mesh, transform or map: diffusion.py draw_light_map).
fn light_map_texel(in: VertexOut, sv: SurfaceVarying, per_vertex: AmbientVarying, q: VisibilityVarying, front: bool) -> LightMapTexel {
    let stretch = vec2<f32>(length(dpdx(in.world)), length(dpdy(in.world)));
    return LightMapTexel(irradiance_at(in, sv, q), vec4<f32>(stretch, 0.0, 1.0));
}

// The irradiance alone: the stretch depends on the geometry only, and the map kept from before still holds it.
fn light_map_irradiance(in: VertexOut, sv: SurfaceVarying, per_vertex: AmbientVarying, q: VisibilityVarying, front: bool) -> vec4<f32> {
    return irradiance_at(in, sv, q);
}

#include "diffusion_entries.wgsl"
