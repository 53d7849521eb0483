// Shared uniform layouts. Their numpy twins live in render/uniforms.py;
// a test checks that the byte sizes agree.

struct Light {
    position: vec4<f32>,     // xyz; w = kind: 0 directional, 1 point, 2 spot
    direction: vec4<f32>,    // xyz = direction the light travels; w = cos(outer cone angle)
    radiance: vec4<f32>,     // rgb = color × intensity; w = cos(inner cone angle)
    attenuation: vec4<f32>,  // constant, linear, quadratic, unused
};

struct FrameUniforms {
    view_proj: mat4x4<f32>,
    view: mat4x4<f32>,
    eye: vec4<f32>,
    ambient: vec4<f32>,
    counts: vec4<u32>,       // x = number of lights, y = width, z = height
    lights: array<Light, 16>,
};

struct ObjectData {
    model: mat4x4<f32>,
    normal_matrix: mat4x4<f32>,  // inverse-transpose of the model's 3×3 part (in the upper 3×3)
    ambient: vec4<f32>,
    diffuse: vec4<f32>,          // rgb; w = 1 when the diffuse texture is used
    specular: vec4<f32>,         // rgb; w = shininess
    emissive: vec4<f32>,         // rgb; w = 0, a CSG primitive's depth tie-break (techniques/csg/csg_clip.wgsl)
    // x = object id (Frame.aov("object_id"); a CSG primitive's: its CSG object's); y = the row of the slots'
    // per-object tables (render/shading.shaded_parts: the object's index, or a CSG primitive's row after them)
    ids: vec4<u32>,
};
