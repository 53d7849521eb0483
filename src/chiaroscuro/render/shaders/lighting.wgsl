// Blinn-Phong for one light, the formula Material documents:
//   radiance · attenuation · spot · (kd · max(N·L, 0) + ks · max(N·H, 0)^shininess [N·L > 0])
#include "common.wgsl"

struct LightSample {
    to_light: vec3<f32>,   // unit vector from the point towards the light
    radiance: vec3<f32>,   // colour × intensity × attenuation × spot cone
};

// The light's kind read from its uniform record (0 directional, 1 point, 2 spot).
fn light_kind(light: Light) -> u32 {
    return u32(light.position.w + 0.5);
}

fn sample_light(light: Light, p: vec3<f32>) -> LightSample {
    return sample_light_of_kind(light, p, light_kind(light));
}

// `kind` given separately so a caller that knows it at pipeline-creation time
// (override constants) lets the compiler drop the other branches.
fn sample_light_of_kind(light: Light, p: vec3<f32>, kind: u32) -> LightSample {
    var s: LightSample;
    if (kind == 0u) {
        s.to_light = -normalize(light.direction.xyz);
        s.radiance = light.radiance.rgb;
        return s;
    }
    let d = light.position.xyz - p;
    let dist = length(d);
    s.to_light = d / max(dist, 1e-20);
    let att = 1.0 / (light.attenuation.x + dist * (light.attenuation.y + dist * light.attenuation.z));
    var cone = 1.0;
    if (kind == 2u) {
        cone = smoothstep(light.direction.w, light.radiance.w, dot(-s.to_light, normalize(light.direction.xyz)));
    }
    s.radiance = light.radiance.rgb * att * cone;
    return s;
}

fn blinn_phong(n: vec3<f32>, v: vec3<f32>, l: vec3<f32>, kd: vec3<f32>, ks: vec3<f32>, shininess: f32) -> vec3<f32> {
    let n_dot_l = dot(n, l);
    if (n_dot_l <= 0.0) {
        return vec3<f32>(0.0);
    }
    let h = normalize(l + v);
    let spec = pow(max(dot(n, h), 0.0), shininess);
    return kd * n_dot_l + ks * spec;
}
