"""Cube maps as function tables (the lecture's "other utilization" of cube maps: "3D vector normalization;
storage of any computationally demanding function (up to R³ → R³) for shaders").

    render/cube_tables.py         the generic table (core): a cube (array) of fn(direction) -> rgb, from numpy
                                  or a compute shader
    normalisation.py              Material(surface=cs.VertexNormal(normalise="cube")): the normalisation cube map
    techniques/brdf/lobe_table.py the costly function: Lafortune(..., environment_weights="table"), each lobe's
                                  exact environment weight W(wo)

TECHNIQUE is this folder's record (render/registry.py)."""

from ...render.registry import Technique
from . import normalisation

TECHNIQUE = Technique(
    "function_tables",
    slots=(normalisation.NORMALISATION_SLOT, normalisation.NORMALISATION_MATERIAL_SLOT),
    bench_figures=normalisation.BENCH_FIGURES,
)
