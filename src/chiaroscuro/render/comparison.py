"""Frames of several scenes timed against each other on one Renderer, their frames interleaved (a, b, b, a, …)
so a shared machine's load hits each alike: the fair ratio of two techniques' costs (the records' bench figures)."""

from __future__ import annotations

import math
import statistics
import time


def quantile(xs, q: float) -> float:
    """The q-quantile of `xs` by linear interpolation between order statistics (numpy's default); nan values
    are left out, and nan if none is left."""
    values = sorted(x for x in xs if not math.isnan(x))
    if not values:
        return float("nan")
    position = q * (len(values) - 1)
    below = math.floor(position)
    above = min(below + 1, len(values) - 1)
    return values[below] + (values[above] - values[below]) * (position - below)


def quartiles(values) -> tuple:
    """(median, p25, p75) of `values`: a figure and its spread."""
    return quantile(values, 0.5), quantile(values, 0.25), quantile(values, 0.75)


def interleaved_samples(scenes: dict, recipes: dict | None = None, width: int = 1024, height: int = 768,
                        frames: int = 20, warmup: int = 3) -> tuple:
    """({name: [(wall ms, process CPU ms, GPU ms, Python encode ms, render thread CPU ms), ...] per frame} of each
    scene in `scenes` (name -> Scene with a camera; `recipes`: name -> Recipe, default Recipe()), readback included,
    after `warmup` untimed rounds, the order alternating every round (round k's frames are the k-th of every list);
    and whether the device has timestamps (else GPU ms are 0).  Python encode ms: Frame.timings["cpu_encode_ms"]
    (wall clock); render thread CPU ms: this thread's CPU time in Renderer.render (planning, encoding, submit; not
    the rasteriser's threads nor the readback), which a loaded machine's preemption does not inflate."""
    from .recipe import Recipe
    from .renderer import Renderer

    renderer = Renderer(width, height)
    recipes = recipes or {}
    samples = {name: [] for name in scenes}
    for k in range(warmup + frames):
        for name in scenes if k % 2 == 0 else reversed(list(scenes)):
            scene = scenes[name]
            c0, t0, r0 = time.process_time(), time.perf_counter(), time.thread_time()
            frame = renderer.render(scene, scene.camera, recipes.get(name, Recipe()))
            render_ms = (time.thread_time() - r0) * 1e3
            frame.image_array()
            wall, cpu = (time.perf_counter() - t0) * 1e3, (time.process_time() - c0) * 1e3
            if k >= warmup:
                timings = frame.timings
                samples[name].append((wall, cpu, timings["gpu_ms"], timings["cpu_encode_ms"], render_ms))
    return samples, renderer.gpu.has_timestamps


def interleaved_medians(scenes: dict, recipes: dict | None = None, width: int = 1024, height: int = 768,
                        frames: int = 20, warmup: int = 3) -> tuple:
    """({name: (wall ms, process CPU ms, GPU ms)} medians over `frames` frames of each scene in `scenes`
    (interleaved_samples), and whether the device has timestamps (else GPU ms are 0)."""
    samples, timestamps = interleaved_samples(scenes, recipes, width, height, frames, warmup)
    medians = {name: tuple(statistics.median(column) for column in list(zip(*rows))[:3]) for name, rows in samples.items()}
    return medians, timestamps
