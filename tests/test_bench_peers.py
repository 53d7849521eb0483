"""The peers' driver (benchmarks/peers/): a peer and chiaroscuro interleaved in one process, CPU time beside wall,
rounds pooled into per-pair ratios, the verdict on the fair rows, and chiaroscuro's shadow map redrawn every
frame when asked.  The peers themselves need not be installed: a stand-in peer renders numpy frames."""

from __future__ import annotations

import argparse
import json
import sys
import types
from pathlib import Path

import numpy as np
import pytest

PEERS = Path(__file__).resolve().parents[1] / "benchmarks" / "peers"
sys.path.insert(0, str(PEERS))

import _common  # noqa: E402
import run as peers_run  # noqa: E402
import run_chiaroscuro  # noqa: E402
import run_pair  # noqa: E402

import chiaroscuro as cs  # noqa: E402
from chiaroscuro.bench.interleave import Samples  # noqa: E402


@pytest.fixture
def stand_in_vispy(monkeypatch):
    """A `run_vispy` module whose frames are numpy fills; `events` records every frame of it and of chiaroscuro."""
    events = []

    def setup(scene, args):
        def render_and_read():
            events.append("vispy")
            return np.zeros((scene["height"], scene["width"], 4), np.uint8)
        return render_and_read, {"version": "stand-in"}

    monkeypatch.setitem(sys.modules, "run_vispy", types.SimpleNamespace(setup=setup))
    render = cs.Renderer.render

    def counted(self, *a, **k):
        events.append("chiaroscuro")
        return render(self, *a, **k)

    monkeypatch.setattr(cs.Renderer, "render", counted)
    return events


def _result(capsys) -> dict:
    line = next(l for l in capsys.readouterr().out.splitlines() if l.startswith(_common.RESULT_PREFIX))
    return json.loads(line[len(_common.RESULT_PREFIX):])


def test_a_pair_interleaves_the_peers_frames_with_ours_in_one_process(stand_in_vispy, capsys):
    assert run_pair.main(["--peer", "vispy", "--width", "48", "--height", "32", "--frames", "3", "--warmup", "1"]) == 0
    assert stand_in_vispy == ["vispy", "chiaroscuro"] * 4
    r = _result(capsys)
    assert r["status"] == "ok" and r["mode"] == "in-process" and r["order"] == ["vispy", "chiaroscuro"]
    ours, peer = r["rows"]["chiaroscuro"], r["rows"]["vispy"]
    assert len(ours["times_ms"]) == len(ours["cpu_times_ms"]) == len(peer["times_ms"]) == 3
    ratios = np.array(ours["times_ms"]) / np.array(peer["times_ms"])  # times rounded to 0.1 µs in the JSON
    assert ours["over_peer_x"] == pytest.approx(np.median(ratios), rel=0.05)
    assert ours["over_peer_x_p25"] == pytest.approx(np.percentile(ratios, 25), rel=0.05)
    assert ours["cpu_p25_ms"] <= ours["cpu_median_ms"] <= ours["cpu_p75_ms"] and "over_peer_x" not in peer


def test_with_shadows_the_pair_puts_the_redrawn_map_first_and_the_cached_one_beside_it(stand_in_vispy, capsys):
    argv = ["--peer", "vispy", "--width", "48", "--height", "32", "--frames", "2", "--warmup", "1", "--shadows"]
    assert run_pair.main(argv) == 0
    r = _result(capsys)
    ours = [run_pair.REDRAWN, run_pair.REDRAWN_PCF5, run_pair.REDRAWN_DEFAULT, run_pair.REDRAWN_UNCULLED, run_pair.CACHED]
    assert r["order"] == ["vispy"] + ours
    assert stand_in_vispy == (["vispy"] + ["chiaroscuro"] * len(ours)) * 3
    assert all("over_peer_x" in r["rows"][label] for label in ours)


def test_beside_the_peers_the_shadow_map_has_their_texel_density(monkeypatch):
    """The rows against pygfx draw a map of PEER_MAP_SIZE² (pygfx's fixed 1024² over its fitted 14.28 units; ours
    is fitted to 14.21 × 12.77 units of this scene), the informational rows a 5 × 5 PCF and the library default."""
    from peer_scene import build_peer_scene

    recipes = []
    render = cs.Renderer.render
    from chiaroscuro.techniques.shadows import shadow_map

    culls = []
    monkeypatch.setattr(cs.Renderer, "render", lambda self, scene, camera, recipe=None: recipes.append(recipe)
                        or culls.append(shadow_map.CULL_CLOSED_CASTERS) or render(self, scene, camera, recipe))
    monkeypatch.setattr(shadow_map, "CULL_CLOSED_CASTERS", shadow_map.CULL_CLOSED_CASTERS)  # restored after
    scene = build_peer_scene(48, 32)
    rows = run_pair.chiaroscuro_rows("map")
    assert [label for label, *_ in rows] == [run_pair.REDRAWN, run_pair.REDRAWN_PCF5, run_pair.REDRAWN_DEFAULT,
                                             run_pair.REDRAWN_UNCULLED, run_pair.CACHED]
    drawn = {}
    for label, every_frame, size, pcf, cull_none in rows:
        args = _common.parse_args(["--shadows", "map", "--width", "48", "--height", "32"])
        args.map_every_frame, args.map_size, args.pcf, args.map_cull_none = every_frame, size, pcf, cull_none
        render_and_read, info = run_chiaroscuro.setup(scene, args)
        render_and_read()
        drawn[label] = (recipes[-1].shadow_map_size, recipes[-1].shadow_pcf, info["shadow_settings"], culls[-1])
    default = cs.Recipe()
    assert _common.PEER_MAP_SIZE == 1024
    assert drawn[run_pair.REDRAWN][:2] == drawn[run_pair.CACHED][:2] == (1024, default.shadow_pcf)
    assert drawn[run_pair.REDRAWN_PCF5][:2] == (1024, 5)
    assert drawn[run_pair.REDRAWN_DEFAULT][:2] == (default.shadow_map_size, default.shadow_pcf)
    assert "1024x1024 map" in drawn[run_pair.REDRAWN][2] and "5x5 PCF" in drawn[run_pair.REDRAWN_PCF5][2]
    # Only the unculled row draws closed casters' back faces into the map; the others cull them.
    assert drawn[run_pair.REDRAWN_UNCULLED][:2] == (1024, default.shadow_pcf)
    assert [label for label, d in drawn.items() if not d[3]] == [run_pair.REDRAWN_UNCULLED]
    assert "--map-size" in peers_run.SHADOW_RUNNERS["chiaroscuro-redrawn"][1]


@pytest.mark.parametrize("every_frame", [True, False])
def test_map_every_frame_redraws_chiaroscuros_shadow_map_for_every_frame(monkeypatch, every_frame):
    from peer_scene import build_peer_scene

    frames = []
    render = cs.Renderer.render
    monkeypatch.setattr(cs.Renderer, "render", lambda self, *a, **k: frames.append(render(self, *a, **k)) or frames[-1])
    args = argparse.Namespace(shadows="map", map_every_frame=every_frame)
    render_and_read, info = run_chiaroscuro.setup(build_peer_scene(48, 32), args)
    for _ in range(3):
        render_and_read()
    drew_map = ["shadow map 0" in frame.passes for frame in frames]
    assert drew_map == ([True] * 3 if every_frame else [True, False, False])
    assert ("redrawn every frame" in info["shadow_settings"]) == every_frame


def test_time_frames_reports_process_cpu_time_beside_wall():
    wall, cpu, last = _common.time_frames(lambda: np.ones((2, 2, 4)), frames=4, warmup=1)
    assert len(wall) == len(cpu) == 4 and last.shape == (2, 2, 4)
    assert all(c >= 0 for c in cpu) and all(w >= 0 for w in wall)
    spread = _common.spread_ms("cpu_", [1.0, 2.0, 3.0, 4.0])
    assert spread["cpu_median_ms"] == 2.5 and spread["cpu_p25_ms"] == 1.75 and spread["cpu_p75_ms"] == 3.25


# -- run.py: pooling rounds, the verdict, the tables ----------------------------------------------------------
def _pair(peer, ours_label, ours, theirs):
    """run_pair.py's result for frames that took `ours` and `theirs` ms (wall and CPU alike)."""
    samples = {label: Samples(list(ms), list(ms), [float("nan")] * len(ms)) for label, ms in ((peer, theirs), (ours_label, ours))}
    return {"peer": f"pair:{peer}", "status": "ok", "rows": run_pair.pair_result(peer, samples)}


def test_rounds_of_a_pair_pool_into_per_pair_ratios():
    merged = peers_run.merge_pairs([_pair("vispy", "chiaroscuro", [10.0, 30.0], [20.0, 20.0]),
                                    _pair("vispy", "chiaroscuro", [40.0], [10.0])])
    row = merged["rows"]["chiaroscuro"]
    assert merged["rounds"] == 2 and merged["frames"] == 3 and row["times_ms"] == [10.0, 30.0, 40.0]
    assert row["over_peer_x"] == pytest.approx(1.5)  # pairs 0.5, 1.5, 4 (medians' ratio would be 30 / 20)
    assert row["over_peer_x_p25"] == pytest.approx(1.0) and row["over_peer_cpu_x_p75"] == pytest.approx(2.75)


def test_the_verdict_takes_the_interleaved_ratio_and_binds_on_the_worst_peer():
    pairs = [_pair("vispy", "chiaroscuro", [5.0, 5.0, 6.0], [10.0, 10.0, 10.0]),
             _pair("pygfx", "chiaroscuro", [5.0, 5.0, 5.0], [20.0, 20.0, 20.0])]
    results = [{"peer": "chiaroscuro", "status": "ok", "median_ms": 9.0},
               {"peer": "pyrender", "status": "ok", "median_ms": 18.0},
               {"peer": "vispy", "status": "ok", "median_ms": 100.0}]  # ignored: vispy was measured interleaved
    v = peers_run.verdict(results, False, pairs)
    assert v["ratios"]["vispy"] == {"ratio": 0.5, "measured": "interleaved in one process"}
    assert v["ratios"]["pyrender"] == {"ratio": 0.5, "measured": "subprocess medians"}
    assert v["binding_peer"] in ("vispy", "pyrender") and v["met"] and v["target_ratio"] == 0.6
    pairs[1] = _pair("pygfx", "chiaroscuro", [7.0, 7.0, 7.0], [10.0, 10.0, 10.0])
    v = peers_run.verdict(results, False, pairs)
    assert v["binding_peer"] == "pygfx" and v["ratio"] == pytest.approx(0.7) and not v["met"]


def test_the_shadow_verdict_judges_the_map_redrawn_every_frame():
    pairs = [_pair("pygfx", run_pair.REDRAWN, [8.0], [20.0])]
    results = [{"peer": "chiaroscuro-redrawn", "status": "ok", "median_ms": 8.0},
               {"peer": "chiaroscuro", "status": "ok", "median_ms": 2.0},
               {"peer": "pyrender", "status": "ok", "median_ms": 40.0}]
    v = peers_run.verdict(results, True, pairs)
    assert v["target_ratio"] == 0.4 and "redrawn every frame" in v["target"]
    assert v["ratios"]["pygfx"]["ratio"] == 0.4 and v["ratios"]["pyrender"]["ratio"] == 0.2 and v["met"]
    assert peers_run.SHADOW_ROWS.index("chiaroscuro-redrawn") < peers_run.SHADOW_ROWS.index("chiaroscuro")


def test_the_pairs_table_prints_each_rows_spread_and_ratio():
    merged = peers_run.merge_pairs([_pair("pygfx", "chiaroscuro", [10.0, 12.0], [20.0, 20.0])] * 2)
    text = peers_run.fmt_pairs([merged, {"peer": "pair:vispy", "status": "not_installed"}])
    assert "0.55x (0.50–0.60)" in text and peers_run.INSTALL_HINT in text
    assert text.splitlines()[0].split()[:2] == ["pair", "row"]


def test_run_py_measures_the_in_process_peers_in_pairs_and_the_rest_alone(monkeypatch, capsys):
    ran = []

    def fake_run_one(label, args, w, h, xdg):
        ran.append(label)
        if label.startswith("pair:"):
            return _pair(label[5:], "chiaroscuro", [5.0, 6.0], [10.0, 10.0])
        return {"peer": label, "status": "not_installed"}

    monkeypatch.setattr(peers_run, "run_one", fake_run_one)
    assert peers_run.main(["--frames", "2"]) == 0
    assert ran == ["pair:vispy", "pair:pygfx", "pyrender", "chiaroscuro"]
    out = capsys.readouterr().out
    assert out.index("in one process, frames interleaved") < out.index("one subprocess per row")
    ran.clear()
    assert peers_run.main(["--frames", "2", "--subprocess"]) == 0
    assert ran == ["vispy", "pygfx", "pyrender", "chiaroscuro"]


# -- OpenCSG: the whole frame against the whole frame ---------------------------------------------------------
def _load_opencsg_runner(path=PEERS / "opencsg" / "run.py"):
    import importlib.util

    spec = importlib.util.spec_from_file_location("opencsg_run", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_opencsg_figure_is_our_whole_frame_over_opencsgs_best_whole_frame():
    """OpenCSG's SCS+OQ has the fastest CSG passes but Goldfeather the fastest whole frame: the ratio is ours'
    best whole frame (wall, and CPU) over Goldfeather's, never our GPU timestamps over their wall time."""
    report = {"size": 512, "frames": 5, "adapter": "test", "models": {"m": {
        "primitives": 3, "triangles": 100,
        "opencsg": {"SCS+OQ": {"csg_ms": 10.0, "frame_ms": 50.0, "frame_cpu_ms": 40.0},
                    "Goldfeather": {"csg_ms": 30.0, "frame_ms": 40.0, "frame_cpu_ms": 32.0}},
        "chiaroscuro": {"scs": {"csg_ms": 2.0, "frame_ms": 20.0, "frame_cpu_ms": 8.0, "gpu_ms": 3.0, "passes": 3},
                        "goldfeather": {"csg_ms": 9.0, "frame_ms": 30.0, "frame_cpu_ms": 6.0, "gpu_ms": 9.0, "passes": 8}}}}}
    line = next(l for l in _load_opencsg_runner().format_report(report).splitlines() if l.startswith("m "))
    cells = line.split("|")
    assert "Goldfeather" in cells[1] and "scs" in cells[2]
    assert cells[3].split() == ["0.50", "0.25"]  # 20 / 40 wall, 8 / 32 CPU


def test_the_like_for_like_opencsg_table_takes_its_per_pixel_shading_rows_first():
    """The harness shades each OpenCSG setting twice: per pixel like ours ("/pixel") and by the fixed-function
    pipeline. The first table compares with the best per-pixel row, the second with the best fixed-function row,
    and repeated pairs give each its own ratio."""
    runner = _load_opencsg_runner()
    theirs = {"SCS": {"csg_ms": 8.0, "frame_ms": 10.0, "frame_cpu_ms": 20.0},
              "SCS/pixel": {"csg_ms": 8.0, "frame_ms": 16.0, "frame_cpu_ms": 25.0},
              "SCS+OQ/pixel": {"csg_ms": 9.0, "frame_ms": 12.0, "frame_cpu_ms": 24.0}}
    ours = {"scs": {"csg_ms": 2.0, "frame_ms": 6.0, "frame_cpu_ms": 12.0, "gpu_ms": 3.0, "passes": 3}}
    assert runner.opencsg_best(theirs, "pixel")[0] == "SCS+OQ/pixel" and runner.opencsg_best(theirs, "fixed")[0] == "SCS"
    assert runner.pair_ratios([(theirs, ours)], "pixel")["wall"] == pytest.approx(0.5)
    assert runner.pair_ratios([(theirs, ours)], "fixed")["wall"] == pytest.approx(0.6)
    report = {"size": 512, "frames": 5, "adapter": "test", "models": {"m": {
        "primitives": 3, "triangles": 100, "opencsg": theirs, "chiaroscuro": ours,
        "ratio": {s: runner.pair_ratios([(theirs, ours)], s) for s in runner.SHADINGS}}}}
    text = runner.format_report(report)
    rows = [l.split("|") for l in text.splitlines() if l.startswith("m ")]
    assert text.index("like for like") < text.index("fixed-function pipeline (per-vertex")
    assert "SCS+OQ/pixel" in rows[0][1] and rows[0][3].split() == ["0.50", "0.50"]  # 6 / 12, 12 / 24
    assert rows[1][1].split()[0] == "SCS" and rows[1][3].split() == ["0.60", "0.60"]  # 6 / 10, 12 / 20


def test_saved_frames_are_named_in_plain_ascii():
    """--save-dir names each row's PNG from its label: no '²', ',' or spaces in the file names."""
    names = [run_pair.slug(label) for label, *_ in run_pair.chiaroscuro_rows("map")]
    assert names == ["chiaroscuro-map-redrawn-every-frame", "chiaroscuro-map-redrawn-5x5-PCF",
                     "chiaroscuro-map-redrawn-2048-default", "chiaroscuro-map-redrawn-nothing-culled",
                     "chiaroscuro-map-cached"]


def test_the_still_view_draws_off_row_is_never_our_best():
    """The A/B baseline (SCS with CPU culling and merged draws off) is listed beside our settings; the ratio to
    OpenCSG takes our best real setting even when the baseline row happens to be faster, and repeated pairs
    give the median of the pairs' ratios."""
    runner = _load_opencsg_runner()
    theirs = {"SCS+OQ": {"csg_ms": 5.0, "frame_ms": 40.0, "frame_cpu_ms": 40.0}}
    ours = [{"scs": {"frame_ms": f, "frame_cpu_ms": f}, "goldfeather": {"frame_ms": 90.0, "frame_cpu_ms": 90.0},
             "scs, still-view draws off": {"frame_ms": 1.0, "frame_cpu_ms": 1.0}} for f in (20.0, 24.0, 36.0)]
    assert runner.best(ours[0], runner.BASELINES)[0] == "scs"
    r = runner.pair_ratios([(theirs, o) for o in ours])
    assert r["wall"] == pytest.approx(0.6) and r["wall_range"] == [0.5, 0.9] and r["pairs"] == 3
