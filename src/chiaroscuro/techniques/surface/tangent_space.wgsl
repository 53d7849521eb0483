// Debug view "tangent-space-lighting" (tangent_space.py): the lecture's vertex-shader variant of normal
// mapping. The vertex stage moves L (first light) and V into the vertex's tangent frame; the fragment lights
// with the normal-map texel as it is, Blinn-Phong, no TBN per fragment. On a flat mesh the frame is constant,
// so this equals the world-space slot (normal_map.wgsl); on a curved one the interpolated tangent-space L and
// V drift from the per-fragment frame's (the lecture's point about interpolated frames).
#include "tangent_frame.wgsl"

struct TangentSpaceOut {
    @invariant @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,     // only for the light's radiance (attenuation, cone), not its direction
    @location(1) uv: vec2<f32>,
    @location(2) color: vec3<f32>,
    @location(3) to_light: vec3<f32>,  // tangent space, not unit: interpolates linearly, normalised per fragment
    @location(4) to_eye: vec3<f32>,
};

@vertex
fn vs_tangent_space(v: VertexIn, t: TangentIn) -> TangentSpaceOut {
    let b = forward_vertex(v);
    let f = tangent_frame(b, tangent_vertex(v, t.tangent));
    var to_light = vec3<f32>(0.0, 0.0, 1.0);
    if (LIGHT_COUNT > 0u) {
        let light = frame.lights[0];
        to_light = select(light.position.xyz - b.world, -light.direction.xyz, kind_of_light(0u) == 0u);
    }
    return TangentSpaceOut(b.clip, b.world, b.uv, b.color, to_tangent(f, to_light), to_tangent(f, frame.eye.xyz - b.world * frame.eye.w));
}

@fragment
fn fs_tangent_space(in: TangentSpaceOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    // Objects without a tangent-space normal map: the unperturbed normal, +z of their tangent frame.
    var n = vec3<f32>(0.0, 0.0, 1.0);
    if (detail.scale.w > 0.5 && NORMAL_MAP_SPACE == 0u) {
        n = tangent_space_normal(normal_map_texel(in.uv));
    }
    n = select(-n, n, front);
    let none = vec3<f32>(0.0);
    let p = material_params(Surface(in.world, none, in.uv, none, none, none, 1.0), in.color);
    var c = p.emissive + p.ambient * frame.ambient.rgb;
    if (LIGHT_COUNT > 0u) {
        let radiance = light_at(0u, in.world).radiance;
        c += radiance * blinn_phong(n, normalize(in.to_eye), normalize(in.to_light), p.albedo, p.specular, p.exponent);
    }
    return vec4<f32>(c, 1.0);
}
