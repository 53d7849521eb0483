"""Surface detail (the lecture's normal map, bump map, parallax and displacement slides): surface slots a
material chooses (render/shading.py), each finding the shading normal, uv and position per fragment.

    Material(surface=cs.VertexNormal(tangent_frame=True))   the vertex normal with the mesh's tangent frame
                                                 (BRDFs in the tangent frame: Lafortune)  maps.py
    Material(normal_map=..., normal_scale=...)   normal map in tangent or object space   maps.py
    Material(surface=cs.BumpMap(height, scale))  bump map from a height field            maps.py
    Material(surface=cs.Parallax(height, depth)) parallax / parallax occlusion mapping  parallax.py
    Material(surface=cs.DistanceMapped(h, depth)) distance-map displacement, sphere traced  distance_map.py
    render --view tangent-space-lighting         the lecture's tangent-space variant      tangent_space.py

TECHNIQUE is this folder's record (render/registry.py)."""

from ...render.registry import Technique
from . import demos, distance_map, maps, parallax, scenes, tangent_space

TECHNIQUE = Technique(
    "surface",
    slots=(maps.VERTEX_FRAME_MATERIAL_SLOT, maps.NORMAL_MAP_MATERIAL_SLOT, maps.BUMP_MAP_MATERIAL_SLOT, parallax.PARALLAX_MATERIAL_SLOT,
           distance_map.DISTANCE_MAP_MATERIAL_SLOT),
    stages=(tangent_space.stages,),
    debug_views=tangent_space.DEBUG_VIEWS,
    cards=demos.CARDS,
    demos=demos.DEMOS + scenes.DEMOS,
    bench_rows=scenes.BENCH_ROWS,
    bench_figures=scenes.BENCH_FIGURES,
)
