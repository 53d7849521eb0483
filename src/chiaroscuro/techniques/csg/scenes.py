"""CSG demo scenes, named techniques, gallery cards and bench rows.

The models are the OpenCSG/OpenSCAD test models of
`benchmarks/peers/opencsg/` (same tessellation, `$fn` as in the .scad files),
built with the Python API; OpenSCAD's z-up is turned to y-up.
"""

from __future__ import annotations

import numpy as np

from ... import math3d
from ...reference import checks
from ...render.registry import Card
from ...scene.camera import Camera
from ...scene.demos import Demo
from ...scene.lights import DirectionalLight, PointLight
from ...scene.material import Material
from ...scene.mesh import Mesh
from ...scene.scene import Scene
from . import tree as csg

GOLD = Material(diffuse=(0.9, 0.62, 0.15), specular=(0.5, 0.5, 0.4), shininess=48)
GREEN = Material(diffuse=(0.35, 0.7, 0.25), specular=(0.3, 0.3, 0.3), shininess=32)
BLUE = Material(diffuse=(0.2, 0.4, 0.85), specular=(0.4, 0.4, 0.4), shininess=48)
RED = Material(diffuse=(0.8, 0.2, 0.15), specular=(0.4, 0.4, 0.4), shininess=48)
Z_UP = math3d.rotate((1, 0, 0), -90.0)


def csg_logo(fn: int = 48):
    """(cube(2) ∩ sphere(1.35)) − three orthogonal cylinders r = 0.6 (csg_logo.scad)."""
    body = csg.box(2, material=GOLD) & csg.sphere(1.35, fn, material=BLUE)
    cyl = csg.cylinder(3, 0.6, segments=fn, material=GREEN)
    return (body - cyl - cyl.transformed(math3d.rotate((1, 0, 0), 90)) - cyl.transformed(math3d.rotate((0, 1, 0), 90)))._named("csg logo", None)


def cube_minus_spheres(fn: int = 32, radius: float = 0.7):
    """cube(2) minus 8 spheres at its corners (cube_minus_8_spheres.scad)."""
    ball = csg.sphere(radius, fn, material=GREEN)  # one mesh, placed 8 times (shared vertex buffers)
    holes = [ball.transformed(math3d.translate((x, y, z))) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    return csg.Difference(csg.box(2, material=GOLD), *holes, name="cube minus 8 spheres")


def grid_27(fn: int = 20, radius: float = 0.58):
    """cube(2) minus 27 spheres on a unit lattice (grid3d_27.scad, OpenCSG's "3D-Grid")."""
    ball = csg.sphere(radius, fn, material=RED)
    holes = [ball.transformed(math3d.translate((x, y, z))) for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1)]
    return csg.Difference(csg.box(2, material=GOLD), *holes, name="grid of 27")


def box_minus_torus():
    """A non-convex subtraction (convexity 2): Goldfeather peels the torus into two layers."""
    torus = csg.solid(Mesh.torus(0.75, 0.3, 48, 24, name="torus"), material=RED)
    return (csg.box(1.6, material=BLUE) - torus.transformed(math3d.rotate((1, 0, 0), 90)))._named("box minus torus", None)


def _lights(scene):
    scene.add_light(DirectionalLight(direction=(-0.4, -1.0, -0.6), intensity=0.85))
    scene.add_light(PointLight(position=(3, 4, 5), intensity=0.5, attenuation=(1, 0.02, 0.01)))


def _single(node) -> Scene:
    scene = Scene(background=(1.0, 1.0, 1.0), ambient=(0.15, 0.15, 0.15))
    scene.add(node, material=GOLD, transform=Z_UP, name=node.name or "csg")
    # One directional light, like the OpenCSG harness's GL_LIGHT0 at (0.5, 1, 1, 0).
    scene.add_light(DirectionalLight(direction=(-0.5, -1.0, -1.0), intensity=1.0))
    # The OpenCSG harness's view: gluPerspective(40, 1, 0.5, 20), gluLookAt(3, 2.5, 4.5).
    scene.camera = Camera.look_at((3.0, 2.5, 4.5), (0, 0, 0), fov_y=40.0, near=0.5, far=20.0)
    return scene


def _csg_demo() -> Scene:
    scene = Scene(background=(0.03, 0.035, 0.05), ambient=(0.14, 0.14, 0.16))
    scene.add(Mesh.plane((14, 10), (1, 1), name="ground"), material=Material(diffuse=(0.55, 0.55, 0.58)))
    scene.add(csg_logo(), transform=math3d.compose(math3d.translate((-3.3, 1.0, 0.4)), Z_UP), name="csg logo")
    scene.add(cube_minus_spheres(), transform=math3d.compose(math3d.translate((-0.9, 1.0, -0.6)), Z_UP), name="cube minus 8 spheres")
    scene.add(grid_27(), transform=math3d.compose(math3d.translate((1.6, 1.0, 0.4)), Z_UP), name="grid of 27")
    scene.add(box_minus_torus(), transform=math3d.translate((3.9, 0.8, -0.8)), name="box minus torus")
    _lights(scene)
    scene.camera = Camera.look_at((0.4, 5.2, 10.4), (0.3, 0.8, 0), fov_y=45.0, near=0.5, far=60.0)
    return scene


def _logo() -> Scene:
    return _single(csg_logo())


def _spheres() -> Scene:
    return _single(cube_minus_spheres())


def _grid() -> Scene:
    return _single(grid_27())


# What this module adds to the csg record (techniques/csg/__init__.py).
DEMOS = (
    Demo("csg", "image-space CSG: the CSG logo, a cube minus 8 spheres, a grid of 27 subtractions and a box minus a torus, "
                "on a ground plane", _csg_demo),
    Demo("csg-logo", "the CSG logo alone, (cube ∩ sphere) − 3 cylinders, in the OpenCSG benchmark's view", _logo),
    Demo("csg-spheres", "a cube minus 8 spheres, in the OpenCSG benchmark's view", _spheres),
    Demo("csg-grid", "a cube minus 27 spheres on a lattice (OpenCSG's 3D grid), in the OpenCSG benchmark's view", _grid),
)
CLI_NAMES = {
    "csg-scs": ("image-space CSG by SCS (convex primitives; others fall back to Goldfeather per object)", {"csg": "scs"}),
    "csg-goldfeather": ("image-space CSG by Goldfeather's algorithm (any closed primitives)", {"csg": "goldfeather"}),
    "csg-auto": ("image-space CSG: per product SCS or Goldfeather, whichever bounded plan draws less", {"csg": "auto"}),
}

CARDS = (
    Card("csg-auto", "CSG: SCS + Goldfeather (auto)", "csg", ("blinn-phong", "csg-auto"),
         "Image-space CSG composited with an ordinary ground plane; SCS for the convex models, Goldfeather for the box minus a torus.", check=checks.CSG_DEPTH),
    Card("csg-goldfeather", "CSG: Goldfeather", "csg-logo", ("blinn-phong", "csg-goldfeather"),
         "The CSG logo by Goldfeather's algorithm: candidate faces, signed stencil counts, z-test merge.", check=checks.CSG_DEPTH),
    Card("csg-scs", "CSG: SCS", "csg-grid", ("blinn-phong", "csg-scs"),
         "A cube minus 27 spheres by SCS: linear intersection, a short overlap-graph subtraction sequence, clipping.", check=checks.CSG_DEPTH),
    Card("csg-shadow-map", "CSG with shadow maps", "csg", ("blinn-phong", "csg-auto", "shadow-map"),
         "The same CSG models casting shadow-map shadows through their holes: the light pass draws each "
         "tree's exact solid (manifold3d, computed once per edit); the camera view still never computes it.", check=checks.visibility(csg=True)),
    Card("csg-depth-complexity", "CSG: depth complexity", "csg-grid", ("blinn-phong", "csg-scs"),
         "Frame.aov('csg_depth_complexity'): primitive faces under each pixel (black 0, white the maximum).",
         "csg_depth_complexity", check=checks.CSG_DEPTH),
)


def depth_complexity_picture(frame) -> np.ndarray:
    """Frame.aov("csg_depth_complexity") as a heat ramp: black = no face, white = the most faces."""
    count = np.asarray(frame.aov("csg_depth_complexity"), np.float64)
    t = count / max(float(count.max()), 1.0)
    return np.stack([np.clip(2 * t, 0, 1), np.clip(2 * t - 0.5, 0, 1), np.clip(3 * t - 2, 0, 1) + 0.15 * (count == 0)], -1)


DEBUG_VIEWS = {"csg_depth_complexity": depth_complexity_picture}

BENCH_ROWS = (
    ("csg-spheres", ("csg-scs",)),
    ("csg-spheres", ("csg-goldfeather",)),
    ("csg-logo", ("csg-scs",)),
    ("csg-grid", ("csg-scs",)),
    ("csg", ("csg-auto",)),
    ("csg", ("csg-auto", "shadow-map")),
)
