"""Accumulation-buffer multi-pass effects (TECHNIQUES.md §14): antialiasing by jittered sub-frames, depth of
field by lens samples (accFrustum), motion blur by stratified shutter times.  TECHNIQUE is this folder's record
(render/registry.py): its frame driver, options object (Accumulation), CLI names, demo scene, cards and bench rows."""

from ... import math3d
from ...reference import checks
from ...render.registry import Card, Technique
from ...scene.camera import Camera
from ...scene.demos import Demo
from ...scene.lights import DirectionalLight, PointLight
from ...scene.material import Material
from ...scene.mesh import Mesh
from ...scene.scene import Scene
from . import accumulate, figures  # noqa: F401
from .options import OPTIONS, Accumulation  # noqa: F401


def multipass_scene() -> Scene:
    scene = Scene(background=(0.04, 0.045, 0.06), ambient=(0.12, 0.12, 0.14))
    scene.add(Mesh.plane((30, 30), (1, 1), name="ground"), material=Material(diffuse=(0.5, 0.5, 0.52)))
    colours = ((0.9, 0.3, 0.25), (0.95, 0.75, 0.2), (0.3, 0.8, 0.35), (0.25, 0.5, 0.95), (0.7, 0.35, 0.85))
    for i, (x, z) in enumerate(((-1.2, 4.6), (-0.6, 2.0), (0.9, 0.0), (2.2, -2.5), (3.6, -5.0))):
        scene.add(Mesh.icosphere(3, 0.6), material=Material(diffuse=colours[i], specular=(0.4, 0.4, 0.4), shininess=48),
                  transform=math3d.translate((x, 0.6, z)), name=f"sphere {i}")
    mover = scene.add(Mesh.box((0.8, 0.8, 0.8)), material=Material(diffuse=(0.9, 0.9, 0.9), specular=(0.3, 0.3, 0.3)),
                      transform=math3d.translate((-1.5, 1.9, 0.0)), name="moving box")
    mover.velocity = (6.0, 0.0, 0.0)
    scene.add_light(DirectionalLight(direction=(-0.4, -1.0, -0.5), intensity=0.9))
    scene.add_light(PointLight(position=(-3, 4, 6), intensity=0.4, attenuation=(1, 0.02, 0.01)))
    scene.camera = Camera.look_at((0.0, 2.2, 8.0), (0.5, 0.6, 0.0), fov_y=45.0, near=0.5, far=60.0)
    return scene


TECHNIQUE = Technique(
    "multipass",
    options=OPTIONS,
    frame_driver=accumulate.DRIVER,
    cli_names={
        "aa4": ("antialiasing: 4 jittered sub-frames (Red Book table) in an rgba32float accumulation buffer", {"samples": 4}),
        "aa8": ("antialiasing: 8 jittered sub-frames (Red Book table) in an rgba32float accumulation buffer", {"samples": 8}),
        "aa16": ("antialiasing: 16 jittered sub-frames (Halton) in an rgba32float accumulation buffer", {"samples": 16}),
        "dof": ("depth of field: 16 stratified lens samples, aperture 0.25, focus at the camera's target (accFrustum)",
                {"aperture": 0.25, "samples": 16}),
        "motion-blur": ("motion blur: 16 stratified shutter times over 1/4 s, objects moved by their velocity",
                        {"shutter": 0.25, "samples": 16}),
    },
    demos=(Demo("multipass", "accumulation-buffer effects: five spheres at distances 3.5 to 14 (the camera's target, "
                             "in focus, at 8.2), one moving right, on a ground plane", multipass_scene),),
    cards=(
        Card("aa8", "Antialiasing: accumulation buffer, 8 samples", "multipass", ("blinn-phong", "aa8"),
             "Eight sub-frames jittered by the Red Book's j8 table, averaged in an rgba32float target (blend constant 1/8).",
             check=checks.ANTIALIASING),
        Card("dof", "Depth of field (accFrustum)", "multipass", ("blinn-phong", "dof"),
             "Sixteen lens positions on two rings with a uniform disk's second moment, each with the frustum shift that "
             "keeps the focus plane (the camera's target, distance 8.2) still.", check=checks.LENS_AND_SHUTTER),
        Card("motion-blur", "Motion blur (accumulation buffer)", "multipass", ("blinn-phong", "motion-blur"),
             "Sixteen stratified shutter times over 1/4 s; the box moving at 6 units/s smears, the rest stays sharp.",
             check=checks.LENS_AND_SHUTTER),
    ),
    bench_rows=(
        ("multipass", ("blinn-phong",)),
        ("multipass", ("blinn-phong", "aa8")),
        ("multipass", ("blinn-phong", "dof")),
        ("multipass", ("blinn-phong", "motion-blur")),
    ),
    bench_figures=figures.BENCH_FIGURES,
)
