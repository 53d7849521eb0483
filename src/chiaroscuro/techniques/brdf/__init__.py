"""Reflectance (the lecture's BRDF slides): BRDF slot choices a material makes (render/shading.py).

    Material(brdf=cs.Lafortune(lobes=...))        Lafortune lobes, lit by lights and the environment   lafortune.py
    Material(brdf=cs.Lafortune.preset("clay"))    published fits and the lecture's lobe orientations   scene/lafortune.py

TECHNIQUE is this folder's record (render/registry.py)."""

from ...render.registry import Technique
from . import lafortune

TECHNIQUE = Technique(
    "brdf",
    slots=(lafortune.LAFORTUNE_MATERIAL_SLOT,),
)
