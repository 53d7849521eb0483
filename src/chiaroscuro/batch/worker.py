"""What a worker process runs: frame groups and bake ranges, each result written atomically before the task
returns, so a task that is retried or rescheduled after a worker died redoes nothing already finished.

Each worker process keeps, per job, the Scene it built (once) and a Renderer per image size (with its
pipelines, bundles and GPU scene), for every task the scheduler gives it (`_STATE`).
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import os
import socket
import time
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..files import write_atomically
from .outputs import file_name, output_array, write_array

#: job key -> {"scene": Scene, "renderers": {(w, h): Renderer}, "plan": a bake plan}: what this process reuses.
_STATE: dict = {}
#: Frame records (the commit point of a frame: written after all its files) and the render log, in the output folder.
FRAMES = "frames"
LOG = "log"
PARTS = "parts"


def scene_factory(text: str):
    """The callable "package.module:function" or "path/file.py:function" names (one sentence if it cannot be found)."""
    module_name, _, name = text.rpartition(":")
    if not module_name or not name:
        raise InputError(f"a scene factory is \"module:function\" or \"file.py:function\", got {text!r}")
    try:
        if module_name.endswith(".py"):
            path = Path(module_name)
            if not path.is_file():
                raise InputError(f"the scene factory's file {path} does not exist")
            spec = importlib.util.spec_from_file_location(f"chiaroscuro_factory_{abs(hash(str(path.resolve())))}", path)
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
        else:
            module = importlib.import_module(module_name)
    except InputError:
        raise
    except Exception as exc:  # the user's module failed to import: say which and why
        raise InputError(f"cannot import the scene factory's module {module_name!r}: {type(exc).__name__}: {exc}") from None
    factory = getattr(module, name, None)
    if not callable(factory):
        raise InputError(f"{module_name!r} has no function {name!r} for the scene factory")
    return factory


def build_scene(spec):
    """The Scene a job's "scene" describes (a built-in name, {"file", "ground"} or {"factory", "args"})."""
    from ..scene import Scene

    if isinstance(spec, str):
        from ..render.registry import demo_scene

        return demo_scene(spec)
    if "file" in spec:
        path = Path(spec["file"])
        if path.suffix.lower() in (".csg", ".scad"):
            from ..scene.framing import add_ground
            from ..techniques.csg.openscad import scene_from_openscad

            scene = scene_from_openscad(path)
            if spec.get("ground"):
                add_ground(scene)
            return scene
        from ..scene import load_scene

        return load_scene(path, ground=spec.get("ground", False))
    scene = scene_factory(spec["factory"])(**spec.get("args", {}))
    if not isinstance(scene, Scene):
        raise InputError(f"the scene factory {spec['factory']!r} returned {type(scene).__name__}, not a chiaroscuro Scene")
    return scene


def _state(job_key: str, scene_spec) -> dict:
    state = _STATE.get(job_key)
    if state is None:
        _STATE.clear()  # one job at a time per process: the previous job's scene and renderers go
        state = _STATE[job_key] = {"scene": build_scene(scene_spec), "renderers": {}, "plan": None}
    return state


def worker_name() -> str:
    """This process's Dask worker address (or host:pid outside a worker)."""
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"{socket.gethostname()}:{os.getpid()}"


def frame_record_path(folder: Path, frame) -> Path:
    return folder / FRAMES / f"{frame.name}.json"


def read_record(path: Path):
    """A finished frame's record, or None (absent or unreadable: the frame is rendered again)."""
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def finished_record(folder: Path, frame, job_key: str):
    """The frame's record if it was finished for this job and its files are all there, else None."""
    done = read_record(frame_record_path(folder, frame))
    if done is None or done.get("job") != job_key or not all((folder / f).is_file() for f in done.get("files", {}).values()):
        return None
    return done


def render_frames(job_key: str, scene_spec, frames, outputs, folder: str) -> list[dict]:
    """Render `frames` (one group: one recipe and size) with this process's Renderer, each frame's files
    and then its record written atomically; frames whose record exists already are returned as they are."""
    from ..render import Renderer

    folder = Path(folder)
    state = _state(job_key, scene_spec)
    scene = state["scene"]
    records = []
    for frame in frames:
        done = finished_record(folder, frame, job_key)
        if done is not None:
            records.append(done)
            continue
        t0 = time.perf_counter()
        renderer = state["renderers"].get(frame.size)
        if renderer is None:
            renderer = state["renderers"][frame.size] = Renderer(*frame.size)
        camera = frame.camera.camera(scene)
        recipe = frame.recipe()
        colour_formats = {fmt for aov, fmt in outputs if aov == "color"}
        if colour_formats and "png" not in colour_formats:
            # Only the float colour is written: render it, not a direct frame and then its colour again.  (With the
            # PNG the frame stays direct: its image is `chiaroscuro render`'s, whatever else the job writes.)
            recipe = recipe.with_(direct=False)
        result = renderer.render(scene, camera, recipe)
        arrays = {(aov, fmt): output_array(result, aov, fmt) for aov, fmt in outputs}  # waits for the GPU, reads back
        t1 = time.perf_counter()
        files = {}
        for (aov, fmt), data in arrays.items():
            name = f"{FRAMES}/{file_name(frame.name, aov, fmt)}"
            write_array(folder / name, data, fmt)
            files[f"{aov}.{fmt}"] = name
        t2 = time.perf_counter()
        record = dict(frame.describe(), job=job_key, files=files, eye=[float(v) for v in camera.eye],
                      forward=[float(v) for v in camera.forward], fov=float(camera.fov_y),
                      render_ms=(t1 - t0) * 1e3, write_ms=(t2 - t1) * 1e3, gpu_ms=float(result.timings["gpu_ms"]),
                      worker=worker_name(), pid=os.getpid(), lp_threads=os.environ.get("LP_NUM_THREADS"), finished=time.time())
        write_atomically(frame_record_path(folder, frame), lambda tmp: Path(tmp).write_text(json.dumps(record)))
        _log(folder, f"rendered {frame.name}")
        records.append(record)
    return records


def _log(folder: Path, line: str) -> None:
    """One line in this process's own log file (no other process appends to it): what was done, once each."""
    (folder / LOG).mkdir(parents=True, exist_ok=True)
    with open(folder / LOG / f"{socket.gethostname()}-{os.getpid()}.txt", "a") as f:
        f.write(f"{line}\n")


# -- bakes ---------------------------------------------------------------------------------------------------
def bake_plan(scene, bake: dict):
    """The bake's plan (bake/ambient.AmbientPlan or bake/intervals.IntervalPlan) for `scene`."""
    if bake["kind"] == "ambient":
        from ..bake.ambient import AmbientPlan

        return AmbientPlan(scene, bake.get("rays", 256), bake.get("max_distance"), bake.get("seed", 0))
    from ..bake.intervals import IntervalPlan

    return IntervalPlan(scene, bake.get("resolution", 256), bake.get("steps", 256))


def part_path(folder: Path, bake: dict, part: tuple) -> Path:
    side, start, stop = part
    return folder / PARTS / f"{bake['kind']}-{side:03d}-{start:09d}-{stop:09d}.npz"


def bake_parts(job_key: str, scene_spec, bake: dict, parts, folder: str) -> list[dict]:
    """Cast the rays of `parts` ((side or receiver, start, stop) ranges) with this process's plan, each range's
    result written atomically to parts/; ranges already there are skipped."""
    folder = Path(folder)
    state = _state(job_key, scene_spec)
    if state["plan"] is None:
        state["plan"] = bake_plan(state["scene"], bake)
    plan = state["plan"]
    records = []
    for part in parts:
        path = part_path(folder, bake, part)
        record = {"part": path.name, "worker": worker_name(), "pid": os.getpid(), "seconds": 0.0}
        if not path.is_file():
            t0 = time.perf_counter()
            result = plan.cast(*part)
            arrays = dict(zip(("access", "bent"), result)) if bake["kind"] == "ambient" else {"visible": result}
            write_atomically(path, lambda tmp: np.savez(tmp, **arrays))
            record["seconds"] = time.perf_counter() - t0
            _log(folder, f"baked {path.name}")
        records.append(record)
    return records
