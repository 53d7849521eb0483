"""Recipe: the choices for one frame, plain data.

Later techniques add their fields here (shadows per light, surface detail,
environment lighting, CSG mode, post effects, accumulation samples); the
renderer asks the technique registry which passes each choice needs.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from ..errors import InputError

SHADING_MODELS = ("blinn-phong", "unlit")
COLOR_FORMATS = ("rgba16float", "rgba32float")


@dataclass(frozen=True)
class Recipe:
    #: "blinn-phong": forward per-pixel Blinn-Phong; "unlit": diffuse colour × texture + emissive.
    shading: str = "blinn-phong"
    #: Linear colour target format; rgba32float for exact accumulation and float tests.
    color_format: str = "rgba16float"

    def __post_init__(self):
        if self.shading not in SHADING_MODELS:
            raise InputError(f"unknown shading model {self.shading!r}; choose one of {', '.join(SHADING_MODELS)}")
        if self.color_format not in COLOR_FORMATS:
            raise InputError(f"unknown colour format {self.color_format!r}; choose one of {', '.join(COLOR_FORMATS)}")

    def with_(self, **changes) -> "Recipe":
        return replace(self, **changes)


#: Named techniques for the CLI's `-t` and the gallery: name -> (description, recipe changes).
TECHNIQUES: dict = {
    "blinn-phong": ("forward per-pixel Blinn-Phong shading, up to 16 lights", {"shading": "blinn-phong"}),
    "unlit": ("albedo only: diffuse colour × texture + emissive, no lights", {"shading": "unlit"}),
}


def recipe_from_techniques(names, base: Recipe | None = None) -> Recipe:
    recipe = base or Recipe()
    for name in names:
        if name not in TECHNIQUES:
            raise InputError(f"unknown technique {name!r}; available: {', '.join(sorted(TECHNIQUES))}")
        recipe = replace(recipe, **TECHNIQUES[name][1])
    return recipe
