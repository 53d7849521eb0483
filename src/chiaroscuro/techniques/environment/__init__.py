"""Environment maps (TECHNIQUES.md §0.4, §9, the lecture's environment-map chapter): cube-map skybox, mirror
reflection, refraction with dispersion, environment lighting from a cos^n-prefiltered cube built on the GPU
(prefilter.py). TECHNIQUE is this folder's record (render/registry.py)."""

from ...render.registry import Technique
from .cubemap import Environment  # noqa: F401
from . import stage
from . import scenes
from . import prefilter

TECHNIQUE = Technique("environment", stages=(stage.environment_stages,), slots=tuple(stage.ENV_SLOTS.values()), cli_names=stage.CLI_NAMES, cards=scenes.CARDS,
                      bench_rows=scenes.BENCH_ROWS, bench_figures=prefilter.BENCH_FIGURES, demos=scenes.DEMOS)
