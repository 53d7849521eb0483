"""The Lafortune demo scenes and gallery cards: one card per preset (scene/lafortune.py LAFORTUNE_PRESETS).

Each card shows the preset on uv spheres side by side under the procedural sky (techniques/environment):
left, lit by the lights only; middle, the same material with the environment's light too
(Material.environment_lighting = 1).  The lecture's lobe-orientation cases (all but the Phong lobe itself)
add, right, the plain Phong lobe under the same lights, so what the orientation changes shows against it.
The lights are chosen per case so that its property is visible:

    measured fits, phong-lobe, isotropic   a key light above left, in front
    off-specular                           a grazing light from the left: the peak slides towards the rim
    back-reflection                        a point light beside the camera: light comes back towards it
    anisotropic                            a key light; the spheres' uvs give the tangent frame (t round the
                                           pole, b along the meridians), so the highlight is drawn out

Every card is checked against numpy's Lafortune formula (reference/checks.lafortune) at embree hits.
"""

from __future__ import annotations

import numpy as np

from ... import math3d
from ...reference import checks
from ...render.registry import Card
from ...scene.camera import Camera
from ...scene.demos import Demo
from ...scene.lafortune import LAFORTUNE_PRESETS, Lafortune
from ...scene.lights import DirectionalLight, PointLight
from ...scene.material import Material
from ...scene.mesh import Mesh
from ...scene.scene import Scene
from ..environment.scenes import sky, sky_environment

RADIUS = 0.8
#: Sphere centres' spacing along x.
PITCH = 1.85
#: The measured fits, then the lecture's lobe-orientation cases (LAFORTUNE_PRESETS' order).
MEASURED = ("blue-paint", "clay", "felt", "primer", "brushed-metal")
ORIENTATIONS = ("phong-lobe", "isotropic", "off-specular", "back-reflection", "anisotropic")
EYE, TARGET = (0.0, 0.9, 5.6), (0.0, 0.0, 0.0)
#: What the light of each preset shows (the default: KEY_LIGHT).
KEY_LIGHT = ("key light above left", lambda: DirectionalLight(direction=(0.55, -0.6, -0.6), intensity=2.2))
LIGHTING = {
    "off-specular": ("a grazing light from the left, a little behind the spheres",
                     lambda: DirectionalLight(direction=(0.95, -0.2, 0.25), intensity=2.2)),
    "anisotropic": ("a light from the left at the spheres' height, so the lobe's long axis (b) is the one seen",
                    lambda: DirectionalLight(direction=(0.85, -0.08, -0.5), intensity=2.2)),
    "back-reflection": ("point light beside the camera", lambda: PointLight(position=(0.9, 1.5, 5.2), intensity=14.0,
                                                                            attenuation=(0.0, 0.0, 1.0))),
}


def lafortune_sphere(name: str) -> Mesh:
    """A uv sphere: its uvs give the tangent frame anisotropic lobes need (t round the y axis, b pole to pole)."""
    return Mesh.uv_sphere(RADIUS, 96, 48, name=name)


def spheres_of(preset: str) -> tuple:
    """(label, Material) per sphere, left to right."""
    brdf = Lafortune.preset(preset)
    shown = [(f"{preset}, lights", Material(diffuse=None, brdf=brdf)),
             (f"{preset}, lights + environment", Material(diffuse=None, brdf=brdf, environment_lighting=1.0))]
    if preset in ORIENTATIONS and preset != "phong-lobe":
        shown.append(("phong-lobe, lights (for comparison)", Material(diffuse=None, brdf=Lafortune.preset("phong-lobe"))))
    return tuple(shown)


def lafortune_scene(preset: str) -> Scene:
    """The preset's spheres in a row under the procedural sky and the preset's light (LIGHTING)."""
    scene = Scene(background=(0.5, 0.6, 0.8), ambient=(0.03, 0.03, 0.035))
    scene.environment = sky_environment()
    shown = spheres_of(preset)
    for k, (label, material) in enumerate(shown):
        x = (k - (len(shown) - 1) / 2) * PITCH
        scene.add(lafortune_sphere(label), material=material, transform=math3d.translate((x, 0.0, 0.0)), name=label)
    scene.add_light(LIGHTING.get(preset, KEY_LIGHT)[1]())
    # Every sphere in the frame at the gallery's 4:3 with a margin: the half-width the row needs, seen from EYE.
    half = (len(shown) - 1) / 2 * PITCH + RADIUS + 0.25
    fov_y = 2.0 * np.degrees(np.arctan(half / np.linalg.norm(np.subtract(EYE, TARGET)) / (4.0 / 3.0)))
    scene.camera = Camera.look_at(EYE, TARGET, fov_y=float(fov_y), near=0.5, far=40.0)
    return scene


def scene_name(preset: str) -> str:
    return f"lafortune-{preset}"


def _description(preset: str) -> str:
    what = LAFORTUNE_PRESETS[preset][2]
    shown = spheres_of(preset)
    order = ", ".join(f"{where}: {label}" for where, (label, _) in zip(("left", "middle" if len(shown) > 2 else "right", "right"), shown))
    return f"Lafortune preset {preset!r} — {what}. {LIGHTING.get(preset, KEY_LIGHT)[0].capitalize()}; {order}."


DEMOS = tuple(Demo(scene_name(p), f"Lafortune preset {p}: {LAFORTUNE_PRESETS[p][2]}, lit by lights and by the sky",
                   lambda p=p: lafortune_scene(p)) for p in MEASURED + ORIENTATIONS)

CARDS = tuple(Card(scene_name(p), f"Lafortune: {p}", scene_name(p), ("blinn-phong", "environment"), _description(p),
                   check=checks.lafortune(sky)) for p in MEASURED + ORIENTATIONS)
