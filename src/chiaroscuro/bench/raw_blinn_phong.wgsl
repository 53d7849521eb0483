// The bench's floor for a lit frame: positions + normals, one directional light, per-pixel Blinn-Phong
// (ambient·kd + light·(kd·max(N·L, 0) + ks·max(N·H, 0)^n) where N·L > 0), written straight into the sRGB
// target. Written for the bench alone: it includes nothing of the renderer's WGSL.

struct FrameUniforms {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    to_light: vec4<f32>,      // unit vector towards the light
    light: vec4<f32>,         // colour × intensity
    ambient: vec4<f32>,
};

struct ObjectUniforms {
    model: mat4x4<f32>,
    normal_matrix: mat4x4<f32>,  // inverse transpose of the model's 3×3, in the upper left
    diffuse: vec4<f32>,
    ambient: vec4<f32>,
    specular: vec4<f32>,         // rgb, shininess in w
};

@group(0) @binding(0) var<uniform> frame: FrameUniforms;
@group(1) @binding(0) var<uniform> object: ObjectUniforms;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

@vertex
fn vs_main(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> Varyings {
    let world = object.model * vec4<f32>(position, 1.0);
    var out: Varyings;
    out.clip = frame.view_proj * world;
    out.world = world.xyz;
    out.normal = (object.normal_matrix * vec4<f32>(normal, 0.0)).xyz;
    return out;
}

@fragment
fn fs_main(in: Varyings) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let l = frame.to_light.xyz;
    var color = frame.ambient.rgb * object.ambient.rgb;
    let n_dot_l = dot(n, l);
    if (n_dot_l > 0.0) {
        let h = normalize(l + normalize(frame.eye.xyz - in.world));
        let spec = pow(max(dot(n, h), 0.0), object.specular.w);
        color += frame.light.rgb * (object.diffuse.rgb * n_dot_l + object.specular.rgb * spec);
    }
    return vec4<f32>(color, 1.0);
}
