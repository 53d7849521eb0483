"""The accumulation buffer's bench figures (issue 13's goals: an N-sub-frame frame ≤ 1.1 × N plain frames +
readback, Python ≤ 0.2 ms per sub-frame): each measured against the plain frame, frames interleaved in one
process (render/comparison.py), per-round ratios reported as median and p25–p75."""

from __future__ import annotations

from ...render.comparison import interleaved_samples, quartiles
from ...render.recipe import recipe_from_techniques
from ...render.registry import demo_scene
from .accumulate import sample_count

WALL, CPU, GPU, ENCODE, RENDER_THREAD = range(5)  # interleaved_samples' columns


def _rows(scene: str, names, width, height, frames, warmup):
    """Per-frame samples of the plain Blinn-Phong frame and of each CLI name in `names` added to it."""
    techniques = {"plain": ("blinn-phong",), **{name: ("blinn-phong", name) for name in names}}
    recipes = {name: recipe_from_techniques(t) for name, t in techniques.items()}
    samples, timestamps = interleaved_samples({name: demo_scene(scene) for name in recipes}, recipes, width, height,
                                              frames, warmup)
    return samples, recipes, timestamps


def _spread(values, digits=3) -> str:
    median, p25, p75 = quartiles(values)
    return f"{median:.{digits}f} (p25–p75 {p25:.{digits}f}–{p75:.{digits}f})"


def frame_vs_plain(scene: str = "peer", width: int = 1024, height: int = 768, frames: int = 10, warmup: int = 2) -> dict:
    """-t aa8 against 8 plain frames: per interleaved round, aa8's time / (8 × the plain frame's); value the GPU
    ratio (timestamps: N sub-frames' scene passes, the centre's depth pass and one group pass per 8 sub-frames
    against N scene passes; readback is outside them), wall and process CPU beside it (each frame with its own
    readback: 8 readbacks on the right); then the same GPU and CPU ratios for aa16 (two groups), dof and motion blur
    (16 sub-frames each) against 16 plain frames."""
    names = ("aa8", "aa16", "dof", "motion-blur")
    samples, recipes, timestamps = _rows(scene, names, width, height, frames, warmup)
    unit = "GPU" if timestamps else "wall"

    def ratio(name, column):
        n = sample_count(recipes[name])
        return [a[column] / (n * p[column]) for a, p in zip(samples[name], samples["plain"]) if p[column] > 0]

    first = ratio("aa8", GPU if timestamps else WALL)
    others = "; ".join(f"{name} (N={sample_count(recipes[name])}) {unit} {_spread(ratio(name, GPU if timestamps else WALL))}, "
                       f"CPU {_spread(ratio(name, CPU))}" for name in names[1:])
    n = sample_count(recipes["aa8"])
    return {"name": f"multipass / accumulation N={n}: frame vs {n} × plain frame + readback ({scene}, {width}x{height}, "
                    f"{frames} frames interleaved): {unit} ratio {_spread(first)}; wall {_spread(ratio('aa8', WALL))}, "
                    f"process CPU {_spread(ratio('aa8', CPU))}; against N × plain frame likewise: {others}",
            "value": quartiles(first)[0], "unit": f"× {n} plain frames"}


def python_per_sub_frame(scene: str = "multipass", width: int = 320, height: int = 240, frames: int = 10,
                         warmup: int = 2) -> dict:
    """The Python an accumulated frame adds per sub-frame, (its time − the plain frame's) / N per interleaved round,
    for aa8, dof and motion blur: of the render thread's CPU time in Renderer.render (planning, uploads, encoding,
    the driver, the submit call; the value: the largest median) and, beside it, of Frame.timings' cpu_encode_ms
    (wall clock, which preemption on a loaded machine inflates)."""
    samples, recipes, _ = _rows(scene, ("aa8", "dof", "motion-blur"), width, height, frames, warmup)

    def per_sub_frame(column):
        return {name: [(a[column] - p[column]) / sample_count(recipes[name]) for a, p in zip(rows, samples["plain"])]
                for name, rows in samples.items() if name != "plain"}

    thread, encode = per_sub_frame(RENDER_THREAD), per_sub_frame(ENCODE)
    text = ", ".join(f"{name} (N={sample_count(recipes[name])}) {_spread(thread[name])} (wall clock "
                     f"{quartiles(encode[name])[0]:.3f})" for name in thread)
    return {"name": f"multipass / accumulation: Python ms per sub-frame ({scene}, {width}x{height}, {frames} frames "
                    f"interleaved with the plain frame; render thread CPU time): {text}",
            "value": max(quartiles(values)[0] for values in thread.values()), "unit": "ms per sub-frame"}


BENCH_FIGURES = (frame_vs_plain, python_per_sub_frame)
