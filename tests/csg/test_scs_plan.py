"""SCS planning is bounded (issue #7): the sweep bound never undercuts the longest chain a ray really meets,
its caps fall back to coarser bounds with a CsgPlanWarning and still render the exact solid, and
csg="auto" keeps the plan with fewer draws.

The chain oracle is independent of the planner: per pixel, the ray's entry/exit interval through every
subtracted box (slab method), and the longest chain S₁ → S₂ → … with each exit inside the next solid and
exits increasing (the order SCS pushes the surface), by dynamic programming over the intervals.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.techniques.csg import scs, stage
from chiaroscuro.techniques.csg.scs import CsgPlanWarning
from time_limit import time_limit

from oracles import raycast as rc

from .oracle import compare, exact_depth
from .test_csg_render import EYE, FOV, H, TARGET, W, _camera, _check, _scene


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


@pytest.fixture(autouse=True)
def planned_sequences(monkeypatch):
    """These tests are about the planned bound: a plan's only SCS product would otherwise find its sequence on
    the GPU in its first frame (scs.DISCOVER; test_the_menger_sponge_found_on_the_gpu below, and
    tests/csg/test_csg_render.py::test_sequence_found_on_the_gpu_for_a_tunnel)."""
    monkeypatch.setattr(scs, "DISCOVER", False)


def _time_limit(seconds):
    """Planning must finish: a hard limit instead of a hang (not a speed assertion)."""
    return time_limit(seconds, "planning")


def _menger(level=3, d=2.0):
    """OpenSCAD's example024 built directly: a cube minus three rotated copies of the recursive bars."""
    bars = []

    def negative(side, y, z, depth):
        third = side / 3
        bars.append(cs.csg.box((d * 1.1, third, third)).transformed(cs.math3d.translate((0.0, y, z))))
        if depth > 1:
            for i in (-1, 0, 1):
                for j in (-1, 0, 1):
                    if i or j:
                        negative(third, y + i * third, z + j * third, depth - 1)

    negative(d, 0.0, 0.0, level)
    turns = [np.eye(4), cs.math3d.rotate((0, 0, 1), 90.0), cs.math3d.rotate((0, 1, 0), 90.0)]
    sponge = cs.csg.difference(cs.csg.box(d), *[b.transformed(t) for t in turns for b in bars])
    # example024's rotate([45, atan(1/sqrt(2)), 0]): a corner towards the viewer, every world box overlapping.
    tilt = cs.math3d.compose(cs.math3d.rotate((0, 1, 0), float(np.degrees(np.arctan(1 / np.sqrt(2))))),
                             cs.math3d.rotate((1, 0, 0), 45.0))
    return sponge.transformed(tilt)


def _plan(renderer, node, algorithm, eye=EYE):
    scene = _scene(node)
    tables = stage.scene_tables(renderer.gpu, scene, algorithm)
    return stage.plan_frame(tables, _camera(eye), W, H, algorithm), tables


def test_planning_the_menger_sponge_is_bounded(renderer):
    """Issue #7: example024's 219 bars took > 120 s in the exhaustive chain search; now a cap names the coarse
    bound it took, and `auto` keeps Goldfeather, whose plan draws less than that bounded SCS plan."""
    sponge = _menger()
    with _time_limit(60), pytest.warns(CsgPlanWarning, match="LENS_PAIRS"):
        plan, _ = _plan(renderer, sponge, "scs", eye=(4.5, 3.5, 6.0))
    product = plan.products[0]
    assert product.algorithm == "scs" and len(product.subtracted) == 219
    assert "coarse bound" in product.detail["fallback"]
    assert product.detail["sweeps"] >= 1 and len(product.detail["sequence"]) > 0
    with _time_limit(60), pytest.warns(CsgPlanWarning, match="csg='auto' then kept goldfeather"):
        auto = _plan(renderer, sponge, "auto", eye=(4.5, 3.5, 6.0))[0].products[0]
    assert auto.algorithm == "goldfeather" and auto.detail["draws"] < scs.draws(product)


def _random_boxes(rng, n):
    out = []
    for _ in range(n):
        size = rng.uniform(0.2, 1.2, 3)
        out.append(cs.csg.box(tuple(size)).transformed(cs.math3d.translate(rng.uniform(-0.8, 0.8, 3))))
    return out


def _ray_chain(node_boxes, eye, target, width, height):
    """Longest chain along any pixel's ray (the oracle of the module docstring)."""
    o, d, _ = rc.perspective_rays(eye, target, (0.0, 1.0, 0.0), FOV, width, height)
    o, d = o.reshape(-1, 3), d.reshape(-1, 3)
    enter, leave = [], []
    for lo, hi in node_boxes:
        with np.errstate(divide="ignore", invalid="ignore"):
            t0, t1 = (lo - o) / d, (hi - o) / d
        a = np.minimum(t0, t1).max(axis=1)
        b = np.maximum(t0, t1).min(axis=1)
        hit = b > np.maximum(a, 0)
        enter.append(np.where(hit, a, np.nan))
        leave.append(np.where(hit, b, np.nan))
    enter, leave = np.array(enter).T, np.array(leave).T
    best = 0
    for a, b in zip(enter, leave):
        k = np.flatnonzero(np.isfinite(a))
        if len(k) <= best:
            continue
        order = k[np.argsort(b[k])]
        chain = {}
        for j in order:
            chain[j] = 1 + max((chain[i] for i in chain if a[j] < b[i] < b[j]), default=0)
        best = max(best, max(chain.values()))
    return best


@pytest.mark.parametrize("seed", range(6))
def test_sweep_bounds_cover_the_longest_chain_a_ray_meets(renderer, seed):
    """The lens bound, the coarse bound and the capped bounds are all ≥ the true longest chain."""
    rng = np.random.default_rng(seed)
    cutters = _random_boxes(rng, 9)
    node = cs.csg.difference(cs.csg.box(2.0), *cutters)
    truth = _ray_chain([c.world_bounds for c in cutters], EYE, TARGET, W, H)
    plan, tables = _plan(renderer, node, "scs")
    product = plan.products[0]
    vp = _camera().view_projection(W, H)
    exact, note = scs.sweeps_bound(product.subtracted, tables, vp, product.rect, W, H, plan.rects)
    coarse = scs.coarse_bound(product.subtracted, tables.world_boxes, plan.rects, product.rect)
    scs_visits = scs.SEARCH_VISITS
    try:
        scs.SEARCH_VISITS = 3
        capped, capped_note = scs.sweeps_bound(product.subtracted, tables, vp, product.rect, W, H, plan.rects)
    finally:
        scs.SEARCH_VISITS = scs_visits
    print(f"seed {seed}: ray chain {truth}, lens bound {exact}, capped search {capped}, coarse {coarse}")
    assert note is None and truth <= exact <= coarse
    assert exact <= capped <= coarse
    if capped_note is not None:
        assert "SEARCH_VISITS" in capped_note


def _drilled_block(rng, n):
    cutters = []
    for _ in range(n):
        m = cs.math3d.compose(cs.math3d.translate(rng.uniform(-0.6, 0.6, 3)), cs.math3d.rotate(rng.normal(size=3), rng.uniform(0, 360)))
        cutters.append((cs.csg.sphere(rng.uniform(0.2, 0.45), 24) if rng.uniform() < 0.5 else
                        cs.csg.cylinder(2.4, rng.uniform(0.1, 0.25), segments=20)).transformed(m))
    return cs.csg.difference(cs.csg.box(1.6), *cutters)


@pytest.mark.parametrize("cap", ["LENS_PAIRS", "SEARCH_VISITS"])
def test_a_capped_plan_still_renders_the_exact_solid(renderer, cap, monkeypatch):
    """Each fallback (the coarse bound past LENS_PAIRS, the group size past SEARCH_VISITS) names itself in a
    CsgPlanWarning and draws what manifold3d computes."""
    node = _drilled_block(np.random.default_rng(7), 10)
    monkeypatch.setattr(scs, cap, 0)
    with pytest.warns(CsgPlanWarning, match=cap):
        _check(renderer, node, "scs", f"{cap} capped")


@pytest.mark.parametrize("count", [75, 91])
def test_sampling_a_sequence_longer_than_a_query_set(renderer, count):
    """A sequence of more than 4096 steps (WebGPU's most occlusion queries per set): the second frame of a
    view samples it (scs.sample_sequence); that used to fail creating the query set. With 91 slabs the push
    queries (4052) and the shading draws' (92) together passed 4096: one set must hold both."""
    slabs = [cs.csg.box((1.9, 0.02, 1.9)).transformed(
        cs.math3d.compose(cs.math3d.translate((0.0, -0.35 + 0.7 * k / (count - 1), 0.0)),
                          cs.math3d.rotate((1, 0, 0), 8.0 * (k % 5 - 2))))
        for k in range(count)]
    node = cs.csg.difference(cs.csg.box(1.6), *slabs)
    scene = _scene(node)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CsgPlanWarning)
        first = renderer.render(scene, _camera(), cs.Recipe(csg="scs")).depth.copy()
        plan = next(iter(stage.scene_tables(renderer.gpu, scene, "scs").plans.values()))
        steps = len(plan.products[0].detail["sequence"])
        frame = renderer.render(scene, _camera(), cs.Recipe(csg="scs"))  # the second frame samples
    assert steps > 4096 and plan.sampled and plan.products[0].detail["sampled_steps"] <= steps
    assert np.array_equal(frame.depth, first)
    ref, band = exact_depth(node, EYE, TARGET, FOV, W, H, near=0.5)
    rep = compare(frame.depth, ref, band)
    print(f"{count} slabs: {steps} steps, {plan.products[0].detail['sampled_steps']} kept by sampling, {rep}")
    assert rep["agree"] >= 0.995 and rep["covered"] > 50


@pytest.mark.parametrize("count", [1, 3, 30])
def test_auto_keeps_the_plan_with_fewer_draws(renderer, count):
    node = _drilled_block(np.random.default_rng(count), count)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CsgPlanWarning)
        auto = _plan(renderer, node, "auto")[0].products[0]
        scs_plan = _plan(renderer, node, "scs")[0].products[0]
        gold = _plan(renderer, node, "goldfeather")[0].products[0]
    scs_draws, gold_draws = scs.draws(scs_plan), stage._goldfeather_draws(gold)
    print(f"{count} cutters: auto {auto.algorithm}, scs {scs_draws} draws, goldfeather {gold_draws} draws")
    assert auto.algorithm == ("scs" if scs_draws <= gold_draws else "goldfeather")


def test_an_accumulated_frame_keeps_every_sub_frames_plan(renderer):
    """aa16 plans 17 views (16 jittered sub-frames and the centre): the next frame of the same scene and camera
    finds each of them (a cache of 8 cleared when full re-planned every sub-frame on every frame), and its
    pixels are the first frame's."""
    node = cs.csg.difference(cs.csg.box(1.6), cs.csg.sphere(1.0, 24))
    scene = _scene(node)
    recipe = cs.Recipe(csg="scs", samples=16, color_format="rgba32float")
    first = renderer.render(scene, _camera(), recipe).color.copy()
    plans = dict(stage.scene_tables(renderer.gpu, scene, "scs").plans)
    assert len(plans) == 17
    again = renderer.render(scene, _camera(), recipe).color
    after = stage.scene_tables(renderer.gpu, scene, "scs").plans
    assert all(after.get(key) is plan for key, plan in plans.items())
    assert np.array_equal(again, first)


def test_the_menger_sponge_found_on_the_gpu(renderer, monkeypatch):
    """example024's 219 bars under csg="scs" with the sequence found on the GPU (scs.DISCOVER): no planning cap
    and no warning, a sequence of fewer pushes than solids, the depth bit-identical to the capped plan's (the
    coarse bound's long sequence) and the exact solid's (manifold3d ray cast; at 112×96 the bars' edges leave
    no pixel outside the primitive band, so every pixel is compared)."""
    from chiaroscuro.reference.csg import compare

    monkeypatch.setattr(scs, "DISCOVER", True)
    sponge, eye = _menger(), (4.5, 3.5, 6.0)
    scene, cam = _scene(sponge), _camera(eye)
    with warnings.catch_warnings():
        warnings.simplefilter("error", CsgPlanWarning)
        found = renderer.render(scene, cam, cs.Recipe(csg="scs"))
    product = stage.scene_tables(renderer.gpu, scene, "scs").plans[(cam.view_projection(W, H).tobytes(), W, H, "scs")].products[0]
    pushes = sum(map(len, product.detail["sequence"]))
    monkeypatch.setattr(scs, "DISCOVER", False)
    with pytest.warns(CsgPlanWarning, match="LENS_PAIRS"):
        planned = renderer.render(_scene(sponge), cam, cs.Recipe(csg="scs"))
    ref, band = exact_depth(sponge, eye, TARGET, FOV, W, H, near=0.5)
    rep = compare(found.depth, ref, np.zeros_like(band))
    print(f"menger sponge: {product.detail['sweeps']} rounds, {pushes} pushes kept of 219 solids; {rep}")
    assert product.detail["bound"] is None and "csg scs rounds" in found.passes and pushes < 219
    assert np.array_equal(found.depth_ndc, planned.depth_ndc)
    assert rep["agree"] >= 0.97 and rep["covered"] > 1000


def _cutters_through_a_point(rng, n, spread):
    """Spheres and rotated cylinders near the origin: with a small spread most hold one common point (the CSG
    logo's three cylinders all hold its centre); with a large one few do."""
    out = []
    for _ in range(n):
        m = cs.math3d.compose(cs.math3d.translate(rng.uniform(-spread, spread, 3)),
                              cs.math3d.rotate(rng.normal(size=3), rng.uniform(0, 360)))
        out.append((cs.csg.sphere(rng.uniform(0.3, 0.6), 16) if rng.uniform() < 0.4 else
                    cs.csg.cylinder(rng.uniform(1.0, 2.6), rng.uniform(0.15, 0.5), segments=16)).transformed(m))
    return out


@pytest.mark.parametrize("seed", range(8))
def test_the_shared_point_shortcut_gives_the_lens_searchs_bound(renderer, seed, monkeypatch):
    """scs.SHARED_POINT stops the lens search when as many subtracted solids as the coarse bound hold one point
    on screen; the bound must be what the full search finds (the shortcut only skips work), for views where it
    applies and where it does not."""
    rng = np.random.default_rng(100 + seed)
    node = cs.csg.difference(cs.csg.box(1.8), *_cutters_through_a_point(rng, int(rng.integers(3, 7)), (0.05, 0.4, 0.9)[seed % 3]))
    eye = tuple(rng.uniform(-1, 1, 3) * 0.8 + np.array(EYE))
    plan, tables = _plan(renderer, node, "scs", eye=eye)
    product = plan.products[0]
    vp = _camera(eye).view_projection(W, H)
    args = (product.subtracted, tables, vp, product.rect, W, H, plan.rects)
    calls = []
    footprint = scs._footprint
    monkeypatch.setattr(scs, "_footprint", lambda *a: calls.append(1) or footprint(*a))
    tables.footprints.clear()
    fast = scs.sweeps_bound(*args)
    took_shortcut = not calls
    monkeypatch.setattr(scs, "SHARED_POINT", False)
    tables.footprints.clear()
    full = scs.sweeps_bound(*args)
    coarse = scs.coarse_bound(product.subtracted, tables.world_boxes, plan.rects, product.rect)
    print(f"seed {seed}: shortcut {took_shortcut}, bound {fast[0]} (full search {full[0]}, coarse {coarse})")
    assert fast == full


def test_the_csg_logo_skips_its_lens_search(renderer, monkeypatch):
    """The logo's three cylinders all hold its centre: its plan takes the coarse bound (3) without footprints."""
    logo = cs.demo_scene("csg-logo")
    tables = stage.scene_tables(renderer.gpu, logo, "scs")
    monkeypatch.setattr(scs, "_footprint", lambda *a: pytest.fail("the lens search ran"))
    plan = stage.plan_frame(tables, logo.camera, W, H, "scs")
    assert plan.products[0].detail["sweeps"] == 3


def test_the_lens_hull_holds_the_lens():
    """scs._lens_points' hull must hold the whole lens of two balls (the lens search and the SHARED_POINT shortcut
    rely on it). A small ball whose centre lies beyond the circle's plane (a < 0: near the rim inside a large
    ball) makes the lens as wide as that ball, not the circle (review of 4044bee)."""
    from scipy.spatial import Delaunay

    s1, s2 = np.array([0, 0, 0, 1.0]), np.array([2.05, 0, 0, 3.0])
    p = np.array([0.0, 0.9, 0.0])
    assert np.linalg.norm(p - s1[:3]) <= s1[3] and np.linalg.norm(p - s2[:3]) <= s2[3]  # in both balls
    for a, b in ((s1, s2), (s2, s1)):
        assert Delaunay(scs._lens_points(a, b)).find_simplex(p) >= 0


def test_a_chain_through_a_lens_rim_is_not_undercut():
    """Along the ray at y = 0.65 the base's front is inside the small sphere A (not in box B), A's back inside B
    (whose bounding ball, radius 3 about (2.05, 0, 0), puts A's centre beyond the lens plane), B's back inside the
    small sphere C: the chain A -> B -> C, which the class order B, A, C needs 3 sweeps for. The lens hull missed
    that rim and planned 2: 95.9 % of pixels agreed with the exact Boolean (review of 4044bee)."""
    w, h = 112, 96
    eye, target = (-30.0, 0.65, 0.0), (0.0, 0.65, 0.0)
    fov = float(np.degrees(2 * np.arctan(0.35 / 30.5)))
    t = cs.math3d.translate
    hyz = float(np.sqrt((9 - 1.5 ** 2) / 2))
    b = cs.csg.box((3.0, 2 * hyz, 2 * hyz)).transformed(t((2.05, 0, 0)))
    node = cs.csg.difference(cs.csg.box((4.5, 0.4, 0.4)).transformed(t((2.25, 0.65, 0))), b,
                             cs.csg.sphere(1.0, 48), cs.csg.sphere(0.1, 24).transformed(t((3.55, 0.65, 0))))
    scene = _scene(node)
    camera = cs.Camera.look_at(eye, target, fov_y=fov, near=0.5, far=None)
    r = cs.Renderer(w, h)
    plan = stage.plan_frame(stage.scene_tables(r.gpu, scene, "scs"), camera, w, h, "scs")
    frame = r.render(scene, camera, cs.Recipe(csg="scs", color_format="rgba32float"))
    ref, band = exact_depth(node, eye, target, fov, w, h, near=0.5)
    rep = compare(frame.depth, ref, band)
    assert plan.products[0].detail["sweeps"] == 3 and rep["agree"] >= 0.995, rep
