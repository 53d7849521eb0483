"""Cube maps as function tables (the lecture's "other utilization" of cube maps: "3D vector normalization;
storage of any computationally demanding function (up to R³ → R³) for shaders").

    cube_table.py      the generic table: a cube (array) of fn(direction) -> rgb, from numpy or a compute shader
    lobe_table.py      Lafortune(..., environment_weights="table"): each lobe's exact environment weight W(wo)
    normalisation.py   Material(surface=cs.VertexNormal(normalise="cube")): the normalisation cube map
    scenes.py          the furnace demo, its cards and the bench figures (table vs analytic, cube vs normalize())

TECHNIQUE is this folder's record (render/registry.py)."""

from ...render.registry import Technique
from . import lobe_table, normalisation  # noqa: F401  (lobe_table fills the Lafortune slot's table hook)

TECHNIQUE = Technique(
    "function-tables",
    slots=(normalisation.NORMALISATION_SLOT, normalisation.NORMALISATION_MATERIAL_SLOT),
)
