"""Non-photorealistic rendering's options objects: Recipe(npr_edges=Edges(width=2)), Recipe(contours=Contours(width=3));
each turns its effect on and stands for its flat Recipe fields.  (Toon is a BRDF of the material, scene.material.Toon;
the frame-wide style stays Recipe(shading="toon", toon_bands=...), checked by the Recipe.)"""

from __future__ import annotations

from dataclasses import dataclass

from ...errors import InputError
from ...render.recipe import Options, is_real


def _whole(value, low, high) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and low <= value <= high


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


OPTIONS = (Edges, Contours)
