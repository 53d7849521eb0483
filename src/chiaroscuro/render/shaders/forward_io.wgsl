// The forward pass's vertex outputs. lavapipe interpolates every vertex output, read or not (four unused
// vec4 cost a pixel-bound frame about 6 %), and WGSL's entry-point structs cannot be nested, so each
// combination of slots with per-vertex data (Slot.per_vertex) has its own struct and entry points
// (forward.wgsl; render/shading.py ENTRY_POINTS): none, the ambient slot's, the visibility slot's, both.
// The core fields are the same in all four, at the same locations.

struct VertexOut {
    @invariant @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) color: vec3<f32>,
};

// + the ambient slot's AmbientVarying (baked accessibility and bent normal per side).
struct AmbientVertexOut {
    @invariant @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) color: vec3<f32>,
    @location(4) ambient_front: vec4<f32>,
    @location(5) ambient_back: vec4<f32>,
};

// + the visibility slot's VisibilityVarying (light-space positions of up to four lights).
struct MappedVertexOut {
    @invariant @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) color: vec3<f32>,
    @location(6) light_space_0: vec4<f32>,
    @location(7) light_space_1: vec4<f32>,
    @location(8) light_space_2: vec4<f32>,
    @location(9) light_space_3: vec4<f32>,
};

// + both.
struct SlotVertexOut {
    @invariant @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) color: vec3<f32>,
    @location(4) ambient_front: vec4<f32>,
    @location(5) ambient_back: vec4<f32>,
    @location(6) light_space_0: vec4<f32>,
    @location(7) light_space_1: vec4<f32>,
    @location(8) light_space_2: vec4<f32>,
    @location(9) light_space_3: vec4<f32>,
};
