"""The distance map's bench pair (`chiaroscuro bench`): one carved brick floor filling the frame, drawn with
cs.DistanceMapped at 16 iterations and, as the issue's baseline, plainly (the same mesh, vertex normals)."""

from __future__ import annotations

from ... import math3d
from ...scene.camera import Camera
from ...scene.demos import Demo
from ...scene.lights import DirectionalLight
from ...scene.material import DistanceMapped, Material
from ...scene.mesh import Mesh
from ...scene.scene import Scene
from . import height_fields

#: Iterations of the benched march (the issue's figure).
ITERATIONS = 16


def _floor(carved: bool) -> Scene:
    scene = Scene(background=(0.02, 0.025, 0.04), ambient=(0.1, 0.1, 0.12))
    surface = DistanceMapped(height_fields.bricks(256), depth=0.12, iterations=ITERATIONS) if carved else None
    material = Material(diffuse=(0.72, 0.36, 0.24), specular=(0.15, 0.15, 0.15), shininess=24,
                        **({"surface": surface} if carved else {}))
    scene.add(Mesh.plane((8.0, 8.0), name="brick floor"), material=material, transform=math3d.rotate((0, 1, 0), 20))
    scene.add_light(DirectionalLight(direction=(-0.8, -0.6, -0.3), color=(1.0, 0.95, 0.85), intensity=1.0))
    scene.camera = Camera.look_at((0.0, 2.0, 1.5), (0.0, 0.0, -0.4), fov_y=55.0)
    return scene


DEMOS = (
    Demo("distance-map-floor", f"a carved brick floor filling the view, distance-mapped ({ITERATIONS} iterations, "
                               "the bench of the distance map)", lambda: _floor(True)),
    Demo("distance-map-floor-plain", "the distance-map-floor mesh shaded plainly (the distance map's bench baseline)",
         lambda: _floor(False)),
)
BENCH_ROWS = (("distance-map-floor-plain", ("blinn-phong",)), ("distance-map-floor", ("blinn-phong",)))
