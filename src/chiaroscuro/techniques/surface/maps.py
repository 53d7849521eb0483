"""Surface slots "normal-map" and "bump-map" (normal_map.wgsl, bump_map.wgsl): the shading normal from the
material's normal map (tangent or object space) or from a BumpMap's height field; and "vertex-frame"
(vertex_frame.wgsl): the vertex normal with the mesh's tangent frame, for BRDFs defined in it.  All keep the
mesh's position and uv; all compose with every BRDF, ambient, environment and visibility slot."""

from __future__ import annotations

from ...render.shading import MaterialSlot, Slot, SlotFill
from ...scene.material import NORMAL_MAP_SPACES
from .detail import HEIGHT_SLOPE, MAP_SAMPLER, NORMAL_MAP, UNIFORM, detail_uniform, height_slope_view, map_sampler, normal_map_resources

NORMAL_MAP_SLOT = Slot("surface", "normal-map", "techniques/surface/normal_map.wgsl",
                       layout=(UNIFORM, MAP_SAMPLER, NORMAL_MAP), per_vertex=True)
#: No bindings: the frame is the mesh's (its tangents), read per vertex.
VERTEX_FRAME_SLOT = Slot("surface", "vertex-frame", "techniques/surface/vertex_frame.wgsl", per_vertex=True)
BUMP_MAP_SLOT = Slot("surface", "bump-map", "techniques/surface/bump_map.wgsl",
                     layout=(UNIFORM, MAP_SAMPLER, HEIGHT_SLOPE), per_vertex=True)


def normal_map_fill(ctx, obj, choice) -> SlotFill:
    gpu, material = ctx.gpu, obj.material
    uniform = detail_uniform(gpu, material, obj.mesh)
    resources = ((UNIFORM[0], uniform), (MAP_SAMPLER[0], map_sampler(gpu))) + normal_map_resources(gpu, material)
    space = NORMAL_MAP_SPACES.index(material.normal_map_space)
    return SlotFill(NORMAL_MAP_SLOT, (("NORMAL_MAP_SPACE", space),), resources,
                    key=(uniform["buffer"],) + tuple(r for _, r in resources[1:]))


def bump_map_fill(ctx, obj, bump) -> SlotFill:
    gpu = ctx.gpu
    uniform = detail_uniform(gpu, obj.material, obj.mesh, bump.height, bump.scale)
    resources = ((UNIFORM[0], uniform), (MAP_SAMPLER[0], map_sampler(gpu)), (HEIGHT_SLOPE[0], height_slope_view(gpu, bump.height)))
    return SlotFill(BUMP_MAP_SLOT, (), resources, key=(uniform["buffer"],) + tuple(r for _, r in resources[1:]))


#: Material(surface=cs.VertexNormal(tangent_frame=True)): no resources.
VERTEX_FRAME_MATERIAL_SLOT = MaterialSlot("surface", "vertex-frame", lambda ctx, obj, choice: SlotFill(VERTEX_FRAME_SLOT))
#: Material(normal_map=...) and Material(surface=cs.BumpMap(...)) are drawn with these (the surface record).
NORMAL_MAP_MATERIAL_SLOT = MaterialSlot("surface", "normal-map", normal_map_fill)
BUMP_MAP_MATERIAL_SLOT = MaterialSlot("surface", "bump-map", bump_map_fill)
