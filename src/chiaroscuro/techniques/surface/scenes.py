"""The surface-detail bench: one plane, the same frame, shaded plain and through each surface slot.

The issue's speed targets compare a detail slot with plain shading *of the same mesh*: normal mapping
≤ 1.15× plain Blinn-Phong, parallax occlusion at 32 steps and distance-map displacement at 16 iterations
within 2× at 1024×768.  So every bench scene here is the same subdivided plane under the same camera and
lights, differing only in the ground's surface choice; BENCH_ROWS time each one (the bench's rows run
one after the other), and BENCH_FIGURES time each detail against plain with their frames interleaved
(plain, detail, plain, …) so the shared machine's load hits both alike: that ratio is the fair figure.

The height field is a numpy sum of sines (tileable); the normal map is its tangent-space normal.
"""

from __future__ import annotations

import numpy as np

from ...render.comparison import interleaved_medians
from ...scene.camera import Camera
from ...scene.demos import Demo
from ...scene.lights import DirectionalLight, PointLight
from ...scene.material import BumpMap, DistanceMapped, Material, Parallax, VertexNormal
from ...scene.mesh import Mesh
from ...scene.scene import Scene
from ...bake.distance_map import bench_bake
from .height_fields import bricks, normal_map_from_height, sines

PLANE_SIZE = 4.0  # metres: the plane's uv_scale, so detail depths below are in the same units
DETAIL_DEPTH = 0.08  # the height of h = 1 (bump) or the carved depth (parallax, distance map), metres
HEIGHT_TEXELS = 256
#: (cycles along u, cycles along v, amplitude, phase) of the height field's sines (whole cycles: it tiles).
SINES = ((6, 0, 0.20, 0.0), (0, 5, 0.18, 1.1), (9, 7, 0.10, 2.3), (-13, 11, 0.06, 0.4), (21, -17, 0.03, 1.9))
POM_STEPS = 32
#: Tatarchuk's steps by view angle: POM_MIN_STEPS head-on up to POM_STEPS at grazing angles (the technique as
#: usually run; the "parallax" row keeps 32 at every angle, the issue's strict reading).
POM_MIN_STEPS = 8
DISTANCE_ITERATIONS = 16


def height_field(texels: int = HEIGHT_TEXELS) -> np.ndarray:
    """texels² heights in [0, 1] at the texel centres (height_fields.sines of SINES, stretched to fill [0, 1])."""
    total = sum(abs(a) for _, _, a, _ in SINES)
    h = sines(texels, tuple((ku, kv, 0.5 * a / total, phase) for ku, kv, a, phase in SINES))
    return ((h - h.min()) / (h.max() - h.min())).astype(np.float32)


def normal_map_of(height: np.ndarray, depth: float, uv_scale: float) -> np.ndarray:
    """The tangent-space normal map of the surface raised depth·h on a mesh with `uv_scale` units per unit of
    u and v (height_fields.normal_map_from_height, with the depth in texels)."""
    return normal_map_from_height(height, depth * height.shape[1] / uv_scale)


_FIELDS: dict = {}


def _fields() -> tuple:
    """(height field, normal map), made once per process."""
    if not _FIELDS:
        h = height_field()
        _FIELDS["maps"] = (h, normal_map_of(h, DETAIL_DEPTH, PLANE_SIZE))
    return _FIELDS["maps"]


def _surfaces() -> dict:
    """The ground's Material fields per bench scene (the same plane, lights and camera in all)."""
    h, normals = _fields()
    return {
        "plain": {},
        "vertex-frame": dict(surface=VertexNormal(tangent_frame=True)),
        "vertex-normal-cube": dict(surface=VertexNormal(normalise="cube")),
        "normal-map": dict(normal_map=normals),
        "bump-map": dict(surface=BumpMap(h, DETAIL_DEPTH)),
        "parallax": dict(surface=Parallax(h, DETAIL_DEPTH, occlusion=True, min_steps=POM_STEPS, max_steps=POM_STEPS)),
        "parallax-by-angle": dict(surface=Parallax(h, DETAIL_DEPTH, occlusion=True, min_steps=POM_MIN_STEPS, max_steps=POM_STEPS)),
        "distance-map": dict(surface=DistanceMapped(h, DETAIL_DEPTH, iterations=DISTANCE_ITERATIONS)),
    }


def bench_plane(surface: str) -> Scene:
    """A 4 m plane (64² quads) filling the frame, seen 6° to 51° off its normal, with `surface` ("plain" or a surface
    slot's name) on it, lit by a sun and a point light."""
    scene = Scene(background=(0.02, 0.025, 0.04), ambient=(0.12, 0.12, 0.14))
    scene.add(Mesh.plane((PLANE_SIZE, PLANE_SIZE), (64, 64), name="ground"),
              material=Material(diffuse=(0.75, 0.6, 0.45), specular=(0.35, 0.35, 0.35), shininess=48, **_surfaces()[surface]))
    scene.add_light(DirectionalLight(direction=(0.45, -0.8, -0.4), color=(1.0, 0.95, 0.85), intensity=0.8))
    scene.add_light(PointLight(position=(-0.8, 1.2, 0.6), color=(0.8, 0.9, 1.0), intensity=0.9, attenuation=(1, 0.0, 0.3)))
    scene.camera = Camera.look_at(eye=(0.0, 2.2, 1.0), target=(0.0, 0.0, -0.2), fov_y=45.0, near=0.1, far=20.0)
    return scene


#: The scenes benchmarked: plain first (the baseline of every comparison), then each detail.
BENCHED = ("plain", "vertex-frame", "vertex-normal-cube", "normal-map", "bump-map", "parallax", "parallax-by-angle", "distance-map")
#: Rows that run a slot with other settings than its own row: name -> the slot.
VARIANTS = {"parallax-by-angle": "parallax"}
#: What each detail costs, in the figures' names.
SETTINGS = {"vertex-frame": "the mesh's tangent frame carried",
            "vertex-normal-cube": "the normal normalised by the normalisation cube map (techniques/function_tables)", "normal-map": "normal map", "bump-map": "bump map", "parallax": f"parallax occlusion, {POM_STEPS} steps",
            "parallax-by-angle": f"parallax occlusion, {POM_MIN_STEPS}-{POM_STEPS} steps by view angle",
            "distance-map": f"distance map, {DISTANCE_ITERATIONS} iterations"}


def scene_name(surface: str) -> str:
    return f"surface-bench-{surface}"


def interleaved_cost(surface: str, width: int = 1024, height: int = 768, frames: int = 20, warmup: int = 3) -> dict:
    """A bench figure: `surface` against plain shading of the same plane, the same frame, frames alternated
    (plain, detail, detail, plain, …) on one Renderer; value = the detail's median GPU ms over plain's (wall ms
    where the device has no timestamps), the name carries wall, process CPU and GPU ms of both."""
    med, timestamps = interleaved_medians({"plain": bench_plane("plain"), surface: bench_plane(surface)},
                                          width=width, height=height, frames=frames, warmup=warmup)
    column = 2 if timestamps else 0
    (pw, pc, pg), (dw, dc, dg) = med["plain"], med[surface]
    return {"name": f"surface / {SETTINGS[surface]} vs plain Blinn-Phong, same plane {width}x{height}, {frames} frames interleaved "
                    f"(wall {dw:.1f} vs {pw:.1f} ms, CPU {dc:.1f} vs {pc:.1f} ms, GPU {dg:.2f} vs {pg:.2f} ms): "
                    f"{'GPU' if column == 2 else 'wall'} ratio",
            "value": med[surface][column] / med["plain"][column] if med["plain"][column] > 0 else float("nan"), "unit": "× plain"}


# What this module adds to the surface record (techniques/surface/__init__.py).
DEMOS = tuple(Demo(scene_name(s), f"bench scene: a 4 m plane filling the frame, {SETTINGS.get(s, 'plain Blinn-Phong')}",
                   lambda s=s: bench_plane(s)) for s in BENCHED)
BENCH_ROWS = tuple((scene_name(s), ("blinn-phong",)) for s in BENCHED)
#: One interleaved comparison per surface slot, then the distance map's bake (the disk cache bypassed).
COMPARISONS = tuple((lambda s=s: interleaved_cost(s)) for s in BENCHED[1:])
BENCH_FIGURES = COMPARISONS + (lambda: bench_bake(bricks(256)),)
