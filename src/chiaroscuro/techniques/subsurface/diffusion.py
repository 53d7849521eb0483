"""Texture-space diffusion (the lecture's "texture-space approaches" and "light map" slides; Green, GPU Gems
1 ch. 16.4; d'Eon & Luebke, GPU Gems 3 ch. 14): the subsurface slot "texture-space-diffusion"."""

from __future__ import annotations

from dataclasses import dataclass

from ...render.recipe import Options
from ...scene.material import Subsurface


@dataclass(frozen=True)
class TextureSpaceDiffusion(Options, Subsurface):
    """Irradiance in the object's uv layout, blurred by a sum of Gaussians (in construction)."""

    size: int = 1024

    slot_name = "texture-space-diffusion"


PART = {"options": (TextureSpaceDiffusion,)}
