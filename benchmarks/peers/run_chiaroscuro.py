"""Peer runner: chiaroscuro itself, through its public API only.

Rendering: one ``cs.Mesh(vertices, faces)`` per peer-scene object (normals are
derived by chiaroscuro from the shared-vertex geometry -- the cubes have
unshared vertices, so they stay flat), ``cs.Material`` with the object's
diffuse colour, specular and shininess, one ``cs.DirectionalLight`` with
direction (-5, -10, -5), ``cs.Camera.look_at`` with the peer camera.

Each timed frame is ``renderer.render(scene, camera)`` followed by
``frame.image_array()`` (H x W x 4 uint8 sRGB numpy) -- render + readback.

``--shadows`` (= ``--shadows map``): the frame is
``renderer.render(scene, camera, cs.Recipe(shadows="map"))`` -- a shadow map of
the library defaults (2048 x 2048 depth32float, orthographic view fitted to the
scene bounds, 3 x 3 PCF); ``--map-size N`` and ``--pcf K`` set ``shadow_map_size``
and ``shadow_pcf`` (run.py and run_pair.py measure the rows beside the peers at
``_common.PEER_MAP_SIZE`` = 1024, the peers' texel density). ``--shadows map --map-every-frame``: the scene's version moves every frame, so the map is redrawn every frame
as the peers' are (the fair row; without it the map is cached for the still scene); ``--map-cull-none`` draws
the back faces of closed casters into the map too, as the light pass did before it culled them. ``--shadows volumes``: ``cs.Recipe(shadows="volumes")``
-- stencil shadow volumes, z-fail with caps (reported by run.py as
``chiaroscuro-volumes``, not counted as a peer).

If the package is not installed but the repository's ``src/`` is next to this
file (``benchmarks/peers/`` inside the repo), that ``src/`` is used.
"""

from __future__ import annotations

import importlib
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from _common import parse_args, run_peer  # noqa: E402


def _import_chiaroscuro():
    try:
        import chiaroscuro as cs  # noqa: F401
    except ImportError:
        src = os.path.normpath(os.path.join(HERE, "..", "..", "src"))
        if os.path.isdir(os.path.join(src, "chiaroscuro")) and src not in sys.path:
            sys.path.insert(0, src)
        import chiaroscuro as cs  # raises ImportError -> "not installed"
    return cs


def setup(scene_desc, args):
    cs = _import_chiaroscuro()
    import numpy as np

    scene = cs.Scene()
    for obj in scene_desc["objects"]:
        mesh = cs.Mesh(np.ascontiguousarray(obj["vertices"], dtype=np.float32),
                       np.ascontiguousarray(obj["faces"], dtype=np.uint32))
        material = cs.Material(diffuse=tuple(obj["color"]), specular=tuple(obj["specular"]),
                               shininess=float(obj["shininess"]))
        scene.add(mesh, material=material)

    light = scene_desc["light"]
    lp, lt = np.asarray(light["position"]), np.asarray(light["target"])
    scene.add_light(cs.DirectionalLight(direction=tuple((lt - lp).tolist()),  # (-5, -10, -5)
                                        color=tuple(light["color"]), intensity=float(light["intensity"])))

    cam = scene_desc["camera"]
    camera = cs.Camera.look_at(eye=cam["eye"], target=cam["target"], up=cam["up"],
                               fov_y=cam["fov_y"], near=cam["near"], far=cam["far"])
    renderer = cs.Renderer(width=scene_desc["width"], height=scene_desc["height"])
    # None: the library default; --map-size / --pcf: the shadow map's size and kernel (default: the library's).
    settings = {k: v for k, v in (("shadow_map_size", getattr(args, "map_size", None)),
                                  ("shadow_pcf", getattr(args, "pcf", None))) if v is not None}
    recipe = cs.Recipe(shadows=args.shadows, **settings) if args.shadows else None
    # chiaroscuro keeps a still scene's shadow map from frame to frame (pygfx and pyrender redraw theirs every
    # frame). --map-every-frame: the scene changes every frame (its version moves; nothing visible changes),
    # so the map is redrawn for every frame, as the peers' are.
    every_frame = args.shadows == "map" and args.map_every_frame
    # The light pass culls closed casters' back faces; --map-cull-none: as before it did. A module switch, set
    # before every frame, since the rows of run_pair.py interleave in one process.
    shadow_map = importlib.import_module(cs.__name__ + ".techniques.shadows.shadow_map")
    cull = not getattr(args, "map_cull_none", False)

    def render_and_read():
        if every_frame:
            scene.ambient = scene.ambient  # a new scene version: the shadow map is out of date
        shadow_map.CULL_CLOSED_CASTERS = cull
        frame = renderer.render(scene, camera, recipe)
        return frame.image_array()  # (H, W, 4) uint8 sRGB

    info = {"version": getattr(cs, "__version__", "?"),
            "shading": "Blinn-Phong (cs.Material diffuse/specular/shininess)",
            "aa": "library default",
            "readback": "renderer.render() + frame.image_array() -> numpy RGBA uint8",
            "module": os.path.dirname(getattr(cs, "__file__", "") or "?")}
    if recipe is not None:
        if args.shadows == "map":
            info["shadow_settings"] = (f"Recipe(shadows='map'): {recipe.shadow_map_size}x{recipe.shadow_map_size} map, "
                                       f"{recipe.shadow_pcf}x{recipe.shadow_pcf} PCF, fitted to the scene bounds, "
                                       + ("redrawn every frame (--map-every-frame)" if every_frame
                                          else "cached while the scene is static")
                                       + ("; every caster's back faces drawn too (--map-cull-none)" if not cull
                                          else "; closed casters' back faces culled"))
        else:
            info["shadow_settings"] = (f"Recipe(shadows='volumes'): stencil shadow volumes, z-fail with caps, "
                                       f"silhouettes on the {recipe.volume_silhouettes}")
    try:  # optional, informational only
        import wgpu

        a = wgpu.gpu.request_adapter_sync().info
        info["adapter"] = f"{a.get('device', '?')} ({a.get('backend_type', '?')})"
        info["wgpu_version"] = wgpu.__version__
    except Exception:
        pass
    return render_and_read, info


if __name__ == "__main__":
    run_peer("chiaroscuro", setup, parse_args())
