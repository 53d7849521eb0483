"""The accumulation buffer's two ways to run its sub-frames (techniques/multipass/accumulate.py) give the same
frame: the stage list encoded once and replayed per sub-frame after a copy of that sub-frame's uniforms, and the
per-sub-frame fallback (uniforms written, stages encoded and submitted one sub-frame at a time) that a stage
which is not Stage.camera_only forces.  Bit for bit: colour (rgba32float), 8-bit image, depth, visibility."""

import numpy as np
import pytest

import chiaroscuro.techniques  # noqa: F401  (registers the multipass record)
from chiaroscuro import demo_scene
from chiaroscuro.render import registry, uniforms
from chiaroscuro.render.context import POST, Stage
from chiaroscuro.render.recipe import Recipe, recipe_from_techniques
from chiaroscuro.render.renderer import Renderer
from chiaroscuro.scene.camera import Camera
from chiaroscuro.techniques.multipass import accumulate

W, H = 96, 72


def _no_pass(ctx):
    ctx.note_inline_step("fallback marker")


#: A technique whose one stage records nothing but is not camera_only: every frame with it runs per sub-frame.
PER_SUB_FRAME = registry.Technique("test: per sub-frame", stages=(lambda recipe, scene: [Stage("marker", POST, _no_pass)],))


@pytest.fixture(scope="module")
def renderer():
    return Renderer(W, H)


def _frame(renderer, scene, recipe):
    frame = renderer.render(scene, scene.camera, recipe)
    out = {"color": frame.color.copy(), "image": frame.image_array().copy(), "depth": frame.depth.copy(),
           "passes": [p for p in frame.passes], "timed": sorted(frame.timings["passes"])}
    if recipe.shadows is not None:
        out["visibility"] = frame.aov("visibility", light=0).copy()
    return out


def _both(renderer, scene, recipe, monkeypatch):
    """(replayed frame, per-sub-frame frame), checking each ran the path it should."""
    ran = []
    for name in ("replayed_frame", "per_sub_frame"):
        original = getattr(accumulate, name)
        monkeypatch.setattr(accumulate, name, lambda *a, _f=original, _n=name: ran.append(_n) or _f(*a))
    replayed = _frame(renderer, scene, recipe)
    with registry.registered(PER_SUB_FRAME):
        fallback = _frame(renderer, scene, recipe)
    assert ran == ["replayed_frame", "per_sub_frame"]
    return replayed, fallback


@pytest.mark.parametrize("techniques", [("blinn-phong", "aa8"), ("blinn-phong", "dof"), ("blinn-phong", "motion-blur"),
                                        ("toon", "contours", "aa4"), ("unlit", "aa16"), ("planar", "motion-blur")])
def test_replayed_sub_frames_match_the_per_sub_frame_path(renderer, techniques, monkeypatch):
    scene = demo_scene("multipass")
    recipe = recipe_from_techniques(techniques).with_(color_format="rgba32float")
    replayed, fallback = _both(renderer, scene, recipe, monkeypatch)
    plain = renderer.render(scene, scene.camera, recipe_from_techniques(techniques[:-1]).with_(color_format="rgba32float"))
    if recipe.shadows is not None:
        visibility = plain.aov("visibility", light=0)
        assert (visibility < 0.5).sum() > 50  # the planar shadow is there to be replayed
    n = accumulate.sample_count(recipe)
    changed = float(np.abs(replayed["color"] - plain.color).max())
    print(f"{'+'.join(techniques)}: {n} sub-frames, max |replayed − per-sub-frame| colour "
          f"{float(np.abs(replayed['color'] - fallback['color']).max()):.1e}, max change from the plain frame {changed:.3f}")
    assert changed > 0.05  # the sub-frames differ (jitter, lens, shutter): the comparison below can fail
    for key in ("color", "image", "depth", "visibility"):
        assert np.array_equal(replayed.get(key), fallback.get(key)), key
    groups = len(range(0, n, accumulate.group_size(n, W, H, recipe.color_format)))
    assert replayed["passes"] == fallback["passes"]
    assert replayed["passes"].count("accumulate") == groups - 1 and replayed["passes"][-1] == "resolve"
    if renderer.gpu.has_timestamps:
        assert replayed["timed"] == fallback["timed"]


def test_a_stage_that_is_not_camera_only_runs_per_sub_frame(monkeypatch):
    # Shadow-map lookups write this frame's camera matrices while encoding (lookup_records): the driver must not
    # replay them with another sub-frame's camera.  Its visibility (the centre sample's) and colour stay those of
    # the per-sub-frame path, which test_accumulate's composition test measures.
    r = Renderer(W, H)
    scene = demo_scene("multipass")
    recipe = Recipe(shadows="map", samples=4, color_format="rgba32float")
    ran = []
    monkeypatch.setattr(accumulate, "replayed_frame", lambda *a: pytest.fail("replayed a camera-dependent stage"))
    original = accumulate.per_sub_frame
    monkeypatch.setattr(accumulate, "per_sub_frame", lambda *a: ran.append(1) or original(*a))
    frame = r.render(scene, scene.camera, recipe)
    assert ran and frame.passes.count("scene") == 4 and frame.passes[-1] == "resolve"
    assert any(not st.camera_only for st in r._plan(recipe, scene))


@pytest.mark.parametrize("budget_layers", [3, 1])
@pytest.mark.parametrize("techniques", [("blinn-phong", "aa8"), ("blinn-phong", "motion-blur")])
def test_replay_and_fallback_match_in_groups_smaller_than_the_frame(renderer, techniques, budget_layers, monkeypatch):
    # A memory budget for `budget_layers` colour layers: groups of 3, 3, 2 (aa8) or 3 × 5 + 1 (16 shutter times),
    # or one sub-frame per group; both paths the same frame, bit for bit, with one "accumulate" per group but the last.
    scene = demo_scene("multipass")
    recipe = recipe_from_techniques(techniques).with_(color_format="rgba32float")
    monkeypatch.setattr(accumulate, "GROUP_BUDGET", budget_layers * W * H * 16)
    replayed, fallback = _both(renderer, scene, recipe, monkeypatch)
    n = accumulate.sample_count(recipe)
    for key in ("color", "image", "depth"):
        assert np.array_equal(replayed[key], fallback[key]), key
    assert replayed["passes"] == fallback["passes"]
    assert replayed["passes"].count("accumulate") == -(-n // budget_layers) - 1


def _cameras():
    look = Camera.look_at((1.0, 2.2, 8.0), (0.5, 0.6, 0.0), fov_y=45.0, near=0.5, far=60.0)
    return (look, look.with_jitter(0.3, -0.2), Camera.look_at((0, 0, 5), (0, 0, 0), orthographic=True, ortho_height=2.0),
            Camera.look_at((3, 1, -2), (0, 0.5, 0), fov_y=70.0, near=0.1, far=None, far_epsilon=1e-6))


@pytest.mark.parametrize("recipe", [Recipe(samples=n) for n in (2, 3, 4, 5, 8, 15, 16, 17, 24, 66, 100)]
                         + [Recipe(aperture=0.25), Recipe(aperture=0.1, samples=17, focus_distance=3.0),
                            Recipe(shutter=0.25), Recipe(shutter=0.1, samples=9)])
def test_packed_sub_frame_uniforms_are_each_cameras_own(recipe):
    # The uniforms the replayed sub-frames draw with, byte for byte those pack_frame writes for the cameras the
    # per-sub-frame path builds (sample_cameras), the centre camera's last.
    scene = demo_scene("multipass")
    for camera in _cameras():
        if camera.orthographic and recipe.aperture > 0:
            continue
        for w, h in ((320, 240), (97, 61)):
            centre = uniforms.pack_frame(camera, w, h, scene)
            records = accumulate.sub_frame_records(camera, recipe, centre, w, h)
            expected = [uniforms.pack_frame(c, w, h, scene) for c in accumulate.sample_cameras(camera, recipe, w, h)]
            expected.append(centre)
            assert len(records) == accumulate.sample_count(recipe) + 1
            assert records.tobytes() == np.array(expected).tobytes()


def test_bench_figures_run_interleaved():
    """The record's two bench figures run (tiny here; the timing itself is the bench's, never asserted)."""
    from chiaroscuro.techniques.multipass import figures

    assert set(figures.BENCH_FIGURES) <= set(registry.bench_figures())
    frame = figures.frame_vs_plain("multipass", 48, 36, frames=2, warmup=0)
    python = figures.python_per_sub_frame("multipass", 48, 36, frames=2, warmup=0)
    assert "accumulation N=8: frame vs 8 × plain frame + readback" in frame["name"] and np.isfinite(frame["value"])
    assert all(f"{name} (N=16)" in frame["name"] for name in ("aa16", "dof", "motion-blur"))
    assert "Python ms per sub-frame" in python["name"] and all(n in python["name"] for n in ("aa8", "dof", "motion-blur"))
    assert np.isfinite(python["value"])
