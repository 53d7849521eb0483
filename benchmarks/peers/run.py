#!/usr/bin/env python
"""Peer-comparison benchmark: the same "peer scene" in vispy, pygfx, pyrender
and chiaroscuro.

Usage::

    python benchmarks/peers/run.py [--size 1024x768] [--frames 30] [--json FILE]
                                   [--peers vispy,pygfx,pyrender,chiaroscuro]
                                   [--save-dir DIR] [--peer-python PY] [--repeat N]
                                   [--shadows] [--subprocess] [--strict] [-v]

Every timed frame is *render + readback into a numpy array*; 5 warm-up frames
(``--warmup``) are rendered first; wall ms and process CPU ms per frame.

The fair figures first: the peers that render offscreen in-process (vispy,
pygfx) are measured in ONE process with chiaroscuro, their frames interleaved
(peer, chiaroscuro, peer, chiaroscuro, …; ``run_pair.py``), and the ratio
chiaroscuro ÷ peer is the median of the per-pair ratios (p25–p75 beside it).
Then every row in its own subprocess, back to back (the only way for pyrender,
which patches GL globally; ``--subprocess`` measures every peer this way only).
The verdict: "chiaroscuro <= 0.6 x every peer" (issue 13), from the
interleaved ratio where there is one.

``--shadows``: the same scene with the directional light casting shadows --
pygfx ``light.cast_shadow`` (+ ``cast_shadow``/``receive_shadow`` on every
mesh), pyrender ``RenderFlags.SHADOWS_DIRECTIONAL``, chiaroscuro
``Recipe(shadows="map")``; vispy has no shadow support and is reported as
skipped. chiaroscuro's map is redrawn every frame (``chiaroscuro-redrawn``,
the fair row, first: the peers redraw theirs) and cached for the still scene
beside it; ``chiaroscuro-volumes`` (stencil shadow volumes) is measured for
information and is not a peer. The target becomes "the redrawn shadow-map
frame <= 0.4 x every peer".

Interpreters: every runner uses this interpreter (``sys.executable``) unless
``--peer-python`` (or the env var ``PEERS_PYTHON``) names another one for the
three peers, or a ``.venv-peers`` venv exists at the repository root, in which
case the peers (and their in-process pairs) run in ``.venv-peers/bin/python``
and chiaroscuro alone stays here. A peer whose import fails is reported as not
installed and skipped.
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

from _common import NOT_INSTALLED_EXIT, PEER_MAP_SIZE, RESULT_PREFIX  # noqa: E402

PEERS = ("vispy", "pygfx", "pyrender")
ALL = PEERS + ("chiaroscuro",)
#: Issue 13's goals: the peer scene <= 0.6 x vispy (every peer), the redrawn shadow-map frame <= 0.4 x pygfx.
TARGET_RATIO = 0.6
SHADOW_TARGET_RATIO = 0.4
INSTALL_HINT = "not installed (pip install chiaroscuro[peers])"
#: Peers measured in one process with chiaroscuro, frames interleaved (run_pair.py): offscreen in-process.
IN_PROCESS = ("vispy", "pygfx")

# --shadows mode: the rows and each one's runner script and arguments; the fair chiaroscuro row first.
SHADOW_ROWS = ("vispy", "pygfx", "pyrender", "chiaroscuro-redrawn", "chiaroscuro", "chiaroscuro-volumes")
SHADOW_RUNNERS = {"pygfx": ("pygfx", ["--shadows", "map"]), "pyrender": ("pyrender", ["--shadows", "map"]),
                  "chiaroscuro-redrawn": ("chiaroscuro", ["--shadows", "map", "--map-every-frame", "--map-size", str(PEER_MAP_SIZE)]),
                  "chiaroscuro": ("chiaroscuro", ["--shadows", "map", "--map-size", str(PEER_MAP_SIZE)]),
                  "chiaroscuro-volumes": ("chiaroscuro", ["--shadows", "volumes"])}
#: The chiaroscuro row the verdict judges: with shadows, the map redrawn every frame as the peers' are.
FAIR_ROW = {False: "chiaroscuro", True: "chiaroscuro-redrawn"}
#: peers without any shadow support: reported, not run
NO_SHADOWS = {"vispy": "no shadow support (skipped)"}
#: rows measured in --shadows mode that are not peers (information only)
NOT_PEERS = ("chiaroscuro-volumes",)
OURS = ("chiaroscuro", "chiaroscuro-redrawn") + NOT_PEERS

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


def runner_for(label: str, shadows: bool) -> tuple:
    """(the peer whose interpreter and GL environment it needs, runner script, its extra arguments) of a row;
    `pair:<peer>` is that peer and chiaroscuro in one process."""
    if label.startswith("pair:"):
        peer = label[len("pair:"):]
        return peer, "pair", ["--peer", peer] + (["--shadows", "map"] if shadows else [])
    if shadows:
        peer, extra = SHADOW_RUNNERS[label]
        return peer, peer, list(extra)
    return label, label, []


def run_one(label: str, args, w: int, h: int, xdg_dir: str) -> dict:
    """Run one row's runner in a subprocess; `label` is the row (a peer, chiaroscuro-…, or pair:<peer>)."""
    peer, script, extra = runner_for(label, args.shadows)
    py = pick_python(peer, args)
    cmd = [py, os.path.join(HERE, f"run_{script}.py"), "--width", str(w), "--height", str(h),
           "--frames", str(args.frames), "--warmup", str(args.warmup)] + extra
    if args.save_dir:
        os.makedirs(args.save_dir, exist_ok=True)
        name = label.replace(":", "-") + ("-shadows" if args.shadows and label not in NOT_PEERS else "")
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
        sys.stderr.write(f"--- {label} stderr ---\n{proc.stderr}\n")
    return result


def merge_pairs(runs: list) -> dict:
    """Pool several rounds of one in-process pair: each row's frames concatenated, round after round, and the
    spreads and per-pair ratios computed again over them (run_pair.py's pair_result)."""
    ok = [r for r in runs if r["status"] == "ok"]
    if len(runs) == 1 or not ok:
        return runs[0]
    from run_chiaroscuro import _import_chiaroscuro
    from run_pair import pair_result

    _import_chiaroscuro()  # the repository's src/ when the package is not installed
    from chiaroscuro.bench.interleave import Samples

    labels = list(ok[-1]["rows"])
    samples = {label: Samples(sum((r["rows"][label]["times_ms"] for r in ok), []),
                              sum((r["rows"][label]["cpu_times_ms"] for r in ok), [])) for label in labels}
    for s in samples.values():
        s.gpu = [float("nan")] * len(s.wall)
    merged = dict(ok[-1])
    merged.update(rows=pair_result(ok[-1]["peer"][len("pair:"):], samples), rounds=len(ok),
                  frames=len(samples[labels[0]].wall))
    failed = [r.get("error", r["status"]) for r in runs if r["status"] != "ok"]
    if failed:
        merged["failed_rounds"] = failed
    return merged


def merge_rounds(runs: list) -> dict:
    """Pool the frame times of several rounds of one peer into one result."""
    ok = [r for r in runs if r["status"] == "ok"]
    if len(runs) == 1 or not ok:
        return runs[0]
    import numpy as np

    from _common import spread_ms

    pooled = np.concatenate([np.asarray(r["times_ms"]) for r in ok])
    cpu = np.concatenate([np.asarray(r.get("cpu_times_ms", [np.nan] * len(r["times_ms"]))) for r in ok])
    merged = dict(ok[-1])
    merged.update({"frames": int(pooled.size), "times_ms": [float(x) for x in pooled], "cpu_times_ms": [float(x) for x in cpu],
                   **spread_ms("", pooled), **spread_ms("cpu_", cpu), "rounds": len(ok),
                   "round_medians_ms": [r["median_ms"] for r in ok]})
    failed = [r.get("error", r["status"]) for r in runs if r["status"] != "ok"]
    if failed:
        merged["failed_rounds"] = failed
    if all("stock_with_depth_median_ms" in r for r in ok):
        merged["stock_with_depth_median_ms"] = float(np.median([r["stock_with_depth_median_ms"] for r in ok]))
    return merged


def _spread(r: dict, prefix: str = "", unit: str = "ms") -> str:
    """'median (p25–p75)' of a row's {prefix}median_ms / p25 / p75 (or of its over_peer_… ratios)."""
    if unit == "x":
        return f"{r[prefix]:.2f}x ({r[prefix + '_p25']:.2f}–{r[prefix + '_p75']:.2f})"
    return f"{r[prefix + 'median_ms']:.1f} ({r[prefix + 'p25_ms']:.1f}–{r[prefix + 'p75_ms']:.1f})"


def _columns(header: tuple, rows: list, left: int = 1) -> str:
    """The first `left` columns left-aligned, the others right-aligned; rows of two cells are messages."""
    widths = [len(hd) for hd in header]
    for row in rows:
        if len(row) == len(header):
            widths = [max(w, len(c)) for w, c in zip(widths, row)]
    lines = ["  ".join(h.ljust(widths[i]) for i, h in enumerate(header)),
             "  ".join("-" * widths[i] for i in range(len(header)))]
    for row in rows:
        if len(row) == len(header):
            lines.append("  ".join(c.ljust(widths[i]) if i < left else c.rjust(widths[i]) for i, c in enumerate(row)))
        else:  # message rows span the remaining columns
            lines.append(row[0].ljust(widths[0]) + "  " + row[1])
    return "\n".join(lines)


def _message(r: dict) -> str:
    if r["status"] == "not_installed":
        return INSTALL_HINT if r["peer"] not in OURS else "not importable (pip install -e .)"
    if r["status"] == "unsupported":
        return r["error"]
    return "error: " + str(r.get("error", "?"))[:90]


def fmt_pairs(pairs: list) -> str:
    """The in-process pairs: each row's wall and CPU ms per frame, and chiaroscuro ÷ peer per pair."""
    header = ("pair", "row", "wall ms (p25-p75)", "CPU ms (p25-p75)", "chiaroscuro/peer wall", "CPU")
    rows = []
    for r in pairs:
        if r["status"] != "ok":
            rows.append((r["peer"], _message(r)))
            continue
        for label, row in r["rows"].items():
            ratio = ("-", "-") if "over_peer_x" not in row else (_spread(row, "over_peer_x", "x"),
                                                                 _spread(row, "over_peer_cpu_x", "x"))
            rows.append((r["peer"], label, _spread(row), _spread(row, "cpu_")) + ratio)
    return _columns(header, rows, left=2)


def fmt_table(results: list, cs_median):
    header = ("peer", "wall ms (p25-p75)", "p10 ms", "p90 ms", "CPU ms (p25-p75)", "triangles", "chiaroscuro/peer")
    rows = []
    for r in results:
        if r["status"] == "ok":
            own = r["peer"] in OURS
            ratio = "-" if own or cs_median is None else f"{cs_median / r['median_ms']:.2f}x"
            cpu = _spread(r, "cpu_") if "cpu_median_ms" in r else "-"
            rows.append((r["peer"], _spread(r), f"{r['p10_ms']:.1f}", f"{r['p90_ms']:.1f}", cpu, str(r["triangles"]), ratio))
        else:
            rows.append((r["peer"], _message(r)))
    return _columns(header, rows)


def verdict(results: list, shadows: bool = False, pairs: list = ()) -> dict:
    """Whether the fair chiaroscuro row is within the target ratio of every peer that ran: against a peer
    measured in one process, the median per-pair ratio; otherwise the ratio of the subprocess medians."""
    ratio_target = SHADOW_TARGET_RATIO if shadows else TARGET_RATIO
    fair = FAIR_ROW[bool(shadows)]
    if shadows:
        target = f"chiaroscuro shadow-map frame, map redrawn every frame, <= {ratio_target} x every peer (shadows on)"
    else:
        target = f"chiaroscuro <= {ratio_target} x every peer"
    ok = {r["peer"]: r for r in results if r["status"] == "ok"}
    cs = ok.get(fair)
    cs_label = "chiaroscuro (map redrawn every frame)" if shadows else "chiaroscuro"
    ratios = {}
    for p in (p for p in pairs if p["status"] == "ok"):
        ratios[p["peer"][len("pair:"):]] = (p["rows"][cs_label]["over_peer_x"], "interleaved in one process")
    for peer in PEERS:
        if peer in ok and peer not in ratios and cs is not None:
            ratios[peer] = (cs["median_ms"] / ok[peer]["median_ms"], "subprocess medians")
    if not ratios:
        why = "no peer ran" if cs is not None or pairs else "chiaroscuro did not run"
        return {"target": target, "met": None, "reason": why}
    worst = max(ratios, key=lambda peer: ratios[peer][0])
    return {"target": target, "met": bool(ratios[worst][0] <= ratio_target), "target_ratio": ratio_target,
            "ratios": {peer: {"ratio": x, "measured": how} for peer, (x, how) in ratios.items()},
            "binding_peer": worst, "ratio": ratios[worst][0], "measured": ratios[worst][1]}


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
    p.add_argument("--subprocess", action="store_true",
                   help="every row in its own subprocess, back to back (no in-process interleaved pairs)")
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
    paired = [] if args.subprocess else [x for x in IN_PROCESS if x in wanted and not (args.shadows and x in NO_SHADOWS)]
    print(f"peer scene {w}x{h}{mode}, {args.warmup} warm-up + {args.frames} timed frames (render + readback to "
          f"numpy); " + (f"{', '.join(paired)} each in one process with chiaroscuro, frames interleaved; " if paired else "")
          + "the other rows one subprocess each", flush=True)
    order = [f"pair:{x}" for x in paired] + [x for x in rows if x in wanted and x not in paired]
    rounds = {label: [] for label in order}
    if args.shadows:
        for peer in [x for x in order if x in NO_SHADOWS]:
            print(f"  {peer}: {NO_SHADOWS[peer]}", flush=True)
            rounds[peer].append({"peer": peer, "status": "unsupported", "error": NO_SHADOWS[peer]})
    with tempfile.TemporaryDirectory(prefix="peers-xdg-") as xdg:
        os.chmod(xdg, 0o700)
        for rnd in range(max(1, args.repeat)):
            for label in order:
                if (rnd and rounds[label][0]["status"] != "ok") or (args.shadows and label in NO_SHADOWS):
                    continue  # missing / broken / shadowless peers are not retried
                prefix = f"round {rnd + 1}: " if args.repeat > 1 else ""
                print(f"  {prefix}running {label} ...", end="", flush=True)
                r = run_one(label, args, w, h, xdg)
                if label in ("vispy", "pair:vispy") and r["status"] == "error" and "PEERS_VISPY_APP" not in os.environ:
                    # EGL unusable here: retry the subprocess with vispy's OSMesa backend
                    PEER_ENV["vispy"]["PEERS_VISPY_APP"] = "osmesa"
                    r2 = run_one(label, args, w, h, xdg)
                    if r2["status"] == "ok":
                        r2["egl_error"] = r.get("error")
                    r = r2 if r2["status"] != "not_installed" else r
                if r["status"] != "ok":
                    status = r["status"]
                elif "rows" in r:
                    status = ", ".join(f"{k} {row['median_ms']:.1f} ms" for k, row in r["rows"].items())
                else:
                    status = f"{r['median_ms']:.1f} ms"
                print(f" {status}", flush=True)
                rounds[label].append(r)
    pairs = [merge_pairs(rounds[label]) for label in order if label.startswith("pair:")]
    results = [merge_rounds(rounds[label]) for label in order if not label.startswith("pair:")]

    fair = FAIR_ROW[bool(args.shadows)]
    cs = next((r for r in results if r["peer"] == fair and r["status"] == "ok"), None)
    cs_median = cs["median_ms"] if cs else None
    if pairs:
        print("\nin one process, frames interleaved (the fair figures: chiaroscuro ÷ peer per pair of frames, "
              "median and p25–p75):")
        print(fmt_pairs(pairs))
    if results:
        print("\none subprocess per row, back to back" + (f" (chiaroscuro/peer: {fair}'s median ÷ the peer's)" if cs else "") + ":")
        print(fmt_table(results, cs_median))
    v = verdict(results, args.shadows, pairs)
    print()
    if v["met"] is None:
        print(f"target {v['target']}: n/a ({v['reason']})")
    else:
        others = "; ".join(f"{peer} {r['ratio']:.2f} ({r['measured']})" for peer, r in v["ratios"].items())
        print(f"target {v['target']}: {'MET' if v['met'] else 'NOT MET'} -- ratio to the binding peer "
              f"{v['binding_peer']} {v['ratio']:.2f} ({v['measured']}); every peer: {others}")
    for r in results:
        if r["status"] == "ok" and r["peer"] in NOT_PEERS and cs_median:
            print(f"info (not a peer): {r['peer']} {r['median_ms']:.1f} ms = {r['median_ms'] / cs_median:.2f} x {fair}")
    for r in pairs + results:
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
                   "pairs": pairs, "results": results, "verdict": v}
        with open(args.json, "w") as f:
            json.dump(payload, f, indent=2)
        print(f"wrote {args.json}")
    if args.strict and v["met"] is not True:
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
