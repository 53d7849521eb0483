"""Built-in procedural demo scenes (no downloads), by name.

Each builder returns a Scene whose `camera` attribute is a good default view.
A technique's record (render/registry.py) lists its own Demo entries; the
lookup by name (`demo_scene`, `demo_scene_names`) reads every record.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .. import math3d
from .camera import Camera
from .lights import DirectionalLight, PointLight, SpotLight
from .material import Material
from .mesh import Mesh
from .scene import Scene


@dataclass(frozen=True)
class Demo:
    """A built-in scene a technique record offers: `build()` returns a fresh Scene with a good `camera`."""

    name: str
    description: str
    build: Callable


def checker_texture(size=256, squares=8, a=(0.85, 0.85, 0.85), b=(0.35, 0.35, 0.4)) -> np.ndarray:
    """A procedural checkerboard (float RGB in [0, 1])."""
    idx = (np.arange(size) * squares // size)
    mask = (idx[:, None] + idx[None, :]) % 2 == 0
    return np.where(mask[..., None], np.array(a), np.array(b)).astype(np.float32)


def _demo() -> Scene:
    scene = Scene(background=(0.02, 0.025, 0.04), ambient=(0.12, 0.12, 0.14))
    scene.add(Mesh.plane((12, 12), (40, 40), name="ground"),
              material=Material(diffuse=(1, 1, 1), texture=checker_texture(), specular=(0.05, 0.05, 0.05), shininess=16))
    scene.add(Mesh.torus_knot(2, 3, radius=0.9, tube=0.28, segments=768, sides=48, name="torus knot"),
              material=Material(diffuse=(0.85, 0.25, 0.15), specular=(0.6, 0.6, 0.6), shininess=64),
              transform=math3d.translate((0, 1.5, 0)))
    scene.add(Mesh.icosphere(5, 0.7, name="sphere"),
              material=Material(diffuse=(0.2, 0.45, 0.85), specular=(0.8, 0.8, 0.8), shininess=96),
              transform=math3d.translate((-2.6, 0.7, 1.2)))
    scene.add(Mesh.icosphere(4, 0.45, name="small sphere"),
              material=Material(diffuse=(0.95, 0.8, 0.2), specular=(0.5, 0.5, 0.5), shininess=48),
              transform=math3d.translate((2.4, 0.45, 1.6)))
    scene.add(Mesh.box((1, 1, 1), name="box"),
              material=Material(diffuse=(0.3, 0.75, 0.35), specular=(0.2, 0.2, 0.2), shininess=24),
              transform=math3d.compose(math3d.translate((2.6, 0.5, -1.4)), math3d.rotate((0, 1, 0), 30)))
    scene.add(Mesh.torus(0.6, 0.2, 96, 48, name="torus"),
              material=Material(diffuse=(0.7, 0.4, 0.8), specular=(0.5, 0.5, 0.5), shininess=64),
              transform=math3d.compose(math3d.translate((-2.4, 0.62, -1.6)), math3d.rotate((1, 0, 0), 70)))
    scene.add_light(DirectionalLight(direction=(-0.4, -1.0, -0.5), color=(1.0, 0.95, 0.85), intensity=0.8))
    scene.add_light(PointLight(position=(-3, 4, 3), color=(0.4, 0.6, 1.0), intensity=1.2, attenuation=(1, 0.05, 0.02)))
    scene.add_light(SpotLight(position=(3, 5, 3), direction=(-0.5, -1, -0.5), color=(1, 0.8, 0.6), intensity=1.5,
                              inner_angle=18, outer_angle=28))
    scene.camera = Camera.look_at(eye=(0, 3.4, 7.2), target=(0, 0.9, 0), fov_y=45.0, near=0.1, far=100.0)
    return scene


def peer_scene(sphere_subdivisions: int = 5, ground_divisions: int = 50) -> Scene:
    """The peer scene (about 51k triangles); the bench's triangle sweep refines or coarsens its spheres (the
    small one a level below) and its ground: (4, 25) 12.8k, (6, 100) 204k, (7, 316) 937k triangles."""
    scene = Scene(background=(0.1, 0.1, 0.12), ambient=(0.1, 0.1, 0.1))
    scene.add(Mesh.plane((10, 10), (ground_divisions, ground_divisions), name="ground"),
              material=Material(diffuse=(0.6, 0.6, 0.6)))
    sphere = Mesh.icosphere(sphere_subdivisions, 1.0, name="sphere")
    for x in (-1.6, 1.6):
        scene.add(sphere, material=Material(diffuse=(0.8, 0.3, 0.2), specular=(0.3, 0.3, 0.3), shininess=32),
                  transform=math3d.translate((x, 1, 0)))
    scene.add(Mesh.icosphere(sphere_subdivisions - 1, 0.6, name="small sphere"),
              material=Material(diffuse=(0.2, 0.4, 0.8), specular=(0.3, 0.3, 0.3), shininess=32),
              transform=math3d.translate((0, 0.6, 2.2)))
    cube = Mesh.box((0.8, 0.8, 0.8), name="cube")
    for x, z in ((-3, -2), (3, -2), (-3, 2.5), (3, 2.5)):
        scene.add(cube, material=Material(diffuse=(0.3, 0.7, 0.3)), transform=math3d.translate((x, 0.4, z)))
    scene.add_light(DirectionalLight(direction=(-5, -10, -5), color=(1, 1, 1), intensity=1.0))
    scene.camera = Camera.look_at(eye=(0, 5, 10), target=(0, 0.5, 0), fov_y=45.0, near=0.1, far=100.0)
    return scene


def _spheres() -> Scene:
    scene = Scene(background=(0, 0, 0), ambient=(0.05, 0.05, 0.05))
    scene.add(Mesh.plane((8, 8), (1, 1), name="ground"), material=Material(diffuse=(0.7, 0.7, 0.7)))
    scene.add(Mesh.icosphere(4, 1.0, name="sphere"),
              material=Material(diffuse=(0.8, 0.3, 0.2), specular=(0.5, 0.5, 0.5), shininess=32),
              transform=math3d.translate((0, 1, 0)))
    scene.add_light(PointLight(position=(2, 4, 3), color=(1, 1, 1), intensity=1.0))
    scene.camera = Camera.look_at(eye=(0, 1.5, 5), target=(0, 0.8, 0), fov_y=45.0, near=0.1, far=100.0)
    return scene


CORE_DEMOS = (
    Demo("demo", "a ground plane, a torus knot, spheres, a box and a torus under three lights (100k+ triangles)", _demo),
    Demo("peer", "the scene every peer renderer draws in the bench (about 51k triangles, one directional light)", peer_scene),
    Demo("spheres", "a sphere over a plane with one point light (small; used by tests and examples)", _spheres),
)
