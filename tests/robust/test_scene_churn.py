"""A long-lived Renderer frees the scenes the user drops, with their GPU state (issue #8).

Renderer._scenes maps scenes weakly to their SceneGpu, but the SceneGpu (and the CSG tables) held the
scene strongly, so no scene rendered through a renderer was ever freed: 200 scenes went 292 → 562 MB RSS
and 81 → 2469 GPU objects.  Counted here: live scenes, SceneGpu records and wgpu buffers/textures/bind
groups, not RSS (printed only).
"""

import gc
import resource
import weakref

import wgpu

import chiaroscuro as cs
from chiaroscuro.render.scene_gpu import SceneGpu
from chiaroscuro.techniques.environment.scenes import sky_environment

SCENES = 60
ENV = sky_environment()
#: (kind of scene, recipe): every technique with per-scene caches (intervals need a slow bake: left out).
RECIPES = [
    ("plain", cs.Recipe()),
    ("plain", cs.Recipe(shadows="map", shadow_map_size=64)),
    ("plain", cs.Recipe(shadows="volumes")),
    ("plain", cs.Recipe(shadows="planar")),
    ("plain", cs.Recipe(ambient_occlusion=True, ambient_occlusion_rays=8)),
    ("csg", cs.Recipe(shadows="map", shadow_map_size=64)),
    ("env", cs.Recipe()),
    ("plain", cs.Recipe(shading="toon", npr_edges=True, contours=True)),
    ("plain", cs.Recipe(samples=2)),
]


def fresh_scene(kind):
    s = cs.Scene()
    s.add(cs.Mesh.plane((6, 6), (2, 2)), material=cs.Material(two_sided=True))
    if kind == "csg":
        s.add(cs.csg.box(1.0) - cs.csg.sphere(0.65), transform=cs.math3d.translate((0, 0.6, 0)))
    else:
        s.add(cs.Mesh.box(1.0), transform=cs.math3d.translate((0, 0.6, 0)), material=cs.Material(reflectivity=0.5 * (kind == "env")))
    if kind == "env":
        s.environment = ENV
    s.add_light(cs.DirectionalLight(direction=(-0.3, -1, -0.2)))
    return s


def gpu_objects():
    counts = wgpu.diagnostics.object_counts.get_dict()
    return {k: counts[k]["count"] for k in ("Buffer", "Texture", "BindGroup", "RenderBundle")}


def live_gpu_objects():
    """(type, label) of every wgpu buffer, texture and bind group Python still holds: what a failing count names."""
    kinds = (wgpu.GPUBuffer, wgpu.GPUTexture, wgpu.GPUBindGroup)
    return {id(o): (type(o).__name__, o.label) for o in gc.get_objects() if isinstance(o, kinds)}


def test_scenes_dropped_by_the_user_are_freed_with_their_gpu_objects():
    # Records other tests' renderers still hold (a batch worker keeps its job's scene and renderer) are not this test's.
    gc.collect()
    records_before = sum(isinstance(o, SceneGpu) for o in gc.get_objects())
    renderer = cs.Renderer(32, 32)
    camera = cs.Camera.look_at((0, 2, 4), (0, 0.5, 0))
    # The renderer's pool holds up to two target sets (a second while an earlier frame is alive: one the collector
    # has not reached yet, say): fill it first, so a frame that lingers later does not count as a scene's leftovers.
    held = [renderer.render(fresh_scene("plain"), camera) for _ in range(2)]
    del held
    dropped, after_first_round = [], None
    for i in range(SCENES):
        kind, recipe = RECIPES[i % len(RECIPES)]
        scene = fresh_scene(kind)
        renderer.render(scene, camera, recipe).image_array()
        dropped.append(weakref.ref(scene))
        del scene
        if i == len(RECIPES) - 1:
            gc.collect()
            after_first_round = gpu_objects()
            objects_first_round = live_gpu_objects()
    gc.collect()
    alive = sum(ref() is not None for ref in dropped)
    records = sum(isinstance(o, SceneGpu) for o in gc.get_objects())
    print(f"RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB peak; GPU objects after one round "
          f"{after_first_round}, after {SCENES} scenes {gpu_objects()}")
    assert alive == 0, f"{alive} of {SCENES} dropped scenes are still alive"
    assert len(renderer._scenes) == 0 and records == records_before
    new = sorted(v for k, v in live_gpu_objects().items() if k not in objects_first_round)
    assert gpu_objects() == after_first_round, f"left behind: {new}"  # flat: nothing per scene is left behind
