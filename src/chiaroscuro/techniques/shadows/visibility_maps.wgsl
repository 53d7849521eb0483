// Visibility slot "maps" (render/shading.py): the 2D shadow maps of the MAPPED_LIGHTS looked up inside the
// shading pass (no camera-depth pre-pass and no full-screen lookup pass), every other light × its
// visibility mask (visibility.wgsl). A light's light-space position is interpolated from the vertices
// (exact: affine in the world position; cheaper on software rasterisers than a per-fragment matrix), or,
// where the surface slot moved the point off the mesh (parallax, distance maps: s.height < 1), computed
// from the surface's own position.
// At most four such lights (one varying each, shadow_map.SHADED_MAPS).
#include "forward_shading.wgsl"
#include "shadow_map_lookup.wgsl"

// Bit i set: light i's 2D map is looked up here.
override MAPPED_LIGHTS: u32 = 0u;
@group(3) @binding(32) var<uniform> map_lookups: array<MapLookup, 16>;
@group(3) @binding(33) var light_maps: texture_depth_2d_array;
@group(3) @binding(34) var light_map_sampler: sampler_comparison;

fn is_mapped(i: u32) -> bool {
    return (MAPPED_LIGHTS & (1u << i)) != 0u;
}

// Light i's varying: the number of mapped lights before it.
fn mapped_slot(i: u32) -> u32 {
    return countOneBits(MAPPED_LIGHTS & ((1u << i) - 1u));
}

fn visibility_vertex(world: vec4<f32>) -> VisibilityVarying {
    var out: VisibilityVarying;
    for (var i = 0u; i < LIGHT_COUNT; i++) {
        if (is_mapped(i)) {
            out.light_space[mapped_slot(i)] = map_lookups[i].world_to_light * world;
        }
    }
    return out;
}

fn light_visibility_at(i: u32, pixel: vec2<f32>, per_vertex: VisibilityVarying, s: Surface, lit: bool) -> f32 {
    if (!is_mapped(i)) {
        return light_visibility(i, pixel);
    }
    if (!lit) {
        return 1.0;  // no lookup where the light adds nothing (facing away)
    }
    var q = per_vertex.light_space;
    var p = q[mapped_slot(i)];
    if (s.height < 1.0) {
        p = map_lookups[i].world_to_light * vec4<f32>(s.position, 1.0);  // a parallax / displaced point, off the mesh
    }
    return map_visibility_2d(map_lookups[i], p, kind_of_light(i) == 2u, light_maps, light_map_sampler);
}
