// Shadow-map lookups shared by the lookup pass (shadow_map.wgsl fs_lookup_2d) and the visibility slot
// "maps" inside the shading pass (visibility_maps.wgsl): the lookup record and PCF of the 2D maps.
#include "depth_convention.wgsl"

// PCF: the mean of PCF×PCF bilinear depth comparisons one texel apart (odd kernel sizes).
override PCF: u32 = 3u;

// MapLookup: everything the lookups need for one light, declared in shadow_map.py (MAP_LOOKUP) with its
// numpy layout. 256 bytes, the uniform-offset alignment: the lookup pass binds light i's record alone,
// the shading pass all of them.
#include "map_lookup.wgsl"

// -- PCF of the 2D maps, for both lookups ---------------------------------------------------
// Weight of texel `m` (relative to the base texel) in the sum of the k×k bilinear comparisons at
// offsets −h…h (k = 2h + 1): 1 − f as the first texel of the leftmost tap, f as the second of the
// rightmost, 1 in between (both); f is the sub-texel fraction.
fn pcf_axis_weight(m: i32, h: i32, f: f32) -> f32 {
    return select(0.0, 1.0 - f, m <= h) + select(0.0, f, m > -h);
}

// PCF over layer `layer` of `maps` at `uv` for the depth `reference` (ref at or nearer than stored: lit,
// shadow_map.COMPARISON_SAMPLER; the comparisons,
// not the depths, are filtered). The k + 1 texels per axis the k×k bilinear comparisons touch are read
// as ((k+1)/2)² gathered 2×2 comparison blocks (4 for 3×3) and weighted here in float precision rather
// than with the sampler's sub-texel bits. Clamp-to-edge sampler: texels beyond the border repeat it.
fn pcf_2d(maps: texture_depth_2d_array, comparison: sampler_comparison, layer: i32, uv: vec2<f32>,
          reference: f32, texel_size: f32) -> f32 {
    let texel = uv / texel_size - 0.5;  // texel-centre coordinates
    let base = floor(texel);
    let f = texel - base;
    let h = i32(PCF / 2u);
    var sum = 0.0;
    for (var my = -h; my <= h; my += 2) {
        let wy = vec2<f32>(pcf_axis_weight(my, h, f.y), pcf_axis_weight(my + 1, h, f.y));
        for (var mx = -h; mx <= h; mx += 2) {
            let wx = vec2<f32>(pcf_axis_weight(mx, h, f.x), pcf_axis_weight(mx + 1, h, f.x));
            // Gathered at the block's shared corner, half a texel from every texel boundary.
            let at = (base + vec2<f32>(f32(mx + 1), f32(my + 1))) * texel_size;
            // Components: x = (column 0, row 1), y = (1, 1), z = (1, 0), w = (0, 0) of the 2×2 block.
            let g = textureGatherCompare(maps, comparison, at, layer, reference);
            sum += dot(g, vec4<f32>(wx.x * wy.y, wx.y * wy.y, wx.y * wy.x, wx.x * wy.x));
        }
    }
    return sum / f32(PCF * PCF);
}

// Visibility in [0, 1] of the surface point `q` (in light space, homogeneous) from a directional light
// (`spot` false: orthographic map) or a spot light (perspective map), layers of `maps`. Points outside
// the light's frustum are lit: nothing there casts a shadow.
fn map_visibility_2d(l: MapLookup, q: vec4<f32>, spot: bool, maps: texture_depth_2d_array,
                     comparison: sampler_comparison) -> f32 {
    var p = q.xyz / q.w;
    var inside = true;
    if (spot) {
        // q is in the light's view space; project as the light pass did (reversed-Z), depth from n, f, distance.
        let distance = -p.z;
        let near = l.params.x;
        let far = l.params.y;
        inside = distance > near && distance < far;  // not behind the light, not beyond its far plane
        let d = clamp(distance, near, far);  // the same where inside; finite elsewhere
        p = vec3<f32>(l.projection.xy * p.xy / d, perspective_depth(near, far, d));
    }
    inside = inside && abs(p.x) <= 1.0 && abs(p.y) <= 1.0 && p.z >= 0.0 && p.z <= 1.0;
    // The gathers run on every fragment and a select keeps 1 outside, with no early return before them: returns
    // ahead of the gathers made lavapipe's compiler crash beside a loop in the BRDF (Lafortune's lobes) once the
    // light index was a constant (forward.wgsl's written-out lights; a lone spot light before them). lavapipe runs
    // a branch's body on every lane anyway, so the select costs it nothing.
    let uv = vec2<f32>(0.5 * p.x + 0.5, 0.5 - 0.5 * p.y);
    return select(1.0, pcf_2d(maps, comparison, i32(l.params.w), uv, p.z, l.params.z), inside);
}
