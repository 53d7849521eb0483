"""Alternate `chiaroscuro bench` between two source trees (A = before a change, B = after) on one machine:
A B A B … in separate processes (two versions of the package cannot share one), then per row the median
over rounds of each run's medians, B/A for GPU, CPU-encode and wall ms.  Usage:
    python tools/bench_ab.py OLD_SRC NEW_SRC [--rounds 3] [--frames 10] [--size 1024x768] [--json out.json]
OLD_SRC / NEW_SRC: the `src` folders of two checkouts (e.g. a `git worktree` of the commit before)."""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile


def run(src: str, frames: int, size: str) -> dict:
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as f:
        out = f.name
    env = dict(os.environ, PYTHONPATH=src)
    subprocess.run([sys.executable, "-m", "chiaroscuro.cli", "bench", "--frames", str(frames), "--size", size, "--json", out],
                   env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(out, encoding="utf-8") as f:
        return json.load(f)


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("old")
    p.add_argument("new")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--frames", type=int, default=10)
    p.add_argument("--size", default="1024x768")
    p.add_argument("--json")
    a = p.parse_args()
    runs = {"A": [], "B": []}
    for k in range(a.rounds):
        for side, src in (("A", a.old), ("B", a.new)) if k % 2 == 0 else (("B", a.new), ("A", a.old)):
            runs[side].append(run(src, a.frames, a.size))
            print(f"round {k + 1}: {side} done", file=sys.stderr)
    table = {}
    for side, reports in runs.items():
        for report in reports:
            for row in report["rows"]:
                key = (row["scene"], row["technique"])
                for m in ("gpu_ms", "cpu_encode_ms", "wall_ms"):
                    table.setdefault(key, {}).setdefault((side, m), []).append(row[m])
    print(f"{'scene':<10} {'technique':<28} {'wall A':>8} {'wall B':>8} {'B/A':>6}   {'cpu A':>7} {'cpu B':>7} {'B/A':>6}   {'gpu B/A':>7}")
    rows = []
    for (scene, tech), m in table.items():
        med = {k: statistics.median(v) for k, v in m.items()}
        if ("A", "wall_ms") not in med or ("B", "wall_ms") not in med:
            continue
        ratio = lambda name: med[("B", name)] / med[("A", name)] if med[("A", name)] > 0 else float("nan")
        rows.append({"scene": scene, "technique": tech, **{f"{s}_{n}": med[(s, n)] for (s, n) in med}})
        print(f"{scene:<10} {tech:<28} {med[('A', 'wall_ms')]:>8.2f} {med[('B', 'wall_ms')]:>8.2f} {ratio('wall_ms'):>6.3f}   "
              f"{med[('A', 'cpu_encode_ms')]:>7.2f} {med[('B', 'cpu_encode_ms')]:>7.2f} {ratio('cpu_encode_ms'):>6.3f}   "
              f"{ratio('gpu_ms'):>7.3f}")
    if a.json:
        with open(a.json, "w", encoding="utf-8") as f:
            json.dump({"rounds": a.rounds, "frames": a.frames, "size": a.size, "rows": rows}, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
