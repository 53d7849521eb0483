// Surface slot "vertex-normal": the interpolated vertex normal, renormalised and turned towards the
// viewer on back faces; the mesh's own position and uv.
#include "forward_shading.wgsl"

fn surface_sample(in: VertexOut, front: bool) -> Surface {
    return Surface(in.world, toward_viewer(in.normal, front), in.uv);
}
