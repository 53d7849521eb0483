"""The command line: renders, prints, and on bad input one sentence, exit 2, no output file."""

import json

import numpy as np
import pytest
import trimesh
from PIL import Image

from chiaroscuro.cli import main


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_render_demo_scene_writes_png(tmp_path, capsys):
    out = tmp_path / "demo.png"
    rc, stdout, _ = run(capsys, "render", "spheres", "--size", "96x64", "-o", str(out))
    assert rc == 0 and out.is_file() and "wrote" in stdout
    img = np.asarray(Image.open(out))
    assert img.shape == (64, 96, 4)
    assert img[..., :3].std() > 5  # a picture, not a flat fill


def test_render_mesh_file_with_camera(tmp_path, capsys):
    mesh = tmp_path / "ball.ply"
    trimesh.creation.icosphere(2).export(mesh)
    out = tmp_path / "ball.png"
    rc, _, _ = run(capsys, "render", str(mesh), "--size", "64x64", "--eye", "0,0,4", "--target", "0,0,0", "-o", str(out))
    assert rc == 0
    img = np.asarray(Image.open(out))[..., :3].astype(int)
    # The sphere (radius 1 at distance 4, fov 40°) covers the centre and not the corners.
    assert abs(img[32, 32] - img[0, 0]).sum() > 30


def test_render_with_technique(tmp_path, capsys):
    out = tmp_path / "u.png"
    rc, stdout, _ = run(capsys, "render", "spheres", "-t", "unlit", "--size", "48x32", "-o", str(out))
    assert rc == 0 and out.is_file()


@pytest.mark.parametrize(
    "argv, message",
    [
        (["render", "nope"], "unknown scene 'nope'"),
        (["render", "missing.obj"], "no such file: missing.obj"),
        (["render", "spheres", "--size", "0x10"], "at least 1x1"),
        (["render", "spheres", "--size", "100000x10"], "exceeds this device's limit"),
        (["render", "spheres", "--size", "big"], "WIDTHxHEIGHT"),
        (["render", "spheres", "-t", "nope"], "unknown technique 'nope'"),
        (["render", "spheres", "--eye", "1,2"], "--eye must be three numbers"),
        (["render", "spheres", "--eye", "0,0,0", "--target", "0,0,0"], "must be different points"),
        (["bench", "--frames", "0"], "--frames must be at least 1"),
        (["render"], "required"),
    ],
)
def test_bad_input_exit_2_one_sentence_no_output(tmp_path, capsys, argv, message):
    out = tmp_path / "x.png"
    argv = argv + (["-o", str(out)] if argv[0] == "render" and len(argv) > 1 else [])
    rc, stdout, err = run(capsys, *argv)
    assert rc == 2
    assert message in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
    assert not list(tmp_path.iterdir())  # no partial or temporary files either


def test_bad_mesh_files(tmp_path, capsys):
    bad_format = tmp_path / "mesh.xyz"
    bad_format.write_text("1 2 3\n")
    rc, _, err = run(capsys, "render", str(bad_format), "-o", str(tmp_path / "a.png"))
    assert rc == 2 and "unknown mesh format '.xyz'" in err
    empty = tmp_path / "empty.obj"
    empty.write_text("# nothing\n")
    rc, _, err = run(capsys, "render", str(empty), "-o", str(tmp_path / "b.png"))
    assert rc == 2 and "no triangles" in err
    nan = tmp_path / "nan.obj"
    nan.write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n")
    rc, _, err = run(capsys, "render", str(nan), "-o", str(tmp_path / "c.png"))
    assert rc == 2 and ("NaN" in err or "no triangles" in err)
    assert not (tmp_path / "a.png").exists() and not (tmp_path / "b.png").exists() and not (tmp_path / "c.png").exists()


def test_bad_output_suffix(tmp_path, capsys):
    rc, _, err = run(capsys, "render", "spheres", "-o", str(tmp_path / "out.txt"))
    assert rc == 2 and "output file must end in" in err
    assert not (tmp_path / "out.txt").exists()


def test_info(capsys):
    rc, stdout, _ = run(capsys, "info")
    assert rc == 0 and "adapter:" in stdout and "backend:" in stdout
    rc, stdout, _ = run(capsys, "info", "--json")
    info = json.loads(stdout)
    assert info["adapter_type"] in ("CPU", "DiscreteGPU", "IntegratedGPU", "VirtualGPU", "Unknown")
    assert info["limits"]["max-texture-dimension-2d"] >= 2048


def test_bench_json(tmp_path, capsys, monkeypatch):
    import chiaroscuro.bench as bench

    monkeypatch.setattr(bench, "BENCH_ROWS", [("spheres", ("blinn-phong",))])
    out = tmp_path / "bench.json"
    rc, stdout, _ = run(capsys, "bench", "--size", "64x48", "--frames", "2", "--json", str(out))
    assert rc == 0 and "floor" in stdout and "spheres" in stdout
    report = json.loads(out.read_text())
    rows = {r["technique"]: r for r in report["rows"]}
    assert rows["floor"]["wall_ms"] > 0 and rows["blinn-phong"]["passes"] >= 1
    assert rows["blinn-phong"]["wall_x_floor"] > 0


def test_gallery(tmp_path, capsys, monkeypatch):
    import chiaroscuro.gallery as gallery

    monkeypatch.setattr(gallery, "CARDS", [gallery.Card("bp", "Blinn-Phong", "spheres"),
                                           gallery.Card("n", "normals", "spheres", view="normal")])
    rc, stdout, _ = run(capsys, "gallery", "-o", str(tmp_path / "g"), "--size", "64x48")
    assert rc == 0
    html = (tmp_path / "g" / "index.html").read_text()
    assert "bp.png" in html and "n.png" in html and "GPU" in html
    assert (tmp_path / "g" / "bp.png").is_file() and (tmp_path / "g" / "n.png").is_file()
