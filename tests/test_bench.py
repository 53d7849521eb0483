"""The bench (chiaroscuro/bench/): frames interleaved in the order it says, its statistics, the raw Blinn-Phong
pipeline's picture against an analytic sphere, the scaling sweep and the CLI flags.  No speed is asserted."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import trimesh

from chiaroscuro import bench
from chiaroscuro.bench import interleave, raw
from chiaroscuro.cli import main
from chiaroscuro.gpu import get_gpu
from chiaroscuro.render import Recipe, Renderer
from chiaroscuro.render.registry import demo_scene


# -- interleaving ---------------------------------------------------------------------------------------------
def test_run_interleaved_calls_the_kinds_in_turns_and_drops_the_warmup():
    calls, rounds = [], []

    def kind(name, gpu):
        def frame():
            calls.append(name)
            return gpu
        return frame

    samples = interleave.run_interleaved({"row": kind("row", 2.5), "floor": kind("floor", None)}, 4, warmup=2,
                                         on_round=rounds.append)
    assert calls == ["row", "floor"] * 6 and rounds == list(range(6))
    assert [len(s.wall) for s in samples.values()] == [4, 4] and len(samples["row"].cpu) == 4
    assert samples["row"].gpu == [2.5] * 4 and all(math.isnan(g) for g in samples["floor"].gpu)
    assert all(w >= 0 for w in samples["row"].wall + samples["floor"].cpu)


def test_a_bench_row_alternates_its_frames_with_floor_frames(monkeypatch):
    renderer = Renderer(32, 24)
    scene = demo_scene("spheres")
    order = []
    render, floor = renderer.render, renderer.floor_frame
    monkeypatch.setattr(renderer, "render", lambda *a, **k: (order.append("row"), render(*a, **k))[1])
    monkeypatch.setattr(renderer, "floor_frame", lambda: (order.append("floor"), floor())[1])
    row, floors = bench.measure_row(renderer, scene, scene.camera, Recipe(), frames=3, warmup=1)
    assert order == ["row", "floor"] * 4
    assert len(floors.wall) == 3 and row["passes"] >= 1
    for key in ("wall", "cpu", "floor_wall"):
        assert row[f"{key}_p25"] <= row[f"{key}_ms"] <= row[f"{key}_p75"]
    assert row["floor_x_p25"] <= row["floor_x"] <= row["floor_x_p75"] and row["floor_x"] > 0


# -- statistics -----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [1, 2, 3, 4, 7, 20])
def test_quantiles_are_numpys_linear_percentiles(n):
    xs = np.random.default_rng(n).lognormal(size=n)
    for q in (0.25, 0.5, 0.75):
        assert interleave.quantile(list(xs), q) == pytest.approx(np.percentile(xs, 100 * q), rel=1e-12)
    with_nan = list(xs) + [float("nan")]
    assert interleave.spread(with_nan)["median"] == pytest.approx(np.median(xs))
    assert math.isnan(interleave.spread([])["p25"])


def test_the_ratio_is_the_median_of_per_pair_ratios_not_the_ratio_of_medians():
    a = interleave.Samples(wall=[2.0, 9.0, 4.0, 5.0], cpu=[1.0, 1.0, 1.0, 1.0], gpu=[1.0] * 4)
    b = interleave.Samples(wall=[1.0, 3.0, 1.0, 0.0], cpu=[2.0, 4.0, 1.0, 1.0], gpu=[float("nan")] * 4)
    r = interleave.compare(a, b, "floor_")
    # per pair: 2, 3, 4 (the fourth pair's floor took no time: left out); medians' ratio would be 4.5 / 1 = 4.5
    assert (r["floor_x"], r["floor_x_p25"], r["floor_x_p75"]) == (3.0, 2.5, 3.5)
    assert r["floor_cpu_x"] == pytest.approx(np.median([0.5, 0.25, 1.0, 1.0]))
    assert math.isnan(r["floor_gpu_x"])
    s = interleave.summary(a, "row_")
    assert s["row_wall_ms"] == 4.5 and s["row_wall_p25"] == pytest.approx(np.percentile(a.wall, 25))


# -- the raw Blinn-Phong pipeline -------------------------------------------------------------------------------
def _srgb(linear):
    c = np.clip(linear, 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055) * 255.0


def _look_at(eye, target, up):
    f = np.subtract(target, eye) / np.linalg.norm(np.subtract(target, eye))
    s = np.cross(f, up) / np.linalg.norm(np.cross(f, up))
    u = np.cross(s, f)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = s, u, -f
    view[:3, 3] = -view[:3, :3] @ np.asarray(eye, float)
    return view, s, u, f


def test_the_raw_pipeline_shades_a_sphere_as_the_blinn_phong_formula_does():
    """A unit sphere seen from (0.3, 0.5, 4): every pixel's ray hits the analytic sphere in numpy and is shaded
    ka·A + kd·max(N·L, 0) + ks·max(N·H, 0)^n (N·L > 0), sRGB-encoded; the pipeline draws a 5-times subdivided
    icosphere with its analytic vertex normals."""
    w, h, fov = 160, 120, 35.0
    eye, kd, ka, ks, shininess = np.array([0.3, 0.5, 4.0]), (0.7, 0.35, 0.2), (0.7, 0.35, 0.2), (0.5, 0.5, 0.5), 24.0
    ambient, light = np.array([0.1, 0.1, 0.12]), np.array([0.9, 0.85, 0.8])
    to_light = np.array([0.4, 0.8, 0.45]) / np.linalg.norm([0.4, 0.8, 0.45])
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=1.0)
    normals = sphere.vertices / np.linalg.norm(sphere.vertices, axis=1, keepdims=True)
    view, s, u, f = _look_at(eye, (0, 0, 0), (0, 1, 0))
    pipeline = raw.RawBlinnPhong(get_gpu().device, w, h)
    pipeline.set_scene([raw.RawObject(np.asarray(sphere.vertices), normals, np.asarray(sphere.faces), np.eye(4),
                                      kd, ka, ks, shininess)],
                       raw.RawView(view, fov, 0.1, 100.0), to_light, light, ambient, background=(0.0, 0.0, 0.0))
    image = pipeline.frame()[..., :3].astype(float)

    # rays through pixel centres (row 0 at the top)
    t = math.tan(math.radians(fov) / 2)
    x = ((np.arange(w) + 0.5) / w * 2 - 1) * t * w / h
    y = (1 - (np.arange(h) + 0.5) / h * 2) * t
    d = f[None, None] + x[None, :, None] * s[None, None] + y[:, None, None] * u[None, None]
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    b = d @ eye
    disc = b * b - (eye @ eye - 1.0)
    hit = disc > 0
    dist = -b - np.sqrt(np.where(hit, disc, 0.0))
    p = eye + dist[..., None] * d
    n = p / np.linalg.norm(p, axis=-1, keepdims=True)
    v = -d
    n_dot_l = n @ to_light
    half = (to_light + v) / np.linalg.norm(to_light + v, axis=-1, keepdims=True)
    spec = np.maximum(np.sum(n * half, axis=-1), 0.0) ** shininess
    lit = (n_dot_l > 0)[..., None] * light * (np.multiply.outer(np.maximum(n_dot_l, 0), kd) + np.multiply.outer(spec, ks))
    expected = _srgb(ambient * ka + lit)

    # away from the silhouette (the polygon's outline differs from the circle's by a fraction of a pixel)
    inner = disc > 0.08
    outside = disc < -0.08
    err = np.abs(image - expected)[inner]
    assert inner.sum() > 2000
    assert err.mean() < 0.5 and np.percentile(err, 99) <= 1.0 and err.max() <= 1.5, (err.mean(), err.max())
    assert np.all(image[outside] == 0)


def test_the_raw_pipeline_draws_the_peer_scene_as_our_renderer_does():
    """The floor must draw the same picture as the frame it is the floor of (else the ratio compares two jobs)."""
    renderer = Renderer(96, 72)
    out = bench.raw_comparison(renderer, demo_scene("peer"), frames=1, warmup=0)
    assert out["image_mean_abs_diff"] < 0.25 and out["image_p99_abs_diff"] <= 1.0
    assert out["triangles"] == 51128 and out["size"] == [96, 72]
    assert out["x_p25"] <= out["x"] <= out["x_p75"] and out["ours_wall_ms"] > 0 and out["raw_cpu_ms"] >= 0


def test_a_scene_with_other_lights_is_refused_by_the_raw_pipeline():
    with pytest.raises(ValueError, match="one directional light"):
        raw.scene_objects(demo_scene("spheres"))  # a point light


# -- the scaling sweep ----------------------------------------------------------------------------------------
def _peer_triangles(sphere_subdivisions, ground_divisions):
    """Two icospheres, a smaller one a level coarser, a subdivided ground and four 12-triangle cubes."""
    return 2 * 20 * 4 ** sphere_subdivisions + 20 * 4 ** (sphere_subdivisions - 1) + 2 * ground_divisions ** 2 + 4 * 12


def test_the_sweeps_named_sizes_are_the_issues():
    assert [round(_peer_triangles(*s), -2) for s in bench.SCALING_SCENES] == [12800, 51100, 204400, 937000]
    assert bench.SCALING_SIDES == (512, 1024, 2048)


def test_the_scaling_sweep_measures_each_size_and_its_growth(monkeypatch):
    monkeypatch.setattr(bench, "SCALING_SCENES", ((1, 2), (2, 6)))
    monkeypatch.setattr(bench, "SCALING_SIDES", (16, 32))
    sweep = bench.scaling_sweep(24, 16, frames=1, warmup=0)
    assert [(e["sweep"], e["amount"]) for e in sweep] == [
        ("triangles", _peer_triangles(1, 2)), ("triangles", _peer_triangles(2, 6)), ("pixels", 256), ("pixels", 1024)]
    assert [e["size"] for e in sweep] == [[24, 16], [24, 16], [16, 16], [32, 32]]
    assert "growth" not in sweep[0] and "growth" not in sweep[2]
    for before, after in ((sweep[0], sweep[1]), (sweep[2], sweep[3])):
        size_ratio = after["amount"] / before["amount"]
        assert after["growth"] == pytest.approx(after["ours_wall_ms"] / before["ours_wall_ms"] / size_ratio)
        assert after["raw_growth"] == pytest.approx(after["raw_wall_ms"] / before["raw_wall_ms"] / size_ratio)
        assert after["cpu_growth"] == pytest.approx(after["ours_cpu_ms"] / before["ours_cpu_ms"] / size_ratio)
        assert after["raw_cpu_growth"] == pytest.approx(after["raw_cpu_ms"] / before["raw_cpu_ms"] / size_ratio)
    lines = bench.format_scaling(sweep)
    assert len(lines) == 2 + len(sweep) and "growth" in lines[1]


# -- the command line ------------------------------------------------------------------------------------------
class _Bar:
    def __init__(self):
        self.count = 0

    def update(self, n):
        self.count += n

    def set_postfix_str(self, s):
        pass


@pytest.fixture
def small_bench(monkeypatch):
    monkeypatch.setattr(bench, "BENCH_ROWS", [("spheres", ("blinn-phong",))])
    monkeypatch.setattr(bench, "BENCH_FIGURES", [])
    monkeypatch.setattr(bench, "SCALING_SCENES", ((1, 2), (2, 4)))
    monkeypatch.setattr(bench, "SCALING_SIDES", (16, 24))


@pytest.mark.parametrize("scaling", [False, True])
def test_the_progress_bar_counts_every_round(small_bench, scaling):
    bar = _Bar()
    bench.run_bench(32, 24, frames=2, bar=bar, scaling=scaling)
    assert bar.count == bench.total_frames(2, scaling=scaling) == (1 + 1 + 4 * scaling) * (bench.WARMUP + 2)


def test_cli_bench_prints_the_interleaved_figures_first_and_writes_them_all(small_bench, tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert main(["bench", "--size", "48x32", "--frames", "2", "--json", str(out)]) == 0
    stdout = capsys.readouterr().out
    lines = stdout.splitlines()
    header = next(line for line in lines if line.startswith("scene"))
    assert header.index("x floor") < header.index("wall ms") < header.index("GPU ms")
    assert lines.index(header) > next(i for i, line in enumerate(lines) if "raw Blinn-Phong" in line)
    assert "scaling" not in stdout
    report = json.loads(out.read_text())
    assert report["scaling"] is None and report["order"].startswith("each round: the row's frame, then the floor's")
    rows = {r["technique"]: r for r in report["rows"]}
    row = rows["blinn-phong"]
    for key in ("floor_x", "floor_x_p25", "floor_x_p75", "floor_cpu_x", "floor_gpu_x", "wall_ms", "wall_p25",
                "wall_p75", "cpu_ms", "cpu_p25", "cpu_p75", "gpu_ms", "cpu_encode_ms", "passes", "floor_wall_ms"):
        assert key in row, key
    assert row["wall_x_floor"] == row["floor_x"] and rows["floor"]["floor_x"] == 1.0
    frames = row["frames_ms"]
    assert len(frames["row"]["wall"]) == len(frames["floor"]["cpu"]) == 2
    assert row["floor_x"] == pytest.approx(np.median(np.divide(frames["row"]["wall"], frames["floor"]["wall"])))
    assert report["raw_blinn_phong"]["size"] == [48, 32] and "cpu_x" in report["raw_blinn_phong"]


def test_cli_bench_scaling_adds_the_sweep(small_bench, tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert main(["bench", "--size", "32x24", "--frames", "1", "--scaling", "--json", str(out)]) == 0
    stdout = capsys.readouterr().out
    assert "scaling (peer scene" in stdout
    sweep = json.loads(out.read_text())["scaling"]
    assert [e["sweep"] for e in sweep] == ["triangles", "triangles", "pixels", "pixels"]


def test_cli_bench_scaling_with_bad_frames_fails_in_one_sentence(capsys):
    assert main(["bench", "--scaling", "--frames", "0"]) == 2
    err = capsys.readouterr().err
    assert "--frames must be at least 1" in err and "Traceback" not in err
