#!/usr/bin/env python
"""Peer-comparison benchmark: the same "peer scene" in vispy, pygfx, pyrender
and chiaroscuro, each in its own subprocess, back to back.

Usage::

    python benchmarks/peers/run.py [--size 1024x768] [--frames 30] [--json FILE]
                                   [--peers vispy,pygfx,pyrender,chiaroscuro]
                                   [--save-dir DIR] [--peer-python PY] [--repeat N]
                                   [--shadows] [--strict] [-v]

Every timed frame is *render + readback into a numpy array*; 5 warm-up frames
(``--warmup``) are rendered first. The table lists the median, p10 and p90
frame time, the triangle count and the ratio chiaroscuro / peer, followed by
the verdict of the target "chiaroscuro <= 0.5 x the fastest peer".

``--shadows``: the same scene with the directional light casting shadows --
pygfx ``light.cast_shadow`` (+ ``cast_shadow``/``receive_shadow`` on every
mesh), pyrender ``RenderFlags.SHADOWS_DIRECTIONAL``, chiaroscuro
``Recipe(shadows="map")``; vispy has no shadow support and is reported as
skipped. An extra row ``chiaroscuro-volumes`` (``Recipe(shadows="volumes")``,
stencil shadow volumes) is measured for information and is not a peer. The
target becomes "the shadow-map frame <= 0.5 x the fastest peer measured in
the same run".

Interpreters: every runner uses this interpreter (``sys.executable``) unless
``--peer-python`` (or the env var ``PEERS_PYTHON``) names another one for the
three peers, or a ``.venv-peers`` venv exists at the repository root, in which
case the peers run in ``.venv-peers/bin/python`` and chiaroscuro stays here.
A peer whose import fails is reported as not installed and skipped.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)

from _common import NOT_INSTALLED_EXIT, RESULT_PREFIX  # noqa: E402

PEERS = ("vispy", "pygfx", "pyrender")
ALL = PEERS + ("chiaroscuro",)
TARGET_RATIO = 0.5
INSTALL_HINT = "not installed (pip install chiaroscuro[peers])"

# --shadows mode: the rows, the runner script of each and the value of its --shadows.
SHADOW_ROWS = ("vispy", "pygfx", "pyrender", "chiaroscuro", "chiaroscuro-volumes")
SHADOW_RUNNERS = {"pygfx": ("pygfx", "map"), "pyrender": ("pyrender", "map"),
                  "chiaroscuro": ("chiaroscuro", "map"), "chiaroscuro-volumes": ("chiaroscuro", "volumes")}
#: peers without any shadow support: reported, not run
NO_SHADOWS = {"vispy": "no shadow support (skipped)"}
#: rows measured in --shadows mode that are not peers (information only)
NOT_PEERS = ("chiaroscuro-volumes",)

# Extra environment per runner (GL contexts differ; set before any GL import).
PEER_ENV = {
    "vispy": {"EGL_PLATFORM": "surfaceless"},
    "pyrender": {"PYOPENGL_PLATFORM": "egl", "EGL_PLATFORM": "surfaceless"},
    "pygfx": {},
    "chiaroscuro": {},
}


def parse_size(text: str):
    try:
        w, h = text.lower().split("x")
        return int(w), int(h)
    except Exception as exc:  # pragma: no cover
        raise argparse.ArgumentTypeError(f"--size must look like 1024x768, got {text!r}") from exc


def pick_python(peer: str, args) -> str:
    if peer == "chiaroscuro":
        return sys.executable
    if args.peer_python:
        return args.peer_python
    alt = os.path.join(REPO, ".venv-peers", "bin", "python")
    if os.path.exists(alt):
        return alt
    return sys.executable


def run_one(label: str, args, w: int, h: int, xdg_dir: str) -> dict:
    """Run one row's runner in a subprocess; `label` is the row (a peer, or chiaroscuro-volumes)."""
    peer, shadows = SHADOW_RUNNERS[label] if args.shadows else (label, None)
    py = pick_python(peer, args)
    cmd = [py, os.path.join(HERE, f"run_{peer}.py"), "--width", str(w), "--height", str(h),
           "--frames", str(args.frames), "--warmup", str(args.warmup)]
    if shadows:
        cmd += ["--shadows", shadows]
    if args.save_dir:
        os.makedirs(args.save_dir, exist_ok=True)
        name = label if not shadows or label in NOT_PEERS else f"{label}-shadows"
        cmd += ["--save", os.path.join(args.save_dir, f"{name}.png")]
    env = dict(os.environ)
    for key, value in PEER_ENV.get(peer, {}).items():
        env.setdefault(key, value)  # an explicitly exported value wins
    env.setdefault("XDG_RUNTIME_DIR", xdg_dir)  # silences Mesa/lavapipe WSI warnings
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=args.timeout,
                              cwd=REPO)
    except subprocess.TimeoutExpired:
        return {"peer": label, "status": "error", "error": f"timed out after {args.timeout}s",
                "python": py}
    except OSError as exc:
        return {"peer": label, "status": "error", "error": f"cannot start {py}: {exc}", "python": py}
    wall = time.perf_counter() - t0
    result = None
    for line in proc.stdout.splitlines():
        if line.startswith(RESULT_PREFIX):
            result = json.loads(line[len(RESULT_PREFIX):])
    if result is None:
        missing = "ModuleNotFoundError" in (proc.stderr or "")
        status = "not_installed" if proc.returncode == NOT_INSTALLED_EXIT or missing else "error"
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-5:]
        result = {"peer": label, "status": status, "error": " | ".join(tail) or f"exit {proc.returncode}"}
    result["peer"] = label  # chiaroscuro-volumes runs run_chiaroscuro.py
    result.setdefault("python", py)
    result["subprocess_wall_s"] = round(wall, 2)
    if args.verbose and proc.stderr.strip():
        sys.stderr.write(f"--- {peer} stderr ---\n{proc.stderr}\n")
    return result


def merge_rounds(runs: list) -> dict:
    """Pool the frame times of several rounds of one peer into one result."""
    ok = [r for r in runs if r["status"] == "ok"]
    if len(runs) == 1 or not ok:
        return runs[0]
    import numpy as np

    pooled = np.concatenate([np.asarray(r["times_ms"]) for r in ok])
    merged = dict(ok[-1])
    merged.update({"frames": int(pooled.size), "times_ms": [float(x) for x in pooled],
                   "median_ms": float(np.median(pooled)), "p10_ms": float(np.percentile(pooled, 10)),
                   "p90_ms": float(np.percentile(pooled, 90)), "rounds": len(ok),
                   "round_medians_ms": [r["median_ms"] for r in ok]})
    failed = [r.get("error", r["status"]) for r in runs if r["status"] != "ok"]
    if failed:
        merged["failed_rounds"] = failed
    if all("stock_with_depth_median_ms" in r for r in ok):
        merged["stock_with_depth_median_ms"] = float(np.median([r["stock_with_depth_median_ms"] for r in ok]))
    return merged


def fmt_table(results: list, cs_median):
    header = ("peer", "median ms", "p10 ms", "p90 ms", "triangles", "chiaroscuro/peer")
    rows = []
    for r in results:
        if r["status"] == "ok":
            own = r["peer"] == "chiaroscuro" or r["peer"] in NOT_PEERS
            ratio = "-" if own or cs_median is None else f"{cs_median / r['median_ms']:.2f}x"
            rows.append((r["peer"], f"{r['median_ms']:.1f}", f"{r['p10_ms']:.1f}", f"{r['p90_ms']:.1f}",
                         str(r["triangles"]), ratio))
        elif r["status"] == "not_installed":
            msg = INSTALL_HINT if r["peer"] != "chiaroscuro" else "not importable (pip install -e .)"
            rows.append((r["peer"], msg, "", "", "", ""))
        elif r["status"] == "unsupported":
            rows.append((r["peer"], r["error"], "", "", "", ""))
        else:
            rows.append((r["peer"], "error: " + str(r.get("error", "?"))[:90], "", "", "", ""))
    widths = [len(hd) for hd in header]
    for row in rows:
        for i, c in enumerate(row):
            if row[2] or i == 0:  # message rows do not size the numeric columns
                widths[i] = max(widths[i], len(c))
    lines = ["  ".join(h.ljust(widths[i]) for i, h in enumerate(header)),
             "  ".join("-" * widths[i] for i in range(len(header)))]
    for row in rows:
        if row[2]:
            lines.append("  ".join(c.ljust(widths[i]) if i == 0 else c.rjust(widths[i]) for i, c in enumerate(row)))
        else:  # message rows span the remaining columns
            lines.append(row[0].ljust(widths[0]) + "  " + row[1])
    return "\n".join(lines)


def verdict(results: list, shadows: bool = False) -> dict:
    ok = {r["peer"]: r for r in results if r["status"] == "ok"}
    peers_ok = [ok[p] for p in PEERS if p in ok]
    cs = ok.get("chiaroscuro")
    if shadows:
        target = f"chiaroscuro shadow-map frame <= {TARGET_RATIO} x fastest peer (same run, shadows on)"
    else:
        target = f"chiaroscuro <= {TARGET_RATIO} x fastest peer"
    if cs is None or not peers_ok:
        why = "chiaroscuro did not run" if cs is None else "no peer ran"
        return {"target": target, "met": None, "reason": why}
    fastest = min(peers_ok, key=lambda r: r["median_ms"])
    ratio = cs["median_ms"] / fastest["median_ms"]
    return {"target": target, "met": bool(ratio <= TARGET_RATIO),
            "fastest_peer": fastest["peer"], "fastest_peer_median_ms": fastest["median_ms"],
            "chiaroscuro_median_ms": cs["median_ms"], "ratio": ratio,
            "budget_ms": TARGET_RATIO * fastest["median_ms"]}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--size", type=parse_size, default=(1024, 768), help="WxH, default 1024x768")
    p.add_argument("--frames", type=int, default=30, help="timed frames per peer (default 30)")
    p.add_argument("--warmup", type=int, default=5, help="untimed warm-up frames (default 5)")
    p.add_argument("--json", default=None, help="write all results to this JSON file")
    p.add_argument("--peers", default=None,
                   help="comma list, default: all four (with --shadows also chiaroscuro-volumes)")
    p.add_argument("--save-dir", default=None, help="save each peer's last frame as PNG here")
    p.add_argument("--peer-python", default=os.environ.get("PEERS_PYTHON"),
                   help="interpreter for vispy/pygfx/pyrender (default: .venv-peers if present, else this one)")
    p.add_argument("--timeout", type=float, default=600.0, help="per-peer subprocess timeout (s)")
    p.add_argument("--repeat", type=int, default=1,
                   help="run all peers this many rounds (interleaved) and pool the frame times")
    p.add_argument("--shadows", action="store_true",
                   help="the directional light casts shadows (shadow maps; vispy skipped; "
                        "adds chiaroscuro-volumes)")
    p.add_argument("--strict", action="store_true", help="exit 1 if the target is not met")
    p.add_argument("-v", "--verbose", action="store_true", help="echo the runners' stderr")
    args = p.parse_args(argv)
    w, h = args.size
    rows = SHADOW_ROWS if args.shadows else ALL
    wanted = [s.strip() for s in (args.peers or ",".join(rows)).split(",") if s.strip()]
    unknown = [s for s in wanted if s not in rows]
    if unknown:
        p.error(f"unknown peer(s) {unknown}; choose from {rows}")

    mode = ", shadows on (the directional light casts shadows)" if args.shadows else ""
    print(f"peer scene {w}x{h}{mode}, {args.warmup} warm-up + {args.frames} timed frames "
          f"(render + readback to numpy) per peer, one subprocess each", flush=True)
    order = [x for x in rows if x in wanted]
    rounds = {peer: [] for peer in order}
    if args.shadows:
        for peer in [x for x in order if x in NO_SHADOWS]:
            print(f"  {peer}: {NO_SHADOWS[peer]}", flush=True)
            rounds[peer].append({"peer": peer, "status": "unsupported", "error": NO_SHADOWS[peer]})
    with tempfile.TemporaryDirectory(prefix="peers-xdg-") as xdg:
        os.chmod(xdg, 0o700)
        for rnd in range(max(1, args.repeat)):
            for peer in order:
                if (rnd and rounds[peer][0]["status"] != "ok") or (args.shadows and peer in NO_SHADOWS):
                    continue  # missing / broken / shadowless peers are not retried
                label = f"round {rnd + 1}: " if args.repeat > 1 else ""
                print(f"  {label}running {peer} ...", end="", flush=True)
                r = run_one(peer, args, w, h, xdg)
                if peer == "vispy" and r["status"] == "error" and "PEERS_VISPY_APP" not in os.environ:
                    # EGL unusable here: retry the subprocess with vispy's OSMesa backend
                    PEER_ENV["vispy"]["PEERS_VISPY_APP"] = "osmesa"
                    r2 = run_one(peer, args, w, h, xdg)
                    if r2["status"] == "ok":
                        r2["egl_error"] = r.get("error")
                    r = r2 if r2["status"] != "not_installed" else r
                status = f"{r['median_ms']:.1f} ms" if r["status"] == "ok" else r["status"]
                print(f" {status}", flush=True)
                rounds[peer].append(r)
    results = [merge_rounds(rounds[peer]) for peer in order]

    cs = next((r for r in results if r["peer"] == "chiaroscuro" and r["status"] == "ok"), None)
    cs_median = cs["median_ms"] if cs else None
    print()
    print(fmt_table(results, cs_median))
    v = verdict(results, args.shadows)
    print()
    if v["met"] is None:
        print(f"target {v['target']}: n/a ({v['reason']})")
    else:
        print(f"target {v['target']}: {'MET' if v['met'] else 'NOT MET'} -- chiaroscuro "
              f"{v['chiaroscuro_median_ms']:.1f} ms vs {v['fastest_peer']} {v['fastest_peer_median_ms']:.1f} ms "
              f"(ratio {v['ratio']:.2f}, budget {v['budget_ms']:.1f} ms)")
    for r in results:
        if r["status"] == "ok" and r["peer"] in NOT_PEERS and v.get("fastest_peer_median_ms"):
            print(f"info (not a peer): {r['peer']} {r['median_ms']:.1f} ms = "
                  f"{r['median_ms'] / v['fastest_peer_median_ms']:.2f} x {v['fastest_peer']}")
    for r in results:
        if r.get("failed_rounds"):
            print(f"warning: {r['peer']} failed in {len(r['failed_rounds'])} round(s): {r['failed_rounds'][0][:200]}")
    for r in results:
        if r["status"] == "ok" and r["peer"] == "pyrender" and "stock_with_depth_median_ms" in r:
            print(f"note: pyrender stock render() (colour + depth readback) median "
                  f"{r['stock_with_depth_median_ms']:.1f} ms; table uses colour-only readback")

    if args.json:
        payload = {"size": [w, h], "frames": args.frames, "warmup": args.warmup, "repeat": args.repeat,
                   "shadows": bool(args.shadows),
                   "machine": {"platform": platform.platform(), "processor": platform.processor(),
                               "cpu_count": os.cpu_count()},
                   "results": results, "verdict": v}
        with open(args.json, "w") as f:
            json.dump(payload, f, indent=2)
        print(f"wrote {args.json}")
    if args.strict and v["met"] is not True:
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
