#!/usr/bin/env python
"""chiaroscuro's image-space CSG side by side with OpenCSG (and with manifold3d booleans).

    python benchmarks/peers/opencsg/run.py [--size 512] [--frames 20] [--models csg-spheres,csg-logo,csg-grid]
                                           [--json FILE] [--save-dir DIR] [--no-manifold] [--repeats 3] [--orbit 0.7]

1. Builds `ocsg_models` (setup.sh: apt packages + g++) unless it is there.
2. Writes each model's primitives — the triangles chiaroscuro draws, in world space — to a file the
   harness loads into display lists, so both libraries render identical geometry from the identical
   view (gluPerspective(40, 1, 0.5, 20), gluLookAt(3, 2.5, 4.5)) at SIZE².
3. Runs every OpenCSG algorithm setting (Goldfeather, SCS; with occlusion queries; with depth-complexity
   sampling) and chiaroscuro's (goldfeather, scs), back to back, medians after 3 warm-up frames:
   - OpenCSG "frame": OpenCSG::render() + the shading pass (depth `equal`) + glFinish(), wall and process
     CPU time (std::clock); "csg": OpenCSG::render() + glFinish() alone;
   - chiaroscuro "frame": renderer.render() until the GPU is done (depth, shading, the empty forward pass),
     no readback, wall and process CPU time; "csg": GPU time of the CSG depth passes (timestamps).  Our
     settings' frames are taken in turns (SETTINGS), one of them SCS with the still-view draws off (CPU
     back-face culling, merged draws, push boxes: stage.CULL_ON_CPU / MERGE_DRAWS, scs.PUSH_BOXES): the A/B
     line of the report.
   With --repeats N the OpenCSG run and ours alternate N times per model: every figure is the median over
   the runs, the ratio the median of the N pairs' ratios (their range beside it).
   The fair figure is the whole frame against the whole frame: chiaroscuro's best setting ÷ OpenCSG's best
   setting by whole frame, wall and CPU (issue 13's target ≤ 0.5).  OpenCSG only finds depth; the harness's
   shading pass runs twice per setting: lit per pixel like ours ("<setting>/pixel", Blinn-Phong: the
   like-for-like table, printed first) and by the fixed-function pipeline (per-vertex, no specular: cheaper).  "csg" figures are listed per setting
   only: GPU timestamps against a wall time including glFinish are not the same measure.
4. manifold3d: the Boolean computed as a mesh then rendered, against image-space CSG, for a first
   frame of a new model and for an interactive edit (one subtracted primitive moved).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
os.environ.setdefault("XDG_RUNTIME_DIR", tempfile.gettempdir())
try:
    import chiaroscuro as cs
except ImportError:  # run from a checkout without installing
    sys.path.insert(0, str(ROOT / "src"))
    import chiaroscuro as cs

from chiaroscuro.techniques.csg import scs, stage  # noqa: E402

BUILD = Path(os.environ.get("CHIAROSCURO_OPENCSG_BUILD", Path(tempfile.gettempdir()) / "chiaroscuro-opencsg"))


def build_harness() -> Path | None:
    exe = BUILD / "ocsg_models"
    src = HERE / "ocsg_models.cpp"
    if exe.is_file() and exe.stat().st_mtime >= src.stat().st_mtime:
        return exe
    run = subprocess.run(["bash", str(HERE / "setup.sh"), str(BUILD)], capture_output=True, text=True)
    if run.returncode != 0 or not exe.is_file():
        print(f"OpenCSG harness not built: {(run.stderr or run.stdout).strip()}", file=sys.stderr)
        return None
    return exe


def export_model(scene, path: Path):
    """The scene's single CSG product as the harness's primitive file (world-space render triangles)."""
    obj = next(o for o in scene.objects if o.csg is not None)
    nf = cs.csg.normalize(obj.csg)
    if len(nf.products) != 1:
        raise SystemExit(f"{scene.name}: OpenCSG renders one product per call; this model has {len(nf.products)}")
    prod = nf.products[0]
    items = [(i, 0) for i in prod.intersected] + [(i, 1) for i in prod.subtracted]
    with open(path, "wb") as f:
        f.write(b"OCSG" + struct.pack("<II", 1, len(items)))
        for index, op in items:
            p = nf.primitives[index]
            m = obj.transform @ p.transform
            r = p.mesh.render
            pos = (r.positions @ m[:3, :3].T + m[:3, 3]).astype(np.float32)
            nrm = (r.normals @ np.linalg.inv(m[:3, :3])).astype(np.float32)
            idx = np.ascontiguousarray(r.indices, np.uint32)
            f.write(struct.pack("<IIII", op, p.convexity, len(pos), len(idx)))
            f.write(pos.tobytes() + nrm.tobytes() + idx.tobytes())
    return len(items), sum(len(nf.primitives[i].mesh.faces) for i, _ in items)


def run_opencsg(exe, size, frames, model_file, save_prefix=None, orbit: float = 0.0) -> dict:
    args = [str(exe), str(size), str(frames), str(model_file)] + ([save_prefix] if save_prefix else [])
    env = {**os.environ, "EGL_PLATFORM": os.environ.get("EGL_PLATFORM", "surfaceless"), "OCSG_ORBIT_DEG": str(orbit)}
    out = subprocess.run(args, capture_output=True, text=True, timeout=900, env=env)
    if out.returncode != 0:
        raise RuntimeError(out.stderr.strip())
    results = {}
    for line in out.stdout.splitlines():
        if line.startswith("RESULT "):
            _, name, med, best, frame, *cpu = line.split()  # a harness built before CPU time: 4 fields
            results[name] = {"csg_ms": float(med), "csg_min_ms": float(best), "frame_ms": float(frame),
                             "frame_cpu_ms": float(cpu[0]) if cpu else float("nan")}
    return results


class _Sync:
    """Waits until the GPU has finished everything submitted (a 16-byte buffer read)."""

    def __init__(self, gpu):
        import wgpu

        self.gpu = gpu
        self.buffer = gpu.device.create_buffer(size=16, usage=wgpu.BufferUsage.COPY_SRC | wgpu.BufferUsage.COPY_DST)

    def __call__(self):
        self.gpu.queue.read_buffer(self.buffer)


#: Our settings: name -> (csg algorithm, still-view draws on). "still-view draws" are what a plan's second use
#: adds beside its sampled sequence: CPU back-face culling, merged draws and push boxes (stage.CULL_ON_CPU,
#: stage.MERGE_DRAWS, scs.PUSH_BOXES); the row without them is the A/B baseline, listed but never our best.
SETTINGS = {"scs": ("scs", True), "goldfeather": ("goldfeather", True), "scs, still-view draws off": ("scs", False)}
BASELINES = {"scs, still-view draws off"}


def _still_view_draws(on: bool):
    stage.CULL_ON_CPU = stage.MERGE_DRAWS = scs.PUSH_BOXES = on


def orbit_camera(camera, degrees: float):
    """The harness's view turned about the y axis (OCSG_ORBIT_DEG in ocsg_models.cpp: the same eyes)."""
    a = np.radians(degrees)
    x, y, z = 3.0, 2.5, 4.5
    eye = (x * np.cos(a) - z * np.sin(a), y, x * np.sin(a) + z * np.cos(a))
    return cs.Camera.look_at(eye, (0, 0, 0), fov_y=camera.fov_y, near=camera.near, far=camera.far)


def run_chiaroscuro(renderer, scene_name, frames, settings=tuple(SETTINGS), orbit: float = 0.0) -> dict:
    """Every setting's frames in turns (a, b, c, a, b, c, …), each on its own copy of the scene (plans are kept
    per scene, and the still-view switches act when a plan is used the second time).  `orbit`: frame f's eye
    turned by f·orbit degrees (3 warm-up frames first, as the harness), every frame a new view."""
    sync = _Sync(renderer.gpu)
    runs = {}
    before = (stage.CULL_ON_CPU, stage.MERGE_DRAWS, scs.PUSH_BOXES)  # restored as they were, whatever happens
    try:
        for name in settings:
            algo, on = SETTINGS[name]
            scene, recipe = cs.demo_scene(scene_name), cs.Recipe(csg=algo)
            _still_view_draws(on)
            for f in range(3):
                renderer.render(scene, orbit_camera(scene.camera, f * orbit) if orbit else scene.camera, recipe)
            runs[name] = (scene, recipe, on, {"walls": [], "cpus": [], "csg": [], "gpu": [], "passes": 0})
        sync()
        for f in range(3, 3 + frames):
            for name, (scene, recipe, on, rows) in runs.items():
                _still_view_draws(on)
                camera = orbit_camera(scene.camera, f * orbit) if orbit else scene.camera
                c0, t0 = time.process_time(), time.perf_counter()
                frame = renderer.render(scene, camera, recipe)
                sync()
                rows["walls"].append((time.perf_counter() - t0) * 1e3)
                rows["cpus"].append((time.process_time() - c0) * 1e3)
                t = frame.timings
                rows["csg"].append(sum(v for k, v in t["passes"].items() if k.startswith("csg") and k != "csg shade"))
                rows["gpu"].append(t["gpu_ms"])
                rows["passes"] = len(frame.passes)
    finally:
        stage.CULL_ON_CPU, stage.MERGE_DRAWS, scs.PUSH_BOXES = before
    return {name: {"csg_ms": statistics.median(r["csg"]), "frame_ms": statistics.median(r["walls"]),
                   "frame_cpu_ms": statistics.median(r["cpus"]), "gpu_ms": statistics.median(r["gpu"]),
                   "frame_ms_p25_p75": [float(v) for v in np.percentile(r["walls"], [25, 75])],
                   "frame_cpu_ms_p25_p75": [float(v) for v in np.percentile(r["cpus"], [25, 75])],
                   "passes": r["passes"]} for name, (_, _, _, r) in runs.items()}


def _median_of(runs: list) -> dict:
    """Per setting, the median over repeated runs of each figure (run_opencsg / run_chiaroscuro dicts)."""
    out = {}
    for name in runs[0]:
        out[name] = {k: (statistics.median(r[name][k] for r in runs) if isinstance(v, (int, float)) else v)
                     for k, v in runs[0][name].items()}
    return out


def best(settings: dict, skip=()) -> tuple:
    """(name, figures) of the setting with the fastest whole frame (wall), leaving out `skip`."""
    return min(((k, v) for k, v in settings.items() if k not in skip), key=lambda kv: kv[1]["frame_ms"])


#: OpenCSG's shading passes (ocsg_models.cpp): "pixel", its rows named "<algorithm>/pixel", lights per pixel
#: (Blinn-Phong, as chiaroscuro shades: the like-for-like figure, reported first); "fixed", the fixed-function
#: pipeline's per-vertex lighting with no specular term (cheaper; OpenCSG's own examples shade this way).
SHADINGS = ("pixel", "fixed")


def opencsg_best(settings: dict, shading: str) -> tuple:
    """OpenCSG's best whole frame among its rows with that shading pass (all rows for a harness built before
    the per-pixel rows)."""
    pixel = {k for k in settings if k.endswith("/pixel")}
    if not pixel:
        return best(settings)
    return best(settings, pixel if shading == "fixed" else set(settings) - pixel)


def pair_ratios(pairs: list, shading: str = "pixel") -> dict:
    """Median and range over repeated (OpenCSG run, our run) pairs of our best ÷ OpenCSG's best with that
    shading pass, wall and CPU."""
    wall = [best(ours, BASELINES)[1]["frame_ms"] / opencsg_best(theirs, shading)[1]["frame_ms"] for theirs, ours in pairs]
    cpu = [best(ours, BASELINES)[1]["frame_cpu_ms"] / opencsg_best(theirs, shading)[1]["frame_cpu_ms"] for theirs, ours in pairs]
    return {"wall": statistics.median(wall), "cpu": statistics.median(cpu), "wall_range": [min(wall), max(wall)],
            "cpu_range": [min(cpu), max(cpu)], "pairs": len(pairs)}


def _manifold_mesh(node, world):
    import manifold3d as m3d

    def build(n):
        if isinstance(n, cs.csg.Primitive):
            m = world @ n.transform
            v = n.mesh.vertices @ m[:3, :3].T + m[:3, 3]
            return m3d.Manifold(m3d.Mesh(vert_properties=np.ascontiguousarray(v, np.float32),
                                         tri_verts=np.ascontiguousarray(n.mesh.faces, np.uint32)))
        parts = [build(c) for c in n.children]
        acc = parts[0]
        for p in parts[1:]:
            acc = acc + p if isinstance(n, cs.csg.Union) else (acc ^ p if isinstance(n, cs.csg.Intersection) else acc - p)
        return acc

    out = build(node).to_mesh()
    return cs.Mesh(np.asarray(out.vert_properties)[:, :3], np.asarray(out.tri_verts), name="boolean")


def _moved(node):
    """The same difference with its last subtracted primitive moved by 0.05 (the interactive edit)."""
    kids = list(node.children)
    kids[-1] = kids[-1].transformed(cs.math3d.translate((0.05, 0.03, 0.0)))
    return cs.csg.Difference(*kids, name=node.name)


def manifold_comparison(renderer, scene_name, repeats=5) -> dict:
    """First frame of a new model and one interactive edit: manifold3d Boolean + render vs image-space CSG."""
    sync = _Sync(renderer.gpu)
    base = cs.demo_scene(scene_name)
    obj = next(o for o in base.objects if o.csg is not None)
    node, world, material = obj.csg, obj.transform, obj.material
    recipe = cs.Recipe()

    def fresh_scene():
        s = cs.Scene(background=base.background, ambient=base.ambient)
        for light in base.lights:
            s.add_light(light)
        return s

    rows = {"manifold_first": [], "csg_first": [], "manifold_edit": [], "csg_edit": [], "manifold_boolean_only": []}
    for _ in range(repeats):
        # first frame of a new model (pipelines warm: the renderer drew every kind of pass before)
        t0 = time.perf_counter()
        mesh = _manifold_mesh(node, world)
        rows["manifold_boolean_only"].append((time.perf_counter() - t0) * 1e3)
        s = fresh_scene()
        s.add(mesh, material=material)
        renderer.render(s, base.camera, recipe)
        sync()
        rows["manifold_first"].append((time.perf_counter() - t0) * 1e3)
        t0 = time.perf_counter()
        s2 = fresh_scene()
        s2.add(node.transformed(np.eye(4)), material=material, transform=world)
        renderer.render(s2, base.camera, recipe)
        sync()
        rows["csg_first"].append((time.perf_counter() - t0) * 1e3)
        # interactive edit: move one subtracted primitive, draw the next frame
        moved = _moved(node)
        t0 = time.perf_counter()
        mesh2 = _manifold_mesh(moved, world)
        s.remove(s.objects[0])
        s.add(mesh2, material=material)
        renderer.render(s, base.camera, recipe)
        sync()
        rows["manifold_edit"].append((time.perf_counter() - t0) * 1e3)
        t0 = time.perf_counter()
        s2.objects[0].csg = moved
        renderer.render(s2, base.camera, recipe)
        sync()
        rows["csg_edit"].append((time.perf_counter() - t0) * 1e3)
    return {k: statistics.median(v) for k, v in rows.items()}


def cold_first_frame(size, scene_name) -> float:
    """First CSG frame in a fresh process (pipeline compilation included), measured in a subprocess."""
    code = (
        "import os,time,tempfile; os.environ.setdefault('XDG_RUNTIME_DIR', tempfile.gettempdir());"
        "import chiaroscuro as cs, wgpu; r=cs.Renderer(%d,%d); s=cs.demo_scene(%r);"
        "b=r.gpu.device.create_buffer(size=16, usage=wgpu.BufferUsage.COPY_SRC|wgpu.BufferUsage.COPY_DST);"
        "t=time.perf_counter(); r.render(s, s.camera); r.gpu.queue.read_buffer(b); print((time.perf_counter()-t)*1e3)"
    ) % (size, size, scene_name)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600,
                         env={**os.environ, "PYTHONPATH": str(ROOT / "src")})
    try:
        return float(out.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return float("nan")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--models", default="csg-spheres,csg-logo,csg-grid")
    ap.add_argument("--json", help="write every figure to this file")
    ap.add_argument("--save-dir", help="write OpenCSG's last frames (PPM) and chiaroscuro's (PNG) here")
    ap.add_argument("--no-manifold", action="store_true", help="skip the manifold3d comparison")
    ap.add_argument("--repeats", type=int, default=1,
                    help="(OpenCSG run, our run) pairs per model, in turns; figures are medians over the pairs")
    ap.add_argument("--orbit", type=float, default=0.0,
                    help="turn both sides' eye about the y axis by this many degrees a frame: every frame a new "
                         "view (a user orbiting), where the default measures a still view")
    args = ap.parse_args(argv)
    exe = build_harness()
    renderer = cs.Renderer(args.size, args.size)
    report = {"size": args.size, "frames": args.frames, "adapter": renderer.gpu.adapter.summary, "models": {},
              "orbit": args.orbit}
    save = Path(args.save_dir) if args.save_dir else None
    if save:
        save.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.models.split(","):
            scene = cs.demo_scene(name)
            model_file = Path(tmp) / f"{name}.bin"
            count, tris = export_model(scene, model_file)
            entry = {"primitives": count, "triangles": tris}
            theirs, ours = [], []
            for k in range(max(1, args.repeats)):
                if exe is not None:
                    theirs.append(run_opencsg(exe, args.size, args.frames, model_file,
                                              str(save / f"opencsg_{name}") if save and k == 0 else None, args.orbit))
                ours.append(run_chiaroscuro(renderer, name, args.frames, orbit=args.orbit))
            if theirs:
                entry["opencsg"] = _median_of(theirs)
                present = SHADINGS if any(k.endswith("/pixel") for k in theirs[0]) else ("fixed",)  # an older harness: fixed only
                entry["ratio"] = {shading: pair_ratios(list(zip(theirs, ours)), shading) for shading in present}
            entry["chiaroscuro"] = _median_of(ours)
            if save:
                renderer.render(scene, scene.camera, cs.Recipe()).image().save(save / f"chiaroscuro_{name}.png")
            if not args.no_manifold:
                entry["manifold3d"] = manifold_comparison(renderer, name)
            report["models"][name] = entry
            print(f"  measured {name}", file=sys.stderr, flush=True)
    if not args.no_manifold:
        report["cold_first_frame_ms"] = cold_first_frame(args.size, args.models.split(",")[0])
    print(format_report(report))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2))
        print(f"wrote {args.json}")
    return 0


def format_report(report) -> str:
    view = (f"camera orbiting {report['orbit']:g}° a frame (every frame a new view)" if report.get("orbit")
            else "a still view")
    lines = [f"image-space CSG at {report['size']}x{report['size']}, {report['frames']} frames (medians), {view}, {report['adapter']}"]
    shadings = SHADINGS if any(k.endswith("/pixel") for e in report["models"].values() for k in e.get("opencsg", {})) else ("all",)
    headings = {"pixel": "OpenCSG's shading pass lit per pixel (Blinn-Phong, as ours: like for like)",
                "fixed": "OpenCSG's shading pass by the fixed-function pipeline (per-vertex lighting, no specular: cheaper)",
                "all": "OpenCSG's shading pass by the fixed-function pipeline"}
    for shading in shadings:
        lines.append(f"whole frame against whole frame, each side's best setting by frame wall time; ratio = chiaroscuro ÷ "
                     f"OpenCSG; {headings[shading]}:")
        lines.append(f"{'model':<12} {'prims':>5} {'tris':>6} | {'OpenCSG best':<20} {'frame':>7} {'CPU':>7} | "
                     f"{'chiaroscuro':<12} {'frame':>7} {'CPU':>7} | {'ratio wall':>10} {'CPU':>6}")
        for name, e in report["models"].items():
            ours = best(e["chiaroscuro"], BASELINES)
            if "opencsg" in e:
                theirs = opencsg_best(e["opencsg"], "fixed" if shading == "all" else shading)
                ocsg = f"{theirs[0]:<20} {theirs[1]['frame_ms']:>7.2f} {theirs[1]['frame_cpu_ms']:>7.2f}"
                r = (e.get("ratio") or {}).get("fixed" if shading == "all" else shading) or {
                    "wall": ours[1]["frame_ms"] / theirs[1]["frame_ms"], "cpu": ours[1]["frame_cpu_ms"] / theirs[1]["frame_cpu_ms"]}
                ratio = f"{r['wall']:>10.2f} {r['cpu']:>6.2f}"
                if r.get("pairs", 1) > 1:
                    ratio += (f"  ({r['pairs']} pairs: wall {r['wall_range'][0]:.2f}-{r['wall_range'][1]:.2f}, "
                              f"CPU {r['cpu_range'][0]:.2f}-{r['cpu_range'][1]:.2f})")
            else:
                ocsg, ratio = f"{'(not built)':<20} {'':>7} {'':>7}", ""
            lines.append(f"{name:<12} {e['primitives']:>5} {e['triangles']:>6} | {ocsg} | "
                         f"{ours[0]:<12} {ours[1]['frame_ms']:>7.2f} {ours[1]['frame_cpu_ms']:>7.2f} | {ratio}")
    lines.append("")
    lines.append("every setting (csg ms / frame ms; OpenCSG's csg ms is wall time to glFinish, ours GPU timestamps):")
    for name, e in report["models"].items():
        parts = [f"{k} {v['csg_ms']:.1f}/{v['frame_ms']:.1f}" for k, v in e.get("opencsg", {}).items()]
        parts += [f"chiaroscuro-{k} {v['csg_ms']:.1f}/{v['frame_ms']:.1f}" for k, v in e["chiaroscuro"].items()]
        lines.append(f"  {name}: " + ", ".join(parts))
    ab = [(name, e["chiaroscuro"]) for name, e in report["models"].items()
          if {"scs", "scs, still-view draws off"} <= set(e["chiaroscuro"])]
    if ab:
        lines.append("")
        lines.append("still-view draws (CPU back-face culling, merged draws, push boxes), scs frames in turns with them off; "
                     "wall / CPU ms, off -> on:")
        for name, c in ab:
            off, on = c["scs, still-view draws off"], c["scs"]
            lines.append(f"  {name}: wall {off['frame_ms']:.2f} -> {on['frame_ms']:.2f} ({on['frame_ms'] / off['frame_ms']:.2f}x), "
                         f"CPU {off['frame_cpu_ms']:.2f} -> {on['frame_cpu_ms']:.2f} ({on['frame_cpu_ms'] / off['frame_cpu_ms']:.2f}x), "
                         f"CSG passes GPU {off['csg_ms']:.2f} -> {on['csg_ms']:.2f}")
    if any("manifold3d" in e for e in report["models"].values()):
        lines.append("")
        lines.append(f"{'model':<12} {'manifold first':>14} {'CSG first':>10} {'ratio':>6} | {'manifold edit':>13} "
                     f"{'CSG edit':>9} {'ratio':>6} | {'boolean alone':>13}")
        for name, e in report["models"].items():
            m = e.get("manifold3d")
            if m:
                lines.append(f"{name:<12} {m['manifold_first']:>14.1f} {m['csg_first']:>10.1f} {m['csg_first'] / m['manifold_first']:>6.2f} | "
                             f"{m['manifold_edit']:>13.1f} {m['csg_edit']:>9.1f} {m['csg_edit'] / m['manifold_edit']:>6.2f} | "
                             f"{m['manifold_boolean_only']:>13.1f}")
        if "cold_first_frame_ms" in report:
            lines.append(f"(first CSG frame in a fresh process, pipeline compilation included: {report['cold_first_frame_ms']:.0f} ms)")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
