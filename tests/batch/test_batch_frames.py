"""Frames on a 2-worker LocalCluster: bit-identical to in-process renders, resumable, nothing lost or redone
when a worker is killed or the batch is interrupted (issue 14)."""

from __future__ import annotations

import json
import math
import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import chiaroscuro as cs
from chiaroscuro import batch

from .conftest import worker_pids

SIZE = 64


def turntable_cameras(scene, frames, degrees=360.0):
    """The turntable as the issue defines it, from the scene camera: the eye turned about the vertical line
    through the point the camera looks at (written out here, not taken from batch/job.py)."""
    base = scene.camera
    target = base.eye + base.forward * base.target_distance
    cams = []
    for k in range(frames):
        a = math.radians(degrees * k / frames)
        d = base.eye - target
        rotated = np.array([d[0] * math.cos(a) + d[2] * math.sin(a), d[1], -d[0] * math.sin(a) + d[2] * math.cos(a)])
        cams.append(cs.Camera.look_at(target + rotated, target, (0, 1, 0), fov_y=base.fov_y, near=base.near, far=base.far,
                                      fit_to_scene=base.fit_to_scene))
    return cams


def in_process(scene_name, cameras, recipe=None, size=SIZE):
    scene = cs.demo_scene(scene_name)
    renderer = cs.Renderer(size, size)
    out = []
    for camera in cameras(scene) if callable(cameras) else cameras:
        frame = renderer.render(scene, camera, recipe or cs.Recipe())
        out.append((frame.image_array(), frame.color, frame.depth))
    return out


def manifest(folder: Path) -> dict:
    return json.loads((folder / "manifest.json").read_text())


def rendered_lines(folder: Path) -> list[str]:
    return [line for f in sorted((folder / "log").glob("*.txt")) for line in f.read_text().splitlines() if line.startswith("rendered")]


def turntable_job(folder, frames=24, **extra):
    return {"scene": "spheres", "camera": {"turntable": {"frames": frames}}, "size": f"{SIZE}x{SIZE}",
            "outputs": ["color.png", "color.npy", "depth.npy"], "output": str(folder), **extra}


def test_turntable_on_two_workers_is_bit_identical_to_in_process(cluster, tmp_path):
    folder = tmp_path / "spin"
    result = batch(turntable_job(folder), client=cluster, progress=False)
    assert result.complete and result.done_now == 24 and result.skipped == 0
    expected = in_process("spheres", lambda s: turntable_cameras(s, 24))
    m = manifest(folder)
    assert m["complete"] and [r["frame"] for r in m["frames"]] == list(range(24))
    assert len({r["pid"] for r in m["frames"]}) == 2, "both workers rendered frames"
    for record, (image, color, depth) in zip(m["frames"], expected):
        png = np.asarray(Image.open(folder / record["files"]["color.png"]))
        assert np.array_equal(png, image), record["name"]
        assert np.array_equal(np.load(folder / record["files"]["color.npy"]), color)
        assert np.array_equal(np.load(folder / record["files"]["depth.npy"]), depth)
    # the turntable turns: frame 6 (90°) differs from frame 0; frame 12 sees the scene from behind
    assert not np.array_equal(expected[0][0], expected[6][0])
    # run again: nothing is redone
    again = batch(turntable_job(folder), client=cluster, progress=False)
    assert again.complete and again.done_now == 0 and again.skipped == 24
    assert len(rendered_lines(folder)) == 24


def test_a_worker_killed_mid_batch_loses_nothing(cluster, tmp_path):
    folder = tmp_path / "killed"
    killed = {}

    def kill_the_busy_worker(records):
        if killed:
            return
        pids = set(worker_pids(cluster).values())
        busy = pids - {records[0]["pid"]}  # the other worker is inside a task of its own
        # wait until it has finished a frame of that task (its record on disk), then kill it mid-task
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            mine = [json.loads(p.read_text()) for p in (folder / "frames").glob("[0-9]*.json")]
            if any(r["pid"] in busy for r in mine):
                break
            time.sleep(0.05)
        pid = busy.pop()
        os.kill(pid, signal.SIGKILL)
        killed["pid"] = pid

    result = batch(turntable_job(folder, frames_per_task=3), client=cluster, progress=False, on_result=kill_the_busy_worker)
    assert killed, "a worker was killed"
    assert result.complete and result.finished == 24
    m = manifest(folder)
    assert m["complete"] and sorted(r["frame"] for r in m["frames"]) == list(range(24)), "every frame listed once"
    lines = rendered_lines(folder)
    assert len(lines) == len(set(lines)), "no finished frame rendered twice"
    # A worker writes a frame's log line just after its record (the commit point): the kill may fall between the
    # two, so the killed worker's last finished frame may have its record (kept, not redone) and no log line.
    missing = {f"rendered {i:05d}" for i in range(24)} - set(lines)
    killed_frames = {f"rendered {r['frame']:05d}" for r in m["frames"] if r["pid"] == killed["pid"]}
    assert len(missing) <= 1 and missing <= killed_frames, f"frames never rendered by a live worker: {missing}"
    assert killed_frames, "the killed worker's finished frames were kept"
    expected = in_process("spheres", lambda s: turntable_cameras(s, 24))
    for record in m["frames"]:
        assert np.array_equal(np.asarray(Image.open(folder / record["files"]["color.png"])), expected[record["frame"]][0])
    # the cluster is back to two workers for the next tests
    cluster.wait_for_workers(2, timeout=120)


def wait_until_idle(client, timeout: float = 120.0) -> None:
    """Until no worker is still executing a task: a cancelled task that was already running goes on to its end
    (Dask cannot interrupt it), and under load that takes longer than any fixed sleep."""
    def executing(dask_worker):
        return len(dask_worker.state.executing) + len(dask_worker.state.long_running)

    deadline = time.monotonic() + timeout
    while any(client.run(executing).values()):
        assert time.monotonic() < deadline, "a cancelled task was still running after 2 minutes"
        time.sleep(0.1)


def test_interrupted_batch_leaves_a_consistent_manifest_and_resumes(cluster, tmp_path):
    folder = tmp_path / "stopped"
    job = turntable_job(folder, frames=8, frames_per_task=2)

    def stop(records):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        batch(job, client=cluster, progress=False, on_result=stop)
    m = manifest(folder)
    on_disk = sorted(int(p.stem) for p in (folder / "frames").glob("[0-9]*.json"))
    assert not m["complete"] and 2 <= m["finished"] < 8
    assert sorted(r["frame"] for r in m["frames"]) == on_disk[:m["finished"]] or \
        {r["frame"] for r in m["frames"]} <= set(on_disk)
    for record in m["frames"]:  # every frame the manifest lists is whole
        assert all((folder / f).is_file() for f in record["files"].values())
    wait_until_idle(cluster)  # a task still running when the batch stopped may finish a frame now: the next run keeps it
    before = set(rendered_lines(folder))
    result = batch(job, client=cluster, progress=False)
    assert result.complete and result.skipped >= m["finished"]
    lines = rendered_lines(folder)
    assert sorted(lines) == sorted(f"rendered {i:05d}" for i in range(8)), "nothing finished before was redone"
    assert before <= set(lines)


def test_recipes_sweeps_sizes_and_outputs(cluster, tmp_path):
    folder = tmp_path / "sweep"
    job = {"scene": "spheres", "techniques": [["blinn-phong"], ["unlit"]], "sweep": {"exposure": {"from": 0.5, "to": 1.5, "steps": 2}},
           "sizes": ["48x32"], "outputs": ["color.png", "color.png16", "normal.npy", "object_id.npy"], "output": str(folder),
           "frames_per_task": 2}
    result = batch(job, client=cluster, progress=False)
    assert result.complete and result.total == 4
    m = manifest(folder)
    expected_order = [(["blinn-phong"], 0.5), (["blinn-phong"], 1.5), (["unlit"], 0.5), (["unlit"], 1.5)]
    assert [(r["techniques"], r["sweep"]["exposure"]) for r in m["frames"]] == expected_order
    scene = cs.demo_scene("spheres")
    renderer = cs.Renderer(48, 32)
    for record, (techniques, exposure) in zip(m["frames"], expected_order):
        shading = "unlit" if techniques == ["unlit"] else "blinn-phong"
        frame = renderer.render(scene, scene.camera, cs.Recipe(shading=shading, exposure=exposure))
        assert np.array_equal(np.asarray(Image.open(folder / record["files"]["color.png"])), frame.image_array())
        assert np.array_equal(np.load(folder / record["files"]["object_id.npy"]), frame.aov("object_id"))
        assert np.array_equal(np.load(folder / record["files"]["normal.npy"]), frame.aov("normal"), equal_nan=True)
        assert np.array_equal(read_png16(folder / record["files"]["color.png16"]),
                              np.round(np.clip(frame.color, 0, 1) * 65535).astype(np.uint16))
    assert record["files"]["color.png16"].endswith(".color16.png")


def read_png16(path: Path) -> np.ndarray:
    """An independent reader of the 16-bit RGBA PNGs (unfiltered rows, as written): chunks, CRCs, inflate."""
    import struct
    import zlib

    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        (length,), kind = struct.unpack(">I", data[pos:pos + 4]), data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        assert struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])[0] == zlib.crc32(kind + body)
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    width, height, depth, colour, *_ = header
    assert (depth, colour) == (16, 6)
    raw = np.frombuffer(zlib.decompress(idat), np.uint8).reshape(height, 1 + width * 8)
    assert not raw[:, 0].any()
    return raw[:, 1:].copy().view(">u2").reshape(height, width, 4).astype(np.uint16)


def test_keyframes_factory_scene_and_video(cluster, tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    factory = tmp_path / "my_scene.py"
    factory.write_text("import numpy as np\nimport chiaroscuro as cs\n\ndef make(radius=1.0):\n    scene = cs.demo_scene('spheres')\n"
                       "    sphere = scene.objects[1]\n    sphere.transform = sphere.transform @ np.diag([radius, radius, radius, 1.0])\n"
                       "    return scene\n")
    folder = tmp_path / "keys"
    keys = [{"frame": 0, "eye": [0, 1.5, 5], "target": [0, 0.8, 0], "fov": 40}, {"frame": 4, "eye": [4, 2.5, 3], "target": [0, 1, 0], "fov": 50}]
    job = {"scene": {"factory": f"{factory}:make", "args": {"radius": 0.5}}, "camera": {"keyframes": keys, "frames": 5},
           "size": "64x48", "output": str(folder), "video": {"fps": 5}}
    result = batch(job, client=cluster, progress=False)
    assert result.complete and len(result.video) == 1
    scene = cs.demo_scene("spheres")
    scene.objects[1].transform = scene.objects[1].transform @ np.diag([0.5, 0.5, 0.5, 1.0])
    renderer = cs.Renderer(64, 48)
    m = manifest(folder)
    for n, record in enumerate(m["frames"]):
        w = n / 4
        eye = (1 - w) * np.array([0, 1.5, 5]) + w * np.array([4, 2.5, 3])
        target = (1 - w) * np.array([0, 0.8, 0]) + w * np.array([0, 1, 0])
        camera = cs.Camera.look_at(eye, target, fov_y=40 + 10 * w, near=scene.camera.near, far=scene.camera.far)
        expected = renderer.render(scene, camera).image_array()
        assert np.array_equal(np.asarray(Image.open(folder / record["files"]["color.png"])), expected), n
    import imageio.v3 as iio

    video = iio.imread(result.video[0], index=None)
    assert video.shape[0] == 5 and video.shape[1:3] == (48, 64)


def scheduler_clients(client) -> set:
    """The ids of the clients connected to the client's scheduler."""
    return set(client.run_on_scheduler(lambda dask_scheduler: list(dask_scheduler.clients)))


def test_cli_on_an_existing_scheduler(cluster, tmp_path, capsys, monkeypatch):
    from chiaroscuro.cli import main

    job_file = tmp_path / "job.json"
    job_file.write_text(json.dumps(turntable_job("spin", frames=4)))  # output relative to the working directory
    monkeypatch.chdir(tmp_path)
    clients_before = scheduler_clients(cluster)
    status = main(["batch", str(job_file), "--scheduler", cluster.scheduler.address, "-q"])
    out, err = capsys.readouterr()
    assert status == 0, err
    # the client the run opened on someone else's scheduler is closed with the run (it was left connected, and
    # retried the connection when that scheduler went away)
    deadline = time.monotonic() + 10
    while scheduler_clients(cluster) != clients_before and time.monotonic() < deadline:
        time.sleep(0.1)
    assert scheduler_clients(cluster) == clients_before
    assert out.startswith(f"wrote {tmp_path / 'spin'} (4 frames now, 0 finished before")
    assert manifest(tmp_path / "spin")["complete"]
    expected = in_process("spheres", lambda s: turntable_cameras(s, 4))
    for k in range(4):
        assert np.array_equal(np.asarray(Image.open(tmp_path / "spin" / "frames" / f"{k:05d}.color.png")), expected[k][0])


def test_a_local_cluster_of_its_own(tmp_path):
    """Without a client, the batch starts a LocalCluster with the workers' environment, and closes it."""
    result = batch(turntable_job(tmp_path / "own", frames=2), workers=1, worker_env={"LP_NUM_THREADS": "1"}, progress=False)
    assert result.complete
    m = manifest(tmp_path / "own")
    assert [r["lp_threads"] for r in m["frames"]] == ["1", "1"]
    expected = in_process("spheres", lambda s: turntable_cameras(s, 2))
    for record in m["frames"]:
        assert np.array_equal(np.asarray(Image.open(tmp_path / "own" / record["files"]["color.png"])), expected[record["frame"]][0])
