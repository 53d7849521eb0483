"""`chiaroscuro bench`: per scene and technique, GPU ms per frame (timestamps),
CPU encode ms, wall ms including the 8-bit readback, passes per frame, and
each as a multiple of the floor (one trivial full-screen pass plus readback
at the same size).  Medians after warm-up.
"""

from __future__ import annotations

import json
import platform
import statistics
import time

from .gpu.cache import format_cache_stats
from .render import Recipe, Renderer, recipe_from_techniques, registry
from .render.registry import demo_scene

#: (scene, technique names) rows: every technique record's bench_rows (render/registry.py), always current.
BENCH_ROWS = registry.Listing(registry.bench_rows)
#: Figures that are not frames (bake speed, …): functions () -> {"name", "value", "unit"}, from the records.
BENCH_FIGURES = registry.Listing(registry.bench_figures)


def _median(xs):
    return float(statistics.median(xs)) if xs else float("nan")


#: Untimed frames before each row's timed ones.
WARMUP = 3


def _tick(bar, label=None):
    """Advance a progress bar (tqdm-like: update / set_postfix_str) by one frame; None is silent."""
    if bar is not None:
        if label is not None:
            bar.set_postfix_str(label)
        bar.update(1)


def measure_floor(renderer: Renderer, frames: int, warmup: int = WARMUP, bar=None) -> dict:
    walls, gpus = [], []
    for i in range(warmup + frames):
        _tick(bar, "floor" if i == 0 else None)
        t0 = time.perf_counter()
        renderer.floor_frame()
        wall = (time.perf_counter() - t0) * 1e3
        if i >= warmup:
            walls.append(wall)
            gpus.append(sum(renderer._floor_timings.values()))
    return {"scene": "-", "technique": "floor", "gpu_ms": _median(gpus), "cpu_encode_ms": 0.0, "wall_ms": _median(walls), "passes": 1}


def measure(renderer: Renderer, scene, camera, recipe: Recipe, frames: int, warmup: int = WARMUP, bar=None, label=None) -> dict:
    walls, gpus, cpus = [], [], []
    passes = 0
    for i in range(warmup + frames):
        _tick(bar, label if i == 0 else None)
        t0 = time.perf_counter()
        frame = renderer.render(scene, camera, recipe)
        frame.image_array()
        wall = (time.perf_counter() - t0) * 1e3
        if i >= warmup:
            walls.append(wall)
            t = frame.timings
            gpus.append(t["gpu_ms"])
            cpus.append(t["cpu_encode_ms"])
            passes = len(frame.passes)
    return {"gpu_ms": _median(gpus), "cpu_encode_ms": _median(cpus), "wall_ms": _median(walls), "passes": passes,
            "wall_p10": sorted(walls)[len(walls) // 10], "wall_p90": sorted(walls)[(len(walls) * 9) // 10]}


def total_frames(frames: int, rows=None) -> int:
    """Frames `run_bench` renders (warm-up included): the length of its progress bar."""
    return (1 + len(rows or BENCH_ROWS)) * (WARMUP + frames)


def run_bench(width=1024, height=768, frames=20, rows=None, bar=None) -> dict:
    """Measure the floor and every row; `bar` (a tqdm bar of `total_frames` frames, or None) shows progress."""
    renderer = Renderer(width, height)
    floor = measure_floor(renderer, frames, bar=bar)
    results = [floor]
    for scene_name, techniques in rows or BENCH_ROWS:
        label = f"{scene_name} / {'+'.join(techniques)}"
        if bar is not None:
            bar.set_postfix_str(f"{label} (preparing)")
        scene = demo_scene(scene_name)
        recipe = recipe_from_techniques(techniques)
        row = measure(renderer, scene, scene.camera, recipe, frames, bar=bar, label=label)
        row.update(scene=scene_name, technique="+".join(techniques), triangles=scene.triangle_count)
        results.append(row)
    for row in results:
        row["gpu_x_floor"] = row["gpu_ms"] / floor["gpu_ms"] if floor["gpu_ms"] > 0 else float("nan")
        row["wall_x_floor"] = row["wall_ms"] / floor["wall_ms"]
    gpu = renderer.gpu
    figures = [fn() for fn in BENCH_FIGURES]
    return {
        "size": [width, height], "frames": frames, "adapter": gpu.adapter.summary, "backend": gpu.backend,
        "machine": platform.platform(), "timestamps": gpu.has_timestamps, "rows": results, "figures": figures,
        "caches": gpu.cache_stats(),
    }


def format_table(report: dict) -> str:
    rows = report["rows"]
    sw = max(5, *(len(r["scene"]) for r in rows))
    tw = max(9, *(len(r["technique"]) for r in rows))
    lines = [f"chiaroscuro bench  {report['size'][0]}x{report['size'][1]}, {report['frames']} frames (medians), {report['adapter']}"]
    # The records' figures first: their comparisons interleave the frames they compare in one process (the
    # fair figures on a shared, noisy machine); the rows below run one after another.
    lines += [f"{f['name']}: {f['value']:.4g} {f['unit']}" for f in report.get("figures", ())]
    lines.append(f"{'scene':<{sw}} {'technique':<{tw}} {'tris':>7} {'passes':>6} {'GPU ms':>8} {'CPU enc':>8} {'wall ms':>8} "
                 f"{'GPU/floor':>9} {'wall/floor':>10}")
    for r in rows:
        lines.append(
            f"{r['scene']:<{sw}} {r['technique']:<{tw}} {r.get('triangles', 0):>7} {r['passes']:>6} {r['gpu_ms']:>8.2f} "
            f"{r['cpu_encode_ms']:>8.3f} {r['wall_ms']:>8.2f} {r['gpu_x_floor']:>9.1f} {r['wall_x_floor']:>10.1f}"
        )
    if "caches" in report:
        lines.append(format_cache_stats(report["caches"]))
    return "\n".join(lines)


def write_json(report: dict, path) -> None:
    with open(path, "w", encoding="utf-8") as f:
        json.dump(report, f, indent=2)
