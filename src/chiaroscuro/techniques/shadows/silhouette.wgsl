// Shadow-volume silhouettes in a compute pass (volume_silhouettes = "compute"): one invocation
// per triangle (caps) and per edge (sides) appends the volume's triangles to an index list over
// the caster's [N vertices at their place; the same N at infinity] and counts them into the
// arguments of the indirect draw that follows — the same triangles the CPU path builds
// (techniques/shadows/volume.py: shadow_volume_triangles), in whatever order the atomics give.

struct VolumeLight {
    // The light in the caster's model space: (xyz, 1) point or spot, (−direction, 0) directional.
    position: vec4<f32>,
};
@group(0) @binding(0) var<uniform> light: VolumeLight;

struct MeshCounts {
    vertex_count: u32,  // N: vertex v + N is v at infinity
    face_count: u32,
    edge_count: u32,
    sheet: u32,         // 1: a flat open mesh (front cap turned to the light, back cap its reverse)
};
@group(1) @binding(0) var<storage, read> faces: array<vec4<u32>>;   // a, b, c, unused
@group(1) @binding(1) var<storage, read> planes: array<vec4<f32>>;  // (n, −n·p0)
@group(1) @binding(2) var<storage, read> edges: array<vec4<u32>>;   // a, b (as in face f0), f0, f1
@group(1) @binding(3) var<uniform> mesh: MeshCounts;

// drawIndexedIndirect arguments; index_count is cleared to 0 before every build.
struct DrawIndexedArgs {
    index_count: atomic<u32>,
    instance_count: u32,
    first_index: u32,
    base_vertex: i32,
    first_instance: u32,
};
@group(2) @binding(0) var<storage, read_write> draw: DrawIndexedArgs;
@group(2) @binding(1) var<storage, read_write> volume_indices: array<u32>;

const NO_FACE: u32 = 0xffffffffu;

// P_t · L, the render path's formula: > 0 when triangle f faces the light.
fn light_side(f: u32) -> f32 {
    let pl = planes[f];
    return dot(pl.xyz, light.position.xyz) + pl.w * light.position.w;
}

fn put(at: u32, a: u32, b: u32, c: u32) {
    volume_indices[at] = a;
    volume_indices[at + 1u] = b;
    volume_indices[at + 2u] = c;
}

// Dispatches are two-dimensional when a mesh has more than 65535 × 64 items.
fn item(id: vec3<u32>, groups: vec3<u32>) -> u32 {
    return id.x + id.y * groups.x * 64u;
}

@compute @workgroup_size(64)
fn build_caps(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let f = item(id, groups);
    if (f >= mesh.face_count) {
        return;
    }
    let s = light_side(f);
    let t = faces[f];
    let n = mesh.vertex_count;
    let point = light.position.w != 0.0;
    if (mesh.sheet != 0u) {
        if (s == 0.0) {
            return;
        }
        var a = t.x;
        var c = t.z;
        if (s < 0.0) {
            a = t.z;
            c = t.x;
        }
        if (point) {
            let at = atomicAdd(&draw.index_count, 6u);
            put(at, a, t.y, c);
            put(at + 3u, c + n, t.y + n, a + n);
        } else {
            put(atomicAdd(&draw.index_count, 3u), a, t.y, c);
        }
    } else if (s > 0.0) {
        put(atomicAdd(&draw.index_count, 3u), t.x, t.y, t.z);
    } else if (point) {
        // Back cap, as it is, at infinity (a directional light's collapses to a point: none).
        put(atomicAdd(&draw.index_count, 3u), t.x + n, t.y + n, t.z + n);
    }
}

@compute @workgroup_size(64)
fn build_sides(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = item(id, groups);
    if (i >= mesh.edge_count) {
        return;
    }
    let e = edges[i];
    let s0 = light_side(e.z);
    var facing1: bool;
    if (e.w == NO_FACE) {
        if (mesh.sheet == 0u || s0 == 0.0) {
            return;
        }
        facing1 = !(s0 > 0.0);
    } else {
        facing1 = light_side(e.w) > 0.0;
    }
    let facing0 = s0 > 0.0;
    if (facing0 == facing1) {
        return;
    }
    // Quad (p, q, q∞, p∞), p -> q against the edge's direction in its light-facing triangle.
    var p = e.y;
    var q = e.x;
    if (!facing0) {
        p = e.x;
        q = e.y;
    }
    let n = mesh.vertex_count;
    if (light.position.w != 0.0) {
        let at = atomicAdd(&draw.index_count, 6u);
        put(at, p, q, q + n);
        put(at + 3u, p, q + n, p + n);
    } else {
        put(atomicAdd(&draw.index_count, 3u), p, q, q + n);
    }
}
