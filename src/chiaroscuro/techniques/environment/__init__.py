"""Environment maps (TECHNIQUES.md §0.4, the lecture's environment-map chapter): cube-map skybox, mirror
reflection, refraction with dispersion, irradiance and cos^h-prefiltered glossy environment lighting."""

from .cubemap import Environment  # noqa: F401
from . import stage  # noqa: F401
from . import scenes  # noqa: F401
