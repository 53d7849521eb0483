"""Default views and lights for scenes that come without them (mesh files, CLI)."""

from __future__ import annotations

import math

import numpy as np

from .camera import Camera
from .lights import DirectionalLight, PointLight


def framing_camera(scene, fov_y: float = 40.0, direction=(0.45, 0.4, 1.0)) -> Camera:
    """A camera that sees the scene's whole bounding sphere from `direction` (towards the eye)."""
    lo, hi = scene.bounds()
    centre = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)
    dist = radius / math.sin(math.radians(fov_y / 2)) * 1.05
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    return Camera.look_at(tuple(centre + d * dist), tuple(centre), (0, 1, 0), fov_y=fov_y,
                          near=max(dist - radius * 1.5, dist * 1e-3), far=dist + radius * 2)


def add_default_lights(scene):
    """A key directional light from above-front and a dim point light near the camera side."""
    lo, hi = scene.bounds()
    centre = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)
    scene.add_light(DirectionalLight(direction=(-0.5, -1.0, -0.6), intensity=0.9))
    scene.add_light(PointLight(position=tuple(centre + np.array([0.6, 1.2, 1.5]) * radius * 2.5), intensity=0.4))
