"""The Lafortune bench: a 3-lobe Lafortune material against Blinn-Phong on the same scene, the same frame.

The issue's speed target: "a 3-lobe Lafortune material at 1024×768 ≤ 1.3× Blinn-Phong on the same scene, same
run".  Each bench scene is the same ground plane and spheres under the same camera and lights, every object
wearing either the blue-paint fit (3 lobes, C and n per channel: the costliest preset to evaluate; the
figures also time clay, per channel too, and felt, a 3-lobe grey fit) or a Blinn-Phong material of
blue-paint's diffuse colour; lit by the lights only, or by the lights and the sky (environment_lighting = 1:
one prefiltered lookup per lobe and channel).  BENCH_ROWS time each scene alone;
BENCH_FIGURES time Lafortune against Blinn-Phong with their frames interleaved (render/comparison.py).
"""

from __future__ import annotations

from ... import math3d
from ...render.comparison import interleaved_medians
from ...scene.camera import Camera
from ...scene.demos import Demo
from ...scene.lafortune import Lafortune
from ...scene.lights import DirectionalLight, PointLight
from ...scene.material import Material
from ...scene.mesh import Mesh
from ...scene.scene import Scene
from ..environment.scenes import sky_environment

#: The 3-lobe fits benchmarked: blue-paint's and clay's C and n differ per channel (three pows per lobe and light),
#: felt's are grey (one pow per lobe and light).
PRESET, GREY_PRESET = "blue-paint", "felt"
TIMED_PRESETS = (PRESET, "clay", GREY_PRESET)
MODELS = ("blinn-phong", "lafortune")
LIGHTING = ("lights", "environment")


def material_of(model: str, lighting: str, preset: str = PRESET) -> Material:
    """The bench material: the preset, or Blinn-Phong with blue-paint's diffuse ρd and a comparable highlight."""
    brdf = Lafortune.preset(preset if model == "lafortune" else PRESET)
    environment = 1.0 if lighting == "environment" else 0.0
    if model == "lafortune":
        return Material(diffuse=None, brdf=brdf, environment_lighting=environment)
    return Material(diffuse=tuple(brdf.diffuse), specular=(0.3, 0.3, 0.3), shininess=40, environment_lighting=environment)


def bench_scene(model: str, lighting: str, preset: str = PRESET) -> Scene:
    """A 6 m ground plane filling the lower frame and three spheres, all in `model`'s material, a sun and a point
    light (and the sky for `lighting` = "environment")."""
    scene = Scene(background=(0.5, 0.6, 0.8), ambient=(0.05, 0.05, 0.06))
    if lighting == "environment":
        scene.environment = sky_environment()
    material = material_of(model, lighting, preset)
    scene.add(Mesh.plane((6, 6), (32, 32), name="ground"), material=material)
    for k in range(3):
        scene.add(Mesh.uv_sphere(0.7, 64, 32, name=f"sphere {k}"), material=material,
                  transform=math3d.translate((1.6 * (k - 1), 0.7, -0.4 * abs(k - 1))), name=f"sphere {k}")
    scene.add_light(DirectionalLight(direction=(0.45, -0.8, -0.4), color=(1.0, 0.95, 0.85), intensity=1.2))
    scene.add_light(PointLight(position=(-1.5, 2.0, 1.5), color=(0.8, 0.9, 1.0), intensity=2.0, attenuation=(1, 0.0, 0.3)))
    scene.camera = Camera.look_at(eye=(0.0, 2.0, 4.2), target=(0.0, 0.5, 0.0), fov_y=50.0, near=0.1, far=30.0)
    return scene


def scene_name(model: str, lighting: str) -> str:
    return f"brdf-bench-{model}-{lighting}"


def interleaved_cost(lighting: str, preset: str = PRESET, width: int = 1024, height: int = 768, frames: int = 20,
                     warmup: int = 3) -> dict:
    """A bench figure: a 3-lobe preset against Blinn-Phong on the same scene, frames interleaved; value = the
    median GPU ms ratio (wall ms where the device has no timestamps); the name carries wall, CPU and GPU ms."""
    med, timestamps = interleaved_medians({m: bench_scene(m, lighting, preset) for m in MODELS}, width=width, height=height,
                                          frames=frames, warmup=warmup)
    column = 2 if timestamps else 0
    (bw, bc, bg), (lw, lc, lg) = med["blinn-phong"], med["lafortune"]
    ratio = med["lafortune"][column] / med["blinn-phong"][column] if med["blinn-phong"][column] > 0 else float("nan")
    return {"name": f"brdf / 3-lobe Lafortune ({preset}) vs Blinn-Phong ({'lights + sky' if lighting == 'environment' else 'lights only'}): "
                    f"{'GPU' if column == 2 else 'wall'} ratio {ratio:.3f} (target ≤ 1.3; same scene {width}x{height}, {frames} frames "
                    f"interleaved; wall {lw:.1f} vs {bw:.1f} ms, CPU {lc:.1f} vs {bc:.1f} ms, GPU {lg:.2f} vs {bg:.2f} ms)",
            "value": ratio, "unit": "× Blinn-Phong"}


DEMOS = tuple(Demo(scene_name(m, li), f"bench scene: ground and three spheres in {'the ' + PRESET + ' Lafortune fit' if m == 'lafortune' else 'Blinn-Phong'}, "
                                      f"{'lit by the lights and the sky' if li == 'environment' else 'lit by the lights'}",
                   lambda m=m, li=li: bench_scene(m, li)) for li in LIGHTING for m in MODELS)
BENCH_ROWS = tuple((scene_name(m, li), ("blinn-phong", "environment")) for li in LIGHTING for m in MODELS)
BENCH_FIGURES = tuple((lambda p=p: interleaved_cost("lights", p)) for p in TIMED_PRESETS) + (lambda: interleaved_cost("environment"),)
