"""Frames of several kinds timed in turns in one process (a, b, a, b, …), so the load of a shared machine
hits each kind alike, and the statistics the bench prints: median and p25–p75 of wall and process CPU time,
and the ratio of two kinds per pair of neighbouring frames.

No GPU (the quantile is render/comparison.py's): the peers' driver (benchmarks/peers/) uses it for their frames too.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from ..render.comparison import quantile


@dataclass
class Samples:
    """One kind's timed frames, in the order they ran: wall and process CPU ms, GPU ms (nan: no timestamps)."""

    wall: list = field(default_factory=list)
    cpu: list = field(default_factory=list)
    gpu: list = field(default_factory=list)


def spread(xs) -> dict:
    """{"median", "p25", "p75"} of `xs` (nan values left out; all nan where none is left)."""
    return {"median": quantile(xs, 0.5), "p25": quantile(xs, 0.25), "p75": quantile(xs, 0.75)}


def pair_ratios(numerators, denominators) -> list:
    """numerator[k] / denominator[k] for each pair of frames timed next to each other (nan where it is not
    defined: a zero or nan denominator)."""
    return [n / d if d > 0 and not math.isnan(n) else float("nan") for n, d in zip(numerators, denominators)]


def run_interleaved(frames: dict, count: int, warmup: int = 3, on_round=None) -> dict:
    """Call each of `frames` (name -> a function that renders and reads back one frame, returning its GPU ms
    or None) once per round, in the dict's order, for `warmup` untimed rounds and then `count` timed ones.
    `on_round(k)` runs before round k.  Returns {name: Samples}: frame i of every kind ran in round i."""
    samples = {name: Samples() for name in frames}
    for k in range(warmup + count):
        if on_round is not None:
            on_round(k)
        for name, frame in frames.items():
            c0, t0 = time.process_time(), time.perf_counter()
            gpu = frame()
            wall, cpu = (time.perf_counter() - t0) * 1e3, (time.process_time() - c0) * 1e3
            if k >= warmup:
                s = samples[name]
                s.wall.append(wall)
                s.cpu.append(cpu)
                s.gpu.append(float("nan") if gpu is None else float(gpu))
    return samples


def frames_of(samples: dict) -> dict:
    """Every timed frame of each kind, for the JSON: {kind: {"wall": […], "cpu": […], "gpu": […]}} (ms, in order)."""
    return {name: {"wall": s.wall, "cpu": s.cpu, "gpu": s.gpu} for name, s in samples.items()}


def summary(s: Samples, prefix: str = "") -> dict:
    """Flat figures of one kind's samples: {prefix}wall_ms, {prefix}wall_p25, … for wall, cpu and gpu."""
    out = {}
    for name, xs in (("wall", s.wall), ("cpu", s.cpu), ("gpu", s.gpu)):
        st = spread(xs)
        out.update({f"{prefix}{name}_ms": st["median"], f"{prefix}{name}_p25": st["p25"], f"{prefix}{name}_p75": st["p75"]})
    return out


def compare(a: Samples, b: Samples, prefix: str = "") -> dict:
    """a ÷ b frame by frame (a's frame k against b's frame k of the same round): median and p25–p75 of the
    ratios of wall, CPU and GPU time, as {prefix}x (wall), {prefix}x_p25, …, {prefix}cpu_x, {prefix}gpu_x."""
    out = {}
    for name, xa, xb in (("", a.wall, b.wall), ("cpu_", a.cpu, b.cpu), ("gpu_", a.gpu, b.gpu)):
        st = spread(pair_ratios(xa, xb))
        out.update({f"{prefix}{name}x": st["median"], f"{prefix}{name}x_p25": st["p25"], f"{prefix}{name}x_p75": st["p75"]})
    return out
