"""Recipe: the choices for one frame, plain data.

Later techniques add their fields here (shadows per light, surface detail,
environment lighting, CSG mode, post effects, accumulation samples); the
renderer asks the technique registry which passes each choice needs.
"""

from __future__ import annotations

import math
import functools
from dataclasses import dataclass, field, replace
from dataclasses import fields as dataclass_fields

from ..bake.ambient import check_max_distance, check_rays
from ..errors import InputError

SHADING_MODELS = ("blinn-phong", "unlit", "toon")
COLOR_FORMATS = ("rgba16float", "rgba32float")
#: Shadow techniques (techniques/shadows/): one name for every light, or a tuple with one entry per light.
SHADOW_TECHNIQUES = ("planar", "map", "volumes", "volumes-zpass", "intervals")
CSG_ALGORITHMS = ("auto", "goldfeather", "scs")
#: How the linear colour (× exposure) becomes the 8-bit image: clip at 1, Reinhard c/(1+c), ACES filmic fit.
TONE_MAPPINGS = ("none", "reinhard", "aces")


@dataclass(frozen=True)
class Recipe:
    #: "blinn-phong": forward per-pixel Blinn-Phong; "unlit": diffuse colour × texture + emissive.
    shading: str = "blinn-phong"
    #: Linear colour target format; rgba32float for exact accumulation and float tests.
    color_format: str = "rgba16float"
    #: The 8-bit image (image(), PNG, window) shows tone_mapping(exposure × colour); Frame.color stays linear.
    exposure: float = 1.0
    tone_mapping: str = "none"

    # -- shadows (techniques/shadows, TECHNIQUES.md §1–4) --
    #: None, a technique name for every light, or a tuple (name or None per light).
    shadows: object = None
    #: Shadow-map resolution (texels per side) and percentage-closer filter kernel (k×k, 1 = one compare).
    shadow_map_size: int = 2048
    shadow_pcf: int = 3
    #: Constant and slope-scaled depth bias of the light pass (depth-format units / per unit slope), away from
    #: the light.  Maps are reversed-Z float depth, where a unit is 2^-23 of the depth itself: 16 units keep
    #: lit surfaces ~2e-6 of their distance in front of the map, at any distance (float32 round-off of the
    #: looked-up point is ~1e-7 of the scene's size).
    shadow_bias: float = 16.0
    shadow_slope_bias: float = 2.0
    #: Where shadow-volume silhouettes are found: "cpu" (numpy, cached per light), "gpu" (the lecture's
    #: four-vertices-per-edge vertex-shader trick) or "compute" (a compute pass building the index list).
    volume_silhouettes: str = "cpu"
    #: Planar shadows: 1 = opaque, below 1 = semi-transparent (each pixel darkened once).
    planar_opacity: float = 1.0
    #: Occlusion interval maps: the sun's position t in [0, 1] along its path and its angular size dt.
    sun_time: float = 0.5
    sun_angular_size: float = 0.02

    # -- ambient occlusion (techniques/ambient, TECHNIQUES.md §5) --
    #: Scale each object's ambient term by its baked per-vertex accessibility (bake/ambient.py).
    ambient_occlusion: bool = False
    #: The bake's rays per vertex and maximum occluder distance (math.inf: no limit); None takes the value
    #: of the scene's own bake (bake_ambient_occlusion(scene, ...)), else 256 rays and no limit.
    ambient_occlusion_rays: int | None = None
    ambient_occlusion_distance: float | None = None

    # -- image-space CSG (techniques/csg, TECHNIQUES.md §13) --
    csg: str = "auto"

    # -- accumulation-buffer effects (techniques/multipass, TECHNIQUES.md §14) --
    #: Jittered sub-frames averaged for antialiasing (1 = off); depth of field: lens radius (world units,
    #: 0 = pinhole) and the distance that stays sharp (None: the camera's target distance, Camera.look_at);
    #: motion blur: shutter time in seconds (0 = off).
    samples: int = 1
    aperture: float = 0.0
    focus_distance: float | None = None
    shutter: float = 0.0

    # -- environment maps (techniques/environment, TECHNIQUES.md §0.4, §7–9) --
    #: Use scene.environment (skybox, reflection, refraction, environment light) when the scene has one.
    environment: bool = True

    # -- non-photorealistic rendering (techniques/npr, TECHNIQUES.md §11 Sobel) --
    #: Toon shading ("toon"): number of flat bands of N·L; Sobel edges on view depth and normals (POST):
    #: on/off, the threshold of the edge strength, the kernel's spacing in pixels (wider = thicker lines);
    #: silhouette contours (OVERLAY): on/off and their width in pixels.
    toon_bands: int = 3
    npr_edges: bool = False
    edge_threshold: float = 0.8
    edge_width: int = 1
    contours: bool = False
    contour_width: float = 2.0

    def __post_init__(self):
        if self.shading not in SHADING_MODELS:
            raise InputError(f"unknown shading model {self.shading!r}; choose one of {', '.join(SHADING_MODELS)}")
        if self.color_format not in COLOR_FORMATS:
            raise InputError(f"unknown colour format {self.color_format!r}; choose one of {', '.join(COLOR_FORMATS)}")
        if isinstance(self.exposure, bool) or not isinstance(self.exposure, (int, float)) or not (math.isfinite(self.exposure) and self.exposure > 0):
            raise InputError(f"exposure must be a positive number (a factor on the linear colour; 0.5 is one stop darker), got {self.exposure!r}")
        if self.tone_mapping not in TONE_MAPPINGS:
            raise InputError(f"unknown tone mapping {self.tone_mapping!r}; choose one of {', '.join(TONE_MAPPINGS)}")
        names = self.shadows if isinstance(self.shadows, tuple) else (self.shadows,)
        for name in names:
            if name is not None and name not in SHADOW_TECHNIQUES:
                raise InputError(f"unknown shadow technique {name!r}; choose one of {', '.join(SHADOW_TECHNIQUES)}")
        if self.volume_silhouettes not in ("cpu", "gpu", "compute"):
            raise InputError(f"volume_silhouettes must be 'cpu', 'gpu' or 'compute', got {self.volume_silhouettes!r}")
        if not (isinstance(self.shadow_map_size, int) and 1 <= self.shadow_map_size <= 16384):
            raise InputError(f"shadow_map_size must be a whole number of texels from 1 to 16384, got {self.shadow_map_size!r}")
        if not (isinstance(self.shadow_pcf, int) and self.shadow_pcf >= 1 and self.shadow_pcf % 2 == 1):
            raise InputError(f"shadow_pcf must be an odd kernel size >= 1, got {self.shadow_pcf!r}")
        if not all(isinstance(b, (int, float)) and abs(b) < 1e6 for b in (self.shadow_bias, self.shadow_slope_bias)):
            raise InputError(f"shadow_bias and shadow_slope_bias must be finite numbers, got {self.shadow_bias!r}, {self.shadow_slope_bias!r}")
        if isinstance(self.planar_opacity, bool) or not isinstance(self.planar_opacity, (int, float)) or not 0.0 <= self.planar_opacity <= 1.0:
            raise InputError(f"planar_opacity must be in [0, 1], got {self.planar_opacity!r}")
        if not (isinstance(self.sun_time, (int, float)) and 0.0 <= self.sun_time <= 1.0):
            raise InputError(f"sun_time must be in [0, 1] (the sun's place along its path), got {self.sun_time!r}")
        if not (isinstance(self.sun_angular_size, (int, float)) and 0.0 < self.sun_angular_size <= 1.0):
            raise InputError(f"sun_angular_size must be in (0, 1] (the sun's width dt in units of t), got {self.sun_angular_size!r}")
        if not isinstance(self.ambient_occlusion, bool):
            raise InputError(f"ambient_occlusion must be True or False, got {self.ambient_occlusion!r}")
        if self.ambient_occlusion_rays is not None:
            check_rays(self.ambient_occlusion_rays, "ambient_occlusion_rays")
        check_max_distance(self.ambient_occlusion_distance, "ambient_occlusion_distance")
        if self.csg not in CSG_ALGORITHMS:
            raise InputError(f"unknown CSG algorithm {self.csg!r}; choose one of {', '.join(CSG_ALGORITHMS)}")
        if isinstance(self.samples, bool) or not isinstance(self.samples, int) or not 1 <= self.samples <= 1024:
            raise InputError(f"samples must be a whole number of sub-frames from 1 to 1024, got {self.samples!r}")
        for name, value, low in (("aperture", self.aperture, 0.0), ("focus_distance", self.focus_distance, None), ("shutter", self.shutter, 0.0)):
            if name == "focus_distance" and value is None:
                continue  # the camera's target distance
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or (value < 0.0 if low is not None else value <= 0.0):
                raise InputError(f"{name} must be a finite number {'>= 0' if low is not None else '> 0'}, got {value!r}")
        if not isinstance(self.environment, bool):
            raise InputError(f"environment must be True or False, got {self.environment!r}")
        if isinstance(self.toon_bands, bool) or not isinstance(self.toon_bands, int) or not 2 <= self.toon_bands <= 16:
            raise InputError(f"toon_bands must be a whole number of bands from 2 to 16, got {self.toon_bands!r}")
        if not isinstance(self.npr_edges, bool) or not isinstance(self.contours, bool):
            raise InputError(f"npr_edges and contours must be True or False, got {self.npr_edges!r}, {self.contours!r}")
        if isinstance(self.edge_threshold, bool) or not isinstance(self.edge_threshold, (int, float)) or not 0.0 < self.edge_threshold < 1e6:
            raise InputError(f"edge_threshold must be a positive number (Sobel edge strength), got {self.edge_threshold!r}")
        if isinstance(self.edge_width, bool) or not isinstance(self.edge_width, int) or not 1 <= self.edge_width <= 16:
            raise InputError(f"edge_width must be a whole number of pixels from 1 to 16, got {self.edge_width!r}")
        if isinstance(self.contour_width, bool) or not isinstance(self.contour_width, (int, float)) or not 0.5 <= self.contour_width <= 64:
            raise InputError(f"contour_width must be a number of pixels from 0.5 to 64, got {self.contour_width!r}")

    def shadow_technique(self, light_index: int):
        """The shadow technique of light `light_index` (None: unshadowed)."""
        if isinstance(self.shadows, tuple):
            return self.shadows[light_index] if light_index < len(self.shadows) else None
        return self.shadows

    def with_(self, **changes) -> "Recipe":
        return replace(self, **changes)


def _refuse_unknown_fields(dataclass_init):
    """Recipe(...)'s generated __init__, with a misspelt field (Recipe(shadow="map")) one sentence naming the
    fields, not a TypeError; replace() and with_() go through it too."""
    fields = tuple(f.name for f in dataclass_fields(Recipe))

    @functools.wraps(dataclass_init)
    def __init__(self, *args, **kwargs):
        unknown = sorted(set(kwargs) - set(fields))
        if unknown or len(args) > len(fields):
            what = f"has no field {unknown[0]!r}" if unknown else f"takes at most {len(fields)} values, got {len(args)}"
            raise InputError(f"Recipe {what}; its fields are {', '.join(fields)}")
        dataclass_init(self, *args, **kwargs)

    return __init__


Recipe.__init__ = _refuse_unknown_fields(Recipe.__init__)


#: Named techniques for the CLI's `-t` and the gallery: name -> (description, recipe changes).
TECHNIQUES: dict = {
    "blinn-phong": ("forward per-pixel Blinn-Phong shading, up to 16 lights", {"shading": "blinn-phong"}),
    "unlit": ("albedo only: diffuse colour × texture + emissive, no lights", {"shading": "unlit"}),
}


#: What each Recipe field chooses, for the error naming two techniques that choose it differently.
CHOICES = {
    "shading": "the shading model", "shadows": "the shadow technique", "planar_opacity": "the planar shadows' opacity",
    "volume_silhouettes": "where shadow-volume silhouettes are found", "sun_time": "the sun's place along its path",
    "csg": "the CSG algorithm", "samples": "the number of sub-frames", "aperture": "the lens aperture",
    "focus_distance": "the focus distance", "shutter": "the shutter time", "environment": "whether the environment map is used",
}


def recipe_from_techniques(names, base: Recipe | None = None) -> Recipe:
    """`base` (default Recipe()) with the changes of each named technique; two names that set one field to
    different values (two shadow techniques, two shading models, ...) are an error naming both."""
    if base is not None and not isinstance(base, Recipe):
        raise InputError(f"recipe_from_techniques: base must be a Recipe, got {type(base).__name__}")
    if isinstance(names, str) or not hasattr(names, "__iter__"):
        raise InputError(f"techniques must be a list of names such as ['toon', 'shadow-map'], got {names!r}")
    recipe = base or Recipe()
    chosen: dict = {}  # field -> (technique, value)
    for name in names:
        if not isinstance(name, str) or name not in TECHNIQUES:
            raise InputError(f"unknown technique {name!r}; available: {', '.join(sorted(TECHNIQUES))}")
        changes = TECHNIQUES[name][1]
        for key, value in changes.items():
            earlier, old = chosen.setdefault(key, (name, value))
            if old != value:
                raise InputError(f"-t {earlier} and -t {name} both choose {CHOICES.get(key, key.replace('_', ' '))}; "
                                 "give only one of them")
        recipe = replace(recipe, **changes)
    return recipe
