// What the surface-detail slots share (techniques/surface, detail.py): their group-3 bindings, the mesh's
// tangent frame carried per vertex and re-orthogonalised per fragment (the lecture's warning: interpolated
// frames are neither unit nor orthogonal), the normal map's and the height field's decoding.
// Conventions (TECHNIQUES.md §16): T = +u, B = +v (w = handedness: B = w·N × T), tangent-space normal maps
// n = 2·rgb − 1 with +y = +v (OpenGL/glTF), heights in [0, 1], lengths in the mesh's own units.
#include "forward_shading.wgsl"
#include "surface_detail.wgsl"

// 0 tangent space, 1 object space (Material.normal_map_space).
override NORMAL_MAP_SPACE: u32 = 0u;
// Whether the material has a normal map (a slot that moves the lookup shades with it at the new uv, else with
// the height field's normal): per pipeline, not a branch on a uniform, whose both sides lavapipe samples.
override NORMAL_MAPPED: bool = false;

@group(3) @binding(0) var<uniform> detail: SurfaceDetail;
@group(3) @binding(1) var detail_sampler: sampler;  // linear, repeating: the maps tile
@group(3) @binding(2) var normal_map: texture_2d<f32>;
@group(3) @binding(3) var height_map: texture_2d<f32>;
@group(3) @binding(7) var height_slope: texture_2d<f32>;  // detail.py height_slope_texels

// The tangent in world space (the model's 3×3, not the normal matrix: T follows the surface), its w the
// handedness, flipped by a mirroring model matrix (B = w·N × T must stay +v).
fn tangent_vertex(v: VertexIn, tangent: vec4<f32>) -> SurfaceVarying {
    let m = mat3x3<f32>(object.model[0].xyz, object.model[1].xyz, object.model[2].xyz);
    return SurfaceVarying(vec4<f32>(m * tangent.xyz, select(tangent.w, -tangent.w, determinant(m) < 0.0)));
}

struct TangentFrame {
    t: vec3<f32>,   // unit, world, ⟂ n
    b: vec3<f32>,   // unit, world
    n: vec3<f32>,   // the interpolated normal, unit, world, on the mesh's outer side (not turned to the viewer)
    scale: f32,     // world length per unit of the mesh's own length along t (the model's scale)
    // N and T as interpolated, before Gram–Schmidt (frame_normal's form for slots that read no t, b, n).
    interpolated_normal: vec3<f32>,
    interpolated_tangent: vec4<f32>,
};

// Gram–Schmidt: T ← normalize(T − N(N·T)), B = w·N × T.
fn tangent_frame(in: VertexOut, sv: SurfaceVarying) -> TangentFrame {
    let n = normalize(in.normal);
    let t = normalize(sv.tangent.xyz - n * dot(n, sv.tangent.xyz));
    let b = select(-1.0, 1.0, sv.tangent.w >= 0.0) * cross(n, t);
    return TangentFrame(t, b, n, length(sv.tangent.xyz), in.normal, sv.tangent);
}

// A tangent-space vector in world space, and back.
fn from_tangent(f: TangentFrame, v: vec3<f32>) -> vec3<f32> {
    return v.x * f.t + v.y * f.b + v.z * f.n;
}

fn to_tangent(f: TangentFrame, v: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(v, f.t), dot(v, f.b), dot(v, f.n));
}

// normalize(from_tangent(f, v)) for a tangent-space v that is not unit. `frame_read`: the slot reads t, b and n
// anyway (they are paid for), so through them; else from the interpolated N and T, skipping the normalisation of
// t (a square root and a division: lavapipe's costliest arithmetic): with n = N/|N| (an inverse square root) and
// t' = T − n(n·T) (the Gram–Schmidt t before its normalisation), v.x·t + v.y·b + v.z·n is
// (v.x·t' + v.y·w·n × t' + v.z·|t'|·n) / |t'|, whose scale the result's normalisation drops. n is made unit first
// so the sum grows only as |T| (the model's scale): with N unnormalised it grew as |N|³·|T| and overflowed float32
// for an axis squashed below ~4e-7.
fn frame_normal(f: TangentFrame, v: vec3<f32>, frame_read: bool) -> vec3<f32> {
    if (frame_read) {
        return normalize(from_tangent(f, v));
    }
    let n = f.interpolated_normal * inverseSqrt(dot(f.interpolated_normal, f.interpolated_normal));
    let t = f.interpolated_tangent.xyz - n * dot(n, f.interpolated_tangent.xyz);
    let by = select(-v.y, v.y, f.interpolated_tangent.w >= 0.0);
    return normalize(v.x * t + by * cross(n, t) + (v.z * sqrt(dot(t, t))) * n);
}

// The material's normal map at uv, decoded (n = 2·rgb − 1, not unit). Level 0 without derivatives: the maps
// have one mip level (Gpu.texture), which every gradient picks, and shifted lookups need no mesh-uv gradients.
fn normal_map_texel(uv: vec2<f32>) -> vec3<f32> {
    return textureSampleLevel(normal_map, detail_sampler, texture_uv(uv), 0.0).xyz * 2.0 - 1.0;
}

// A tangent-space texel as a unit normal, normal_scale on x and y (glTF's normalTexture.scale).
fn tangent_space_normal(texel: vec3<f32>) -> vec3<f32> {
    return normalize(vec3<f32>(texel.xy * detail.scale.x, texel.z));
}

// The material's normal map at uv in world space: through the tangent frame (frame_normal's `frame_read`), or
// object space through the normal matrix.
fn mapped_normal(f: TangentFrame, uv: vec2<f32>, frame_read: bool) -> vec3<f32> {
    let texel = normal_map_texel(uv);
    if (NORMAL_MAP_SPACE == 1u) {
        return normalize((object.normal_matrix * vec4<f32>(texel, 0.0)).xyz);
    }
    return frame_normal(f, vec3<f32>(texel.xy * detail.scale.x, texel.z), frame_read);
}

// The height field at uv (bilinear, tiling; one mip level).
fn height_at(uv: vec2<f32>) -> f32 {
    return textureSampleLevel(height_map, detail_sampler, texture_uv(uv), 0.0).r;
}

// (∂h/∂u, ∂h/∂v) per unit of u and v: central differences of the bilinear field one texel apart, read as
// the filtered slope map (one lookup where the four heights cost four: a lookup is most of a fragment's
// cost on lavapipe).
fn height_gradient(uv: vec2<f32>) -> vec2<f32> {
    return textureSampleLevel(height_slope, detail_sampler, texture_uv(uv), 0.0).rg * detail.texel.zw;
}

// The normal of the surface P + height·h(u, v)·N (raised for height > 0, carved h = 1 at the mesh for the
// parallax and distance maps, the same slope): N − height·(∂h/∂u·T/|∂P/∂u| + ∂h/∂v·B/|∂P/∂v|).
fn height_normal(f: TangentFrame, uv: vec2<f32>, height: f32, frame_read: bool) -> vec3<f32> {
    let g = height_gradient(uv) * height / detail.texel.xy;
    return frame_normal(f, vec3<f32>(-g, 1.0), frame_read);
}

// The shading normal of a slot that moved the lookup to uv (it read the frame to move it): the normal map's
// where the material has one, else the height field's.
fn detail_normal(f: TangentFrame, uv: vec2<f32>) -> vec3<f32> {
    if (NORMAL_MAPPED) {
        return mapped_normal(f, uv, true);
    }
    return height_normal(f, uv, detail.scale.y, true);
}

// A Surface from a detail slot's result (normal and base normal turned to the viewer on back faces).
fn detail_surface(f: TangentFrame, position: vec3<f32>, normal: vec3<f32>, uv: vec2<f32>, h: f32, front: bool) -> Surface {
    return Surface(position, select(-normal, normal, front), uv, f.t, f.b, select(-f.n, f.n, front), h);
}
