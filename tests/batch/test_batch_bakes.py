"""AO and interval bakes split into ranges (in-process and on a 2-worker LocalCluster) equal the single-process
bake exactly (issue 14)."""

from __future__ import annotations

import random

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro import batch
from chiaroscuro.bake.ambient import AmbientPlan, bake_ambient_occlusion
from chiaroscuro.bake.intervals import IntervalPlan, bake_intervals, load_intervals
from chiaroscuro.bake.cache import read_bake_file
from chiaroscuro.errors import InputError

#: 2048 rays per vertex: embree batches of 512 vertices, so the spheres scene's sphere (2562 vertices) splits in 6.
AO_RAYS = 2048


@pytest.fixture(autouse=True)
def own_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("CHIAROSCURO_CACHE", str(tmp_path / "cache"))


def same_arrays(a: dict, b: dict):
    assert sorted(a) == sorted(b)
    for k in a:
        if k != "meta":
            assert a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k]), k


def test_ambient_ranges_cast_in_any_order_join_into_the_single_process_bake():
    scene = cs.demo_scene("spheres")
    single = bake_ambient_occlusion(scene, AO_RAYS, seed=5, cache=False, progress=False)
    plan = AmbientPlan(cs.demo_scene("spheres"), AO_RAYS, None, 5)
    ranges = plan.ranges(600)
    assert len(ranges) >= 6 and all(start % plan.chunk == 0 for _, start, _ in ranges)
    shuffled = ranges[:]
    random.Random(1).shuffle(shuffled)
    got = {r: plan.cast(*r) for r in shuffled}  # each range on its own, out of order
    results = [tuple(np.concatenate([got[r][i] for r in ranges if r[0] == side]) for i in (0, 1)) for side in range(len(plan.sides))]
    same_arrays(plan.bake(results).file_arrays(), single.file_arrays())
    with pytest.raises(InputError, match="multiple of"):
        plan.cast(0, 1, 10)


def test_distributed_ambient_bake_equals_the_single_process_bake(cluster, tmp_path):
    single = bake_ambient_occlusion(cs.demo_scene("spheres"), AO_RAYS, seed=3, cache=False, progress=False)
    job = {"scene": "spheres", "bake": {"kind": "ambient", "rays": AO_RAYS, "seed": 3}, "vertices_per_task": 512,
           "output": str(tmp_path / "ao")}
    result = batch(job, client=cluster, progress=False)
    assert result.complete and result.total >= 6
    same_arrays(result.bake.file_arrays(), single.file_arrays())
    _, arrays = read_bake_file(tmp_path / "ao" / "ambient.npz")  # the written file holds the same
    same_arrays(arrays, single.file_arrays())
    again = batch(job, client=cluster, progress=False)  # resumed: every range is on disk already
    assert again.done_now == 0 and again.skipped == result.total
    same_arrays(again.bake.file_arrays(), single.file_arrays())


def test_distributed_interval_bake_equals_the_single_process_bake(cluster, tmp_path):
    resolution, steps = 40, 2048  # batches of 512 texels: each receiver's ~1600 texels split in up to 4
    single = bake_intervals(cs.demo_scene("sundial"), resolution, steps, cache=False, progress=False)
    job = {"scene": "sundial", "bake": {"kind": "intervals", "resolution": resolution, "steps": steps},
           "texels_per_task": 512, "output": str(tmp_path / "iv")}
    result = batch(job, client=cluster, progress=False)
    assert result.total > len(single.objects), "receivers were split into several ranges"
    same_arrays(result.bake.file_arrays(), single.file_arrays())
    assert result.bake.dropped_intervals == single.dropped_intervals
    loaded = load_intervals(tmp_path / "iv" / "intervals.npz")
    same_arrays(loaded.file_arrays(), single.file_arrays())
    plan = IntervalPlan(cs.demo_scene("sundial"), resolution, steps)
    with pytest.raises(InputError, match="multiple of"):
        plan.cast(0, 3, 9)
