"""`chiaroscuro bench`: every row's frames timed in turns with a floor frame in one process (row, floor, row,
floor, …), so a shared machine's load hits both alike, and the row's cost as the median of its per-pair
ratios to the floor (one trivial full-screen pass plus readback at the same size) — the fair figure, printed
first.  Beside it, per frame: wall ms (render + 8-bit readback), process CPU ms (time.process_time), GPU ms
(timestamps), CPU encode ms, passes; medians and p25–p75.

Then the peer scene against a raw Blinn-Phong pipeline written in the bench itself (bench/raw.py), frames
interleaved the same way; `--scaling` adds that comparison over triangle counts and image sizes.
"""

from __future__ import annotations

import json
import platform

import numpy as np

from ..gpu import get_gpu
from ..gpu.cache import format_cache_stats
from ..render import Recipe, Renderer, recipe_from_techniques, registry
from ..render.registry import demo_scene
from ..scene.demos import peer_scene
from .interleave import Samples, compare, frames_of, run_interleaved, summary
from .raw import raw_renderer

#: (scene, technique names) rows: every technique record's bench_rows (render/registry.py), always current.
BENCH_ROWS = registry.Listing(registry.bench_rows)
#: Figures that are not frames (bake speed, …): functions () -> {"name", "value", "unit"}, from the records.
BENCH_FIGURES = registry.Listing(registry.bench_figures)

#: Untimed rounds before each comparison's timed ones (pipelines, bakes and caches are made in them).
WARMUP = 3
#: The triangle sweep: peer_scene(sphere subdivisions, ground divisions) at the bench's size.
SCALING_SCENES = ((4, 25), (5, 50), (6, 100), (7, 316))
#: The pixel sweep: the 51k-triangle peer scene in square images of these sides.
SCALING_SIDES = (512, 1024, 2048)


def _tick(bar, label=None):
    """Advance a progress bar (tqdm-like: update / set_postfix_str) by one round; None is silent."""
    if bar is not None:
        if label is not None:
            bar.set_postfix_str(label)
        bar.update(1)


def _progress(bar, label):
    """An on_round callback for run_interleaved: one tick per round, the label on the first."""
    return lambda k: _tick(bar, label if k == 0 else None)


class OurFrame:
    """One frame of ours, render + 8-bit readback, as run_interleaved calls it; keeps each frame's CPU encode
    ms and the pass count (the Frame itself is dropped, so the renderer's targets go back to its pool)."""

    def __init__(self, renderer: Renderer, scene, camera, recipe: Recipe | None = None, image: bool = False):
        self.renderer, self.scene, self.camera, self.recipe = renderer, scene, camera, recipe or Recipe()
        self.encode_ms, self.passes, self.keep_image, self.image = [], 0, image, None

    def __call__(self):
        frame = self.renderer.render(self.scene, self.camera, self.recipe)
        image = frame.image_array()
        if self.keep_image:
            self.image = image
        t = frame.timings
        self.encode_ms.append(t["cpu_encode_ms"])
        self.passes = len(frame.passes)
        return t["gpu_ms"] if self.renderer.gpu.has_timestamps else None


def floor_frame(renderer: Renderer):
    """The floor as run_interleaved calls it: one trivial full-screen pass at the renderer's size, read back."""
    def frame():
        renderer.floor_frame()
        return sum(renderer._floor_timings.values()) if renderer.gpu.has_timestamps else None
    return frame


def measure_row(renderer: Renderer, scene, camera, recipe: Recipe, frames: int, warmup: int = WARMUP, bar=None,
                label=None) -> tuple:
    """A row's frames interleaved with floor frames (row, floor, row, floor, …): (the row's figures, the floor's
    Samples).  x / cpu_x / gpu_x: the medians of row ÷ floor per pair of wall, CPU and GPU time (p25–p75)."""
    ours = OurFrame(renderer, scene, camera, recipe)
    samples = run_interleaved({"row": ours, "floor": floor_frame(renderer)}, frames, warmup, _progress(bar, label))
    row = summary(samples["row"])
    row.update(compare(samples["row"], samples["floor"], "floor_"))
    row.update(summary(samples["floor"], "floor_"), passes=ours.passes,
               cpu_encode_ms=float(np.median(ours.encode_ms[warmup:])), frames_ms=frames_of(samples))
    return row, samples["floor"]


def raw_comparison(renderer: Renderer, scene, frames: int, warmup: int = WARMUP, bar=None, label=None,
                   recipe: Recipe | None = None) -> dict:
    """Our frame of `scene` against the raw Blinn-Phong pipeline's, interleaved (ours, raw, ours, raw, …) at
    the renderer's size: both frames' figures (ours_…, raw_…), ours ÷ raw per pair (x, cpu_x), and how far
    the last two pictures are apart (mean and p99 of |ours − raw| over the 8-bit RGB channels)."""
    ours = OurFrame(renderer, scene, scene.camera, recipe, image=True)
    raw = raw_renderer(renderer.gpu.device, renderer.width, renderer.height, scene, scene.camera)
    last = {}

    def raw_frame():
        last["image"] = raw.frame()

    samples = run_interleaved({"ours": ours, "raw": raw_frame}, frames, warmup, _progress(bar, label))
    diff = np.abs(ours.image[..., :3].astype(np.int16) - last["image"][..., :3].astype(np.int16))
    out = {"size": [renderer.width, renderer.height], "triangles": scene.triangle_count, "frames": frames}
    out.update(summary(samples["ours"], "ours_"), **summary(samples["raw"], "raw_"))
    out.update(compare(samples["ours"], samples["raw"]), frames_ms=frames_of(samples))
    out.update(image_mean_abs_diff=float(diff.mean()), image_p99_abs_diff=float(np.percentile(diff, 99)))
    return out


def scaling_sweep(width: int, height: int, frames: int, warmup: int = WARMUP, bar=None) -> list:
    """The raw comparison over the triangle sweep (at width×height) and the pixel sweep (51k triangles): one
    entry per size, with `growth` / `cpu_growth`: (ours' wall / CPU ms ÷ the previous size's) ÷ (size ÷
    previous size) — above 1, cost grows faster than linearly there; raw_… the same of the raw pipeline."""
    out = []
    renderer = Renderer(width, height)
    for kind, sizes in (("triangles", SCALING_SCENES), ("pixels", SCALING_SIDES)):
        previous = None
        for size in sizes:
            if kind == "triangles":
                scene, r = peer_scene(*size), renderer
            else:
                scene, r = peer_scene(), Renderer(size, size)
            amount = scene.triangle_count if kind == "triangles" else size * size
            entry = raw_comparison(r, scene, frames, warmup, bar, f"scaling {kind} {amount}")
            entry.update(sweep=kind, amount=amount)
            if previous is not None:
                for side, prefix in (("ours", ""), ("raw", "raw_")):
                    for clock, name in (("wall", "growth"), ("cpu", "cpu_growth")):
                        key = f"{side}_{clock}_ms"
                        entry[prefix + name] = (entry[key] / previous[key]) / (amount / previous["amount"])
            out.append(entry)
            previous = entry
    return out


def total_frames(frames: int, rows=None, scaling: bool = False) -> int:
    """Rounds `run_bench` runs (warm-up included; each round is a frame and its partner): its progress bar."""
    comparisons = len(rows or BENCH_ROWS) + 1 + (len(SCALING_SCENES) + len(SCALING_SIDES) if scaling else 0)
    return comparisons * (WARMUP + frames)


def run_bench(width=1024, height=768, frames=20, rows=None, bar=None, scaling: bool = False) -> dict:
    """Every row against the floor, the peer scene against the raw pipeline, and with `scaling` the sweep;
    `bar` (a tqdm bar of `total_frames` rounds, or None) shows progress."""
    renderer = Renderer(width, height)
    results, floors = [], Samples()
    for scene_name, techniques in rows or BENCH_ROWS:
        label = f"{scene_name} / {'+'.join(techniques)}"
        if bar is not None:
            bar.set_postfix_str(f"{label} (preparing)")
        scene = demo_scene(scene_name)
        row, floor = measure_row(renderer, scene, scene.camera, recipe_from_techniques(techniques), frames,
                                 bar=bar, label=label)
        row.update(scene=scene_name, technique="+".join(techniques), triangles=scene.triangle_count)
        results.append(row)
        floors.wall += floor.wall
        floors.cpu += floor.cpu
        floors.gpu += floor.gpu
    floor_row = {"scene": "-", "technique": "floor", "triangles": 0, "passes": 1, "cpu_encode_ms": 0.0,
                 **summary(floors), **{f"floor_{k}x{q}": 1.0 for k in ("", "cpu_", "gpu_") for q in ("", "_p25", "_p75")}}
    for row in [floor_row] + results:  # the names the JSON had before the frames were interleaved
        row["wall_x_floor"], row["gpu_x_floor"] = row["floor_x"], row["floor_gpu_x"]
    raw = raw_comparison(renderer, demo_scene("peer"), frames, bar=bar, label="peer / raw Blinn-Phong")
    sweep = scaling_sweep(width, height, frames, bar=bar) if scaling else None
    gpu = get_gpu()
    figures = [fn() for fn in BENCH_FIGURES]
    return {
        "size": [width, height], "frames": frames, "warmup": WARMUP, "adapter": gpu.adapter.summary,
        "backend": gpu.backend, "machine": platform.platform(), "timestamps": gpu.has_timestamps,
        "order": "each round: the row's frame, then the floor's (raw comparison: ours, then raw)",
        "rows": [floor_row] + results, "raw_blinn_phong": raw, "scaling": sweep, "figures": figures,
        "caches": gpu.cache_stats(),
    }


def _range(r: dict, key: str, digits: int = 2) -> str:
    """'median (p25–p75)' of a figure whose p25 / p75 sit beside it as key_p25 / key_p75."""
    base = key[:-3] if key.endswith("_ms") else key
    return f"{r[key]:.{digits}f} ({r[base + '_p25']:.{digits}f}–{r[base + '_p75']:.{digits}f})"


def format_raw(raw: dict) -> str:
    w, h = raw["size"]
    return (f"peer scene {w}x{h}, ours ÷ raw Blinn-Phong (interleaved, per pair; p25–p75): wall {_range(raw, 'x')}, "
            f"CPU {_range(raw, 'cpu_x')}; ours {raw['ours_wall_ms']:.2f} ms wall / {raw['ours_cpu_ms']:.2f} ms CPU, "
            f"raw {raw['raw_wall_ms']:.2f} / {raw['raw_cpu_ms']:.2f}; pictures |ours − raw| mean "
            f"{raw['image_mean_abs_diff']:.2f}, p99 {raw['image_p99_abs_diff']:.0f} (of 255)")


def format_scaling(sweep: list) -> list:
    lines = ["scaling (peer scene, ours vs raw Blinn-Phong interleaved; growth = cost ratio ÷ size ratio to the "
             "row above, 1 = linear; wall / CPU):",
             f"{'sweep':<9} {'amount':>9} {'ours ms':>15} {'raw ms':>15} {'ours/raw wall':>17} {'CPU':>17} "
             f"{'growth':>11} {'raw growth':>11}"]
    for e in sweep:
        growth = (f"{e['growth']:>5.2f}/{e['cpu_growth']:<5.2f} {e['raw_growth']:>5.2f}/{e['raw_cpu_growth']:<5.2f}"
                  if "growth" in e else f"{'-':>11} {'-':>11}")
        lines.append(f"{e['sweep']:<9} {e['amount']:>9} {e['ours_wall_ms']:>7.2f}/{e['ours_cpu_ms']:<7.2f} "
                     f"{e['raw_wall_ms']:>7.2f}/{e['raw_cpu_ms']:<7.2f} {_range(e, 'x'):>17} {_range(e, 'cpu_x'):>17} {growth}")
    return lines


def format_table(report: dict) -> str:
    rows = report["rows"]
    sw = max(5, *(len(r["scene"]) for r in rows))
    tw = max(9, *(len(r["technique"]) for r in rows))
    lines = [f"chiaroscuro bench  {report['size'][0]}x{report['size'][1]}, {report['frames']} frames per row, each "
             f"interleaved with a floor frame (medians, p25–p75), {report['adapter']}"]
    if report.get("raw_blinn_phong"):
        lines.append(format_raw(report["raw_blinn_phong"]))
    # The records' figures next: their comparisons interleave the frames they compare in one process too.
    lines += [f"{f['name']}: {f['value']:.4g} {f['unit']}" for f in report.get("figures", ())]
    lines.append(f"{'scene':<{sw}} {'technique':<{tw}} {'tris':>7} {'passes':>6} {'x floor (p25-p75)':>19} "
                 f"{'CPU x floor':>11} {'wall ms (p25-p75)':>21} {'CPU ms':>8} {'GPU ms':>8} {'GPU x fl':>8} {'CPU enc':>8}")
    for r in rows:
        lines.append(
            f"{r['scene']:<{sw}} {r['technique']:<{tw}} {r.get('triangles', 0):>7} {r['passes']:>6} "
            f"{_range(r, 'floor_x', 1):>19} {r['floor_cpu_x']:>11.1f} {_range(r, 'wall_ms'):>21} {r['cpu_ms']:>8.2f} "
            f"{r['gpu_ms']:>8.2f} {r['floor_gpu_x']:>8.1f} {r['cpu_encode_ms']:>8.3f}")
    if report.get("scaling"):
        lines += format_scaling(report["scaling"])
    if "caches" in report:
        lines.append(format_cache_stats(report["caches"]))
    return "\n".join(lines)


def write_json(report: dict, path) -> None:
    with open(path, "w", encoding="utf-8") as f:
        json.dump(report, f, indent=2)
