"""The accumulation buffer's options object: Recipe(Accumulation(samples=8, aperture=0.25)) (TECHNIQUES.md §14)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...errors import InputError
from ...render.recipe import Options


@dataclass(frozen=True)
class Accumulation(Options):
    """Jittered sub-frames averaged for antialiasing (1 = off); depth of field: lens radius in world units
    (0 = pinhole) and the distance that stays sharp (None: the camera's target distance); motion blur: shutter
    time in seconds (0 = off)."""

    samples: int = 1
    aperture: float = 0.0
    focus_distance: float | None = None
    shutter: float = 0.0

    FLAT = {"samples": "samples", "aperture": "aperture", "focus_distance": "focus_distance", "shutter": "shutter"}

    def check(self, name):
        if isinstance(self.samples, bool) or not isinstance(self.samples, int) or not 1 <= self.samples <= 1024:
            raise InputError(f"{name['samples']} must be a whole number of sub-frames from 1 to 1024, got {self.samples!r}")
        for attr, at_least_zero in (("aperture", True), ("focus_distance", False), ("shutter", True)):
            value = getattr(self, attr)
            if attr == "focus_distance" and value is None:
                continue  # the camera's target distance
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or (value < 0.0 if at_least_zero else value <= 0.0):
                raise InputError(f"{name[attr]} must be a finite number {'>= 0' if at_least_zero else '> 0'}, got {value!r}")


OPTIONS = (Accumulation,)
