"""Frames of several scenes timed on one Renderer, interleaved, for the bench's like-with-like figures
(techniques' bench_figures): the shared machine's load hits every scene alike."""

from __future__ import annotations

import statistics
import time


def interleaved_medians(scenes: dict, width: int, height: int, frames: int, warmup: int) -> tuple:
    """Each scene (name -> Scene with its camera) rendered `warmup + frames` times on one Renderer, the frames
    interleaved (a, b, b, a, …) so the shared machine's load hits all alike: ({name: median [wall ms, process
    CPU ms, GPU ms]}, the column to compare: 2, GPU ms, where the device has timestamps, else 0, wall ms)."""
    from .recipe import Recipe
    from .renderer import Renderer

    renderer = Renderer(width, height)
    samples = {name: [] for name in scenes}
    for k in range(warmup + frames):
        for name in scenes if k % 2 == 0 else reversed(list(scenes)):
            scene = scenes[name]
            c0, t0 = time.process_time(), time.perf_counter()
            frame = renderer.render(scene, scene.camera, Recipe())
            frame.image_array()
            wall, cpu = (time.perf_counter() - t0) * 1e3, (time.process_time() - c0) * 1e3
            if k >= warmup:
                samples[name].append((wall, cpu, frame.timings["gpu_ms"]))
    med = {name: [statistics.median(column) for column in zip(*rows)] for name, rows in samples.items()}
    return med, 2 if renderer.gpu.has_timestamps else 0
