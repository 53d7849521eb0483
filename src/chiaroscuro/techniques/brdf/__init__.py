"""Reflectance (the lecture's BRDF slides): BRDF slot choices a material makes (render/shading.py).

    Material(brdf=cs.Lafortune(lobes=...))        Lafortune lobes, lit by lights and the environment   lafortune.py
    Material(brdf=cs.Lafortune.preset("clay"))    published fits and the lecture's lobe orientations   scene/lafortune.py
    LafortuneLobe(albedo_texture=, parameter_texture=)   spatially varying lobes (McAllister's SBRDF)  spatial.py
    demo "spatial-brdf"                           painted and brushed regions from PNG maps        spatial_scene.py
    render lafortune-<preset>                     a gallery card per preset, lights and sky           demos.py
    bench: brdf-bench-*                           3-lobe Lafortune vs Blinn-Phong, frames interleaved scenes.py

TECHNIQUE is this folder's record (render/registry.py)."""

from ...render.registry import Technique
from . import demos, lafortune, scenes, spatial, spatial_scene  # spatial fills the slot's map hooks

TECHNIQUE = Technique(
    "brdf",
    slots=(lafortune.LAFORTUNE_MATERIAL_SLOT,),
    demos=spatial_scene.DEMOS + demos.DEMOS + scenes.DEMOS,
    cards=spatial_scene.CARDS + demos.CARDS,
    bench_rows=scenes.BENCH_ROWS,
    bench_figures=scenes.BENCH_FIGURES,
)
