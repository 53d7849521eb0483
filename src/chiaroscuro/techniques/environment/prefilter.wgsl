// GPU prefiltering of an environment cube map (prefilter.py; TECHNIQUES.md §9).
//   shrink:    one level of the source's mip chain, each texel the mean of the finer level's texels it covers
//              (any size ratio: odd sizes included)
//   prefilter: one face of one output level, P_n(r) = ∫ L(w) (n + 1)/(2π) max(r·w, 0)^n dw at each texel's
//              direction r, by filtered importance sampling (Colbert & Křivánek, GPU Gems 3 ch. 20): the
//              level's quadrature (prefilter.quadrature: directions in the frame of r distributed as the lobe,
//              with weights) read from the source at the mip level of each direction's share of the sphere.
#include "prefilter_params.wgsl"
#include "cube_faces.wgsl"

@group(0) @binding(0) var<uniform> params: PrefilterParams;

// ---- shrink
@group(0) @binding(1) var finer: texture_2d_array<f32>;
@group(0) @binding(2) var coarser: texture_storage_2d_array<rgba16float, write>;

@compute @workgroup_size(8, 8, 1)
fn shrink(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = params.size;
    if (id.x >= size || id.y >= size) {
        return;
    }
    let from_size = textureDimensions(finer).x;
    // The finer texels whose centres fall in this texel (any size ratio, odd sizes included).
    let lo = (id.xy * from_size) / size;
    let hi = max(lo + 1u, ((id.xy + 1u) * from_size) / size);
    var sum = vec3<f32>(0.0);
    for (var y = lo.y; y < hi.y; y++) {
        for (var x = lo.x; x < hi.x; x++) {
            sum += textureLoad(finer, vec2<u32>(x, y), id.z, 0).rgb;
        }
    }
    let count = f32((hi.x - lo.x) * (hi.y - lo.y));
    textureStore(coarser, id.xy, id.z, vec4<f32>(sum / count, 1.0));
}

// ---- prefilter
@group(0) @binding(3) var source: texture_cube<f32>;
@group(0) @binding(4) var source_sampler: sampler;  // trilinear: samples read between mip levels
@group(0) @binding(5) var level_out: texture_storage_2d_array<rgba16float, write>;
// The quadrature's directions in the frame of r (prefilter.quadrature): z along r, weights summing to 1.
@group(0) @binding(6) var<uniform> samples: array<PrefilterSample, 1024>;  // prefilter.MAX_SAMPLES

@compute @workgroup_size(8, 8, 1)
fn prefilter(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = params.size;
    if (id.x >= size || id.y >= size) {
        return;
    }
    let r = cube_texel_direction(params.face, id.x, id.y, size);
    let helper = select(vec3<f32>(0.0, 0.0, 1.0), vec3<f32>(1.0, 0.0, 0.0), abs(r.z) > 0.9);
    let across = normalize(cross(helper, r));
    let along = cross(r, across);
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < params.count; i++) {
        let q = samples[i];
        let w = q.direction.x * across + q.direction.y * along + q.direction.z * r;
        sum += q.weight * textureSampleLevel(source, source_sampler, w, q.lod).rgb;
    }
    textureStore(level_out, id.xy, params.face, vec4<f32>(sum, 1.0));
}
