"""Ambient occlusion's options object: Recipe(ambient_occlusion=AmbientOcclusion(rays=64, distance=1.5))."""

from __future__ import annotations

from dataclasses import dataclass

from ...bake.ambient import check_max_distance, check_rays
from ...render.recipe import Options


@dataclass(frozen=True)
class AmbientOcclusion(Options):
    """The ambient term × baked per-vertex accessibility: the bake's rays per vertex and maximum occluder distance
    (math.inf: no limit); None takes the value of the scene's own bake, else 256 rays and no limit."""

    rays: int | None = None
    distance: float | None = None

    FLAT = {"rays": "ambient_occlusion_rays", "distance": "ambient_occlusion_distance"}
    SWITCH = "ambient_occlusion"

    def check(self, name):
        if self.rays is not None:
            check_rays(self.rays, name["rays"])
        check_max_distance(self.distance, name["distance"])

    def selects(self):
        return {"ambient_occlusion": True}


OPTIONS = (AmbientOcclusion,)
