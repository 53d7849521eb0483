"""Reflectance (the lecture's BRDF slides): BRDF slot choices a material makes (render/shading.py).

    Material(brdf=cs.Lafortune(lobes=...))        Lafortune lobes, lit by lights and the environment   lafortune.py
    Material(brdf=cs.Lafortune.preset("clay"))    published fits and the lecture's lobe orientations   scene/lafortune.py
    LafortuneLobe(albedo_texture=, parameter_texture=)   spatially varying lobes (McAllister's SBRDF)  spatial.py
    Lafortune(..., environment_weights="table")   each lobe's exact environment weight from a cube map
                                                  tabulating it (a cube map as a function table)   lobe_table.py
    demo "spatial-brdf"                           painted and brushed regions from PNG maps        spatial_scene.py
    demos "function-tables-*"                     the lobe table in a white furnace and under the sky  lobe_table_scenes.py
    render lafortune-<preset>                     a gallery card per preset, lights and sky           demos.py
    bench: brdf-bench-*                           3-lobe Lafortune vs Blinn-Phong, frames interleaved scenes.py

TECHNIQUE is this folder's record (render/registry.py)."""

from ...reference.lobe_integral import furnace_check
from ...render.registry import Card, Technique
from ...scene.demos import Demo
from . import demos, lafortune, lobe_table, lobe_table_figures, lobe_table_scenes, scenes, spatial, spatial_scene  # noqa: F401  (lobe_table and spatial fill the slot's hooks)

LOBE_TABLE_DEMOS = (
    Demo("function-tables-furnace", "the three-lobe Lafortune fits in a white furnace: analytic weights (top) vs the lobe table",
         lobe_table_scenes.furnace_rows),
    Demo("function-tables-sky-table", "the three-lobe Lafortune fits lit by the sky, lobe-table weights",
         lambda: lobe_table_scenes.sky_spheres("table")),
    Demo("function-tables-sky-analytic", "the three-lobe Lafortune fits lit by the sky, analytic weights",
         lambda: lobe_table_scenes.sky_spheres("analytic")),
)

LOBE_TABLE_CARDS = (
    Card("function-tables-furnace", "Cube map as a function table: the Lafortune lobe table (white furnace)",
         "function-tables-furnace", ("blinn-phong",),
         "Blue paint, clay, primer and brushed metal (the published three-lobe fits) under a constant white "
         "environment, where each pixel shows the directional albedo ρd + Σ ρs·W(wo). Top: each lobe's "
         "environment weight W from the analytic whole-sphere formula, which counts the lobe's part below the "
         "horizon (primer and blue paint too bright or dark at the rims). Bottom: W read from a cube map "
         "tabulating each lobe's exact hemispherical integral (192² per face, built by a compute shader), within "
         "1 % of numpy quadrature.", check=furnace_check()),
)

TECHNIQUE = Technique(
    "brdf",
    slots=(lafortune.LAFORTUNE_MATERIAL_SLOT,),
    demos=spatial_scene.DEMOS + demos.DEMOS + scenes.DEMOS + LOBE_TABLE_DEMOS,
    cards=spatial_scene.CARDS + demos.CARDS + LOBE_TABLE_CARDS,
    bench_rows=scenes.BENCH_ROWS + tuple((d.name, ("blinn-phong",)) for d in LOBE_TABLE_DEMOS[1:]),
    bench_figures=scenes.BENCH_FIGURES + lobe_table_figures.BENCH_FIGURES,
)
