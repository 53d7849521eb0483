"""The lobe table's bench figures (`chiaroscuro bench`): speed and error of the Lafortune lobe table (a cube map
as a function table) against the analytic weights it replaces — speeds from frames interleaved on one
Renderer (render/comparison.py), errors against numpy quadrature (reference/lobe_integral.py) — and its
build time."""

from __future__ import annotations

import time

import numpy as np

from ...scene.lafortune import Lafortune
from ...render.cube_tables import sample_cube_table
from ...render.comparison import interleaved_medians
from . import lobe_table
from . import lobe_table_scenes as scenes

WIDTH, HEIGHT, FRAMES, WARMUP = 1024, 768, 20, 3


def _speed(title: str, subject: str, baseline: str, scenes_: dict) -> dict:
    med, timestamps = interleaved_medians(scenes_, width=WIDTH, height=HEIGHT, frames=FRAMES, warmup=WARMUP)
    column = 2 if timestamps else 0
    (sw, sc, sg), (bw, bc, bg) = med[subject], med[baseline]
    return {"name": f"{title} {WIDTH}x{HEIGHT}, {FRAMES} frames interleaved (wall {sw:.1f} vs {bw:.1f} ms, process CPU "
                    f"{sc:.1f} vs {bc:.1f} ms, GPU {sg:.2f} vs {bg:.2f} ms): {'GPU' if column == 2 else 'wall'} ratio",
            "value": med[subject][column] / med[baseline][column] if med[baseline][column] > 0 else float("nan"),
            "unit": f"× {baseline}"}


def lobe_table_speed() -> dict:
    """The sky-lit three-lobe fits, environment weights from the lobe table vs analytic."""
    return _speed("brdf / Lafortune environment weights: lobe table vs analytic, 4 three-lobe fits sky-lit,",
                  "table", "analytic", {"analytic": scenes.sky_spheres("analytic"), "table": scenes.sky_spheres("table")})


def analytic_weight(c, n, wo) -> np.ndarray:
    """numpy twin of lafortune.wgsl's analytic_weight: |u|^n · 2π/(n + 2) · max(û.n, 0), u = C ⊙ wo."""
    u = np.asarray(c) * wo
    length = np.linalg.norm(u, axis=-1)
    return np.where(length > 0, length ** n * 2 * np.pi / (n + 2) * np.maximum(u[:, 1] / np.maximum(length, 1e-300), 0), 0.0)


def upper_directions(count: int, seed: int = 5):
    """Random cube-table directions above the horizon and their local wo = (d.x, d.z, d.y) (the slot's lookup)."""
    d = np.random.default_rng(seed).normal(size=(count, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d[:, 2] = np.abs(d[:, 2])
    return d, np.stack([d[:, 0], d[:, 2], d[:, 1]], -1)


def weight_error(weights: str, count: int = 400, not_tiny: float = 0.1) -> dict:
    """Max (value) and mean relative error of W over `count` random directions above the horizon, where W is
    at least `not_tiny` of its largest, every lobe and channel of the four three-lobe fits: the lobe table as
    the GPU samples it, or the analytic formula."""
    from ...gpu.device import get_gpu
    from ...reference.lobe_integral import lobe_integral

    gpu = get_gpu()
    d, wo = upper_directions(count)
    errors = []
    for name in scenes.THREE_LOBE_FITS:
        brdf = Lafortune.preset(name, environment_weights="table")
        table = lobe_table.lobe_table(gpu, brdf)
        for j, lobe in enumerate(brdf.lobes):
            sampled = sample_cube_table(gpu, table, d, j) if weights == "table" else None
            for ch in range(3):
                c, n = lobe.coefficients()[ch], float(lobe.n[ch])
                exact = lobe_integral(c, n, wo)
                got = sampled[:, ch] if weights == "table" else analytic_weight(c, n, wo)
                big = exact >= not_tiny * exact.max()
                errors.append(np.abs(got - exact)[big] / exact[big])
    errors = np.concatenate(errors)
    return {"name": f"brdf / Lafortune W(wo) {weights} vs numpy quadrature, 4 three-lobe fits, {count} directions "
                    f"above the horizon, W ≥ {not_tiny:g} of its max: max relative error (mean {errors.mean():.5f})",
            "value": float(errors.max()), "unit": "relative"}


def furnace_error(weights: str, size: int = 128, samples: int = 100) -> dict:
    """The white-furnace frame's error (max value, mean in the name) against numpy directional albedo."""
    errors = np.concatenate([scenes.furnace_errors(Lafortune.preset(name, environment_weights=weights), size, samples).ravel()
                             for name in scenes.THREE_LOBE_FITS])
    return {"name": f"brdf / white furnace, Lafortune {weights} weights vs numpy directional albedo, "
                    f"4 three-lobe fits, {samples} inner px of a {size}² frame each: max relative error (mean {errors.mean():.5f})",
            "value": float(errors.max()), "unit": "relative"}


def lobe_table_build() -> dict:
    """Building one three-lobe table (the cache bypassed), until its texels are readable."""
    from ...gpu.device import get_gpu

    gpu = get_gpu()
    brdf = Lafortune.preset("clay", environment_weights="table")
    sample_cube_table(gpu, lobe_table.lobe_table(gpu, brdf), np.array([[0.0, 0.0, 1.0]]))  # pipelines compiled first
    t0 = time.perf_counter()
    table = lobe_table.lobe_table(gpu, brdf, cached=False)
    sample_cube_table(gpu, table, np.array([[0.0, 0.0, 1.0]]))  # waits for the build
    ms = (time.perf_counter() - t0) * 1e3
    return {"name": f"brdf / lobe table build, 3 lobes × 3 channels: profiles of {lobe_table.PROFILE_SIZE} heights × "
                    f"{lobe_table.SAMPLES}-point rule, then 6 × {lobe_table.TABLE_SIZE}² texels (GPU compute, until one probe "
                    "read returns)", "value": ms, "unit": "ms"}


BENCH_FIGURES = (lobe_table_speed, lambda: weight_error("table"), lambda: weight_error("analytic"),
                 lambda: furnace_error("table"), lambda: furnace_error("analytic"), lobe_table_build)
