"""Ambient occlusion and bent normals (Pharr & Green, GPU Gems 1 ch. 17; TECHNIQUES.md §5).

The offline half lives in `chiaroscuro.bake.ambient` (per-vertex accessibility and bent normals,
cosine-weighted, embree rays).  TECHNIQUE is this folder's record (render/registry.py): its stage, options, demo scene, card, bench row and
the bake's rays/s bench figure.
"""

from ... import math3d
from . import shading
from .options import OPTIONS, AmbientOcclusion  # noqa: F401
from ...reference import checks
from ...render.registry import Card, Technique
from ...bake.ambient import bench_bake
from ...scene.camera import Camera
from ...scene.demos import Demo
from ...scene.lights import DirectionalLight
from ...scene.material import Material
from ...scene.mesh import Mesh
from ...scene.scene import Scene


def ambient_scene() -> Scene:
    scene = Scene(background=(0.3, 0.32, 0.36), ambient=(0.35, 0.35, 0.38))
    wall = Material(diffuse=(0.8, 0.78, 0.74), ambient=(1, 1, 1), specular=(0.05, 0.05, 0.05))
    scene.add(Mesh.plane((6, 6), (24, 24), name="floor"), material=wall)
    scene.add(Mesh.plane((6, 4), (24, 16), name="back wall"), material=wall,
              transform=math3d.compose(math3d.translate((0, 2, -3)), math3d.rotate((1, 0, 0), 90)))
    scene.add(Mesh.plane((4, 6), (16, 24), name="side wall"), material=wall,
              transform=math3d.compose(math3d.translate((-3, 2, 0)), math3d.rotate((0, 0, 1), -90)))
    scene.add(Mesh.uv_sphere(0.8, 48, 24, name="sphere"), material=Material(diffuse=(0.75, 0.3, 0.25), ambient=(1, 1, 1)),
              transform=math3d.translate((-1.2, 0.8, -1.2)))
    scene.add(Mesh.torus_knot(name="knot"), material=Material(diffuse=(0.3, 0.5, 0.8), ambient=(1, 1, 1)),
              transform=math3d.compose(math3d.translate((1.3, 1.1, 0.6)), math3d.scale(0.7)))
    scene.add_light(DirectionalLight(direction=(-0.4, -1.0, -0.6), color=(1, 1, 1), intensity=0.6))
    scene.camera = Camera.look_at(eye=(4.5, 3.5, 5.5), target=(-0.5, 0.8, -0.5), fov_y=45.0, near=0.1, far=50.0)
    return scene


TECHNIQUE = Technique(
    "ambient",
    options=OPTIONS,
    stages=(shading.ambient_occlusion_stages,),
    slots=(shading.ACCESSIBILITY_SLOT,),
    cli_names={"ao": ("ambient occlusion: the ambient term × baked per-vertex accessibility (the scene's own bake, "
                      "else a 256-ray embree bake on first use)", {"ambient_occlusion": True})},
    cards=(Card("ambient-occlusion", "Ambient occlusion (baked accessibility)", "ambient", ("blinn-phong", "ao"),
                "Per-vertex cosine-weighted accessibility from 256 embree rays per vertex (both sides of open "
                "surfaces) scales the ambient term: "
                "creases, the sphere's contact and the knot's crossings darken.", check=checks.ACCESSIBILITY),),
    bench_rows=(("ambient", ("ao",)),),
    bench_figures=(lambda: bench_bake(ambient_scene()),),
    demos=(Demo("ambient", "a box-room corner (floor and two walls), a sphere on the floor and a torus knot: "
                           "contact creases for ambient occlusion (chiaroscuro.bake.ambient)", ambient_scene),),
)
