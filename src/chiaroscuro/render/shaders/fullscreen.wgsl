// Full-screen passes: one triangle that covers the whole viewport (draw(3), no vertex buffer).

// NDC x, y of vertex i of the covering triangle: (−1, −1), (3, −1), (−1, 3).
fn fullscreen_ndc(i: u32) -> vec2<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return uv * 2.0 - 1.0;
}
