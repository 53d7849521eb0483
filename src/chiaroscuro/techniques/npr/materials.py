"""The "materials" demo scene: per-material BRDFs and per-term textures in one frame (no frame-wide style).

Three spheres, each choosing its own BRDF (Blinn-Phong, Toon(bands=4), Toon with a custom colour ramp), on a
ground whose diffuse colour, specular colour, shininess and emissive colour each follow a texture of their own.
"""

from __future__ import annotations

import numpy as np

from ... import math3d
from ...scene.camera import Camera
from ...scene.demos import Demo, checker_texture
from ...scene.lights import DirectionalLight, PointLight
from ...scene.material import Material, Toon
from ...scene.mesh import Mesh
from ...scene.scene import Scene

#: The custom toon ramp of the right-hand sphere: shadow violet, two warm mid tones, a pale highlight band.
WARM_RAMP = ((0.25, 0.15, 0.4), (0.75, 0.35, 0.25), (0.95, 0.65, 0.3), (1.0, 0.95, 0.8))


def ground_textures(size: int = 64) -> dict:
    """The ground's per-term textures (float RGB in [0, 1]): glossy stripes across a checker, the shininess
    rising from left to right, and a grid of small glowing squares."""
    i, j = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
    stripes = np.where((j // 4) % 2 == 0, 1.0, 0.05)
    glow = ((i % 16 >= 6) & (i % 16 < 10) & (j % 16 >= 6) & (j % 16 < 10)).astype(np.float32)
    return dict(
        texture=checker_texture(size, 8),
        specular_texture=np.repeat(stripes[..., None], 3, axis=2),
        shininess_texture=np.repeat((0.15 + 0.85 * j / (size - 1))[..., None], 3, axis=2),
        emissive_texture=np.repeat(glow[..., None], 3, axis=2),
    )


def materials_scene() -> Scene:
    scene = Scene(background=(0.05, 0.05, 0.07), ambient=(0.12, 0.12, 0.14))
    scene.add(Mesh.plane((8, 8), (1, 1), name="ground"),
              material=Material(diffuse=(0.7, 0.7, 0.7), specular=(1.0, 1.0, 1.0), shininess=24, emissive=(1.0, 0.55, 0.15),
                                **ground_textures()))
    spheres = (("blinn-phong sphere", (0.85, 0.25, 0.15), None),
               ("toon sphere", (0.2, 0.45, 0.9), Toon(bands=4)),
               ("toon ramp sphere", (0.7, 0.7, 0.7), Toon(ramp=WARM_RAMP, highlight=0.6)))
    for k, (name, colour, brdf) in enumerate(spheres):
        scene.add(Mesh.icosphere(4, 0.9, name=name),
                  material=Material(diffuse=colour, specular=(0.6, 0.6, 0.6), shininess=40, brdf=brdf),
                  transform=math3d.translate((2.2 * (k - 1), 0.9, 0)))
    scene.add_light(DirectionalLight(direction=(-0.4, -1.0, -0.5), color=(1.0, 0.97, 0.92), intensity=0.9))
    # Seen mirrored in the ground from the camera: the specular stripes and the shininess ramp show in its highlight.
    scene.add_light(PointLight(position=(1.1, 1.6, 0.2), color=(0.9, 0.95, 1.0), intensity=1.2, attenuation=(1.0, 0.0, 0.05)))
    scene.camera = Camera.look_at(eye=(0, 3.2, 6.5), target=(0, 0.5, 0), fov_y=45.0, near=0.1, far=100.0)
    return scene


#: The npr record's "materials" demo (techniques/npr/__init__.py).
DEMO = Demo("materials", "per-material BRDFs (Blinn-Phong, toon bands, a custom toon ramp) on a ground with per-term "
                         "textures (diffuse, specular, shininess, emissive)", materials_scene)
