"""Shadows (TECHNIQUES.md §1–4): planar projected (stencil), shadow maps,
stencil shadow volumes (z-pass / z-fail), occlusion interval maps.

Each light may use its own technique (`Recipe(shadows=...)`); every technique
writes that light's layer of the frame's visibility masks, which the forward
shading pass multiplies into the light's contribution.  Options objects:
PlanarShadows, ShadowMap, ShadowVolumes, OcclusionIntervals (Recipe(shadows=ShadowMap(size=1024)), or one
per light).  TECHNIQUE is this folder's record (render/registry.py).
"""

from ...render.registry import Technique
from . import intervals, planar, scenes, shadow_map, volume
from .options import OPTIONS, OcclusionIntervals, PlanarShadows, ShadowMap, ShadowVolumes  # noqa: F401

TECHNIQUE = Technique(
    "shadows",
    options=OPTIONS,
    stages=(intervals.interval_stages, planar.planar_stages, shadow_map.shadow_map_stages, volume.provider),
    slots=(shadow_map.MAPS_SLOT,),
    cli_names={**intervals.CLI_NAMES, **scenes.CLI_NAMES, **volume.CLI_NAMES},
    cards=intervals.CARDS + scenes.CARDS + volume.CARDS,
    bench_rows=intervals.BENCH_ROWS + scenes.BENCH_ROWS + volume.BENCH_ROWS,
    bench_figures=intervals.BENCH_FIGURES + scenes.BENCH_FIGURES + volume.BENCH_FIGURES,
    demos=intervals.DEMOS + scenes.DEMOS + volume.DEMOS,
    debug_views={**scenes.DEBUG_VIEWS, **volume.DEBUG_VIEWS},
)
