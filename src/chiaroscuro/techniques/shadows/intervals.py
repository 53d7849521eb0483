"""Soft shadows from occlusion interval maps, the run-time half (Donnelly & Demers, GPU Gems 1 ch. 13;
the lecture's "Soft shadows (occlusion interval maps)"; TECHNIQUES.md §4).  The bake is in
chiaroscuro/bake/intervals.py.

Usage — a static scene, the sun on a fixed path, t in [0, 1] along it::

    from chiaroscuro.bake import SunPath, bake_intervals
    scene.sun_path = SunPath(elevation=55, azimuth=20, light=0)   # scene.lights[0]: a DirectionalLight
    bake_intervals(scene, resolution=256)       # optional: the first render bakes (cached on disk)
    frame = renderer.render(scene, camera, Recipe(shadows="intervals", sun_time=0.3, sun_angular_size=0.02))

The renderer points light `sun_path.light` along `sun_path.direction(recipe.sun_time)` (the scene's
light is replaced, so the shading and every other technique see the same sun), and `sun_angular_size`
is dt in units of t (SunPath.dt_for_degrees converts degrees).  Only that light can use "intervals";
give the other lights their own technique with a tuple, e.g. shadows=("intervals", "map").

Pass "intervals" (order VISIBILITY, needs the depth pre-pass): every baked object drawn again with
depth `equal` into the sun's visibility mask; the fragment fetches its texel's four rises and falls
(nearest, textureLoad) and writes V(t) = Σ max(0, min(F_i, t+dt/2) − max(R_i, t−dt/2)) / dt, a
box-filtered penumbra along the path.  Objects without a bake keep the mask's cleared 1 (lit).
CSG objects cast by their exact solid in the bake and are never baked or drawn here (their stand-in
box is not what the camera sees), so their pixels stay lit.
Fills: the sun's visibility layer.  Reads: camera depth (not written), the interval textures.
"""

from __future__ import annotations

import weakref
from dataclasses import replace

import numpy as np

from ...bake.intervals import (
    DEFAULT_RESOLUTION, DEFAULT_STEPS, IntervalBake, SunPath, attached_intervals, bake_intervals, interval_window,
    scene_key, scene_sun_path,
)
from ...errors import InputError
from ...gpu.flags import BU, SS, TU
from ...gpu.pipelines import MESH_POSITION_ONLY, VertexLayout, bind_group_layout, render_pipeline
from ...gpu.state import Cull, Depth, PassState
from ...render.context import VISIBILITY, VISIBILITY_FORMAT, Stage
from ...reference import checks
from ...render.registry import Card
from ...render.renderer import over_traced_depth, wound
from ...render.scene_gpu import FRAME_LAYOUT, OBJECT_LAYOUT
from ...scene.demos import Demo
from ...scene.lights import DirectionalLight

SHADER = "techniques/shadows/intervals.wgsl"

#: The baked objects drawn again over the depth pre-pass: only the surface already there (`equal`,
#: no write), culled as the shading pass culls them, writing the sun's r32float visibility mask.
INTERVAL_MASK = PassState(depth=Depth("equal", write=False), cull=Cull.BACK)
INTERVAL_MASK_TWO_SIDED = replace(INTERVAL_MASK, cull=Cull.NONE)

#: Group 2: rise and fall textures (rgba16float, read with textureLoad) and the window uniforms; the textures
#: bound as read-only storage, whose textureLoad costs about half a sampled texture's on lavapipe.
INTERVAL_FORMAT = "rgba16float"
INTERVAL_USAGE = TU.STORAGE_BINDING | TU.COPY_DST
INTERVALS_LAYOUT = (
    (0, SS.FRAGMENT, "read-only-storage-texture", INTERVAL_FORMAT),
    (1, SS.FRAGMENT, "read-only-storage-texture", INTERVAL_FORMAT),
    (2, SS.FRAGMENT, "uniform", False),
)
#: The bake's own texture coordinates, a second vertex buffer beside the mesh's positions.
BAKE_UV = VertexLayout(8, ((1, "float32x2", 0),))

__all__ = ["SunPath", "IntervalBake", "bake_intervals", "INTERVAL_MASK"]


def _mask_state(obj) -> PassState:
    closed = obj.mesh.is_closed and not obj.material.two_sided
    return wound(INTERVAL_MASK if closed else INTERVAL_MASK_TWO_SIDED, obj)


# --------------------------------------------------------------------------- the frame's stage


def _point_the_sun(scene, path: SunPath, t: float):
    """Turn the path's light to the sun's direction at t (a scene change only when it moves)."""
    light = scene.lights[path.light]
    moved = replace(light, direction=tuple(float(x) for x in path.direction(t)))
    if moved.direction != light.direction:
        scene.set_light(path.light, moved)


def _current_bake(scene, path: SunPath) -> IntervalBake:
    """The scene's bake if it still matches its content and path; otherwise bake (or load from the disk cache)."""
    bake = attached_intervals(scene)
    if bake is not None:
        receivers = [o.object_index for o in bake.objects]
        if bake.key is None or bake.key == scene_key(scene, path, bake.resolution, bake.steps, receivers):
            return bake
        kept = [i for i in receivers if i < len(scene.objects)] if bake.objects else None
        return bake_intervals(scene, bake.resolution, bake.steps, path=path, receivers=kept or None)
    return bake_intervals(scene, DEFAULT_RESOLUTION, DEFAULT_STEPS, path=path)


def interval_stages(recipe, scene):
    lights = [i for i in range(len(scene.lights)) if recipe.shadow_technique(i) == "intervals"]
    if not lights:
        return []
    path = scene_sun_path(scene)
    if not path.light < len(scene.lights) or not isinstance(scene.lights[path.light], DirectionalLight):
        raise InputError(f"scene.sun_path.light = {path.light} must be the index of a DirectionalLight in scene.lights")
    others = [i for i in lights if i != path.light]
    if others:
        raise InputError(f"occlusion intervals shadow only the sun path's light {path.light}; give light {others[0]} "
                         f"another technique with a tuple, e.g. shadows=('intervals', 'map')")
    _point_the_sun(scene, path, recipe.sun_time)
    bake = _current_bake(scene, path)
    return [Stage("intervals", VISIBILITY, lambda ctx: _encode(ctx, bake, path.light), needs_depth=True, direct=True)]


class _GpuIntervals:
    """A bake's textures, uv buffers and bind groups on one device, plus its window uniforms."""

    def __init__(self, gpu, bake: IntervalBake):
        self.window = gpu.device.create_buffer(size=16, usage=BU.UNIFORM | BU.COPY_DST)
        self.objects = {}
        layout = bind_group_layout(gpu, INTERVALS_LAYOUT)
        for o in bake.objects:
            n = o.resolution
            views = []
            for texels in (o.rise, o.fall):
                tex = gpu.device.create_texture(label=f"intervals {o.name}", size=(n, n, 1), format=INTERVAL_FORMAT,
                                                usage=INTERVAL_USAGE)
                gpu.queue.write_texture({"texture": tex}, np.ascontiguousarray(texels, np.float16).tobytes(),
                                        {"bytes_per_row": 8 * n, "rows_per_image": n}, (n, n, 1))
                views.append(tex.create_view())
            uv_buffer = gpu.device.create_buffer_with_data(data=np.ascontiguousarray(o.uvs, np.float32).tobytes(),
                                                           usage=BU.VERTEX)
            group = gpu.device.create_bind_group(layout=layout, entries=[
                {"binding": 0, "resource": views[0]}, {"binding": 1, "resource": views[1]},
                {"binding": 2, "resource": {"buffer": self.window, "offset": 0, "size": 16}}])
            self.objects[o.object_index] = (uv_buffer, group)


_GPU_BAKES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()  # bake -> {id(gpu): _GpuIntervals}
_BUNDLES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()  # SceneGpu -> (key, bake, render bundle)


def _gpu_intervals(gpu, bake) -> _GpuIntervals:
    per_device = _GPU_BAKES.setdefault(bake, {})
    if id(gpu) not in per_device:
        per_device[id(gpu)] = _GpuIntervals(gpu, bake)
    return per_device[id(gpu)]


def _bundle(ctx, bake, data: _GpuIntervals):
    """The draws of every baked object, recorded once per scene structure, bake and skipped set."""
    sg, gpu = ctx.scene_gpu, ctx.gpu
    # A distance-mapped receiver's pre-pass depth is its traced surface, behind the mesh drawn here: tested
    # nearer-or-equal, it receives the intervals at its mesh's points (as shadow volumes see it: the hull).
    traced = frozenset(ctx.traced_surfaces())
    key = (sg.structure_version, frozenset(ctx.skip_objects), traced)
    recorded = _BUNDLES.get(sg)
    if recorded is not None and recorded[0] == key and recorded[1] is bake:
        return recorded[2]
    drawn = [o.object_index for o in bake.objects
             if o.object_index < len(ctx.scene.objects) and o.object_index not in ctx.skip_objects]
    bundle = None
    if drawn:
        enc = gpu.device.create_render_bundle_encoder(color_formats=[VISIBILITY_FORMAT],
                                                      depth_stencil_format=gpu.depth_stencil_format)
        enc.set_bind_group(0, sg.frame_group)
        for i in drawn:
            state = _mask_state(ctx.scene.objects[i])
            if i in traced:
                state = over_traced_depth(state)
            pipeline = render_pipeline(gpu, SHADER, state, (VISIBILITY_FORMAT,),
                                       gpu.depth_stencil_format, (FRAME_LAYOUT, OBJECT_LAYOUT, INTERVALS_LAYOUT),
                                       vertex_layouts=(MESH_POSITION_ONLY, BAKE_UV))
            uv_buffer, group = data.objects[i]
            mesh = sg.meshes[i]
            enc.set_pipeline(pipeline)
            enc.set_bind_group(1, sg.object_groups[i], [i * sg.stride])
            enc.set_bind_group(2, group)
            enc.set_vertex_buffer(0, mesh.vertex_buffer)
            enc.set_vertex_buffer(1, uv_buffer)
            enc.set_index_buffer(mesh.index_buffer, "uint32")
            enc.draw_indexed(mesh.index_count)
        bundle = enc.finish()
    _BUNDLES[sg] = (key, bake, bundle)  # older structures and bakes are not drawn again
    return bundle


def _encode(ctx, bake: IntervalBake, light: int):
    """Pass "intervals": INTERVAL_MASK state, V(t) of every baked object into light `light`'s mask."""
    data = _gpu_intervals(ctx.gpu, bake)
    start, end, inv_width = interval_window(ctx.recipe.sun_time, ctx.recipe.sun_angular_size)
    ctx.gpu.queue.write_buffer(data.window, 0, np.array([start, end, inv_width, 0.0], np.float32).tobytes())
    bundle = _bundle(ctx, bake, data)
    rp = ctx.begin_render_pass("intervals", color_attachments=[ctx.visibility_layer(light)])
    if bundle is not None:
        rp.execute_bundles([bundle])
    rp.end()


# --------------------------------------------------------------------------- demo scene, gallery, bench (the record's parts)


def bench_bake(resolution: int = 128, steps: int = DEFAULT_STEPS) -> dict:
    """A bench figure: the bake's speed on the sundial scene without the disk cache (all rays cast)."""
    bake = bake_intervals(sundial(), resolution, steps, cache=False, progress=False)
    return {"name": f"interval bake (sundial, 6 objects × {resolution}² texels × {steps} rays, "
                    f"{bake.rays_cast / 1e6:.1f} M rays in {bake.seconds:.2f} s)",
            "value": bake.rays_per_second / 1e6, "unit": "M rays/s"}


def sundial():
    """The "sundial" demo scene: a ground plane, a pillar, a dial with its gnomon, a ring and a wall under
    the sun's arc (scene.sun_path)."""
    from ... import math3d
    from ...scene.camera import Camera
    from ...scene.demos import checker_texture
    from ...scene.material import Material
    from ...scene.mesh import Mesh
    from ...scene.scene import Scene

    scene = Scene(background=(0.45, 0.6, 0.85), ambient=(0.14, 0.15, 0.2))
    stone = Material(diffuse=(0.78, 0.74, 0.66), specular=(0.1, 0.1, 0.1), shininess=16)
    scene.add(Mesh.plane((12, 12), (4, 4), name="ground"),
              material=Material(diffuse=(1, 1, 1), texture=checker_texture(256, 12), specular=(0.03, 0.03, 0.03)))
    scene.add(Mesh.box((0.5, 3.0, 0.5), name="pillar"), material=stone, transform=math3d.translate((-2.0, 1.5, -1.0)))
    scene.add(Mesh.cylinder(1.3, 0.12, 64, name="dial"), material=stone, transform=math3d.translate((1.4, 0.06, 1.0)))
    scene.add(Mesh.box((0.06, 1.0, 1.1), name="gnomon"), material=Material(diffuse=(0.55, 0.4, 0.2), specular=(0.5, 0.45, 0.3), shininess=48),
              transform=math3d.compose(math3d.translate((1.4, 0.45, 1.0)), math3d.rotate((1, 0, 0), -40)))
    scene.add(Mesh.torus(0.75, 0.12, 64, 24, name="ring"), material=Material(diffuse=(0.3, 0.45, 0.75), specular=(0.4, 0.4, 0.4), shininess=48),
              transform=math3d.compose(math3d.translate((1.6, 0.87, -2.2)), math3d.rotate((1, 0, 0), 90)))
    scene.add(Mesh.box((3.0, 0.8, 0.25), name="wall"), material=stone, transform=math3d.translate((-1.2, 0.4, 2.8)))
    scene.sun_path = SunPath(elevation=50.0, azimuth=200.0, light=0)
    scene.add_light(DirectionalLight(direction=tuple(scene.sun_path.direction(0.5)), color=(1.0, 0.93, 0.8), intensity=1.3))
    scene.camera = Camera.look_at(eye=(6.5, 6.0, 8.5), target=(0.0, 0.4, 0.0), fov_y=45.0, near=0.1, far=100.0)
    return scene


# What this module adds to the shadows record (techniques/shadows/__init__.py).
CLI_NAMES = {
    "intervals": ("soft sun shadows from baked occlusion interval maps (needs scene.sun_path)", {"shadows": "intervals"}),
    "sun-morning": ("the sun at t = 0.3 of its path (occlusion intervals)", {"sun_time": 0.3}),
    "sun-evening": ("the sun at t = 0.75 of its path (occlusion intervals)", {"sun_time": 0.75}),
}
DEMOS = (Demo("sundial", "a ground plane, a pillar, a dial with its gnomon, a ring and a wall under the sun's arc "
                         "(scene.sun_path; for shadows='intervals')", sundial),)
CARDS = (
    Card("intervals-morning", "Soft shadows: occlusion intervals, morning (t = 0.3)", "sundial",
         ("blinn-phong", "intervals", "sun-morning"),
         "The sun at t = 0.3 of its arc; each ground texel's baked visible intervals (256 embree rays, "
         "≤ 4 intervals) give V(t) = |[t−dt/2, t+dt/2] ∩ intervals| / dt, a soft penumbra, dt = 0.02.", check=checks.SOFT_SHADOWS),
    Card("intervals-evening", "Soft shadows: occlusion intervals, evening (t = 0.75)", "sundial",
         ("blinn-phong", "intervals", "sun-evening"),
         "The same bake at t = 0.75: the sun has moved along its fixed path; no ray is cast at run time.", check=checks.SOFT_SHADOWS),
)
BENCH_ROWS = (("sundial", ("blinn-phong",)), ("sundial", ("intervals",)))
BENCH_FIGURES = (bench_bake,)
