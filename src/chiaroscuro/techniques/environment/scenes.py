"""The "environment" demo scene, its gallery cards and bench rows."""

from __future__ import annotations

import numpy as np

from ... import math3d
from ...reference import checks
from ...render.registry import Card
from ...scene.camera import Camera
from ...scene.demos import Demo
from ...scene.lights import DirectionalLight
from ...scene.material import Material
from ...scene.mesh import Mesh
from ...scene.scene import Scene
from .cubemap import Environment

SUN = np.array([0.35, 0.6, -0.72]) / np.linalg.norm([0.35, 0.6, -0.72])


def sky(d: np.ndarray) -> np.ndarray:
    """A procedural sky (linear radiance): blue zenith to pale horizon, a warm sun, a dark-brown ground."""
    y = d[..., 1:2]
    zenith, horizon, ground = np.array([0.18, 0.35, 0.85]), np.array([0.85, 0.9, 1.0]), np.array([0.25, 0.2, 0.15])
    up = np.clip(y, 0, 1) ** 0.5
    c = np.where(y >= 0, horizon * (1 - up) + zenith * up, ground + (horizon - ground) * np.exp(8 * np.minimum(y, 0)))
    sun = np.maximum(d @ SUN, 0.0)[..., None]
    return (c + np.array([12.0, 10.0, 7.0]) * sun ** 800 + 0.3 * sun ** 8).astype(np.float32)


_SKY: list = []


def sky_environment() -> Environment:
    """The demo's sky, built once per process (its convolutions are cached on it)."""
    if not _SKY:
        _SKY.append(Environment.from_function(sky, 128, name="procedural sky"))
    return _SKY[0]


def environment_demo() -> Scene:
    scene = Scene(background=(0.5, 0.6, 0.8), ambient=(0.0, 0.0, 0.0))
    scene.environment = sky_environment()
    scene.add(Mesh.plane((12, 12), (1, 1), name="ground"),
              material=Material(diffuse=(0.45, 0.42, 0.38), environment_lighting=1.0))
    scene.add(Mesh.icosphere(4, 0.9), material=Material(diffuse=(0, 0, 0), reflectivity=0.95, dynamic_environment=True),
              transform=math3d.translate((-2.1, 0.9, 0)), name="mirror sphere")
    # Glass: the exact dielectric Fresnel splits all the light between the mirror and the refracted view
    scene.add(Mesh.icosphere(4, 0.9), material=Material(diffuse=(0, 0, 0), transmission=1.0, ior=(1.50, 1.53, 1.56),
                                                         fresnel="exact"),
              transform=math3d.translate((0.0, 0.9, 0)), name="glass sphere")
    scene.add(Mesh.icosphere(4, 0.9), material=Material(diffuse=(0.8, 0.3, 0.25), specular=(0.3, 0.3, 0.3), shininess=64,
                                                         environment_lighting=1.0),
              transform=math3d.translate((2.1, 0.9, 0)), name="diffuse sphere")
    scene.add_light(DirectionalLight(direction=tuple(-SUN), intensity=1.0))
    scene.camera = Camera.look_at((0.0, 2.0, 6.5), (0.0, 0.8, 0.0), fov_y=45.0, near=0.3, far=50.0)
    return scene


def toon_environment_demo() -> Scene:
    """Lit spheres whose banded toon colour shows, each also reflecting or refracting the sky."""
    scene = Scene(background=(0.5, 0.6, 0.8), ambient=(0.2, 0.2, 0.22))
    scene.environment = sky_environment()
    scene.add(Mesh.plane((12, 12), (1, 1), name="ground"), material=Material(diffuse=(0.55, 0.52, 0.48)))
    scene.add(Mesh.icosphere(4, 0.9), material=Material(diffuse=(0.85, 0.25, 0.2), specular=(0.6, 0.6, 0.6), shininess=40,
                                                         reflectivity=0.3),
              transform=math3d.translate((-1.1, 0.9, 0)), name="red mirror-coated sphere")
    scene.add(Mesh.icosphere(4, 0.9), material=Material(diffuse=(0.2, 0.45, 0.85), specular=(0.6, 0.6, 0.6), shininess=40,
                                                         transmission=0.6, ior=1.5, fresnel="exact"),
              transform=math3d.translate((1.1, 0.9, 0)), name="blue glass sphere (Fresnel)")
    scene.add_light(DirectionalLight(direction=(-0.5, -1.0, -0.6), intensity=1.0))
    scene.camera = Camera.look_at((0.0, 2.2, 5.5), (0.0, 0.7, 0.0), fov_y=45.0, near=0.3, far=50.0)
    return scene


CARDS = (Card("environment", "Environment maps: mirror, glass, irradiance", "environment", ("blinn-phong", "environment"),
               "A cube-map sky as background; mirror reflect() of a cube re-rendered each frame from the sphere's centre, Snell refract() with three iors (dispersion) weighted by the exact dielectric Fresnel, and "
               "diffuse / glossy light from the cosine-convolved and cos^h-prefiltered maps.", check=checks.environment(sky)),
         Card("toon-environment", "Toon + environment maps", "toon-environment", ("toon", "environment"),
              "The toon BRDF (3 bands, hard highlight) composed with the environment slot: the red sphere's bands "
              "under a 30 % mirror coat, the blue one's under refraction weighted by the exact dielectric Fresnel (composable shading).",
              check=checks.environment(sky)))

BENCH_ROWS = (
    ("environment", ("blinn-phong", "no-environment")),
    ("environment", ("blinn-phong", "environment")),
    ("toon-environment", ("toon", "environment")),
    ("environment", ("ao", "environment")),
)
DEMOS = (Demo("environment", "environment maps: a dynamic-cube-map mirror, a glass (dispersive) and a diffuse + glossy sphere "
                             "under a procedural sky", environment_demo),
         Demo("toon-environment", "two lit spheres under the procedural sky, one mirror-coated, one Fresnel glass: "
                                  "toon bands with reflection and refraction", toon_environment_demo))
