"""Wrap lighting (the lecture's "wrap lighting" slides; Green, GPU Gems 1 ch. 16.2): the BRDF slot "wrap"."""

from __future__ import annotations

from dataclasses import dataclass

from ...render.recipe import Options
from ...scene.material import Brdf


@dataclass(frozen=True)
class Wrap(Options, Brdf):
    """Diff = max(0, (N·L + wrap)/(1 + wrap)) (in construction)."""

    wrap: float = 0.2
    scatter_width: float = 0.3
    scatter_color: tuple = (0.0, 0.0, 0.0)

    slot_name = "wrap"


PART = {"options": (Wrap,)}
