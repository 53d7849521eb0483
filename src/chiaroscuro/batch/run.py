"""The batch driver: checks the job, finds what is finished, hands the rest to Dask distributed as tasks,
and keeps the output folder's manifest.json consistent with what is on disk.

The output folder:
    manifest.json        the job, versions, seeds, per-frame records (timings, worker), complete or not
    frames/NNNNN.AOV.EXT each frame's files; frames/NNNNN.json its record, written after its files: the
                         commit point (a frame with a record is finished and never rendered again)
    video/*.mp4          with "video": one per recipe and size
    parts/, ambient.npz / intervals.npz   for bakes: each range's result, then the joined bake
    log/                 one file per worker process: a line per frame or range it finished

Resuming is running the same job again: finished frames (records) and ranges (parts/) are skipped.  A task
that fails is retried (`RETRIES`); a task on a worker that dies is rescheduled by Dask and skips what the
dead worker finished.  Ctrl-C cancels the tasks, closes the cluster and writes the manifest from the
records on disk (frames a worker finishes after that are found by the next run).
"""

from __future__ import annotations

import json
import platform
import sys
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ChiaroscuroError, InputError, OutputError
from ..files import write_atomically
from .job import Job, load_job
from .worker import FRAMES, bake_parts, bake_plan, build_scene, finished_record, part_path, render_frames

MANIFEST = "manifest.json"
#: Times a failed task is run again before its frames count as failed.
RETRIES = 2
#: The manifest is rewritten at most this often while frames finish (and always at the end).
MANIFEST_SECONDS = 2.0


@dataclass
class BatchResult:
    """What a batch did: the folder and manifest, the frames (or bake ranges) finished now and before."""

    folder: Path
    manifest: Path
    total: int
    finished: int
    done_now: int
    skipped: int
    seconds: float
    complete: bool
    bake: object = None  # the joined AmbientBake / IntervalBake of a bake job
    video: tuple = ()


def run_batch(job, *, output=None, scheduler: str | None = None, workers: int = 2, threads_per_worker: int = 1,
              worker_env: dict | None = None, client=None, progress: bool | None = None, on_result=None) -> BatchResult:
    """Run a batch job (a .json / .toml file, a dict or a Job; see batch/job.py) on Dask distributed.

    `client`: an existing distributed.Client; else `scheduler` ("tcp://host:8786"): an existing cluster; else a
    LocalCluster of `workers` processes with `threads_per_worker` threads and `worker_env` in their environment
    (e.g. {"LP_NUM_THREADS": "1"}).  `progress`: a tqdm bar and the dashboard link on stderr (None: on a
    terminal).  `on_result(records)`: called in this process after each finished task (frame records, or bake
    part records)."""
    job = load_job(job, output)
    # A model file or factory is built here once, so a bad one fails before anything is written (a built-in
    # scene's name is checked already; the workers build it); a bake's plan needs the scene here anyway.
    plan = None
    if job.bake or not isinstance(job.scene, str):
        scene = build_scene(job.scene)
        plan = bake_plan(scene, job.bake) if job.bake else None
    _check_folder(job)
    show = sys.stderr.isatty() if progress is None else progress
    started = time.time()
    owned = False  # (client, cluster or None) when this run opened the client: it closes what it opened
    if client is None:
        owned = _client(scheduler, workers, threads_per_worker, worker_env)
        client = owned[0]
    folder = None
    try:
        folder = _create_folder(job)  # only now: a scheduler that cannot be reached leaves nothing behind
        if show:
            print(f"chiaroscuro batch: dashboard {client.dashboard_link}", file=sys.stderr, flush=True)
        if plan is not None:
            return _run_bake(job, plan, folder, client, show, on_result, started)
        return _run_frames(job, folder, client, show, on_result, started)
    except BaseException:
        if owned:
            _close(*owned)
            owned = False
            if folder is not None and not job.bake:  # the workers are gone: the manifest lists every finished frame
                done = {}
                _rescan(job, folder, done)
                write_manifest(job, folder, [done[i] for i in sorted(done)], len(job.frames), started)
        raise
    finally:
        if owned:
            _close(*owned)


def _close(client, cluster):
    """Close the client this run opened, and the LocalCluster it started (None: the cluster is someone else's,
    at a scheduler address; only the client is this run's to close)."""
    client.close()
    if cluster is not None:
        cluster.close()


# -- the folder and the manifest ------------------------------------------------------------------------------
def _check_folder(job: Job) -> None:
    """Refuse an output folder that holds another job's results, or other files."""
    folder = job.output
    manifest = folder / MANIFEST
    if manifest.is_file():
        try:
            key = json.loads(manifest.read_text()).get("job_key")
        except (OSError, ValueError):
            key = None
        if key != job.key:
            raise OutputError(f"the output folder {folder} holds another job's results; choose another \"output\" "
                              "(or delete the folder to start again)")
    elif folder.is_dir() and any(folder.iterdir()):
        raise OutputError(f"the output folder {folder} is not empty and holds no batch manifest; choose an empty or new folder")


def _create_folder(job: Job) -> Path:
    folder = job.output
    try:
        (folder / FRAMES).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the batch output folder {folder}: {exc.strerror or exc}") from None
    return folder


def versions() -> dict:
    # The running package's own version (its parent, always imported before batch; importing it here would
    # make batch depend on everything the package's __init__ imports).
    found = {"chiaroscuro": sys.modules[__name__.split(".")[0]].__version__, "python": platform.python_version(), "platform": platform.platform()}
    for name in ("numpy", "wgpu", "dask", "distributed", "embreex"):
        try:
            found[name] = __import__(name).__version__
        except (ImportError, AttributeError):
            found[name] = None
    return found


def write_manifest(job: Job, folder: Path, items: list, total: int, started: float, extra: dict | None = None) -> Path:
    body = {"job": job.spec, "job_key": job.key, "versions": versions(),
            "seeds": {"bake": job.seed} if job.bake else {"ambient_occlusion": 0, "note": "frames draw no random numbers; a recipe "
                      "with ambient occlusion uses the scene's bake, seed 0 unless the scene was baked otherwise"},
            "complete": len(items) == total, "total": total, "finished": len(items), "started": started,
            "updated": time.time(), ("parts" if job.bake else "frames"): items, **(extra or {})}
    path = folder / MANIFEST
    write_atomically(path, lambda tmp: Path(tmp).write_text(json.dumps(body, indent=1)))
    return path


# -- the cluster -------------------------------------------------------------------------------------------
def _client(scheduler, workers, threads_per_worker, worker_env):
    from distributed import Client, LocalCluster

    if scheduler is not None:
        if not isinstance(scheduler, str) or "://" not in scheduler:
            raise InputError(f"a scheduler address looks like tcp://host:8786, got {scheduler!r}")
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError) as exc:
            raise InputError(f"cannot reach the Dask scheduler at {scheduler} ({exc}); start one with `dask scheduler`") from None
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 1024:
        raise InputError(f"workers must be a whole number from 1 to 1024, got {workers!r}")
    env = {str(k): str(v) for k, v in (worker_env or {}).items()}
    cluster = LocalCluster(n_workers=workers, threads_per_worker=threads_per_worker, processes=True, env=env)
    return Client(cluster), cluster


def _progress(total, initial, show, unit):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit=unit, desc="batch", file=sys.stderr, disable=not show, dynamic_ncols=True)


def _gather(client, futures, bar, on_result, collect, checkpoint):
    """Wait for `futures`, passing each one's records to `collect` (and `on_result`); the failures' messages."""
    from distributed import as_completed

    failures = []
    last = time.monotonic()
    for future in as_completed(futures):
        if future.status != "finished":
            failures.append(_failure(future))
            continue
        records = future.result()
        new = collect(records)
        bar.update(new)
        if on_result is not None:
            on_result(records)
        if time.monotonic() - last > MANIFEST_SECONDS:
            checkpoint()
            last = time.monotonic()
    return failures


def _failure(future) -> str:
    try:
        exc = future.exception()
    except Exception as other:  # cancelled or lost: say so
        exc = other
    return f"{type(exc).__name__}: {exc}" if not isinstance(exc, ChiaroscuroError) else str(exc)


def _stop(futures, client):
    for f in futures:
        f.cancel()


# -- frames ------------------------------------------------------------------------------------------------
def _run_frames(job, folder, client, show, on_result, started) -> BatchResult:
    done = {f.index: r for f in job.frames if (r := finished_record(folder, f, job.key)) is not None}
    skipped = len(done)
    todo = [f for f in job.frames if f.index not in done]
    tasks = []
    for group in {f.group: None for f in todo}:  # one recipe and size per task: the worker's Renderer serves them all
        frames = [f for f in todo if f.group == group]
        tasks += [frames[i:i + job.frames_per_task] for i in range(0, len(frames), job.frames_per_task)]
    t0 = time.perf_counter()
    futures = [client.submit(render_frames, job.key, job.scene, chunk, job.outputs, str(folder), retries=RETRIES, pure=False,
                             key=f"chiaroscuro-frames-{chunk[0].name}-{uuid.uuid4().hex[:8]}") for chunk in tasks]

    def collect(records):
        new = sum(r["frame"] not in done for r in records)
        done.update({r["frame"]: r for r in records})
        return new

    def checkpoint():
        write_manifest(job, folder, [done[i] for i in sorted(done)], len(job.frames), started)

    checkpoint()
    with _progress(len(job.frames), skipped, show, "frame") as bar:
        try:
            failures = _gather(client, futures, bar, on_result, collect, checkpoint)
        except BaseException:  # Ctrl-C (or the caller's on_result): stop, and leave a manifest of what is on disk
            _stop(futures, client)
            _rescan(job, folder, done)
            checkpoint()
            finished = len(done)
            if show:
                print(f"\nchiaroscuro batch: stopped; {finished} of {len(job.frames)} frames are finished ({folder / MANIFEST}); "
                      "run the same job again to finish it", file=sys.stderr)
            raise
    _rescan(job, folder, done)
    checkpoint()
    video = ()
    if failures:
        raise ChiaroscuroError(f"{len(failures)} of {len(tasks)} tasks failed after {RETRIES} retries (first: {failures[0]}); "
                               f"the {len(done)} finished frames are kept, run the same job again to retry the rest")
    if job.video:
        video = _write_videos(job, folder, done)
    return BatchResult(folder, folder / MANIFEST, len(job.frames), len(done), len(done) - skipped, skipped,
                       time.perf_counter() - t0, len(done) == len(job.frames), video=video)


def _rescan(job, folder, done):
    """Add the frames whose records are on disk (a task may have finished frames without returning)."""
    for f in job.frames:
        if f.index not in done:
            record = finished_record(folder, f, job.key)
            if record is not None:
                done[f.index] = record


def _write_videos(job, folder, done) -> tuple:
    from .outputs import write_video

    written = []
    for (techniques, size), frames in job.sequences().items():
        name = f"{'+'.join(techniques)}-{size[0]}x{size[1]}.mp4"
        path = folder / "video" / name
        write_video(path, [folder / done[f.index]["files"]["color.png"] for f in frames], job.video["fps"], job.video["quality"])
        written.append(path)
    return tuple(written)


# -- bakes -------------------------------------------------------------------------------------------------
def _run_bake(job, plan, folder, client, show, on_result, started) -> BatchResult:
    from ..bake.ambient import CACHE_FOLDER as AMBIENT_CACHE
    from ..bake.cache import store_entry, write_bake_file
    from ..bake.intervals import CACHE_FOLDER as INTERVALS_CACHE

    ranges = plan.ranges(job.per_task)
    done = {r: {"part": part_path(folder, job.bake, r).name} for r in ranges if part_path(folder, job.bake, r).is_file()}
    skipped = len(done)
    t0 = time.perf_counter()
    by_name = {part_path(folder, job.bake, r).name: r for r in ranges}
    futures = [client.submit(bake_parts, job.key, job.scene, job.bake, [r], str(folder), retries=RETRIES, pure=False,
                             key=f"chiaroscuro-bake-{r[0]}-{r[1]}-{uuid.uuid4().hex[:8]}") for r in ranges if r not in done]

    def collect(records):
        new = [r for r in records if by_name[r["part"]] not in done]
        done.update({by_name[r["part"]]: r for r in new})
        return len(new)

    def checkpoint():
        write_manifest(job, folder, [done[r] for r in ranges if r in done], len(ranges), started)

    checkpoint()
    with _progress(len(ranges), skipped, show, "range") as bar:
        try:
            failures = _gather(client, futures, bar, on_result, collect, checkpoint)
        except BaseException:
            _stop(futures, client)
            checkpoint()
            raise
    if failures:
        checkpoint()
        raise ChiaroscuroError(f"{len(failures)} of {len(futures)} bake tasks failed after {RETRIES} retries (first: {failures[0]}); "
                               "the finished ranges are kept, run the same job again to retry the rest")
    bake = plan.bake(_joined(plan, job.bake, folder, ranges), time.perf_counter() - t0)
    kind = job.bake["kind"]
    out = folder / f"{kind}.npz"
    write_bake_file(out, bake.key, bake.file_arrays())
    # Later renders of the scene find it in the disk cache, as after bake_ambient_occlusion / bake_intervals.
    cache_folder, what = (INTERVALS_CACHE, "occlusion-interval") if kind == "intervals" else (AMBIENT_CACHE, "ambient-occlusion")
    store_entry(cache_folder, bake.key, bake.file_arrays(), what)
    checkpoint_extra = {"bake_file": out.name, "rays_cast": int(bake.rays_cast)}
    write_manifest(job, folder, [done[r] for r in ranges], len(ranges), started, checkpoint_extra)
    return BatchResult(folder, folder / MANIFEST, len(ranges), len(ranges), len(ranges) - skipped, skipped,
                       time.perf_counter() - t0, True, bake=bake)


def _joined(plan, bake: dict, folder: Path, ranges) -> list:
    """Each side's (AO) or receiver's (intervals) result: its ranges' arrays joined in order."""
    pieces: dict = {}
    for r in ranges:
        with np.load(part_path(folder, bake, r)) as arrays:
            pieces.setdefault(r[0], []).append({k: arrays[k] for k in arrays.files})
    if bake["kind"] == "ambient":
        empty = {"access": np.zeros(0, np.float32), "bent": np.zeros((0, 3), np.float32)}  # a side without vertices
        return [tuple(np.concatenate([p[name] for p in pieces.get(k, [empty])]) for name in ("access", "bent"))
                for k in range(len(plan.sides))]
    empty = {"visible": np.zeros((0, plan.steps), bool)}
    return [np.concatenate([p["visible"] for p in pieces.get(k, [empty])]) for k in range(len(plan.receivers))]
