"""Image-space CSG's options object: Recipe(csg=Csg(algorithm="scs")), the same as Recipe(csg="scs")."""

from __future__ import annotations

from dataclasses import dataclass

from ...errors import InputError
from ...render.recipe import Options

ALGORITHMS = ("auto", "goldfeather", "scs")


@dataclass(frozen=True)
class Csg(Options):
    """"goldfeather" (any closed primitives), "scs" (convex primitives only) or "auto" (per product, the bounded
    plan with fewer draws)."""

    algorithm: str = "auto"

    FLAT = {"algorithm": "csg"}
    SWITCH = "csg"

    def check(self, name):
        if self.algorithm not in ALGORITHMS:
            what = "CSG algorithm" if name["algorithm"] == "csg" else name["algorithm"]
            raise InputError(f"unknown {what} {self.algorithm!r}; choose one of {', '.join(ALGORITHMS)}")


OPTIONS = (Csg,)
