"""Batch speed figures (issue 14): the scheduler's overhead per frame against a 512² frame, and the throughput
of 1 and 2 local workers, with lavapipe's rasteriser on one thread (LP_NUM_THREADS=1) and on its default.

    .venv/bin/python tools/bench_batch.py [--frames 24] [--size 512] [--scene demo] [--json out.json]

A tool, not a `chiaroscuro bench` row: each figure starts a LocalCluster (seconds, and two more GPU devices),
renders the job once to warm the workers (scene, Renderer, pipelines) and times a second run of it, which
the warm workers serve from their caches.  The in-process figure renders the same frames with one Renderer
and writes the same PNGs, warm too.  Every mode runs in a subprocess of its own, so LP_NUM_THREADS reaches
lavapipe before the device exists.  Figures are wall-clock seconds: on a shared machine run it when quiet.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def job(scene, frames, size, output):
    return {"scene": scene, "camera": {"turntable": {"frames": frames}}, "size": f"{size}x{size}",
            "outputs": ["color.png"], "output": str(output)}


def in_process(scene_name, frames, size, folder):
    """Seconds for `frames` turntable frames rendered and written as PNG by one warm Renderer in this process."""
    from chiaroscuro.batch.job import load_job
    from chiaroscuro.batch.outputs import write_output
    from chiaroscuro.batch.worker import build_scene
    from chiaroscuro.render import Renderer

    spec = load_job(job(scene_name, frames, size, folder))
    scene = build_scene(spec.scene)
    renderer = Renderer(size, size)
    recipe = spec.frames[0].recipe()
    renderer.render(scene, spec.frames[0].camera.camera(scene), recipe).image_array()  # warm: pipelines, uploads
    t0 = time.perf_counter()
    for f in spec.frames:
        write_output(Path(folder) / f"{f.name}.png", renderer.render(scene, f.camera.camera(scene), recipe), "color", "png")
    seconds = time.perf_counter() - t0
    return f"{seconds} {seconds}"


def on_cluster(scene_name, frames, size, folder, workers):
    """Seconds for the same frames on a warm LocalCluster of `workers` one-thread processes (the second run)."""
    from distributed import Client, LocalCluster

    from chiaroscuro.batch import run_batch

    env = {k: os.environ[k] for k in ("LP_NUM_THREADS",) if k in os.environ}
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, env=env, dashboard_address=":0") as cluster, \
            Client(cluster) as client:
        run_batch(job(scene_name, frames, size, Path(folder) / "warm"), client=client, progress=False)
        t0 = time.perf_counter()
        result = run_batch(job(scene_name, frames, size, Path(folder) / "timed"), client=client, progress=False)
        seconds = time.perf_counter() - t0
    assert result.done_now == frames
    records = json.loads(result.manifest.read_text())["frames"]
    # the workers' own seconds per frame (render, readback, files), summed: what the wall time would be with no scheduler
    own = sum(r["render_ms"] + r["write_ms"] for r in records) / 1e3 / workers
    return f"{seconds} {own}"


def measure(workers, scene, frames, size, lp_threads):
    """Seconds of one mode (0 workers: in process) in a fresh interpreter (LP_NUM_THREADS set before wgpu loads)."""
    env = dict(os.environ)
    env.pop("LP_NUM_THREADS", None)
    if lp_threads is not None:
        env["LP_NUM_THREADS"] = str(lp_threads)
    code = (f"import sys, tempfile; sys.path.insert(0, {str(Path(__file__).parent)!r}); import bench_batch as b; "
            f"d = tempfile.mkdtemp(prefix='bench-batch-'); "
            f"print(b.on_cluster({scene!r}, {frames}, {size}, d, {workers}) if {workers} else b.in_process({scene!r}, {frames}, {size}, d))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    words = out.stdout.strip().splitlines()[-1].split()
    return float(words[0]), float(words[-1])  # wall seconds, and the workers' own (in process: the same)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=24)
    p.add_argument("--size", type=int, default=512)
    p.add_argument("--scene", default="demo")
    p.add_argument("--repeats", type=int, default=2, help="runs of each mode, alternated (the median is reported)")
    p.add_argument("--json")
    a = p.parse_args()
    modes = (("1 process, LP_NUM_THREADS=1", 0, 1), ("1 worker, LP_NUM_THREADS=1", 1, 1), ("2 workers, LP_NUM_THREADS=1", 2, 1),
             ("1 process, default threads", 0, None), ("2 workers, default threads", 2, None))
    runs = {label: [] for label, _, _ in modes}
    for _ in range(a.repeats):  # the modes alternate, so a busy spell on a shared machine hits all of them
        for label, workers, lp in modes:
            runs[label].append(measure(workers, a.scene, a.frames, a.size, lp))
            print(f"{label:<30} {runs[label][-1][0]:7.2f} s  {a.frames / runs[label][-1][0]:6.2f} frames/s "
                  f"(workers' own work {runs[label][-1][1]:.2f} s)", flush=True)
    rows = {label: float(np.median([r[0] for r in v])) for label, v in runs.items()}
    own = float(np.median([r[1] for r in runs["1 worker, LP_NUM_THREADS=1"]]))
    frame = rows["1 process, LP_NUM_THREADS=1"] / a.frames
    overhead = (rows["1 worker, LP_NUM_THREADS=1"] - rows["1 process, LP_NUM_THREADS=1"]) / a.frames
    in_run = (rows["1 worker, LP_NUM_THREADS=1"] - own) / a.frames  # the same run's own frame time: no run-to-run noise
    figures = {
        "frame_s": frame, "overhead_per_frame_s": overhead, "overhead_fraction": overhead / frame,
        "overhead_in_run_per_frame_s": in_run, "overhead_in_run_fraction": in_run / frame,
        "scaling_2_vs_1_worker_lp1": rows["1 worker, LP_NUM_THREADS=1"] / rows["2 workers, LP_NUM_THREADS=1"],
        "two_workers_vs_process_default_threads": rows["1 process, default threads"] / rows["2 workers, default threads"],
        "seconds": rows, "runs": runs, "scene": a.scene, "frames": a.frames, "size": a.size, "cpus": os.cpu_count(),
        "load_average": os.getloadavg(),
    }
    print(f"scheduler overhead per frame: {overhead * 1e3:.1f} ms = {100 * overhead / frame:.1f} % of a {a.size}² frame "
          f"({frame * 1e3:.0f} ms) against the in-process runs; {in_run * 1e3:.1f} ms = {100 * in_run / frame:.1f} % against "
          "the worker's own time in the same run")
    print(f"2 workers / 1 worker throughput (LP_NUM_THREADS=1): {figures['scaling_2_vs_1_worker_lp1']:.2f}×")
    print(f"2 workers / 1 process throughput (default threads): {figures['two_workers_vs_process_default_threads']:.2f}×")
    print(f"load average while measuring: {', '.join(f'{v:.1f}' for v in os.getloadavg())} on {os.cpu_count()} CPUs")
    if a.json:
        Path(a.json).write_text(json.dumps(figures, indent=1))


if __name__ == "__main__":
    main()
