"""Shared plumbing for the per-peer runner scripts.

Every ``run_<peer>.py`` is executed in its own subprocess by ``run.py``. It
builds the peer scene, renders ``warmup`` untimed frames and then ``frames``
timed frames, where each timed frame is *render + readback into a numpy
array*. The result is printed as one line ``PEER_RESULT {json}`` on stdout.

A peer whose import fails reports ``status: "not_installed"`` instead of
crashing; any other failure reports ``status: "error"``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
import traceback

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
if HERE not in sys.path:
    sys.path.insert(0, HERE)

RESULT_PREFIX = "PEER_RESULT "
NOT_INSTALLED_EXIT = 3
#: chiaroscuro's shadow map in the rows measured against the peers: the peers' texel density. pygfx's map is a
#: fixed 1024² over the 14.28 units its runner fits the shadow camera to, pyrender's 2048² over 2 × 14.28;
#: chiaroscuro fits its map to this scene's 14.21 × 12.77 units, so 1024² is the same density (slightly finer),
#: where the library's default 2048² holds four times the texels.
PEER_MAP_SIZE = 1024


def parse_args(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--width", type=int, default=1024)
    p.add_argument("--height", type=int, default=768)
    p.add_argument("--frames", type=int, default=30)
    p.add_argument("--warmup", type=int, default=5)
    p.add_argument("--save", default=None, help="write the last frame to this PNG")
    # Shadow mode (run.py --shadows): the directional light casts shadows.
    # "map" = shadow map (every peer); "volumes" = stencil shadow volumes
    # (chiaroscuro only). A bare --shadows means "map".
    p.add_argument("--shadows", nargs="?", const="map", default=None, choices=("map", "volumes"),
                   help="the directional light casts shadows (map, or volumes for chiaroscuro)")
    # chiaroscuro only: redraw the shadow map every frame, as the peers do (it is cached for a still scene).
    p.add_argument("--map-every-frame", action="store_true",
                   help="chiaroscuro: the scene changes every frame, so its shadow map is redrawn every frame")
    # chiaroscuro only: the shadow map's size and PCF kernel (default: the library's, Recipe()).
    p.add_argument("--map-size", type=int, default=None,
                   help=f"chiaroscuro: shadow_map_size (default: the library's; {PEER_MAP_SIZE} = the peers' texel density)")
    p.add_argument("--pcf", type=int, default=None, help="chiaroscuro: shadow_pcf, the PCF kernel (default: the library's)")
    # chiaroscuro only: the light pass as before it culled closed casters' back faces (shadow_map.CULL_CLOSED_CASTERS).
    p.add_argument("--map-cull-none", action="store_true",
                   help="chiaroscuro: draw every caster's back faces into the shadow map too (nothing culled)")
    return p.parse_args(argv)


def emit(result: dict) -> None:
    sys.stdout.write(RESULT_PREFIX + json.dumps(result) + "\n")
    sys.stdout.flush()


def not_installed(peer: str, exc: BaseException) -> None:
    emit({"peer": peer, "status": "not_installed", "error": f"{type(exc).__name__}: {exc}"})
    sys.exit(NOT_INSTALLED_EXIT)


def save_png(img: np.ndarray, path: str) -> None:
    try:
        from PIL import Image
    except Exception:  # pragma: no cover
        return
    img = np.asarray(img)
    if img.dtype != np.uint8:
        img = np.clip(img * (255.0 if img.max() <= 1.0 else 1.0), 0, 255).astype(np.uint8)
    Image.fromarray(np.ascontiguousarray(img)).save(path)


def held(render_and_read):
    """``render_and_read`` whose image is made a numpy array in host memory inside the timed call (some APIs
    return views / memoryviews); the last image is kept as ``.last``."""
    def frame():
        frame.last = np.asarray(render_and_read())
    frame.last = None
    return frame


def time_frames(render_and_read, frames: int, warmup: int):
    """Call ``render_and_read()`` (must return a numpy image) warmup+frames times.

    Returns (wall ms, process CPU ms of the timed frames, last image).
    """
    frame = held(render_and_read)
    for _ in range(warmup):
        frame()
    times, cpu = [], []
    for _ in range(frames):
        c0, t0 = time.process_time(), time.perf_counter()
        frame()
        times.append((time.perf_counter() - t0) * 1000.0)
        cpu.append((time.process_time() - c0) * 1000.0)
    return times, cpu, frame.last


def spread_ms(prefix: str, xs) -> dict:
    """{prefix}median_ms, {prefix}p10_ms, {prefix}p25_ms, {prefix}p75_ms, {prefix}p90_ms of ``xs``."""
    t = np.asarray(xs, dtype=float)
    return {f"{prefix}median_ms": float(np.median(t)),
            **{f"{prefix}p{q}_ms": float(np.percentile(t, q)) for q in (10, 25, 75, 90)}}


def run_peer(peer: str, setup, args=None) -> None:
    """Generic driver.

    ``setup(scene, args)`` returns ``(render_and_read, info_dict)``; it may raise
    ImportError (reported as not installed).
    """
    args = args or parse_args()
    from peer_scene import build_peer_scene

    scene = build_peer_scene(args.width, args.height)
    try:
        t0 = time.perf_counter()
        render_and_read, info = setup(scene, args)
        setup_s = time.perf_counter() - t0
    except ImportError as exc:
        not_installed(peer, exc)
        return
    except Exception as exc:  # pragma: no cover - reported, not raised
        emit({"peer": peer, "status": "error", "error": f"{type(exc).__name__}: {exc}",
              "traceback": traceback.format_exc()})
        sys.exit(1)
    try:
        times, cpu, img = time_frames(render_and_read, args.frames, args.warmup)
    except Exception as exc:  # pragma: no cover
        emit({"peer": peer, "status": "error", "error": f"{type(exc).__name__}: {exc}",
              "traceback": traceback.format_exc()})
        sys.exit(1)
    img = np.asarray(img)
    if args.save:
        save_png(img, args.save)
    emit({
        "peer": peer,
        "status": "ok",
        "width": args.width,
        "height": args.height,
        "frames": len(times),
        "warmup": args.warmup,
        "times_ms": [round(x, 4) for x in times],
        "cpu_times_ms": [round(x, 4) for x in cpu],
        **spread_ms("", times),
        **spread_ms("cpu_", cpu),
        "triangles": int(scene["triangle_count"]),
        "image_shape": list(img.shape),
        "image_dtype": str(img.dtype),
        "image_mean": float(img[..., :3].mean()) if img.ndim == 3 else float(img.mean()),
        "setup_s": round(setup_s, 3),
        "shadows": args.shadows,
        "python": sys.executable,
        "platform": platform.platform(),
        **info,
    })
