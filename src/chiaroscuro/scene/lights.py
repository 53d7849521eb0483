"""Lights. Radiance reaching a point is color × intensity × attenuation (× spot cone)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .material import _is_real, _rgb


def _vec3(value, what) -> tuple:
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        arr = np.array([])
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise InputError(f"{what} must be three finite numbers, got {value!r}")
    return tuple(float(x) for x in arr)


def _attenuation(value) -> tuple:
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        arr = np.array([])
    if arr.shape != (3,) or not np.all(np.isfinite(arr)) or np.any(arr < 0) or arr.sum() <= 0:
        raise InputError("light attenuation must be three non-negative numbers (constant, linear, quadratic), not all zero")
    return tuple(float(x) for x in arr)


@dataclass(frozen=True)
class Light:
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0

    def _check_intensity(self):
        if not (_is_real(self.intensity) and np.isfinite(self.intensity) and self.intensity >= 0):
            raise InputError(f"a light's intensity must be a non-negative number, got {self.intensity!r}")

    @property
    def radiance(self) -> np.ndarray:
        return np.asarray(self.color, np.float64) * self.intensity


@dataclass(frozen=True)
class PointLight(Light):
    position: tuple = (0.0, 1.0, 0.0)
    #: (constant, linear, quadratic): attenuation = 1 / (c + l·d + q·d²), OpenGL's classic form.
    attenuation: tuple = (1.0, 0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "position", _vec3(self.position, "a point light's position"))
        object.__setattr__(self, "color", _rgb(self.color, "a light's color"))
        object.__setattr__(self, "attenuation", _attenuation(self.attenuation))
        self._check_intensity()


@dataclass(frozen=True)
class DirectionalLight(Light):
    #: The direction the light travels (from the light towards the scene).
    direction: tuple = (0.0, -1.0, 0.0)

    def __post_init__(self):
        d = np.asarray(_vec3(self.direction, "a directional light's direction"))
        n = np.linalg.norm(d)
        if n == 0:
            raise InputError("a directional light's direction must not be the zero vector")
        object.__setattr__(self, "direction", tuple(d / n))
        object.__setattr__(self, "color", _rgb(self.color, "a light's color"))
        self._check_intensity()


@dataclass(frozen=True)
class SpotLight(Light):
    position: tuple = (0.0, 1.0, 0.0)
    direction: tuple = (0.0, -1.0, 0.0)
    inner_angle: float = 20.0  # degrees from the axis: full intensity inside
    outer_angle: float = 30.0  # degrees: zero outside, smoothstep between
    attenuation: tuple = (1.0, 0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "position", _vec3(self.position, "a spot light's position"))
        d = np.asarray(_vec3(self.direction, "a spot light's direction"))
        if np.linalg.norm(d) == 0:
            raise InputError("a spot light's direction must not be the zero vector")
        object.__setattr__(self, "direction", tuple(d / np.linalg.norm(d)))
        object.__setattr__(self, "color", _rgb(self.color, "a light's color"))
        object.__setattr__(self, "attenuation", _attenuation(self.attenuation))
        self._check_intensity()
        # inner < outer strictly: smoothstep(low, high, x) is undefined in WGSL when low >= high.
        if not (_is_real(self.inner_angle) and _is_real(self.outer_angle) and 0 <= self.inner_angle < self.outer_angle < 90):
            raise InputError("a spot light needs 0 <= inner_angle < outer_angle < 90 degrees")


LIGHT_KIND = {DirectionalLight: 0, PointLight: 1, SpotLight: 2}
MAX_LIGHTS = 16
