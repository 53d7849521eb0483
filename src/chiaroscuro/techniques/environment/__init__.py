"""Environment maps (TECHNIQUES.md §0.4, the lecture's environment-map chapter): cube-map skybox, mirror
reflection, refraction with dispersion, irradiance and cos^h-prefiltered glossy environment lighting.
TECHNIQUE is this folder's record (render/registry.py)."""

from ...render.registry import Technique
from .cubemap import Environment  # noqa: F401
from . import stage
from . import scenes

TECHNIQUE = Technique("environment", stages=(stage.environment_stages,), slots=tuple(stage.ENV_SLOTS.values()), cli_names=stage.CLI_NAMES, cards=scenes.CARDS,
                      bench_rows=scenes.BENCH_ROWS, demos=scenes.DEMOS)
