"""A systematic sweep of bad command lines (issue #8): every subcommand × its options with bad values, and bad
input files of every suffix.  Every case must end with exit status 2, exactly one line on stderr starting
"chiaroscuro: ", nothing on stdout, no output file and no temporary file, within a time limit.

Most cases run `main(argv)` in this process (fast); a few run `python -m chiaroscuro` in a subprocess to check
the real streams and exit status; every in-process case runs under an alarm, so one that would run for ever fails
instead of hanging the suite.
"""

from __future__ import annotations

import os
import struct
import subprocess
import sys
from pathlib import Path

import pytest

import chiaroscuro
from chiaroscuro.cli import main
from time_limit import time_limit

#: Seconds one case may take before it counts as a hang.
LIMIT_S = 20

#: Bad input files, by name: their content (bytes).  Every mesh suffix gets an empty, a binary-garbage and a
#: truncated/lying file; .csg/.scad get syntax errors.
BAD_FILES = {
    **{f"empty{suffix}": b"" for suffix in (".obj", ".ply", ".stl", ".off", ".glb", ".gltf", ".csg", ".scad")},
    **{f"binary{suffix}": bytes(range(256)) * 16 for suffix in (".obj", ".ply", ".stl", ".off", ".glb", ".gltf", ".csg", ".scad")},
    "text.glb": b"this is not a glb file\n" * 10,
    "text.gltf": b"{ not json",
    "array.gltf": b"[1, 2, 3]",
    "nomesh.gltf": b'{"asset": {"version": "2.0"}}',
    "comments.obj": b"# only a comment\n",
    "faces_only.obj": b"f 1 2 3\nf 4 5 6\n",
    "bad_index.obj": b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
    "nan.obj": b"v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n",
    "inf.obj": b"v 0 0 0\nv 1 0 0\nv inf 1 0\nf 1 2 3\n",
    "words.obj": b"v a b c\nv d e f\nv g h i\nf 1 2 3\n",
    # A PLY header promising a billion vertices and no data; a binary STL header promising a billion triangles.
    "huge_header.ply": b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty float x\n"
                       b"property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n",
    "huge_header.stl": b"\0" * 80 + struct.pack("<I", 1_000_000_000),
    "truncated.off": b"OFF\n3 1 0\n0 0 0\n1 0 0\n",
    "point.off": b"OFF\n1 0 0\n0 0 0\n",
    "syntax.csg": b"difference() { cube([1,1,1]); sphere(r=0.7);\n",
    "unknown.csg": b"frobnicate(3);\n",
    "syntax.scad": b"cube([1,1,1]\n",
    "nothing.csg": b"// nothing\n",
    "unknown.xyz": b"1 2 3\n",
    "no_suffix_file": b"v 0 0 0\n",
    "ünïcødé.obj": b"garbage \xff\xfe\n",
}


@pytest.fixture
def where(tmp_path):
    """Input files in tmp/in, outputs aimed at tmp/out (which must stay empty), a regular file and a folder."""
    inputs = tmp_path / "in"
    inputs.mkdir()
    for name, content in BAD_FILES.items():
        (inputs / name).write_bytes(content)
    (inputs / "folder.obj").mkdir()
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "dir.png").mkdir()  # an existing folder given as -o
    (tmp_path / "out" / "dir.npz").mkdir()
    (tmp_path / "out" / "dir.json").mkdir()
    (tmp_path / "out" / "afile").write_bytes(b"x")  # an existing file given as a gallery folder
    return tmp_path


def _expand(argv, tmp: Path):
    return [a.format(out=tmp / "out", inp=tmp / "in") for a in argv]


def _files(tmp: Path) -> set:
    return {p.relative_to(tmp) for p in tmp.rglob("*")}


def _in_process(argv, capsys):
    """main(argv) under an alarm: (exit status, stdout, stderr)."""

    with time_limit(LIMIT_S, str(argv)):
        rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def _assert_one_sentence(rc, out, err):
    assert rc == 2, (rc, err)
    assert out == "", out
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("chiaroscuro: ") and "Traceback" not in err, err
    assert len(lines[0]) > len("chiaroscuro: ") + 10, err


R = ["render", "spheres", "--size", "16x16"]  # a valid start; each case spoils one thing
O = ["-o", "{out}/x.png"]
NUMBERS = ["", "abc", "nan", "inf", "-inf", "-1", "1e400"]

CASES = {
    # -- the command itself
    "no-command": [],
    "unknown-command": ["paint"],
    "unknown-option": ["--paint"],
    "render-no-scene": ["render"],
    "render-unknown-option": R + ["--paint"] + O,
    "render-extra-argument": R + ["extra"] + O,
    # -- the scene or mesh file
    "scene-unknown": ["render", "nope", "--size", "16x16"] + O,
    "scene-empty-string": ["render", "", "--size", "16x16"] + O,
    "scene-unicode": ["render", "ünïcødé", "--size", "16x16"] + O,
    "scene-missing-file": ["render", "{inp}/missing.obj", "--size", "16x16"] + O,
    "scene-a-folder": ["render", "{inp}/folder.obj", "--size", "16x16"] + O,
    "scene-the-folder": ["render", "{inp}", "--size", "16x16"] + O,
    "scene-under-a-file": ["render", "/etc/passwd/x.obj", "--size", "16x16"] + O,
    "scene-csg-under-a-file": ["render", "/etc/passwd/x.csg", "--size", "16x16"] + O,
    "scene-missing-csg": ["render", "{inp}/missing.csg", "--size", "16x16"] + O,
    **{f"file-{name}": ["render", f"{{inp}}/{name}", "--size", "16x16"] + O for name in BAD_FILES},
    # -- techniques
    "technique-unknown": R + ["-t", "nope"] + O,
    "technique-empty": R + ["-t", ""] + O,
    "technique-missing-value": R + O + ["-t"],
    "technique-conflict-shadows": R + ["-t", "shadow-map", "-t", "volumes"] + O,
    "technique-conflict-shading": R + ["-t", "toon", "-t", "unlit"] + O,
    "technique-conflict-csg": R + ["-t", "csg-scs", "-t", "csg-goldfeather"] + O,
    # -- --size
    **{f"size-{i}": ["render", "spheres", "--size", s] + O for i, s in enumerate(
        ["", "x", "16", "16x", "x16", "0x16", "16x0", "-16x16", "16x-16", "16.5x16", "nanxnan", "16x16x16", "ɑxb", "sixteen"])},
    # -- camera flags
    **{f"eye-{i}": R + ["--eye", s] + O for i, s in enumerate(["", "a,b,c", "nan,0,0", "inf,0,0", "1,2", "1,2,3,4", "1;2;3"])},
    **{f"target-{i}": R + ["--target", s] + O for i, s in enumerate(["", "nan,0,0", "0,0"])},
    "eye-equals-target": R + ["--eye", "1,1,1", "--target", "1,1,1"] + O,
    **{f"fov-{i}": R + ["--fov", s] + O for i, s in enumerate(NUMBERS + ["0", "180", "360"])},
    **{f"samples-{i}": R + ["--samples", s] + O for i, s in enumerate(NUMBERS + ["0", "1.5", "1025"])},
    **{f"focus-{i}": R + ["--focus", s] + O for i, s in enumerate(NUMBERS + ["0"])},
    **{f"background-{i}": R + ["--background", s] + O for i, s in enumerate(["", "nope", "-1,0,0", "nan,0,0", "inf,0,0", "1,1"])},
    **{f"exposure-{i}": R + ["--exposure", s] + O for i, s in enumerate(NUMBERS)},
    "tone-mapping-unknown": R + ["--tone-mapping", "nope"] + O,
    **{f"view-{i}": R + ["--view", s] + O for i, s in enumerate(["", "nope", "shadow_map99"])},
    # -- the output file
    "output-empty": R + ["-o", ""],
    "output-no-suffix": R + ["-o", "{out}/x"],
    "output-wrong-suffix": R + ["-o", "{out}/x.txt"],
    "output-only-suffix": R + ["-o", "{out}/.png"],
    "output-existing-folder": R + ["-o", "{out}/dir.png"],
    "output-under-a-file": R + ["-o", "/etc/passwd/o.png"],
    "output-under-a-file-deeper": R + ["-o", "{out}/afile/sub/o.png"],
    "output-missing-value": R + ["-o"],
    # -- view (no window opens: each case fails first)
    "view-unknown-scene": ["view", "nope"],
    "view-unknown-technique": ["view", "spheres", "-t", "nope"],
    "view-conflicting-techniques": ["view", "spheres", "-t", "toon", "-t", "unlit"],
    **{f"view-size-{i}": ["view", "spheres", "--size", s] for i, s in enumerate(["big", "0x0", "-5x5", "100000x100000"])},
    "view-exposure-nan": ["view", "spheres", "--exposure", "nan"],
    "view-bad-file": ["view", "{inp}/binary.obj"],
    # -- info
    "info-extra-argument": ["info", "extra"],
    "info-unknown-option": ["info", "--paint"],
    # -- gallery (each fails before a card is rendered)
    "gallery-output-a-file": ["gallery", "-o", "{out}/afile", "--size", "16x16"],
    "gallery-output-under-a-file": ["gallery", "-o", "/etc/passwd/g", "--size", "16x16"],
    "gallery-output-under-a-file-deeper": ["gallery", "-o", "{out}/afile/g", "--size", "16x16"],
    "gallery-output-empty": ["gallery", "-o", "", "--size", "16x16"],
    **{f"gallery-size-{i}": ["gallery", "-o", "{out}/g", "--size", s] for i, s in enumerate(["big", "0x0", "-5x5", "100000x100000"])},
    # -- bench (each fails before a frame is timed)
    **{f"bench-frames-{i}": ["bench", "--size", "16x16", "--frames", s] for i, s in enumerate(["", "abc", "0", "-1", "1.5", "nan"])},
    **{f"bench-size-{i}": ["bench", "--size", s, "--frames", "1"] for i, s in enumerate(["big", "0x0", "100000x100000"])},
    "bench-json-under-a-file": ["bench", "--size", "16x16", "--frames", "1", "--json", "/etc/passwd/b.json"],
    "bench-json-a-folder": ["bench", "--size", "16x16", "--frames", "1", "--json", "{out}/dir.json"],
    "bench-json-empty": ["bench", "--size", "16x16", "--frames", "1", "--json", ""],
    # -- bake
    # -- huge values (the alarm stops a case that would run for ever)
    "render-huge-size": ["render", "spheres", "--size", "100000x100000"] + O,
    "render-huge-size-digits": ["render", "spheres", "--size", "99999999999999999999x1"] + O,
    "render-huge-samples": R + ["--samples", "1000000000"] + O,
    "bench-huge-size": ["bench", "--size", "65536x65536", "--frames", "1"],
    "gallery-huge-size": ["gallery", "-o", "{out}/g", "--size", "65536x65536"],
    "bake-unknown-kind": ["bake", "shadows", "sundial", "-o", "{out}/b.npz"],
    "bake-no-output": ["bake", "intervals", "sundial"],
    "bake-unknown-scene": ["bake", "intervals", "nope", "-o", "{out}/b.npz"],
    "bake-bad-file": ["bake", "intervals", "{inp}/binary.ply", "-o", "{out}/b.npz"],
    "bake-wrong-suffix": ["bake", "intervals", "sundial", "-o", "{out}/b.png"],
    "bake-output-empty": ["bake", "intervals", "sundial", "-o", ""],
    "bake-output-folder": ["bake", "intervals", "sundial", "-o", "{out}/dir.npz", "--resolution", "4", "--steps", "4"],
    "bake-output-under-a-file": ["bake", "intervals", "sundial", "-o", "/etc/passwd/b.npz", "--resolution", "4", "--steps", "4"],
    "bake-no-uvs": ["bake", "intervals", "spheres", "-o", "{out}/b.npz", "--resolution", "4", "--steps", "4"],
    "bake-huge-work": ["bake", "intervals", "sundial", "-o", "{out}/b.npz", "--resolution", "8192", "--steps", "4096"],
    **{f"bake-resolution-{i}": ["bake", "intervals", "sundial", "-o", "{out}/b.npz", "--resolution", s]
       for i, s in enumerate(["", "abc", "0", "-1", "1.5", "nan"])},
    **{f"bake-steps-{i}": ["bake", "intervals", "sundial", "-o", "{out}/b.npz", "--steps", s]
       for i, s in enumerate(["", "abc", "0", "1", "-1", "nan"])},
    **{f"bake-elevation-{i}": ["bake", "intervals", "sundial", "-o", "{out}/b.npz", "--elevation", s]
       for i, s in enumerate(["abc", "nan", "inf", "0", "-10", "91"])},
    **{f"bake-azimuth-{i}": ["bake", "intervals", "sundial", "-o", "{out}/b.npz", "--azimuth", s]
       for i, s in enumerate(["abc", "nan", "inf", "-inf"])},
}


@pytest.mark.parametrize("argv", list(CASES.values()), ids=list(CASES))
def test_bad_command_line_one_sentence_exit_2_no_file(where, capsys, argv):
    before = _files(where)
    rc, out, err = _in_process(_expand(argv, where), capsys)
    _assert_one_sentence(rc, out, err)
    assert _files(where) == before  # no output, no partial file, no temporary file, no folder made


@pytest.fixture
def rename_refused(monkeypatch):
    """Tests run as root, so an unwritable folder is simulated: the rename into place is refused."""

    real = os.replace
    cache = os.environ.get("CHIAROSCURO_CACHE")

    def refuse(src, dst):
        if cache and str(dst).startswith(cache):  # the bake cache stays writable: only the -o folder is refused
            return real(src, dst)
        raise PermissionError(13, "Permission denied", str(dst))

    monkeypatch.setattr(os, "replace", refuse)


def test_unwritable_output_folder_is_one_sentence(where, capsys, rename_refused):
    before = _files(where)
    rc, out, err = _in_process(_expand(R + O, where), capsys)
    _assert_one_sentence(rc, out, err)
    assert "permission" in err.lower() and "x.png" in err
    assert _files(where) == before


def test_unwritable_bake_output_is_one_sentence(where, capsys, rename_refused):
    before = _files(where)
    argv = ["bake", "intervals", "sundial", "-o", "{out}/b.npz", "--resolution", "4", "--steps", "4"]
    rc, out, err = _in_process(_expand(argv, where), capsys)
    _assert_one_sentence(rc, out, err)
    assert "permission" in err.lower()
    assert _files(where) == before


def _subprocess(argv, tmp):
    env = dict(os.environ, PYTHONPATH=str(Path(chiaroscuro.__file__).parents[1]), XDG_RUNTIME_DIR="/tmp")
    try:
        done = subprocess.run([sys.executable, "-m", "chiaroscuro", *_expand(argv, tmp)], capture_output=True, text=True,
                              timeout=LIMIT_S + 10, env=env, cwd=tmp / "out")
    except subprocess.TimeoutExpired:
        pytest.fail(f"{argv} ran past {LIMIT_S + 10} s")
    return done.returncode, done.stdout, done.stderr


#: Cases run in a real process: the streams and exit status exactly, and the huge values that could run for ever.
SUBPROCESS_CASES = {
    "no-command": [],
    "output-under-a-file": ["render", "spheres", "--size", "16x16", "-o", "/etc/passwd/o.png"],
    "bench-huge-frames": ["bench", "--size", "16x16", "--frames", "1000000000"],
    "bake-huge-resolution": ["bake", "intervals", "sundial", "-o", "{out}/b.npz", "--resolution", "1000000"],
    "bake-huge-steps": ["bake", "intervals", "sundial", "-o", "{out}/b.npz", "--steps", "1000000000"],
}


@pytest.mark.parametrize("argv", list(SUBPROCESS_CASES.values()), ids=list(SUBPROCESS_CASES))
def test_bad_command_line_in_a_process(where, argv):
    before = _files(where)
    _assert_one_sentence(*_subprocess(argv, where))
    assert _files(where) == before


def test_help_goes_to_stdout_and_exits_0(where):
    rc, out, err = _subprocess(["--help"], where)
    assert rc == 0 and "usage: chiaroscuro" in out and err == ""
    rc, out, err = _subprocess(["render", "--help"], where)
    assert rc == 0 and "SCENE_OR_MESH_FILE" in out and err == ""


def test_a_message_over_several_lines_is_printed_on_one(where, capsys, monkeypatch):
    """A parser's message (trimesh, OpenSCAD) may hold newlines; stderr still gets exactly one line."""
    import chiaroscuro.cli as cli

    def fail(source, ground=False):
        raise chiaroscuro.InputError("could not read mesh from x.obj: line one\n  line two")

    monkeypatch.setattr(cli, "scene_for", fail)
    rc, out, err = _in_process(_expand(R + O, where), capsys)
    _assert_one_sentence(rc, out, err)
    assert "line one line two" in err
