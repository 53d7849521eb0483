"""Depth-map absorption (the lecture's "absorption using depth-maps" slides; Green, GPU Gems 1 ch. 16.3):
the subsurface slot "absorption"."""

from __future__ import annotations

from dataclasses import dataclass

from ...render.recipe import Options
from ...scene.material import Subsurface


@dataclass(frozen=True)
class Absorption(Options, Subsurface):
    """Scatter = C_light · exp(−σ · thickness) (in construction)."""

    sigma: tuple = (1.0, 2.0, 4.0)
    color: tuple = (1.0, 1.0, 1.0)

    slot_name = "absorption"


PART = {"options": (Absorption,)}
