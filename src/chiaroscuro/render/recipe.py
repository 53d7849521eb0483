"""Recipe: the choices for one frame, plain data.

Each technique's choices are an options object (a frozen `Options` dataclass
in its folder, with its own validation, listed in its registry record):
`Recipe(shadows=cs.ShadowMap(size=1024, pcf=5))`, `Recipe(cs.Accumulation(samples=8))`.
An options object stands for flat Recipe fields (ShadowMap.size is
`shadow_map_size`): it is expanded into them when the Recipe is made, so
`Recipe(shadows=cs.ShadowMap(size=1024))` equals `Recipe(shadows="map",
shadow_map_size=1024)`, and the Recipe checks those fields by calling the
options class.  Options of a technique without flat fields here are kept
whole in `Recipe.options` (`recipe.option(cls)` reads either kind).
"""

from __future__ import annotations

import math
import functools
from dataclasses import dataclass, replace
from dataclasses import fields as dataclass_fields
from typing import ClassVar

from ..errors import InputError
from . import registry

SHADING_MODELS = ("blinn-phong", "unlit", "toon")
COLOR_FORMATS = ("rgba16float", "rgba32float")
#: How the linear colour (× exposure) becomes the 8-bit image: clip at 1, Reinhard c/(1+c), ACES filmic fit.
TONE_MAPPINGS = ("none", "reinhard", "aces")


@dataclass(frozen=True)
class Options:
    """A technique's choices for a frame, checked when made (one sentence, InputError, for a bad value).

    Subclasses are frozen dataclasses; `check(name)` raises for a bad attribute, calling attribute `a` by
    `name[a]` (so a Recipe's own fields are named as the user wrote them)."""

    #: attribute -> the flat Recipe field it stands for; empty: the object is kept whole in Recipe.options.
    FLAT: ClassVar[dict] = {}
    #: The Recipe field whose value this object may be (Recipe(shadows=ShadowMap())); None: positional only.
    SWITCH: ClassVar[str | None] = None
    #: The names of this technique that field takes (ShadowVolumes: "volumes", "volumes-zpass").
    NAMES: ClassVar[tuple] = ()

    def __post_init__(self):
        self.check({name: f"{type(self).__name__}.{name}" for name in self._defaults()})

    def check(self, name: dict) -> None:
        """Raise InputError for a bad attribute (subclasses with something to check override this)."""

    def selects(self) -> dict:
        """The Recipe fields that turn the technique on (ShadowMap: {"shadows": "map"})."""
        return {}

    def recipe_changes(self) -> dict:
        """Every flat Recipe field this object stands for, with the fields that turn it on."""
        return {**self.selects(), **{flat: getattr(self, attr) for attr, flat in self.FLAT.items()}}

    @classmethod
    def _defaults(cls) -> dict:
        """attribute -> default, computed once per class (Recipe() checks every options class)."""
        if "_DEFAULTS" not in cls.__dict__:
            cls._DEFAULTS = {f.name: f.default for f in dataclass_fields(cls)}
        return cls._DEFAULTS

    @classmethod
    def from_recipe(cls, recipe: "Recipe") -> "Options":
        """The object a recipe's flat fields make (attributes without a flat field at their defaults)."""
        return cls(**{attr: getattr(recipe, flat) for attr, flat in cls.FLAT.items()})

    @classmethod
    def check_recipe(cls, recipe: "Recipe") -> None:
        """Refuse a bad flat field of `recipe`, naming it as the Recipe does (shadow_map_size, not ShadowMap.size)."""
        unchecked = object.__new__(cls)  # the frozen dataclass's fields set without running __post_init__
        unchecked.__dict__.update(cls._defaults())
        unchecked.__dict__.update({attr: getattr(recipe, flat) for attr, flat in cls.FLAT.items()})
        unchecked.check(cls._names())

    @classmethod
    def _names(cls) -> dict:
        if "_NAMES" not in cls.__dict__:
            cls._NAMES = {**{name: name for name in cls._defaults()}, **cls.FLAT}
        return cls._NAMES


def is_real(value) -> bool:
    """An int or float that is not a bool (True is an int in Python), for options' checks."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def shadow_techniques() -> tuple:
    """The shadow technique names (techniques/shadows/): Recipe(shadows=...) takes one for every light, or a
    tuple with one entry (a name, an options object or None) per light."""
    return tuple(n for o in registry.options_classes() if o.SWITCH == "shadows" for n in o.NAMES)


def _expand(positional: tuple, given: dict) -> dict:
    """Recipe keyword arguments with every options object (positional, as its SWITCH field's value, or in a
    per-light shadows tuple) replaced by the flat fields it stands for; two that disagree are an error."""
    out = dict(given)
    made: dict = {}  # field -> (value, the options object that set it)
    kept = list(given.get("options", ()) if isinstance(given.get("options", ()), tuple) else ())

    def take(option, where):
        if not option.FLAT and not option.selects():
            if any(type(o) is type(option) for o in kept):
                raise InputError(f"two {type(option).__name__} objects were given; give one")
            kept.append(option)
            return
        for key, value in option.recipe_changes().items():
            earlier = made.setdefault(key, (value, option))
            if earlier[0] != value:
                raise InputError(f"{earlier[1]!r} and {option!r} set {key} to different values; give one of them")
            if key in given and key != where and not isinstance(given[key], (Options, tuple)) and given[key] != value:
                raise InputError(f"{option!r} sets {key} to {value!r} but {key}={given[key]!r} was given too; give one")

    for option in positional:
        take(option, None)
    for key, value in given.items():
        if isinstance(value, Options):
            if value.SWITCH != key:
                where = f"{value.SWITCH}=" if value.SWITCH else "a positional argument"
                raise InputError(f"{type(value).__name__} goes in Recipe({where}...), not in {key}=")
            del out[key]
            take(value, key)
    shadows = given.get("shadows")
    if isinstance(shadows, tuple) and any(isinstance(s, Options) for s in shadows):
        names = []
        for light in shadows:
            if isinstance(light, Options):
                if light.SWITCH != "shadows":
                    raise InputError(f"{type(light).__name__} is not a shadow technique; Recipe(shadows=...) takes "
                                     f"{', '.join(shadow_techniques())}, their options objects or None per light")
                changes = light.recipe_changes()
                names.append(changes.pop("shadows"))
                for key, value in changes.items():
                    earlier = made.setdefault(key, (value, light))
                    if earlier[0] != value:
                        raise InputError(f"two lights' shadow options set {key} to {earlier[0]!r} and {value!r}; "
                                         "it is one value per frame, give one")
            else:
                names.append(light)
        made.pop("shadows", None)
        out["shadows"] = tuple(names)
    out.update({key: value for key, (value, _) in made.items() if not (key == "shadows" and "shadows" in out)})
    if kept:
        out["options"] = tuple(kept)
    return out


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
    #: looked-up point is ~1e-7 of the scene's size). The slope bias is for the default 3×3 PCF: a k×k kernel
    #: wider than that adds (k − 3)/2, one unit per texel it reaches further (shadow_map.kernel_slope_bias).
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

    # -- the output path (last among the fields, so the fields before it keep their positions) --
    #: A frame no stage reads the linear colour of is drawn straight into the 8-bit sRGB target (render/display.py;
    #: Frame.color then renders it again in linear colour when read).  False: always the linear target + present
    #: (for frames whose colour is read anyway), as with color_format="rgba32float" (chosen for its float colour).
    direct: bool = True

    # -- options of techniques that have no flat fields here (Options subclasses with FLAT = {}) --
    options: tuple = ()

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
        known = shadow_techniques()
        for name in names:
            if name is not None and name not in known:
                raise InputError(f"unknown shadow technique {name!r}; choose one of {', '.join(known)}")
        if isinstance(self.toon_bands, bool) or not isinstance(self.toon_bands, int) or not 2 <= self.toon_bands <= 16:
            raise InputError(f"toon_bands must be a whole number of bands from 2 to 16, got {self.toon_bands!r}")
        for name in ("direct", "ambient_occlusion", "environment", "npr_edges", "contours"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(f"{name} must be True or False, got {getattr(self, name)!r}")
        if not isinstance(self.options, tuple) or not all(isinstance(o, Options) and not o.FLAT for o in self.options):
            raise InputError(f"Recipe options must be a tuple of options objects of techniques without Recipe fields, "
                             f"got {self.options!r}")
        kinds = [type(o).__name__ for o in self.options]
        if len(set(kinds)) < len(kinds):
            raise InputError(f"Recipe options hold two {sorted(k for k in kinds if kinds.count(k) > 1)[0]} objects; give one")
        for options in registry.options_classes():  # each technique checks its own flat fields
            if options.FLAT:
                options.check_recipe(self)

    def shadow_technique(self, light_index: int):
        """The shadow technique of light `light_index` (None: unshadowed)."""
        if isinstance(self.shadows, tuple):
            return self.shadows[light_index] if light_index < len(self.shadows) else None
        return self.shadows

    def with_(self, *options, **changes) -> "Recipe":
        """This recipe with some fields changed; options objects (positional, or as their field's value) set
        every flat field they stand for."""
        return replace(self, **_expand(options, changes))

    def option(self, cls):
        """The recipe's options object of class `cls`: built from the flat fields it stands for, else the one in
        `options` (None when the recipe holds none)."""
        if cls.FLAT:
            return cls.from_recipe(self)
        return next((o for o in self.options if type(o) is cls), None)


def _refuse_unknown_fields(dataclass_init):
    """Recipe(...)'s generated __init__, with a misspelt field (Recipe(shadow="map")) one sentence naming the
    fields, not a TypeError, and options objects expanded into the fields they stand for (`_expand`);
    replace() and with_() go through it too."""
    fields = tuple(f.name for f in dataclass_fields(Recipe))

    @functools.wraps(dataclass_init)
    def __init__(self, *args, **kwargs):
        options = tuple(a for a in args if isinstance(a, Options))
        args = tuple(a for a in args if not isinstance(a, Options))
        kwargs = _expand(options, kwargs)
        unknown = sorted(set(kwargs) - set(fields))
        if unknown or len(args) > len(fields):
            what = f"has no field {unknown[0]!r}" if unknown else f"takes at most {len(fields)} values, got {len(args)}"
            raise InputError(f"Recipe {what}; its fields are {', '.join(fields)}")
        dataclass_init(self, *args, **kwargs)

    return __init__


Recipe.__init__ = _refuse_unknown_fields(Recipe.__init__)


#: Named techniques for the CLI's `-t` and the gallery: name -> (description, recipe changes), read from every
#: technique record's cli_names (render/registry.py).
TECHNIQUES = registry.Table(registry.cli_names)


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
    known = registry.cli_names()
    for name in names:
        if not isinstance(name, str) or name not in known:
            raise InputError(f"unknown technique {name!r}; available: {', '.join(sorted(known))}")
        changes = _expand((), known[name].changes)  # options objects as the flat fields they stand for
        kept = changes.pop("options", ())  # options without flat fields: one object per class
        for option in kept:
            earlier, old = chosen.setdefault(type(option), (name, option))
            if old != option:
                raise InputError(f"-t {earlier} and -t {name} both choose {type(option).__name__}; give only one of them")
        if kept:
            changes["options"] = tuple(o for o in recipe.options if type(o) not in {type(k) for k in kept}) + kept
        for key, value in changes.items():
            if key == "options":
                continue
            earlier, old = chosen.setdefault(key, (name, value))
            if old != value:
                raise InputError(f"-t {earlier} and -t {name} both choose {CHOICES.get(key, key.replace('_', ' '))}; "
                                 "give only one of them")
        recipe = replace(recipe, **changes)
    return recipe
