"""The function tables' demo scenes, gallery cards and bench figures.

The white furnace (a constant environment L ≡ 1, no lights, no ambient; environment_lighting = 1): a
Lafortune sphere then shows its directional albedo a(wo) = ρd + Σ ρs·W(wo) at every pixel, so the lobe
table's frame can be checked pixel by pixel against numpy quadrature (reference/lobe_integral.py), and the
analytic weights' error (their lobes dipping below the horizon) shows as a brighter or darker rim.
"""

from __future__ import annotations

import numpy as np

from ...scene.camera import Camera
from ...scene.lafortune import Lafortune
from ...scene.material import Material
from ...scene.mesh import Mesh
from ...scene.scene import Scene
from ..environment.cubemap import Environment

#: The sphere's distance from the camera and the camera's field of view (the sphere fills ~2/3 of the frame).
FURNACE_EYE = (0.0, 0.0, 4.0)
FURNACE_FOV = 40.0


def furnace_camera() -> Camera:
    return Camera.look_at(FURNACE_EYE, (0.0, 0.0, 0.0), fov_y=FURNACE_FOV, near=0.5, far=50.0)


def furnace_sphere(brdf: Lafortune, surface=None) -> Scene:
    """One unit sphere at the origin with the Lafortune BRDF `brdf` (its own ρd) in a white furnace; a
    uv sphere (its tangent frame: u round the y axis) where the lobes are anisotropic, else an icosphere."""
    scene = Scene(background=(0.0, 0.0, 0.0), ambient=(0.0, 0.0, 0.0))
    scene.environment = Environment.constant((1.0, 1.0, 1.0), 16)
    mesh = Mesh.uv_sphere(1.0, 128, 64) if brdf.needs_tangent_frame else Mesh.icosphere(5, 1.0)
    extra = {} if surface is None else {"surface": surface}
    scene.add(mesh, material=Material(brdf=brdf, environment_lighting=1.0, **extra), name="sphere")
    scene.camera = furnace_camera()
    return scene


def sphere_local_directions(camera: Camera, width: int, height: int):
    """The analytic hits of the unit sphere at the origin: (mask H×W, wo H×W×3 in the local frame (t, n, b)
    with t = +u of Mesh.uv_sphere, the horizontal tangent), for the oracle."""
    origins, rays = camera.pixel_rays(width, height)
    b = np.sum(origins * rays, -1)
    disc = b * b - (np.sum(origins * origins, -1) - 1.0)
    hit = disc > 0
    n = origins + (-b - np.sqrt(np.maximum(disc, 0)))[..., None] * rays
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    t = np.cross(np.array([0.0, 1.0, 0.0]), n)
    t /= np.maximum(np.linalg.norm(t, axis=-1, keepdims=True), 1e-12)
    bitangent = np.cross(n, t)
    wo = -rays
    return hit, np.stack([np.sum(wo * t, -1), np.sum(wo * n, -1), np.sum(wo * bitangent, -1)], -1)


def furnace_errors(brdf: Lafortune, size: int = 96, samples: int = 120, seed: int = 0, renderer=None) -> np.ndarray:
    """|frame / oracle − 1| per channel at `samples` inner pixels of the furnace sphere (size² frame): the
    frame's directional albedo against numpy quadrature at each pixel's analytic wo (one-pixel silhouette
    band left out: the mesh's outline is not the analytic sphere's)."""
    from scipy import ndimage

    from ...reference.lobe_integral import directional_albedo
    from ...render import Recipe, Renderer

    scene = furnace_sphere(brdf)
    renderer = renderer or Renderer(size, size)
    frame = renderer.render(scene, scene.camera, Recipe(color_format="rgba32float"))
    hit, wo = sphere_local_directions(scene.camera, size, size)
    inner = ndimage.binary_erosion(hit & (frame.aov("object_id") >= 0), iterations=1)
    rows, cols = np.nonzero(inner)
    pick = np.random.default_rng(seed).choice(len(rows), size=min(samples, len(rows)), replace=False)
    rows, cols = rows[pick], cols[pick]
    return np.abs(frame.color[rows, cols, :3] / directional_albedo(brdf, wo[rows, cols]) - 1)


# -- the gallery's scenes -----------------------------------------------------------------------------------
#: The published three-lobe fits, left to right.
THREE_LOBE_FITS = ("blue-paint", "clay", "primer", "brushed-metal")


def _row_of_spheres(scene: Scene, weights: str, y: float, environment_lighting: float = 1.0):
    from ... import math3d

    for k, name in enumerate(THREE_LOBE_FITS):
        scene.add(Mesh.icosphere(4, 1.0), material=Material(brdf=Lafortune.preset(name, environment_weights=weights),
                                                             environment_lighting=environment_lighting),
                  transform=math3d.translate((2.25 * (k - 1.5), y, 0.0)), name=f"{name} ({weights})")


def furnace_rows() -> Scene:
    """The white furnace (L ≡ 1) of the three-lobe fits: top row weighted analytically, bottom row by the
    lobe table; each sphere shows its directional albedo."""
    scene = Scene(background=(1.0, 1.0, 1.0), ambient=(0.0, 0.0, 0.0))
    scene.environment = Environment.constant((1.0, 1.0, 1.0), 16)
    _row_of_spheres(scene, "analytic", 1.15)
    _row_of_spheres(scene, "table", -1.15)
    scene.camera = Camera.look_at((0.0, 0.0, 13.0), (0.0, 0.0, 0.0), fov_y=32.0, near=1.0, far=50.0)
    return scene


def sky_spheres(weights: str) -> Scene:
    """The bench scene: the three-lobe fits lit by the procedural sky alone (no lights), `weights` "table" or
    "analytic"; a row across a 4:3 frame."""
    from ..environment.scenes import sky_environment

    scene = Scene(background=(0.5, 0.6, 0.8), ambient=(0.0, 0.0, 0.0))
    scene.environment = sky_environment()
    _row_of_spheres(scene, weights, 0.0)
    scene.camera = Camera.look_at((0.0, 1.6, 11.5), (0.0, 0.0, 0.0), fov_y=34.0, near=0.5, far=50.0)
    return scene
