"""Bad job files: one sentence on stderr, exit status 2, nothing written (issue 14).  Every check happens before
a cluster starts, so these run without one (except the unreachable scheduler, which must leave nothing either)."""

from __future__ import annotations

import json
import os

import pytest

from chiaroscuro.cli import main

GOOD = {"scene": "spheres", "size": "32x32", "camera": {"turntable": {"frames": 2}}}


def files_under(path):
    return sorted(str(p.relative_to(path)) for p in path.rglob("*"))


def run(tmp_path, capsys, job, *extra, name="job.json"):
    job_file = tmp_path / name
    job_file.write_text(job if isinstance(job, str) else json.dumps(job))
    before = files_under(tmp_path)
    status = main(["batch", str(job_file), "-q", *extra])
    out, err = capsys.readouterr()
    assert status == 2, err
    assert out == "" and err.startswith("chiaroscuro: ") and err.count("\n") == 1, err
    assert files_under(tmp_path) == before, "nothing written"
    return err


@pytest.mark.parametrize("change, message", [
    ({"techniques": ["shadow-mapp"]}, "unknown technique 'shadow-mapp'"),
    ({"techniques": [["blinn-phong"], ["toon", "nonsense"]]}, "unknown technique 'nonsense'"),
    ({"scene": {"file": "no/such/model.obj"}}, "does not exist"),
    ({"scene": "no-such-scene"}, "unknown scene"),
    ({"scene": {"factory": "no_such_module_anywhere:make"}}, "cannot import the scene factory's module"),
    ({"size": "64 by 64"}, "WIDTHxHEIGHT"),
    ({"sweep": {"sun_tme": [0, 1]}}, "not a Recipe field"),
    ({"sweep": {"sun_time": [0, 2]}}, "sun_time"),
    ({"outputs": ["color.exr"]}, "unknown output"),
    ({"camera": {"orbit": {}}}, "turntable"),
    ({"frames_per_task": 0}, "frames_per_task"),
    ({"colour": "red"}, "unknown job key 'colour'"),
    ({"video": {"fps": 24}, "outputs": ["depth.npy"]}, "color.png"),
    ({"bake": {"kind": "ambient"}}, "bake job takes no"),
])
def test_bad_job_is_one_sentence_and_writes_nothing(tmp_path, capsys, change, message):
    job = dict(GOOD, output=str(tmp_path / "out"), **change)
    assert message in run(tmp_path, capsys, job)


def test_unwritable_output_folder(tmp_path, capsys):
    (tmp_path / "a-file").write_text("x")
    err = run(tmp_path, capsys, dict(GOOD, output=str(tmp_path / "a-file" / "out")))
    assert "is a file, not a folder" in err
    if os.geteuid() != 0:  # root writes anywhere
        locked = tmp_path / "locked"
        locked.mkdir()
        locked.chmod(0o500)
        try:
            assert "not writable" in run(tmp_path, capsys, dict(GOOD, output=str(locked / "out")))
        finally:
            locked.chmod(0o700)


def test_a_folder_of_other_files_or_another_job_is_refused(tmp_path, capsys):
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    assert "holds no batch manifest" in run(tmp_path, capsys, dict(GOOD, output=str(other)))
    (other / "notes.txt").unlink()
    (other / "manifest.json").write_text(json.dumps({"job_key": "another"}))
    assert "another job's results" in run(tmp_path, capsys, dict(GOOD, output=str(other)))


def test_bad_job_files(tmp_path, capsys):
    assert "not valid JSON" in run(tmp_path, capsys, '{"scene": "spheres",')
    assert "not valid TOML" in run(tmp_path, capsys, 'scene = "spheres\n', name="job.toml")
    assert "must end in .json or .toml" in run(tmp_path, capsys, "{}", name="job.yaml")
    assert "needs an \"output\"" in run(tmp_path, capsys, GOOD)
    status = main(["batch", str(tmp_path / "missing.json")])
    assert status == 2 and "no job file" in capsys.readouterr().err


def test_an_unreachable_scheduler_leaves_nothing(tmp_path, capsys):
    err = run(tmp_path, capsys, dict(GOOD, output=str(tmp_path / "out")), "--scheduler", "tcp://127.0.0.1:9")
    assert "cannot reach the Dask scheduler" in err


def test_a_toml_job_reads_as_its_json(tmp_path):
    from chiaroscuro.batch import load_job

    (tmp_path / "job.toml").write_text('scene = "spheres"\nsize = "32x32"\noutput = "out"\noutputs = ["color.png"]\n'
                                       '[camera.turntable]\nframes = 3\n[sweep.exposure]\nfrom = 0.5\nto = 1.0\nsteps = 2\n')
    toml = load_job(tmp_path / "job.toml")
    same = load_job({"scene": "spheres", "size": "32x32", "output": "out", "outputs": ["color.png"],
                     "camera": {"turntable": {"frames": 3}}, "sweep": {"exposure": {"from": 0.5, "to": 1.0, "steps": 2}}})
    assert toml.key == same.key and len(toml.frames) == 6
