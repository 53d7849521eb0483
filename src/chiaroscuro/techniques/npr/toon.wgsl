// Toon ("cartoon-style") shading: the forward pass (render/forward.wgsl's vertex stage and terms, from
// forward_shading.wgsl) with each light's diffuse cos α quantised into flat bands and a hard-edged
// specular highlight; light i's contribution × its visibility mask, so shadows multiply in as before.
//   q(t) = min(floor(t · B), B − 1) / (B − 1),  t = max(N·L, 0),  B = bands
//   colour = emissive + ambient + Σ_i radiance_i · (kd · q(t_i) + ks · [ (N·H)^shininess > highlight ]) · vis_i
// numpy twin: techniques/npr/toon.py toon_reference (the test oracle does not use it).
#include "forward_shading.wgsl"

struct Toon {
    params: vec4<f32>,  // x = number of bands B, y = highlight threshold of (N·H)^shininess
};
@group(3) @binding(0) var<uniform> toon: Toon;

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    return forward_vertex(v);
}

fn toon_band(t: f32) -> f32 {
    let b = toon.params.x;
    return min(floor(t * b), b - 1.0) / (b - 1.0);
}

fn toon_contribution(i: u32, s: Surface) -> vec3<f32> {
    let l = sample_light_of_kind(frame.lights[i], s.world, kind_of_light(i));
    let n_dot_l = dot(s.normal, l.to_light);
    if (n_dot_l <= 0.0) {
        return vec3<f32>(0.0);
    }
    let h = normalize(l.to_light + s.to_eye);
    let spec = pow(max(dot(s.normal, h), 0.0), object.specular.w);
    let highlight = select(0.0, 1.0, spec > toon.params.y);
    return l.radiance * (s.diffuse * toon_band(n_dot_l) + object.specular.rgb * highlight);
}

@fragment
fn fs_toon(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let s = surface(in, front);
    var color = unlit_terms();
    for (var i = 0u; i < LIGHT_COUNT; i++) {
        color += toon_contribution(i, s) * light_visibility(i, in.clip.xy);
    }
    return vec4<f32>(color, 1.0);
}
