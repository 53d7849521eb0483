"""Non-photorealistic rendering's options objects: Recipe(shading=Toon(bands=4)), Recipe(npr_edges=Edges(width=2)),
Recipe(contours=Contours(width=3)); each turns its effect on and stands for its flat Recipe fields."""

from __future__ import annotations

from dataclasses import dataclass

from ...errors import InputError
from ...render.recipe import Options, is_real


def _whole(value, low, high) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and low <= value <= high


@dataclass(frozen=True)
class Toon(Options):
    """Toon shading: N·L quantised into `bands` flat bands."""

    bands: int = 3

    FLAT = {"bands": "toon_bands"}
    SWITCH = "shading"

    def check(self, name):
        if not _whole(self.bands, 2, 16):
            raise InputError(f"{name['bands']} must be a whole number of bands from 2 to 16, got {self.bands!r}")

    def selects(self):
        return {"shading": "toon"}


@dataclass(frozen=True)
class Edges(Options):
    """Sobel edges on view depth and normals (POST): the edge-strength threshold, the kernel's spacing in pixels."""

    threshold: float = 0.8
    width: int = 1

    FLAT = {"threshold": "edge_threshold", "width": "edge_width"}
    SWITCH = "npr_edges"

    def check(self, name):
        if not is_real(self.threshold) or not 0.0 < self.threshold < 1e6:
            raise InputError(f"{name['threshold']} must be a positive number (Sobel edge strength), got {self.threshold!r}")
        if not _whole(self.width, 1, 16):
            raise InputError(f"{name['width']} must be a whole number of pixels from 1 to 16, got {self.width!r}")

    def selects(self):
        return {"npr_edges": True}


@dataclass(frozen=True)
class Contours(Options):
    """Silhouette contours (OVERLAY) of `width` pixels."""

    width: float = 2.0

    FLAT = {"width": "contour_width"}
    SWITCH = "contours"

    def check(self, name):
        if not is_real(self.width) or not 0.5 <= self.width <= 64:
            raise InputError(f"{name['width']} must be a number of pixels from 0.5 to 64, got {self.width!r}")

    def selects(self):
        return {"contours": True}


OPTIONS = (Toon, Edges, Contours)
