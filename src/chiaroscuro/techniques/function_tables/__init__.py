"""Cube maps as function tables (the lecture's "other utilization" of cube maps: "3D vector normalization;
storage of any computationally demanding function (up to R³ → R³) for shaders").

    cube_table.py      the generic table: a cube (array) of fn(direction) -> rgb, from numpy or a compute shader
    lobe_table.py      Lafortune(..., environment_weights="table"): each lobe's exact environment weight W(wo)
    normalisation.py   Material(surface=cs.VertexNormal(normalise="cube")): the normalisation cube map
    scenes.py          the white furnace and sky-lit demo scenes (gallery cards, bench rows)
    figures.py         the bench figures: table vs analytic (speed, error), the cube's error (its speed: the
                       surface bench, techniques/surface/scenes.py)

TECHNIQUE is this folder's record (render/registry.py)."""

from ...reference.lobe_integral import furnace_check
from ...render.registry import Card, Technique
from ...scene.demos import Demo
from . import figures, lobe_table, normalisation, scenes  # noqa: F401  (lobe_table fills the Lafortune slot's table hook)

DEMOS = (
    Demo("function-tables-furnace", "the three-lobe Lafortune fits in a white furnace: analytic weights (top) vs the lobe table",
         scenes.furnace_rows),
    Demo("function-tables-sky-table", "the three-lobe Lafortune fits lit by the sky, lobe-table weights",
         lambda: scenes.sky_spheres("table")),
    Demo("function-tables-sky-analytic", "the three-lobe Lafortune fits lit by the sky, analytic weights",
         lambda: scenes.sky_spheres("analytic")),
)

CARDS = (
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
    "function_tables",
    slots=(normalisation.NORMALISATION_SLOT, normalisation.NORMALISATION_MATERIAL_SLOT),
    demos=DEMOS,
    cards=CARDS,
    bench_rows=tuple((d.name, ("blinn-phong",)) for d in DEMOS[1:]),
    bench_figures=figures.BENCH_FIGURES,
)
