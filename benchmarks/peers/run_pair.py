"""Peer runner: one peer (vispy or pygfx, both offscreen in-process) and chiaroscuro in ONE process, their
frames interleaved (peer, chiaroscuro, peer, chiaroscuro, …), so the load of a shared machine hits both
alike.  Per frame: wall ms and process CPU ms (time.process_time), medians and p25–p75, and chiaroscuro ÷
peer per pair of neighbouring frames.

``--shadows``: chiaroscuro's map redrawn every frame (``--map-every-frame``) at the peers' texel density
(``_common.PEER_MAP_SIZE``, 1024²; ``--map-size`` to change it), the fair row, first; then the same with a 5 × 5
PCF (pygfx's filter footprint), at the library's default 2048², and with nothing culled in the light pass (every
caster's back faces drawn too, as before it culled closed casters'), for information; and the map cached for the
still scene beside them.  Usage (run.py runs it)::

    python benchmarks/peers/run_pair.py --peer pygfx --width 1024 --height 768 --frames 30 [--shadows]

Prints one ``PEER_RESULT {json}`` line, as the single-peer runners do.
"""

from __future__ import annotations

import argparse
import importlib
import os
import platform
import sys
import traceback

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from _common import PEER_MAP_SIZE, emit, held, not_installed, parse_args, save_png, spread_ms  # noqa: E402

#: Peers that render offscreen in the calling process (pyrender patches GL globally: its own process).
IN_PROCESS = ("vispy", "pygfx")
REDRAWN, CACHED = "chiaroscuro (map redrawn every frame)", "chiaroscuro (map cached)"
#: Information beside the fair row: pygfx's filter footprint (its 17 taps sit at offsets up to ±2 texels: a
#: 5 × 5 PCF covers them all), and the library's default map (2048², four times the peers' texels).
REDRAWN_PCF5, REDRAWN_DEFAULT = "chiaroscuro (map redrawn, 5x5 PCF)", "chiaroscuro (map redrawn, 2048² default)"
#: Information too: the fair row with the light pass drawing closed casters' back faces as well (as before it culled).
REDRAWN_UNCULLED = "chiaroscuro (map redrawn, nothing culled)"


def chiaroscuro_rows(shadows: str | None, map_size: int | None = None) -> list:
    """(row label, --map-every-frame, --map-size, --pcf, --map-cull-none) of chiaroscuro's rows beside a peer: the
    fair row (map redrawn every frame at `map_size`, default the peers' texel density PEER_MAP_SIZE) first."""
    if shadows == "map":
        size = map_size or PEER_MAP_SIZE
        return [(REDRAWN, True, size, None, False), (REDRAWN_PCF5, True, size, 5, False),
                (REDRAWN_DEFAULT, True, None, None, False), (REDRAWN_UNCULLED, True, size, None, True),
                (CACHED, False, size, None, False)]
    return [("chiaroscuro", False, None, None, False)]


def slug(label: str) -> str:
    """A file-name form of a row's label, ASCII letters, digits and dashes: 'chiaroscuro (map cached)' ->
    'chiaroscuro-map-cached', 'chiaroscuro (map redrawn, 2048² default)' -> 'chiaroscuro-map-redrawn-2048-default'."""
    return "-".join("".join(c if c.isascii() and c.isalnum() else " " for c in label).split())


def pair_result(peer: str, samples: dict) -> dict:
    """Each row's wall / CPU spread and chiaroscuro ÷ peer per pair (x, cpu_x with p25–p75)."""
    from chiaroscuro.bench.interleave import compare

    rows = {}
    for label, s in samples.items():
        row = {"times_ms": [round(x, 4) for x in s.wall], "cpu_times_ms": [round(x, 4) for x in s.cpu],
               **spread_ms("", s.wall), **spread_ms("cpu_", s.cpu)}
        if label != peer:
            row.update(compare(s, samples[peer], "over_peer_"))
        rows[label] = row
    return rows


def main(argv=None) -> int:
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--peer", required=True, choices=IN_PROCESS)
    known, rest = pre.parse_known_args(argv)
    args = parse_args(rest)
    peer = known.peer
    from peer_scene import build_peer_scene

    scene = build_peer_scene(args.width, args.height)
    frames, info = {}, {}
    try:
        render, info = importlib.import_module(f"run_{peer}").setup(scene, args)
        frames[peer] = held(render)
    except ImportError as exc:
        not_installed(peer, exc)
        return 3
    except Exception as exc:  # reported, not raised
        emit({"peer": peer, "status": "error", "error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc()})
        return 1
    try:
        run_cs = importlib.import_module("run_chiaroscuro")
        for label, every_frame, size, pcf, cull_none in chiaroscuro_rows(args.shadows, args.map_size):
            row_args = {**vars(args), "map_every_frame": every_frame, "map_size": size, "map_cull_none": cull_none,
                        "pcf": args.pcf if pcf is None else pcf}  # --pcf applies to the rows that name none
            render, cs_info = run_cs.setup(scene, argparse.Namespace(**row_args))
            info.setdefault("chiaroscuro_settings", {})[label] = cs_info.get("shadow_settings")
            frames[label] = held(render)
        from chiaroscuro.bench.interleave import run_interleaved  # importable now: run_chiaroscuro found it

        samples = run_interleaved(frames, args.frames, args.warmup)
    except Exception as exc:
        emit({"peer": peer, "status": "error", "error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc()})
        return 1
    if args.save:
        root, ext = os.path.splitext(args.save)
        for label, fn in frames.items():
            save_png(fn.last, args.save if label == peer else f"{root}-{slug(label)}{ext}")
    emit({"peer": peer, "status": "ok", "mode": "in-process", "width": args.width, "height": args.height,
          "frames": args.frames, "warmup": args.warmup, "shadows": args.shadows,
          "order": list(frames), "triangles": int(scene["triangle_count"]), "rows": pair_result(peer, samples),
          "chiaroscuro_version": cs_info.get("version"), "python": sys.executable, "platform": platform.platform(),
          **info})
    return 0


if __name__ == "__main__":
    sys.exit(main())
