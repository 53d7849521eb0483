"""Old against new in one process, frames alternated: the bench rows of two source trees (A = before a change,
B = after) rendered A, B, A, B, … by two Renderers, so load on a shared machine hits both alike.

The old tree is copied to a temporary folder as the package `chiaroscuro_old` (absolute imports and the
WGSL package name rewritten), so both versions live in one interpreter.  Per row: median wall ms (render +
8-bit readback), process CPU ms per frame, GPU ms (timestamps), and B/A.  Usage:
    python tools/bench_ab.py OLD_SRC [--frames 15] [--size 1024x768] [--rows peer/blinn-phong,...] [--json out.json]
OLD_SRC: the `src` folder of a checkout of the commit before (e.g. `git worktree add --detach ../pre 85a2d3c`);
the new tree is the `chiaroscuro` this interpreter imports."""

from __future__ import annotations

import argparse
import importlib
import json
import re
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path


def import_old(src: str):
    root = Path(tempfile.mkdtemp(prefix="bench_ab_"))
    shutil.copytree(Path(src) / "chiaroscuro", root / "chiaroscuro_old", ignore=shutil.ignore_patterns("__pycache__"))
    for path in (root / "chiaroscuro_old").rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        new = re.sub(r"\b(from|import) chiaroscuro(\.| )", r"\1 chiaroscuro_old\2", text)
        new = new.replace('resources.files("chiaroscuro")', 'resources.files("chiaroscuro_old")')
        if new != text:
            path.write_text(new, encoding="utf-8")
    sys.path.insert(0, str(root))
    return importlib.import_module("chiaroscuro_old")


def frame_cost(cs, renderer, scene, recipe):
    c0, t0 = time.process_time(), time.perf_counter()
    frame = renderer.render(scene, scene.camera, recipe)
    frame.image_array()
    wall, cpu = (time.perf_counter() - t0) * 1e3, (time.process_time() - c0) * 1e3
    return wall, cpu, frame.timings["gpu_ms"]


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("old")
    p.add_argument("--frames", type=int, default=15)
    p.add_argument("--size", default="1024x768")
    p.add_argument("--rows", help="comma-separated scene/technique+technique rows (default: every bench row of the old tree)")
    p.add_argument("--json")
    a = p.parse_args()
    import chiaroscuro as new
    from chiaroscuro import bench as new_bench

    old = import_old(a.old)
    old_bench = importlib.import_module("chiaroscuro_old.bench")
    w, h = (int(v) for v in a.size.split("x"))
    rows = [tuple([r.split("/")[0], tuple(r.split("/")[1].split("+"))]) for r in a.rows.split(",")] if a.rows else list(old_bench.BENCH_ROWS)
    versions = {"A": (old, old.Renderer(w, h)), "B": (new, new.Renderer(w, h))}
    print(f"{'scene':<12} {'technique':<30} {'wall A':>8} {'wall B':>8} {'B/A':>6}  {'cpu A':>7} {'cpu B':>7} {'B/A':>6}  {'gpu A':>7} {'gpu B':>7} {'B/A':>6}")
    out = []
    for scene_name, techniques in rows:
        prepared = {}
        for side, (cs, renderer) in versions.items():
            scene = cs.demo_scene(scene_name)
            recipe = cs.render.recipe_from_techniques(list(techniques))
            for _ in range(3):  # warm-up: pipelines, bakes, caches
                frame_cost(cs, renderer, scene, recipe)
            prepared[side] = (cs, renderer, scene, recipe)
        samples = {"A": [], "B": []}
        for k in range(a.frames):
            for side in ("A", "B") if k % 2 == 0 else ("B", "A"):
                samples[side].append(frame_cost(*prepared[side]))
        med = {side: [statistics.median(col) for col in zip(*s)] for side, s in samples.items()}
        ratio = [med["B"][i] / med["A"][i] if med["A"][i] > 0 else float("nan") for i in range(3)]
        label = "+".join(techniques)
        print(f"{scene_name:<12} {label:<30} {med['A'][0]:>8.2f} {med['B'][0]:>8.2f} {ratio[0]:>6.3f}  {med['A'][1]:>7.2f} "
              f"{med['B'][1]:>7.2f} {ratio[1]:>6.3f}  {med['A'][2]:>7.2f} {med['B'][2]:>7.2f} {ratio[2]:>6.3f}", flush=True)
        out.append({"scene": scene_name, "technique": label, "A": med["A"], "B": med["B"], "B_over_A": ratio})
    if a.json:
        with open(a.json, "w", encoding="utf-8") as f:
            json.dump({"size": [w, h], "frames": a.frames, "columns": ["wall_ms", "cpu_ms", "gpu_ms"], "rows": out}, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
