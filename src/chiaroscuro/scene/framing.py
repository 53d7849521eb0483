"""Default views and lights for scenes that come without them (mesh files, CLI)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from .camera import MAX_DISTANCE, Camera
from .lights import DirectionalLight, PointLight


def framing_camera(scene, fov_y: float = 40.0, direction=(0.45, 0.4, 1.0)) -> Camera:
    """A camera that sees the scene's whole bounding sphere from `direction` (towards the eye); its near/far
    follow the scene's bounds at render time (fit_to_scene), so what is added later is not clipped."""
    lo, hi = scene.bounds()
    centre = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)
    dist = radius / math.sin(math.radians(fov_y / 2)) * 1.05
    # The camera's far plane lies past the whole model: it must stay within a camera's range.
    if not (math.isfinite(dist) and np.all(np.isfinite(centre)) and np.abs(centre).max() + dist + 2 * radius <= MAX_DISTANCE):
        raise InputError(f"the scene is {2 * radius:.3g} units across (centred at {np.abs(centre).max():.3g}), more than a camera "
                         f"can frame (distances up to {MAX_DISTANCE:g}); scale the model down")
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    return Camera.look_at(tuple(centre + d * dist), tuple(centre), (0, 1, 0), fov_y=fov_y,
                          near=max(dist - radius * 1.5, dist * 1e-3), far=dist + radius * 2, fit_to_scene=True)


#: The ground's side in units of the model's largest extent: room for shadows of lights down to ~35° elevation.
GROUND_SCALE = 4.0
#: How far below the model's lowest point the ground lies, in units of its largest extent: a face resting
#: on the ground does not fight it for depth.
GROUND_GAP = 2e-3


def add_ground(scene, name: str = "ground"):
    """Add a square receiver plane (Mesh.plane) under the scene's current bounds: centred under them,
    GROUND_SCALE × their largest extent wide, GROUND_GAP × it below their lowest point.  Returns the object."""
    from .. import math3d
    from .material import Material
    from .mesh import Mesh

    lo, hi = scene.bounds()
    extent = max(float(np.max(hi - lo)), 1e-6)
    centre = (lo + hi) / 2
    side = GROUND_SCALE * extent
    return scene.add(Mesh.plane((side, side), (1, 1), name=name),
                     material=Material(diffuse=(0.6, 0.6, 0.6), specular=(0.05, 0.05, 0.05), shininess=8),
                     transform=math3d.translate((centre[0], lo[1] - GROUND_GAP * extent, centre[2])), name=name)


def add_default_lights(scene):
    """A key directional light from above-front and a dim point light near the camera side."""
    lo, hi = scene.bounds()
    centre = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)
    scene.add_light(DirectionalLight(direction=(-0.5, -1.0, -0.6), intensity=0.9))
    scene.add_light(PointLight(position=tuple(centre + np.array([0.6, 1.2, 1.5]) * radius * 2.5), intensity=0.4))
