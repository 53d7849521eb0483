"""Peer runner: pygfx (WebGPU through wgpu-py, same stack as chiaroscuro).

Rendering: one ``gfx.Mesh`` per object (positions, the peer scene's normals,
indices) with ``MeshPhongMaterial`` (per-fragment Blinn-Phong), one
``DirectionalLight`` positioned at (5, 10, 5) targeting the origin, plus an
``AmbientLight``; no shadows.

``--shadows``: ``light.cast_shadow = True`` and every mesh
``cast_shadow = receive_shadow = True``. pygfx's shadow map is fixed at
1024 x 1024 depth32float (``LightRenderState.shadow_map_size``, not configurable)
with a 17-tap PCF (``light_shadow.wgsl``), re-rendered every frame; its
directional shadow camera is orthographic, 1000 x 1000 units by default,
so it is fitted here to the scene (``light.shadow.camera.width/height`` =
the diameter of the scene's bounding sphere, 14.28) -- with the default the
spheres' shadows would be ~1 texel blobs. Defaults kept: ``shadow.bias = 0``,
``shadow.cull_mode = 'front'`` (every caster but the ground is closed; the
one-sided ground faces the light, so it is culled from the map and cannot
self-shadow).

Anti-aliasing is OFF: ``pixel_scale=1`` (pygfx defaults to 2x SSAA on a
pixel-ratio-1 target), ``pixel_filter='nearest'`` and ``ppaa='none'`` (the
default is DDAA post-processing).

Offscreen: ``rendercanvas.offscreen.RenderCanvas``; ``canvas.draw()`` renders,
copies the texture to a mappable buffer and returns an (H, W, 4) uint8 numpy
array -- that call is the timed "render + readback". On a machine without a
GPU wgpu-py picks Mesa's lavapipe (Vulkan on llvmpipe).
"""

from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from _common import parse_args, run_peer  # noqa: E402


def setup(scene_desc, args):
    import numpy as np
    import pygfx as gfx
    import wgpu

    try:
        from rendercanvas.offscreen import RenderCanvas
    except ImportError:  # older stacks
        from wgpu.gui.offscreen import WgpuCanvas as RenderCanvas

    w, h = scene_desc["width"], scene_desc["height"]
    canvas = RenderCanvas(size=(w, h), pixel_ratio=1)
    renderer = gfx.WgpuRenderer(canvas, pixel_scale=1, pixel_filter="nearest", ppaa="none",
                                show_fps=False, enable_events=False)

    cull = os.environ.get("PEERS_NO_CULL", "") not in ("1", "true", "yes")
    scene = gfx.Scene()
    scene.add(gfx.Background.from_color(tuple(scene_desc["background"])))
    for obj in scene_desc["objects"]:
        geom = gfx.Geometry(
            positions=np.ascontiguousarray(obj["vertices"], dtype=np.float32),
            normals=np.ascontiguousarray(obj["normals"], dtype=np.float32),
            indices=np.ascontiguousarray(obj["faces"], dtype=np.uint32),
        )
        mat = gfx.MeshPhongMaterial(color=tuple(obj["color"]), specular=tuple(obj["specular"]),
                                    shininess=obj["shininess"])
        # opaque, and back faces culled (pygfx default: side="both") as chiaroscuro
        # does for closed meshes
        mat.alpha_mode = "solid"
        mat.side = "front" if cull else "both"
        mesh = gfx.Mesh(geom, mat)
        if args.shadows:
            mesh.cast_shadow = True
            mesh.receive_shadow = True
        scene.add(mesh)

    light = scene_desc["light"]
    dl = gfx.DirectionalLight(color=tuple(light["color"]), intensity=2.0 * light["intensity"])
    dl.local.position = tuple(light["position"])
    dl.target.local.position = tuple(light["target"])
    shadow_info = {}
    if args.shadows:
        dl.cast_shadow = True
        # fit the orthographic shadow camera (default 1000 x 1000 units) to the scene
        allv = np.concatenate([o["vertices"] for o in scene_desc["objects"]]).astype(np.float64)
        centre = 0.5 * (allv.min(axis=0) + allv.max(axis=0))
        extent = 2.0 * float(np.linalg.norm(allv - centre, axis=1).max())
        dl.shadow.camera.width = extent
        dl.shadow.camera.height = extent
        shadow_info = {"shadow_settings": (f"cast_shadow on light + meshes; 1024x1024 map (pygfx fixed), "
                                           f"17-tap PCF, ortho shadow camera {extent:.2f} x {extent:.2f} "
                                           f"(default 1000 x 1000), bias {dl.shadow.bias}, "
                                           f"cull_mode {dl.shadow.cull_mode}")}
    scene.add(dl)
    scene.add(dl.target)
    scene.add(gfx.AmbientLight(color=tuple(scene_desc["ambient"]), intensity=1.0))

    cam = scene_desc["camera"]
    # pygfx's fov is defined for the reference aspect; with aspect=1 and
    # maintain_aspect=True on a landscape view the *vertical* fov equals `fov`.
    camera = gfx.PerspectiveCamera(cam["fov_y"], 1.0, depth_range=(cam["near"], cam["far"]))
    camera.world.reference_up = tuple(cam["up"])
    camera.local.position = tuple(cam["eye"])
    camera.look_at(tuple(cam["target"]))

    canvas.request_draw(lambda: renderer.render(scene, camera))

    def render_and_read():
        return canvas.draw()  # (H, W, 4) uint8 numpy

    try:
        info = wgpu.gpu.request_adapter_sync().info  # shared adapter is the same kind
        adapter = f"{info.get('device', '?')} ({info.get('backend_type', '?')})"
    except Exception as exc:  # pragma: no cover
        adapter = f"? ({exc})"
    return render_and_read, {
        "version": gfx.__version__,
        "wgpu_version": wgpu.__version__,
        "adapter": adapter,
        "shading": "Phong (MeshPhongMaterial, per-fragment Blinn-Phong)",
        "aa": "none (pixel_scale=1, pixel_filter=nearest, ppaa=none)",
        "state": "alpha_mode=solid, " + ("side=front (back-face culling)" if cull else "side=both"),
        "readback": "rendercanvas offscreen canvas.draw() -> numpy RGBA uint8",
        **shadow_info,
    }


if __name__ == "__main__":
    run_peer("pygfx", setup, parse_args())
