"""Empty-space skipping of the parallax occlusion search (parallax.wgsl occlusion_carve, detail.py's ceiling
pyramid): it must find exactly what the plain 32-step linear search finds, bit for bit, while reading fewer
heights.

The pyramid is checked against the physics of the read it bounds: a numpy bilinear filter (written here, not
the shader's) at points on a lattice within each level's reach of each cell, and an explicit max over the
texels by index arithmetic.  The frames compare the skipping search with the plain one (SKIP_EMPTY off) on the
bench plane, the POM oracle's scenes and grazing views; a pyramid that is not dilated for the bilinear
footprint and the reach must make that comparison fail, so the comparison can see a wrong skip.  The embree
oracles of test_parallax.py check the plain search itself."""

from __future__ import annotations

import math

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.techniques.surface import detail, parallax, scenes

# --------------------------------------------------------------------------- the pyramid, in numpy


def _bilinear(h, x, y):
    """Bilinear reads of the tiling field h (rows down the image) at texel coordinates (x, y): texel i covers
    [i, i + 1), its centre at i + ½, as a GPU's repeating linear filter."""
    rows, cols = h.shape
    fx, fy = x - 0.5, y - 0.5
    x0, y0 = np.floor(fx).astype(int), np.floor(fy).astype(int)
    ax, ay = fx - x0, fy - y0
    at = lambda yy, xx: h[yy % rows, xx % cols]
    return ((1 - ax) * (1 - ay) * at(y0, x0) + ax * (1 - ay) * at(y0, x0 + 1)
            + (1 - ax) * ay * at(y0 + 1, x0) + ax * ay * at(y0 + 1, x0 + 1))


FIELDS = {"random 37×23": np.random.default_rng(11).random((23, 37)).astype(np.float32),
          "bench 256²": scenes.height_field()}
#: The lattice of points tested per texel (the bench's field is large: coarser there).
LATTICE = {"random 37×23": 8, "bench 256²": 2}


@pytest.mark.parametrize("name", list(FIELDS))
def test_every_ceiling_bounds_the_bilinear_reads_within_its_reach(name):
    """Level l, cell (X, Y) (2^l texels; the last one along an axis takes the remainder): every bilinear read at
    a point within 2^l texels (along u and v) of a point in the cell is at most the cell's ceiling.  Points on
    a lattice of 1/8 texel (1/2 on the bench's field) in the cell, offsets on a lattice of 1/4 of the reach,
    its ends included."""
    h16 = FIELDS[name].astype(np.float16).astype(np.float64)
    rows, cols = h16.shape
    levels = detail.height_ceiling_levels(FIELDS[name])
    assert len(levels) == min(detail.CEILING_LEVELS, max(rows, cols).bit_length())
    for level, ceiling in enumerate(levels):
        s = 1 << level
        assert ceiling.shape == (max(1, rows >> level), max(1, cols >> level))
        ys, xs = np.arange(0, rows, 1 / LATTICE[name]), np.arange(0, cols, 1 / LATTICE[name])
        cy = np.minimum((ys // s).astype(int), ceiling.shape[0] - 1)
        cx = np.minimum((xs // s).astype(int), ceiling.shape[1] - 1)
        bound = ceiling[cy[:, None], cx[None, :]]
        for dy in np.linspace(-s, s, 9):
            for dx in np.linspace(-s, s, 9):
                reads = _bilinear(h16, xs[None, :] + dx, ys[:, None] + dy)
                assert (reads <= bound).all(), (level, dx, dy, float((reads - bound).max()))


def test_ceilings_are_the_max_over_the_footprint_window():
    """Not looser than they must be: each ceiling is the max of the float16 heights whose index lies within
    s + 1 + CEILING_MARGIN of the cell's texels (wrapping), plus CEILING_SLACK, by loops over indices."""
    field = FIELDS["random 37×23"]
    h16 = field.astype(np.float16).astype(np.float32)
    rows, cols = h16.shape
    for level, ceiling in enumerate(detail.height_ceiling_levels(field)):
        s, reach = 1 << level, (1 << level) + 1 + detail.CEILING_MARGIN
        for cy in range(ceiling.shape[0]):
            for cx in range(ceiling.shape[1]):
                y1 = rows if cy == ceiling.shape[0] - 1 else (cy + 1) * s
                x1 = cols if cx == ceiling.shape[1] - 1 else (cx + 1) * s
                window = [h16[y % rows, x % cols] for y in range(cy * s - reach, y1 + reach)
                          for x in range(cx * s - reach, x1 + reach)]
                assert ceiling[cy, cx] == np.float32(max(window) + np.float32(detail.CEILING_SLACK))


@pytest.mark.parametrize("levels", [detail.CEILING_LEVELS, 6])
@pytest.mark.parametrize("shape", [(23, 37), (256, 256), (1, 5), (64, 7), (2, 64), (3, 100)])
def test_the_atlas_holds_every_level_at_its_origin_without_overlap(shape, levels):
    """More levels than the shorter side holds used to overlap (review: a level of floor(H / 2^l) = 0 rows)."""
    levels = detail.height_ceiling_levels(np.random.default_rng(2).random(shape).astype(np.float32), levels)
    atlas = detail.ceiling_atlas(levels)
    owner = np.zeros(atlas.shape, int)
    for level, ceiling in enumerate(levels):
        y, x = detail.ceiling_origin(level, shape)
        assert np.array_equal(atlas[y:y + ceiling.shape[0], x:x + ceiling.shape[1]], ceiling)
        owner[y:y + ceiling.shape[0], x:x + ceiling.shape[1]] += 1
    assert owner.max() == 1


# --------------------------------------------------------------------------- frames: skipping vs the plain search


def _frames(scene, camera, size, skip):
    """(colour, position AOV) of one frame with the search's SKIP_EMPTY set to `skip`."""
    saved = parallax.SKIP_EMPTY
    parallax.SKIP_EMPTY = skip
    try:
        frame = cs.Renderer(*size).render(scene, camera)
        return frame.color.copy(), frame.aov("position").copy(), frame.coverage.copy()
    finally:
        parallax.SKIP_EMPTY = saved


def _differing_pixels(scene, camera, size=(128, 96)):
    plain, skipping = _frames(scene, camera, size, False), _frames(scene, camera, size, True)
    assert np.array_equal(plain[2], skipping[2]) and plain[2].sum() > 0.1 * size[0] * size[1]
    same = [(a == b) | (np.isnan(a) & np.isnan(b)) for a, b in zip(plain[:2], skipping[:2])]  # off the mesh: NaN
    return int((~same[0].all(-1) | ~same[1].all(-1)).sum())


def _bench_plane(size=(256, 192)):
    scene = scenes.bench_plane("parallax")
    return scene, scene.camera, size


def _plane_scene(height, depth=0.15, theta=35.0, azimuth=110.0, orthographic=False, self_shadow=False,
                 min_steps=8, max_steps=32, normal_map=None, distance=1.7):
    """The POM oracle's set-up (test_parallax.py): a unit plane carved `depth`, seen theta° off its normal."""
    scene = cs.Scene(ambient=(0.1, 0.1, 0.1))
    scene.add(cs.Mesh.plane((1.0, 1.0)), cs.Material(diffuse=(0.8, 0.7, 0.6), normal_map=normal_map, surface=cs.Parallax(
        height, depth, min_steps=min_steps, max_steps=max_steps, self_shadow=self_shadow)))
    scene.add_light(cs.DirectionalLight(direction=(-0.6, -0.5, 0.3)))
    th, az = math.radians(theta), math.radians(azimuth)
    eye = (distance * math.sin(th) * math.cos(az), distance * math.cos(th), distance * math.sin(th) * math.sin(az))
    if orthographic:
        camera = cs.Camera.look_at(eye, (0, 0, 0), up=(0, 0, -1), orthographic=True, ortho_height=1.0, near=0.1, far=10.0)
    else:
        camera = cs.Camera.look_at(eye, (0, 0, 0), up=(0, 0, -1), fov_y=36.0, near=0.1, far=10.0)
    return scene, camera


def test_skipping_finds_what_the_plain_search_finds_on_the_bench_plane():
    scene, camera, size = _bench_plane()
    assert _differing_pixels(scene, camera, size) == 0


RANDOM = np.random.default_rng(3).random((32, 32))


@pytest.mark.parametrize("theta, orthographic", [(0.0, False), (30.0, False), (55.0, False), (45.0, True)])
def test_skipping_finds_what_the_plain_search_finds_on_the_oracle_scenes(theta, orthographic):
    assert _differing_pixels(*_plane_scene(RANDOM, theta=theta, orthographic=orthographic)) == 0


@pytest.mark.parametrize("theta", [75.0, 82.0, 87.0])
def test_skipping_finds_what_the_plain_search_finds_at_grazing_angles(theta):
    smooth = scenes.height_field(64)
    assert _differing_pixels(*_plane_scene(smooth, depth=0.05, theta=theta, max_steps=64, distance=0.45)) == 0


def test_skipping_keeps_an_odd_sized_field_with_self_shadow_and_a_normal_map():
    field = np.random.default_rng(9).random((23, 37)) ** 2
    normals = scenes.normal_map_of(field.astype(np.float32), 0.1, 1.0)
    assert _differing_pixels(*_plane_scene(field, depth=0.1, theta=50.0, self_shadow=True, normal_map=normals)) == 0


def _undilated_levels(height, levels=detail.CEILING_LEVELS):
    """A pyramid that is not conservative: each cell's max over its own texels only (no footprint, no reach)."""
    h = height.astype(np.float16).astype(np.float32)
    out = []
    for level in range(detail.ceiling_level_count(h.shape, levels)):
        m = h
        for axis in (0, 1):
            m = detail.block_max(m, 1 << level, axis)
        out.append(m)
    return out


def test_an_undilated_pyramid_makes_the_comparison_fail(monkeypatch):
    """The comparison above can fail: ceilings that bound only their own cell's texels skip past crossings."""
    monkeypatch.setattr(detail, "height_ceiling_levels", _undilated_levels)
    scene = scenes.bench_plane("parallax")
    ground = scene.objects[0]
    # A height array of its own, so no ceiling texture cached for the bench's field is reused.
    ground.material = cs.Material(diffuse=(0.75, 0.6, 0.45), surface=cs.Parallax(
        scenes.height_field().copy(), scenes.DETAIL_DEPTH, min_steps=scenes.POM_STEPS, max_steps=scenes.POM_STEPS))
    assert _differing_pixels(scene, scene.camera, (256, 192)) > 100


def _spike_field(shape, count, seed):
    """Heights of exactly 0 with `count` spikes of 1: the floor hits that expose where a search stops."""
    rng = np.random.default_rng(seed)
    h = np.zeros(shape, np.float32)
    h[rng.integers(0, shape[0], count), rng.integers(0, shape[1], count)] = 1.0
    return h


@pytest.mark.parametrize("max_steps", [64, 256])
def test_skipping_reads_to_the_plain_searchs_last_sample_at_high_step_counts(max_steps):
    """Review finding: the skipping search stopped at sample n where the plain one reads on to 4·ceil(n/4); for
    n with f32(n)·(1/n) < 1 (41, 47, 55, …) a floor of exactly 0 is crossed only after sample n, so the two
    disagreed by an ulp of carve on floor hits (8 pixels here before the fix)."""
    mesh = cs.Mesh.plane((1.0, 1.0))
    r = mesh.render
    tiled = cs.Mesh(r.positions, r.indices.reshape(-1, 3), r.normals, r.uvs * np.array((1.5, 2.5)) + np.array((0.1, -0.2)))
    scene = cs.Scene(ambient=(0.1, 0.1, 0.1))
    scene.add(tiled, cs.Material(diffuse=(0.8, 0.7, 0.6), surface=cs.Parallax(
        _spike_field((40, 24), 3, seed=3), 0.12, min_steps=64, max_steps=max_steps)))
    scene.add_light(cs.DirectionalLight(direction=(-0.6, -0.5, 0.3)))
    th, az = math.radians(62.0), math.radians(110.0)
    eye = (1.9 * math.sin(th) * math.cos(az), 1.9 * math.cos(th), 1.9 * math.sin(th) * math.sin(az))
    camera = cs.Camera.look_at(eye, (0, 0, 0), up=(0, 0, -1), fov_y=40.0, near=0.1, far=10.0)
    assert _differing_pixels(scene, camera) == 0


def _skip_constant(max_steps):
    scene, _ = _plane_scene(RANDOM, min_steps=min(8, max_steps), max_steps=max_steps)
    obj = scene.objects[0]
    fill = parallax.parallax_fill(cs.render.shading.SlotContext(cs.Renderer(8, 8).gpu, None), obj, obj.material.surface)
    return dict(fill.constants)["SKIP_EMPTY"]


def test_skipping_runs_from_its_step_count_and_matches_the_plain_search_there():
    """Materials searching fewer than SKIP_FROM_STEPS steps search without skipping (it costs them more than it
    saves); from there on they skip, and find what the plain search finds at that count too."""
    assert [_skip_constant(n) for n in (4, parallax.SKIP_FROM_STEPS - 1, parallax.SKIP_FROM_STEPS, 32)] == [False, False, True, True]
    n = parallax.SKIP_FROM_STEPS
    for theta in (30.0, 55.0):
        assert _differing_pixels(*_plane_scene(RANDOM, theta=theta, min_steps=n, max_steps=n)) == 0
