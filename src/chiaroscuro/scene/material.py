"""Blinn-Phong materials: plain data, never touching wgpu."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError


def _rgb(value, what):
    """Three non-negative linear floats from (r, g, b) or a colour string: a CSS name or #rgb / #rrggbb."""
    if isinstance(value, str):
        return color_from_string(value, what)
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != (3,) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise InputError(f"{what} must be three non-negative numbers or a colour name such as 'red' or '#ff8000', got {value!r}")
    return tuple(float(x) for x in arr)


def _is_real(value) -> bool:
    """A real number: int, float or a numpy one; not a bool, a string or an array."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def color_from_string(text: str, what: str = "a colour") -> tuple:
    """A CSS colour name ('red', 'steelblue') or hex ('#f80', '#ff8800') as linear RGB: the string names
    an sRGB colour, as on the web, so it is decoded (PIL.ImageColor reads the name)."""
    from PIL import ImageColor

    try:
        r, g, b = ImageColor.getrgb(text.strip())[:3]
    except ValueError:
        raise InputError(f"{what} {text!r} is not a colour name or #rrggbb hex; use e.g. 'red', '#ff8000' or (1.0, 0.2, 0.0)") from None
    return tuple(float(srgb_to_linear(c / 255.0)) for c in (r, g, b))


def srgb_to_linear(c):
    """The sRGB transfer function's inverse (IEC 61966-2-1), elementwise."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def load_texture(value) -> np.ndarray:
    """H×W×4 uint8 sRGB texels from a path, a PIL image or an array (float in [0,1] or uint8)."""
    from PIL import Image

    if isinstance(value, (str, Path)):
        path = Path(value)
        if not path.is_file():
            raise InputError(f"no such texture file: {path}")
        try:
            value = Image.open(path)
        except Exception as exc:
            raise InputError(f"could not read texture {path}: {exc}") from None
    if isinstance(value, Image.Image):
        return np.asarray(value.convert("RGBA"), dtype=np.uint8).copy()
    arr = np.asarray(value)
    if arr.ndim == 2:
        arr = np.repeat(arr[..., None], 3, axis=2)
    if arr.ndim != 3 or arr.shape[2] not in (3, 4) or arr.shape[0] < 1 or arr.shape[1] < 1:
        raise InputError(f"a texture must be an H×W×3 or H×W×4 array, got shape {arr.shape}")
    if arr.dtype.kind not in "biuf":
        raise InputError(f"a texture must be an array of numbers, got {arr.dtype} values")
    if arr.dtype != np.uint8:
        if not np.all(np.isfinite(arr)):
            raise InputError("a texture must not contain NaN or infinite values")
        arr = (np.clip(arr, 0, 1) * 255 + 0.5).astype(np.uint8)
    if arr.shape[2] == 3:
        arr = np.concatenate([arr, np.full(arr.shape[:2] + (1,), 255, np.uint8)], axis=2)
    # A read-only copy: the GPU texture is made once per material, so later edits of the caller's
    # array must not be able to reach (or silently miss) it.
    arr = np.array(arr, dtype=np.uint8, order="C", copy=True)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class Material:
    """color = emissive + ambient·scene.ambient + Σ lights radiance·att·(diffuse·tex·max(N·L,0) + specular·max(N·H,0)^shininess).

    Colours are linear (r, g, b) triples, or strings naming an sRGB colour: CSS names ('red',
    'steelblue') and hex ('#ff8000', '#f80'), decoded to linear."""

    diffuse: tuple = (0.8, 0.8, 0.8)
    ambient: tuple | None = None  # defaults to the diffuse colour
    specular: tuple = (0.0, 0.0, 0.0)
    shininess: float = 32.0
    emissive: tuple = (0.0, 0.0, 0.0)
    texture: object = None  # diffuse texture (sRGB): path, PIL image or array; multiplies `diffuse`
    two_sided: bool = False  # draw back faces too (open meshes, planes seen from below)
    # Environment map (techniques/environment, scene.environment): colour = (1 − r − t)·(the above +
    # environment_lighting·(diffuse·irradiance(N) + specular·prefiltered_shininess(R))) + r·env(R) + t·env(T).
    reflectivity: float = 0.0  # r: mirror reflection env(reflect(I, N))
    transmission: float = 0.0  # t: refraction env(refract(I, N, 1/ior)) (total internal reflection: env(R))
    ior: object = 1.5  # index of refraction, or three (r, g, b) for chromatic dispersion
    environment_lighting: float = 0.0  # weight of the irradiance / prefiltered glossy environment light
    dynamic_environment: bool = False  # reflect/refract a cube map of the scene rendered each frame from its centre

    def __post_init__(self):
        for name in ("reflectivity", "transmission", "environment_lighting"):
            value = getattr(self, name)
            if not (_is_real(value) and np.isfinite(value) and 0.0 <= value):
                raise InputError(f"a material's {name} must be a non-negative number, got {value!r}")
        if not isinstance(self.dynamic_environment, bool):
            raise InputError(f"a material's dynamic_environment must be True or False, got {self.dynamic_environment!r}")
        if self.reflectivity + self.transmission > 1.0:
            raise InputError(f"a material's reflectivity + transmission must be at most 1, got {self.reflectivity + self.transmission!r}")
        iors = np.ravel(np.asarray(self.ior, dtype=object)) if not isinstance(self.ior, (int, float)) else [self.ior]
        if len(iors) not in (1, 3) or not all(isinstance(v, (int, float)) and np.isfinite(v) and v > 0 for v in iors):
            raise InputError(f"a material's ior must be a positive number or three (r, g, b), got {self.ior!r}")
        object.__setattr__(self, "ior", float(iors[0]) if len(iors) == 1 else tuple(float(v) for v in iors))
        object.__setattr__(self, "diffuse", _rgb(self.diffuse, "a material's diffuse colour"))
        object.__setattr__(self, "ambient", _rgb(self.diffuse if self.ambient is None else self.ambient, "a material's ambient colour"))
        object.__setattr__(self, "specular", _rgb(self.specular, "a material's specular colour"))
        object.__setattr__(self, "emissive", _rgb(self.emissive, "a material's emissive colour"))
        if not (_is_real(self.shininess) and np.isfinite(self.shininess) and self.shininess >= 0):
            raise InputError(f"a material's shininess must be a non-negative number, got {self.shininess!r}")
        if not isinstance(self.two_sided, (bool, np.bool_)):
            raise InputError(f"a material's two_sided must be True or False, got {self.two_sided!r}")
        if self.texture is not None:
            object.__setattr__(self, "texture", load_texture(self.texture))
