// The slot interface of the forward fragment (DESIGN.md "Shading is composed, never replaced"): what
// each slot kind computes and hands on. One file per slot choice defines that kind's functions
// (render/shading.py assembles the chosen files with render/forward.wgsl; none knows another's insides):
//   surface:     fn surface_vertex(v: VertexIn, tangent: vec4<f32>) -> SurfaceVarying
//                fn surface_sample(in: VertexOut, per_vertex: SurfaceVarying, front: bool) -> Surface
//                (may discard: a displaced surface the ray misses; a slot with Slot.writes_depth moves
//                s.position off the mesh and the fragment's depth follows it)
//                fn surface_light(s: Surface, wi: vec3<f32>) -> f32
//                (the surface detail's own shadowing of light from wi: 1 = unshadowed)
//   BRDF:        fn brdf_cos(s: Surface, p: Params, wi: vec3<f32>, wo: vec3<f32>) -> vec3<f32>
//                (f_r(wi, wo) · cos θi: the light reflected towards wo per unit radiance from wi)
//                fn brdf_environment(s: Surface, p: Params, wo: vec3<f32>, a: Ambient) -> vec3<f32>
//                (∫ L_env(wi) f_r(wi, wo) cos θi dwi: the environment's light reflected towards wo, written
//                with the environment slot's environment_radiance; 0 without an environment)
//   ambient:     fn ambient_vertex(v: VertexIn) -> AmbientVarying
//                fn ambient_term(s: Surface, per_vertex: AmbientVarying, front: bool) -> Ambient
//   environment: fn environment_light(s: Surface, p: Params, wo: vec3<f32>, a: Ambient, front: bool) -> EnvironmentLight
//                (its `light` is e · brdf_environment(...), e the material's environment_lighting)
//                fn environment_radiance(direction: vec3<f32>, exponent: f32) -> vec3<f32>
//                (P_n(d) = ∫ L_env(w) (n + 1)/(2π) max(d·w, 0)^n dw, the environment prefiltered with the
//                normalised Phong lobe of exponent n ≥ 0 about the unit world direction d; n = 1 is the
//                irradiance / π; 0 without an environment)
//   visibility:  fn visibility_vertex(world: vec4<f32>) -> VisibilityVarying
//                fn light_visibility_at(i: u32, pixel: vec2<f32>, per_vertex: VisibilityVarying, s: Surface, lit: bool) -> f32
//                (s: where the surface is; a slot interpolating per-vertex positions uses s.position where the
//                surface slot moved it off the mesh, s.height < 1)
//   tone:        fn tone(s: Surface, p: Params, pixel: vec2<f32>, color: vec3<f32>) -> vec3<f32>
//                (the shaded colour as drawn: identity, or pen-and-ink hatching of its intensity; pixel:
//                the fragment's framebuffer position)
//   subsurface:  fn subsurface_params(i: u32, s: Surface, p: Params) -> Params
//                (the material's terms as the BRDF sees them for light i: unchanged, or without the diffuse
//                albedo where the slot supplies that light's diffuse itself, texture-space diffusion)
//                fn subsurface_light(s: Surface, p: Params) -> vec3<f32>
//                (light added once: the diffused light map's albedo · irradiance; 0 for an opaque surface)
//                fn subsurface_transmitted(i: u32, s: Surface, p: Params, l: LightSample, wo: vec3<f32>) -> vec3<f32>
//                (per unit radiance of light i: what reaches s through the solid, not shadowed by it, e.g.
//                exp(−σ·thickness) from a light-space depth map; 0 for an opaque surface)
// The fixed composition (forward.wgsl shade), m the material's terms, p_i = subsurface_params(i, s, m):
//   local = m.emissive + a.accessibility · m.ambient ⊙ scene ambient + subsurface_light(s, m)
//         + Σ_i [vis_i · surface_light(s, l_i) · radiance_i · brdf_cos(s, p_i, l_i, wo)
//                + radiance_i · subsurface_transmitted(i, s, m, l_i, wo)]
//   colour = tone(s, m, pixel, e.keep · (local + e.light) + e.seen), e = environment_light(s, m, wo, a, front)

// Where and how the surface is seen at this fragment.
struct Surface {
    position: vec3<f32>,     // world (on the displaced surface where the slot displaces)
    normal: vec3<f32>,       // the shading normal: unit, world, turned towards the viewer
    uv: vec2<f32>,           // where the material's textures are read (shifted by parallax)
    tangent: vec3<f32>,      // the mesh's frame at the fragment, world, unit, re-orthogonalised: T (+u),
    bitangent: vec3<f32>,    // B (+v) and N (turned towards the viewer); T = B = 0 where the slot has none
    base_normal: vec3<f32>,
    height: f32,             // the point's height in the slot's height field, in [0, 1] (1: on the mesh)
};

// Per-vertex data of the surface slot, interpolated: the tangent (world, unnormalised: its length is the
// model's scale along it; w = handedness × the sign of the model's determinant).
struct SurfaceVarying {
    tangent: vec4<f32>,
};

// The material's terms at the surface point (per-term textures applied).
struct Params {
    albedo: vec3<f32>,
    ambient: vec3<f32>,
    specular: vec3<f32>,
    exponent: f32,
    emissive: vec3<f32>,
};

// How open the surface is to the sky: accessibility A in [0, 1] and the bent normal B (unit, world).
struct Ambient {
    accessibility: f32,
    bent_normal: vec3<f32>,
};

// Light from the environment: `light` joins the local terms, which are then weighted by `keep`;
// `seen` is what the mirror and refracted directions see (rgb each, for dispersion and Fresnel).
struct EnvironmentLight {
    light: vec3<f32>,
    keep: vec3<f32>,
    seen: vec3<f32>,
};

// Per-vertex data of the ambient slot, interpolated: the front side's and the back side's.
struct AmbientVarying {
    front: vec4<f32>,
    back: vec4<f32>,
};

// Per-vertex data of the visibility slot, interpolated: up to four light-space positions.
struct VisibilityVarying {
    light_space: array<vec4<f32>, 4>,
};
