"""Non-photorealistic rendering (the lecture's NPR slides): toon shading (Recipe(shading="toon")),
Sobel edges on depth and normals (Recipe(npr_edges=True), POST), silhouette contours as screen-space
quads (Recipe(contours=True), OVERLAY), pen-and-ink hatching through tonal art maps (the tone slot:
Material(tone=Hatching()) or Recipe(Hatching())).  Techniques "toon", "edges", "contours", "hatching",
"hatching-screen" for the CLI's -t; options objects Edges, Contours, Hatching.  TECHNIQUE is this folder's record (render/registry.py)."""

from ... import math3d
from ...reference import checks
from ...render.registry import Card, Technique
from ...scene.camera import Camera
from ...scene.demos import Demo
from ...scene.lights import DirectionalLight
from ...scene.material import Material
from ...scene.mesh import Mesh
from ...scene.scene import Scene
from . import contours, edges, hatching, materials, toon
from .hatching import Hatching  # noqa: F401
from .options import OPTIONS, Contours, Edges  # noqa: F401


def hatching_scene() -> Scene:
    """Objects with uvs (texture-space strokes follow them) on a ground, one low sun casting long shadows."""
    scene = Scene(background=(1.0, 1.0, 1.0), ambient=(0.12, 0.12, 0.12))
    scene.add(Mesh.plane((10, 10), (1, 1), name="ground"), material=Material(diffuse=(0.85, 0.85, 0.85)))
    scene.add(Mesh.uv_sphere(1.0, 48, 24, name="sphere"), material=Material(diffuse=(0.9, 0.9, 0.9)),
              transform=math3d.translate((-1.3, 1.0, 0.2)))
    scene.add(Mesh.torus(name="torus"), material=Material(diffuse=(0.9, 0.9, 0.9)),
              transform=math3d.translate((1.4, 0.45, 0.6)))
    scene.add(Mesh.box((1.0, 1.6, 1.0), name="box"), material=Material(diffuse=(0.9, 0.9, 0.9)),
              transform=math3d.translate((0.6, 0.8, -1.6)))
    scene.add_light(DirectionalLight(direction=(-0.7, -0.8, -0.45), color=(1, 1, 1), intensity=1.0))
    scene.camera = Camera.look_at(eye=(0.5, 3.2, 6.2), target=(0, 0.6, 0), fov_y=45.0, near=0.1, far=100.0)
    return scene


def npr_scene() -> Scene:
    scene = Scene(background=(0.95, 0.95, 0.9), ambient=(0.15, 0.15, 0.15))
    scene.add(Mesh.plane((8, 8), (1, 1), name="ground"), material=Material(diffuse=(0.8, 0.8, 0.75)))
    scene.add(Mesh.icosphere(3, 1.0, name="sphere"), material=Material(diffuse=(0.9, 0.35, 0.2), specular=(0.6, 0.6, 0.6), shininess=40),
              transform=math3d.translate((-1.2, 1.0, 0)))
    scene.add(Mesh.box((1.2, 1.2, 1.2), name="box"), material=Material(diffuse=(0.2, 0.5, 0.9)),
              transform=math3d.translate((1.3, 0.6, -0.3)))
    scene.add_light(DirectionalLight(direction=(-0.5, -1.0, -0.4), color=(1, 1, 1), intensity=1.0))
    scene.camera = Camera.look_at(eye=(0, 2.5, 6), target=(0, 0.7, 0), fov_y=45.0, near=0.1, far=100.0)
    return scene


TECHNIQUE = Technique(
    "npr",
    options=OPTIONS,
    stages=(contours.contour_stages, edges.edge_stages, toon.toon_stages, hatching.hatching_stages),
    slots=(toon.TOON_SLOT, toon.TOON_MATERIAL_SLOT, hatching.HATCHING_SLOT, hatching.HATCHING_MATERIAL_SLOT),
    cli_names={
        "toon": ("toon shading: N·L quantised into 3 flat bands and a hard highlight (shadows multiply in)", {"shading": "toon"}),
        "edges": ("Sobel edges on linear depth and normals, darkening the image (post-process)", {"npr_edges": True}),
        "contours": ("silhouette contours: front/back-face edges as 2-pixel screen-space quads", {"contours": True}),
        "hatching": ("pen-and-ink hatching: 1 − luminance as ink strokes of a tonal art map on the surface (uvs)",
                     {"options": (Hatching(),)}),
        "hatching-screen": ("pen-and-ink hatching with the strokes fixed to the screen (any mesh)",
                            {"options": (Hatching(space="screen"),)}),
    },
    cards=(
        Card("toon", "Toon shading", "npr", ("toon",), "N·L quantised into 3 flat bands plus a hard highlight.", check=checks.TOON),
        Card("edges", "Sobel edges (depth + normals)", "npr", ("blinn-phong", "edges"),
             "Sobel gradient of linear view depth and normals, thresholded, darkening the image.", check=checks.SOBEL_EDGES),
        Card("contours", "Silhouette contours", "npr", ("blinn-phong", "contours"),
             "Edges between front- and back-facing triangles, drawn as 2-pixel screen-space quads.", check=checks.CONTOURS),
        Card("materials", "Per-material BRDFs and per-term textures", "materials", ("blinn-phong",),
             "Blinn-Phong, toon bands and a custom toon ramp side by side; the ground's specular, shininess and glow from "
             "textures.", check=checks.MATERIALS),
        Card("cartoon", "Cartoon: toon + edges + contours", "npr", ("toon", "edges", "contours"),
             "Toon bands with Sobel edges and silhouette contours.", check=checks.CARTOON),
        Card("hatching-contours", "Pen and ink: hatching + contours", "hatching", ("shadow-map", "hatching", "contours"),
             "Ink strokes of a tonal art map on each surface, as dense as the shading is dark (shadows included), "
             "outlined by silhouette contours.", check=checks.HATCHING),
        Card("hatching-edges", "Pen and ink: hatching + Sobel edges", "hatching", ("shadow-map", "hatching", "edges"),
             "The same strokes outlined by Sobel edges on depth and normals (creases too, not only silhouettes).",
             check=checks.HATCHING),
    ),
    bench_rows=(
        ("npr", ("toon",)),
        ("npr", ("blinn-phong", "edges")),
        ("npr", ("blinn-phong", "contours")),
        ("npr", ("toon", "edges", "contours")),
        ("hatching", ("blinn-phong",)),
        ("hatching", ("blinn-phong", "hatching")),
        ("hatching", ("blinn-phong", "hatching-screen")),
    ),
    demos=(Demo("hatching", "pen and ink: a sphere, a torus and a box with uvs on a ground, one low sun",
                hatching_scene),
           Demo("npr", "non-photorealistic rendering: a sphere and a box on a ground plane, one sun", npr_scene),
           materials.DEMO),
)
