"""The shadow techniques' options objects: Recipe(shadows=ShadowMap(size=1024)), or one per light,
Recipe(shadows=(ShadowMap(), PlanarShadows(opacity=0.5))).  Each stands for flat Recipe fields
(shadow_map_size, ...) and checks them; the defaults are the Recipe's."""

from __future__ import annotations

from dataclasses import dataclass

from ...errors import InputError
from ...render.recipe import Options, is_real


@dataclass(frozen=True)
class PlanarShadows(Options):
    """Planar projected shadows (TECHNIQUES.md §1): 1 = opaque, below 1 = semi-transparent (each pixel darkened once)."""

    opacity: float = 1.0

    FLAT = {"opacity": "planar_opacity"}
    SWITCH, NAMES = "shadows", ("planar",)

    def check(self, name):
        if not is_real(self.opacity) or not 0.0 <= self.opacity <= 1.0:
            raise InputError(f"{name['opacity']} must be in [0, 1], got {self.opacity!r}")

    def selects(self):
        return {"shadows": "planar"}


@dataclass(frozen=True)
class ShadowMap(Options):
    """Shadow maps (TECHNIQUES.md §2): texels per side, the k×k percentage-closer filter, and the constant and
    slope-scaled depth bias of the light pass (reversed-Z float depth units; see Recipe.shadow_bias)."""

    size: int = 2048
    pcf: int = 3
    bias: float = 16.0
    slope_bias: float = 2.0

    FLAT = {"size": "shadow_map_size", "pcf": "shadow_pcf", "bias": "shadow_bias", "slope_bias": "shadow_slope_bias"}
    SWITCH, NAMES = "shadows", ("map",)

    def check(self, name):
        if not (isinstance(self.size, int) and 1 <= self.size <= 16384):
            raise InputError(f"{name['size']} must be a whole number of texels from 1 to 16384, got {self.size!r}")
        if not (isinstance(self.pcf, int) and self.pcf >= 1 and self.pcf % 2 == 1):
            raise InputError(f"{name['pcf']} must be an odd kernel size >= 1, got {self.pcf!r}")
        if not all(isinstance(b, (int, float)) and abs(b) < 1e6 for b in (self.bias, self.slope_bias)):
            raise InputError(f"{name['bias']} and {name['slope_bias']} must be finite numbers, got {self.bias!r}, "
                             f"{self.slope_bias!r}")

    def selects(self):
        return {"shadows": "map"}


@dataclass(frozen=True)
class ShadowVolumes(Options):
    """Stencil shadow volumes (TECHNIQUES.md §3): where silhouettes are found ("cpu", "gpu": four vertices per
    edge in the vertex shader, "compute": a compute pass) and z-pass instead of z-fail."""

    silhouettes: str = "cpu"
    zpass: bool = False

    FLAT = {"silhouettes": "volume_silhouettes"}
    SWITCH, NAMES = "shadows", ("volumes", "volumes-zpass")

    def check(self, name):
        if self.silhouettes not in ("cpu", "gpu", "compute"):
            raise InputError(f"{name['silhouettes']} must be 'cpu', 'gpu' or 'compute', got {self.silhouettes!r}")
        if not isinstance(self.zpass, bool):
            raise InputError(f"{name['zpass']} must be True or False, got {self.zpass!r}")

    def selects(self):
        return {"shadows": "volumes-zpass" if self.zpass else "volumes"}


@dataclass(frozen=True)
class OcclusionIntervals(Options):
    """Occlusion interval maps (TECHNIQUES.md §4): the sun's place t in [0, 1] along its path, its angular size dt."""

    sun_time: float = 0.5
    sun_angular_size: float = 0.02

    FLAT = {"sun_time": "sun_time", "sun_angular_size": "sun_angular_size"}
    SWITCH, NAMES = "shadows", ("intervals",)

    def check(self, name):
        if not (is_real(self.sun_time) and 0.0 <= self.sun_time <= 1.0):
            raise InputError(f"{name['sun_time']} must be in [0, 1] (the sun's place along its path), got {self.sun_time!r}")
        if not (is_real(self.sun_angular_size) and 0.0 < self.sun_angular_size <= 1.0):
            raise InputError(f"{name['sun_angular_size']} must be in (0, 1] (the sun's width dt in units of t), "
                             f"got {self.sun_angular_size!r}")

    def selects(self):
        return {"shadows": "intervals"}


OPTIONS = (PlanarShadows, ShadowMap, ShadowVolumes, OcclusionIntervals)
