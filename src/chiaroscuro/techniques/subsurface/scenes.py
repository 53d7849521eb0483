"""The subsurface demo scenes (procedural, no downloaded assets).

- "translucent": a wax candle, a marble pebble and a jade torus knot on a dark ground, lit from BEHIND by a
  spot light that shines towards the camera (so light passing through the solids shows on their near sides)
  and a weak fill from the front; each material brings its own tuned Wrap BRDF and depth-map Absorption.
- "translucent-opaque": the same objects and lights in plain Blinn-Phong materials of the same colours: the
  "regular" picture, and the scene the frame-wide `-t wrap`, `-t tinted-wrap` and `-t absorption` apply to.
- "head": the procedural head (head.py) in a skin material with its own tinted Wrap and texture-space
  diffusion, a warm key light from the front and a cool rim light from behind.
- "head-opaque": the same head and lights, plain Blinn-Phong skin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import math3d
from ...scene.camera import Camera
from ...scene.demos import Demo
from ...scene.lights import DirectionalLight, SpotLight
from ...scene.material import Material
from ...scene.mesh import Mesh
from ...scene.scene import Scene
from .absorption import Absorption
from .diffusion import TextureSpaceDiffusion
from .head import blob, head
from .wrap import SKIN_SCATTER, Wrap


@dataclass(frozen=True)
class Translucent:
    """A translucent material as its parts: the plain Blinn-Phong terms, and the subsurface choices it adds."""

    diffuse: tuple
    specular: tuple
    shininess: float
    wrap: Wrap
    subsurface: object

    def material(self, own: bool) -> Material:
        """The material with its own Wrap and subsurface choice (own=True), or the plain Blinn-Phong one."""
        extra = {"brdf": self.wrap, "subsurface": self.subsurface} if own else {}
        return Material(diffuse=self.diffuse, specular=self.specular, shininess=self.shininess, **extra)


# Lengths are in scene units (the candle is 1.1 tall); σ is per unit length, so exp(−σ·d) over the objects'
# 0.2–1 unit thicknesses spans "glows through" (wax's red) to "barely" (marble's blue).
WAX = Translucent(diffuse=(0.85, 0.62, 0.36), specular=(0.12, 0.12, 0.1), shininess=20.0,
                  wrap=Wrap(wrap=0.5, scatter_width=0.35, scatter_color=(0.75, 0.3, 0.08)),
                  subsurface=Absorption(sigma=(1.6, 3.0, 5.5), color=(0.9, 0.6, 0.3)))
MARBLE = Translucent(diffuse=(0.8, 0.79, 0.75), specular=(0.35, 0.35, 0.35), shininess=80.0,
                     wrap=Wrap(wrap=0.25, scatter_width=0.2, scatter_color=(0.3, 0.28, 0.25)),
                     subsurface=Absorption(sigma=(3.0, 3.4, 4.0), color=(0.6, 0.58, 0.54)))
JADE = Translucent(diffuse=(0.16, 0.48, 0.26), specular=(0.45, 0.45, 0.45), shininess=110.0,
                   wrap=Wrap(wrap=0.4, scatter_width=0.3, scatter_color=(0.08, 0.4, 0.15)),
                   subsurface=Absorption(sigma=(7.0, 1.8, 4.5), color=(0.25, 0.8, 0.4)))
#: Skin: Green's tinted wrap (wrap.SKIN_SCATTER around the terminator); the head is about 2
#: units tall, so the diffusion's default scale (0.01 units per mm of d'Eon's profile) is a life-size head, whose
#: widest Gaussian (2.7 mm) reaches about 18 texels of the 1024² light map: the charts are dilated by 16 (head.py
#: leaves 2 × 20 texels between them).
SKIN = Translucent(diffuse=(0.78, 0.54, 0.44), specular=(0.07, 0.07, 0.07), shininess=24.0,
                   wrap=Wrap(wrap=0.3, scatter_width=0.3, scatter_color=SKIN_SCATTER),
                   subsurface=TextureSpaceDiffusion(gutter=16))

#: The candle's profile, bottom centre to the top of its dome: (radius, height, outward normal's r and y);
#: the rim is listed twice, once facing down and once facing out, so the bottom edge stays sharp.
CANDLE_RADIUS, CANDLE_HEIGHT, DOME = 0.32, 0.85, 0.25


def candle(sections: int = 64, rings: int = 12, *, name: str = "candle") -> Mesh:
    """A closed candle about the y axis standing on y = 0: a flat bottom, straight sides and a dome of height
    DOME on top (a half-ellipse in profile); u goes round, v up the profile."""
    r, h = CANDLE_RADIUS, CANDLE_HEIGHT
    angles = np.linspace(0.0, np.pi / 2, rings + 1)
    # The dome's profile: (r cos a, h + DOME sin a), normal ∝ (cos a / r, sin a / DOME).
    dome_normal = np.stack([np.cos(angles) / r, np.sin(angles) / DOME], axis=1)
    dome_normal /= np.linalg.norm(dome_normal, axis=1, keepdims=True)
    profile = [(0.0, 0.0, 0.0, -1.0), (r, 0.0, 0.0, -1.0), (r, 0.0, 1.0, 0.0)]
    profile += [(r * np.cos(a), h + DOME * np.sin(a), nr, ny) for a, (nr, ny) in zip(angles, dome_normal)]
    profile[-1] = (0.0, h + DOME, 0.0, 1.0)  # the pole exactly on the axis
    profile = np.array(profile)
    lengths = np.linalg.norm(np.diff(profile[:, :2], axis=0), axis=1)
    v = np.concatenate([[0.0], np.cumsum(lengths)]) / lengths.sum()
    # Tables indexed modulo the period, so the seam's two columns are bit-identical.
    phi = 2 * np.pi * np.arange(sections) / sections
    k, j = np.meshgrid(np.arange(len(profile)), np.arange(sections + 1), indexing="ij")
    s, c = np.sin(phi)[j % sections], np.cos(phi)[j % sections]
    radius, y, nr, ny = (profile[k, q] for q in range(4))
    positions = np.stack([radius * s, y, radius * c], axis=-1).reshape(-1, 3) + 0.0
    normals = np.stack([nr * s, ny, nr * c], axis=-1).reshape(-1, 3)
    uvs = np.stack([j / sections, v[k]], axis=-1).reshape(-1, 2)
    # Quads between profile rows; those touching a pole or the doubled rim collapse and Mesh drops them.
    row = sections + 1
    a = (k[:-1, :-1] * row + j[:-1, :-1]).ravel()
    faces = np.concatenate([np.stack([a, a + 1, a + row + 1], 1), np.stack([a, a + row + 1, a + row], 1)])
    return Mesh(positions, faces, normals, uvs, name=name)


def translucent_scene(own: bool) -> Scene:
    """The wax, marble and jade objects lit from behind; `own`: each wears its Translucent material's own
    Wrap and Absorption, else plain Blinn-Phong."""
    scene = Scene(background=(0.015, 0.015, 0.02), ambient=(0.03, 0.03, 0.035))
    scene.add(Mesh.plane((10, 10), (20, 20), name="ground"),
              material=Material(diffuse=(0.07, 0.07, 0.08), specular=(0.05, 0.05, 0.05), shininess=16))
    scene.add(candle(), material=WAX.material(own), transform=math3d.translate((-1.35, 0.0, 0.0)), name="wax candle")
    scene.add(blob(0.5, name="marble pebble"), material=MARBLE.material(own), transform=math3d.translate((0.0, 0.42, 0.25)),
              name="marble pebble")
    knot = Mesh.torus_knot(2, 3, radius=0.34, tube=0.13, segments=384, sides=32, name="jade knot")
    scene.add(knot, material=JADE.material(own),
              transform=math3d.compose(math3d.translate((1.35, 0.68, 0.0)), math3d.rotate((1, 0, 0), 80)), name="jade knot")
    # The back light: above and behind the objects, aimed down past them towards the camera.
    scene.add_light(SpotLight(position=(0.3, 2.4, -3.2), direction=(-0.1, -0.55, 1.0), color=(1.0, 0.9, 0.75), intensity=1.3,
                              inner_angle=30, outer_angle=42))
    scene.add_light(DirectionalLight(direction=(0.4, -0.5, -1.0), color=(0.7, 0.8, 1.0), intensity=0.2))
    scene.camera = Camera.look_at(eye=(0.0, 1.5, 4.4), target=(0.0, 0.5, 0.0), fov_y=40.0, near=0.1, far=50.0)
    return scene


def head_scene(own: bool) -> Scene:
    """The procedural head in skin (its own tinted Wrap and texture-space diffusion when `own`), a key light
    from the front right and a rim light from behind on the left."""
    scene = Scene(background=(0.02, 0.02, 0.025), ambient=(0.04, 0.035, 0.035))
    scene.add(head(), material=SKIN.material(own), transform=math3d.translate((0.0, 1.0, 0.0)), name="head")
    scene.add_light(DirectionalLight(direction=(-0.55, -0.35, -0.75), color=(1.0, 0.93, 0.85), intensity=1.1))
    scene.add_light(DirectionalLight(direction=(0.7, -0.15, 0.7), color=(0.75, 0.85, 1.0), intensity=1.2))
    scene.camera = Camera.look_at(eye=(1.5, 1.35, 3.1), target=(0.0, 0.95, 0.0), fov_y=38.0, near=0.1, far=30.0)
    return scene


DEMOS = (
    Demo("translucent", "a wax candle, a marble pebble and a jade knot lit from behind, each with its own wrap "
                        "lighting and depth-map absorption", lambda: translucent_scene(own=True)),
    Demo("translucent-opaque", "the translucent scene's objects and lights in plain Blinn-Phong (the regular picture)",
         lambda: translucent_scene(own=False)),
    Demo("head", "a procedural head in skin: tinted wrap lighting and texture-space diffusion, a key and a rim light",
         lambda: head_scene(own=True)),
    Demo("head-opaque", "the procedural head and its lights in plain Blinn-Phong skin", lambda: head_scene(own=False)),
)

PART = {"demos": DEMOS}
