// The renderer's one depth convention, reversed-Z (gpu/state.py: NEAR_DEPTH, FAR_DEPTH, the compare
// table; the tests check the two agree): the near plane at depth 1, the far plane or infinity at 0,
// depth buffers cleared to 0. Float depth keeps its relative precision at every distance this way.
const NEAR_DEPTH: f32 = 1.0;
const FAR_DEPTH: f32 = 0.0;

// The nearer of two depths (the z-test "nearer" as arithmetic).
fn nearer_depth(a: f32, b: f32) -> f32 {
    return max(a, b);
}

// True where a depth buffer still holds its cleared value: nothing was drawn.
fn is_cleared_depth(z: f32) -> bool {
    return z <= FAR_DEPTH;
}

// The depth a reversed-Z perspective projection (near n, far f) gives a point at view-axis distance d:
// n (f − d) / ((f − n) d), computed as n/d scaled, without the cancellation of 1 − n/d.
fn perspective_depth(n: f32, f: f32, d: f32) -> f32 {
    return n / (f - n) * (f / d - 1.0);
}
