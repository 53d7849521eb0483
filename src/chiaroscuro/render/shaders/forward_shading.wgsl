// The forward pass's inputs and shading terms, shared by render/forward.wgsl (vs_main, fs_main) and
// its variant with shadow-map lookups inside (techniques/shadows/shadow_map.wgsl, vs_main / fs_shade).
// Bindings: group 0 the frame, group 1 the object (dynamic offset), its diffuse texture and its
// mesh's vertex colours, group 2
// the visibility masks (visibility.wgsl, with LIGHT_COUNT and SHADOWED_LIGHTS; shared with the CSG passes).
#include "lighting.wgsl"
#include "visibility.wgsl"
#include "mesh_io.wgsl"

// Bit i set: light i is a point light / a spot light (else directional). Known per pipeline, so the
// unrolled light loop carries no branch on the kind.
override POINT_LIGHTS: u32 = 0u;
override SPOT_LIGHTS: u32 = 0u;
// 1 when this object's material has a diffuse texture. A per-pipeline constant rather than a
// uniform flag: software rasterisers run both sides of uniform-but-unknown branches.
override HAS_TEXTURE: u32 = 0u;
// 1 when this object's mesh has per-vertex colours (multiplying the diffuse colour); 0 never reads them.
override HAS_VERTEX_COLORS: u32 = 0u;

@group(0) @binding(0) var<uniform> frame: FrameUniforms;
// One object's record, bound per draw with a dynamic offset: a uniform (not a
// per-fragment storage gather), which software rasterisers load once per draw.
@group(1) @binding(0) var<uniform> object: ObjectData;
@group(1) @binding(1) var diffuse_texture: texture_2d<f32>;
@group(1) @binding(2) var diffuse_sampler: sampler;
// Linear RGB (alpha 1) per render vertex (render/scene_gpu.GpuMesh.color_buffer); a stand-in without them.
@group(1) @binding(3) var<storage, read> vertex_colors: array<vec4<f32>>;

struct VertexOut {
    @invariant @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) color: vec3<f32>,
};

// Every variant's vertex stage computes its position here, so depth `equal` holds between them.
fn forward_vertex(v: VertexIn) -> VertexOut {
    let o = object;
    let world = o.model * vec4<f32>(v.position, 1.0);
    var out: VertexOut;
    out.clip = frame.view_proj * world;
    out.world = world.xyz / world.w;
    out.normal = (o.normal_matrix * vec4<f32>(v.normal, 0.0)).xyz;
    out.uv = v.uv;
    out.color = vec3<f32>(1.0);
    if (HAS_VERTEX_COLORS == 1u) {
        out.color = vertex_colors[v.index].rgb;
    }
    return out;
}

// Mesh uvs follow OpenGL (v = 0 at the bottom of the image); WebGPU's texture origin is the top-left.
fn texture_uv(uv: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(uv.x, 1.0 - uv.y);
}

// Diffuse colour × texture × vertex colour (each factor only where the object has it).
fn albedo(o: ObjectData, uv: vec2<f32>, vertex_color: vec3<f32>) -> vec3<f32> {
    var kd = o.diffuse.rgb;
    if (HAS_VERTEX_COLORS == 1u) {
        kd *= vertex_color;
    }
    if (HAS_TEXTURE == 1u) {
        kd *= textureSample(diffuse_texture, diffuse_sampler, texture_uv(uv)).rgb;
    }
    return kd;
}

fn kind_of_light(i: u32) -> u32 {
    if ((SPOT_LIGHTS & (1u << i)) != 0u) {
        return 2u;
    }
    if ((POINT_LIGHTS & (1u << i)) != 0u) {
        return 1u;
    }
    return 0u;
}

// The shading normal: interpolated, renormalised, turned towards the viewer on back faces.
fn shading_normal(in: VertexOut, front: bool) -> vec3<f32> {
    return toward_viewer(in.normal, front);
}

// What Blinn-Phong needs at one fragment, whatever the light.
struct Surface {
    world: vec3<f32>,
    normal: vec3<f32>,
    to_eye: vec3<f32>,
    diffuse: vec3<f32>,
};

fn surface(in: VertexOut, front: bool) -> Surface {
    return Surface(in.world, shading_normal(in, front), normalize(frame.eye.xyz - in.world), albedo(object, in.uv, in.color));
}

// Emission and ambient light: the colour before any light is added.
fn unlit_terms() -> vec3<f32> {
    return object.emissive.rgb + object.ambient.rgb * frame.ambient.rgb;
}

// Light i's Blinn-Phong contribution at the surface, before its visibility.
fn light_contribution(i: u32, s: Surface) -> vec3<f32> {
    let l = sample_light_of_kind(frame.lights[i], s.world, kind_of_light(i));
    return l.radiance * blinn_phong(s.normal, s.to_eye, l.to_light, s.diffuse, object.specular.rgb, object.specular.w);
}

// Every light's contribution, each times its visibility mask at `pixel` (the shadows the masks hold).
fn masked_lights(s: Surface, pixel: vec2<f32>) -> vec3<f32> {
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < LIGHT_COUNT; i++) {
        sum += light_contribution(i, s) * light_visibility(i, pixel);
    }
    return sum;
}
