"""Occlusion interval maps (shadows="intervals", TECHNIQUES.md §4): the bake against analytic and
ray-cast references, the GPU formula against the CPU formula, the disk cache, bad inputs, the CLI.

Oracles written here, independently of chiaroscuro/bake/intervals.py:
- the sun's path to_sun(t) = cos(πt)·east + sin(πt)·noon (the documented definition), in numpy;
- the lecture's V(t) = Σ max(0, min(t+dt/2, F_i) − max(t−dt/2, R_i)) / dt in float64, on the
  window's ends as the shader's float32 uniforms hold them;
- visible runs of the sun from an analytic sphere intersection per (texel, step);
- the mean of 256 directional ray casts (trimesh + embree) from the GPU's own surface points.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import chiaroscuro as cs
from chiaroscuro.bake import IntervalBake, SunPath, bake_intervals, load_intervals, use_intervals
from chiaroscuro.bake import intervals as bake_module
from chiaroscuro.cli import main
from shadows.oracle import sun_direction
from oracles import raycast as rc


@pytest.fixture(autouse=True)
def cache(tmp_path_factory, monkeypatch):
    """Every test bakes into its own empty cache folder."""
    folder = tmp_path_factory.mktemp("cache")
    monkeypatch.setenv("CHIAROSCURO_CACHE", str(folder))
    return folder


def oracle_to_sun(elevation, azimuth, t):
    """Unit vectors towards the sun, from the documented path definition (numpy only)."""
    return sun_direction(elevation, azimuth, t)


def oracle_visibility(rise, fall, t, dt):
    """The lecture's formula in float64 on the shader's float32 window ends."""
    start, end = float(np.float32(t - dt / 2)), float(np.float32(t + dt / 2))
    overlap = np.maximum(0.0, np.minimum(fall.astype(np.float64), end) - np.maximum(rise.astype(np.float64), start))
    return overlap.sum(-1) / (end - start)


def oracle_runs(visible):
    """Visible runs per row of an N×S bool array as lists of (start, end) sample indices (end exclusive)."""
    out = []
    for row in visible:
        runs, k = [], 0
        while k < len(row):
            if row[k]:
                j = k
                while j < len(row) and row[j]:
                    j += 1
                runs.append((k, j))
                k = j
            else:
                k += 1
        out.append(runs)
    return out


def test_sun_path_follows_its_definition():
    path = SunPath(elevation=35.0, azimuth=70.0)
    t = np.linspace(0, 1, 11)
    err = np.abs(path.to_sun(t) - oracle_to_sun(35.0, 70.0, t)).max()
    print(f"path vs definition: max error {err:.1e}")
    assert err < 1e-12
    assert np.allclose(path.direction(0.5), -oracle_to_sun(35.0, 70.0, 0.5))
    assert abs(path.to_sun(0.5)[1] - np.sin(np.radians(35.0))) < 1e-12  # elevation at noon
    assert abs(path.to_sun(0.0)[1]) < 1e-12 and abs(path.to_sun(1.0)[1]) < 1e-12  # horizon at t = 0 and 1
    assert SunPath.dt_for_degrees(0.53) == pytest.approx(0.53 / 180)


def test_runs_keep_the_four_longest():
    steps = 64
    vis = np.zeros((3, steps), bool)
    # Row 0: six runs of lengths 1, 5, 2, 7, 3, 4 -> keeps 5, 7, 3, 4 (the shortest two dropped), by start.
    spans = [(0, 1), (3, 8), (10, 12), (14, 21), (30, 33), (40, 44)]
    for a, b in spans:
        vis[0, a:b] = True
    vis[1, :] = True  # one run over the whole path
    rise, fall, dropped = bake_module.visible_runs(vis)
    assert dropped == 2
    kept = [(3, 8), (14, 21), (30, 33), (40, 44)]
    assert np.array_equal(rise[0] * steps, [a for a, _ in kept]) and np.array_equal(fall[0] * steps, [b for _, b in kept])
    assert (rise[1, 0], fall[1, 0]) == (0.0, 1.0) and not fall[1, 1:].any()
    assert not rise[2].any() and not fall[2].any()  # never visible: V = 0 everywhere


def flat_plane_scene(size=2.0):
    scene = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    scene.add(cs.Mesh.plane((size, size), name="ground"), material=cs.Material(diffuse=(0.5, 0.5, 0.5)))
    scene.add_light(cs.DirectionalLight(direction=(0, -1, 0)))
    scene.sun_path = SunPath(elevation=60.0, light=0)
    return scene


def random_intervals(rng, n_texels):
    """Up to four disjoint intervals per texel, endpoints on a 1/1024 grid (exact in float16)."""
    rise = np.zeros((n_texels, 4))
    fall = np.zeros((n_texels, 4))
    for i in range(n_texels):
        k = rng.integers(0, 5)
        ends = np.sort(rng.choice(1025, 2 * k, replace=False)) / 1024
        rise[i, :k], fall[i, :k] = ends[0::2], ends[1::2]
    return rise, fall


def test_gpu_formula_equals_cpu_formula():
    """GPU V(t) on a flat plane (known uv mapping) equals the CPU formula on the same texture within 1e-5."""
    n = 16
    rng = np.random.default_rng(3)
    rise, fall = random_intervals(rng, n * n)
    rise[0], fall[0] = (0, 0, 0, 0), (1, 0, 0, 0)  # lit all day
    rise[1], fall[1] = (0.5, 0.7, 0, 0), (0.5 + 2 / 1024, 0.7 + 3 / 1024, 0, 0)  # short intervals inside wide windows
    rise, fall = rise.reshape(n, n, 4).astype(np.float16), fall.reshape(n, n, 4).astype(np.float16)
    scene = flat_plane_scene()
    use_intervals(scene, IntervalBake.from_arrays(scene, scene.sun_path, {0: (rise, fall)}))
    cam = cs.Camera.look_at((0, 5, 0), (0, 0, 0), up=(0, 0, -1), orthographic=True, ortho_height=2.0, near=1, far=10)
    renderer = cs.Renderer(128, 128)
    inner = fall[(fall > 0.05) & (fall < 0.95)]
    endpoint = float(inner[0])  # a window of width → 0 straddling a real endpoint
    sweep = [(0.5, 0.3), (0.25, 0.1), (0.8, 0.05), (0.5, 0.02), (0.1, 0.2), (0.0, 0.05), (1.0, 0.1),
             (0.37, 1e-3), (0.61, 1e-4), (endpoint + 0.25e-5, 1e-5), (endpoint - 0.4e-6, 1e-6)]
    worst, inside_cases, partial = 0.0, 0, 0
    for t, dt in sweep:
        frame = renderer.render(scene, cam, cs.Recipe(shadows="intervals", sun_time=t, sun_angular_size=dt))
        gpu = frame.aov("visibility", light=0)
        pos = frame.aov("position")
        u, v = pos[..., 0] / 2 + 0.5, 0.5 - pos[..., 2] / 2  # Mesh.plane: x = (u − ½)·size, z = (½ − v)·size
        col, row = u * n, (1 - v) * n
        frac = np.minimum(np.abs(col - np.round(col)), np.abs(row - np.round(row)))
        ok = np.isfinite(col) & (frac > 0.02)  # pixel centres clearly inside one texel
        c = np.clip(col.astype(int), 0, n - 1)[ok]
        r = np.clip(row.astype(int), 0, n - 1)[ok]
        cpu = oracle_visibility(rise[r, c], fall[r, c], t, dt)
        err = np.abs(gpu[ok] - np.minimum(cpu, 1.0)).max()
        worst = max(worst, err)
        start, end = t - dt / 2, t + dt / 2
        inside_cases += int(np.count_nonzero((rise[r, c] > start) & (fall[r, c] < end) & (fall[r, c] > rise[r, c])))
        partial += int(np.count_nonzero((cpu > 1e-3) & (cpu < 1 - 1e-3)))
        print(f"t={t:.6f} dt={dt:.0e}: {ok.sum()} px, max |GPU − CPU| = {err:.2e}, V in [{gpu[ok].min():.3f}, {gpu[ok].max():.3f}]")
    print(f"worst {worst:.2e}; pixels with an interval inside the window: {inside_cases}; with partial V: {partial}")
    assert worst < 1e-5
    assert inside_cases > 0 and partial > 100  # the sweep really exercised the formula


def sphere_over_plane(radius=0.5, height=0.9):
    scene = cs.Scene()
    scene.add(cs.Mesh.plane((4, 4), name="ground"))
    scene.add(cs.Mesh.icosphere(5, radius, name="ball"), transform=cs.math3d.translate((0, height, 0)))
    scene.add_light(cs.DirectionalLight(direction=(0, -1, 0)))
    scene.sun_path = SunPath(elevation=60.0, azimuth=0.0, light=0)
    return scene


def test_bake_endpoints_match_an_analytic_sphere():
    """Ground texels under a sphere: the baked intervals equal the runs of an exact ray–sphere test per step."""
    radius, height, res, steps = 0.5, 0.9, 64, 256
    scene = sphere_over_plane(radius, height)
    bake = bake_intervals(scene, res, steps, receivers=["ground"])
    ground = bake.for_object(0)
    assert bake.for_object(1) is None and bake.dropped_intervals == 0
    # Texel centres on the plane from Mesh.plane's uv mapping (not from the bake's rasteriser).
    c, r = np.meshgrid(np.arange(res), np.arange(res))
    u, v = (c + 0.5) / res, 1 - (r + 0.5) / res
    points = np.stack([(u - 0.5) * 4, np.zeros_like(u), (0.5 - v) * 4], -1).reshape(-1, 1, 3)
    t = (np.arange(steps) + 0.5) / steps
    dirs = np.broadcast_to(oracle_to_sun(60.0, 0.0, t), (res * res, steps, 3))
    hit = np.isfinite(rc.ray_sphere(np.broadcast_to(points, dirs.shape), dirs, (0, height, 0), radius))
    runs = oracle_runs(~hit)
    rise = ground.rise.reshape(-1, 4).astype(np.float64) * steps
    fall = ground.fall.reshape(-1, 4).astype(np.float64) * steps
    exact, within_one, shadowed = 0, 0, 0
    for i, texel_runs in enumerate(runs):
        expected_r = np.zeros(4)
        expected_f = np.zeros(4)
        for k, (a, b) in enumerate(texel_runs[:4]):
            expected_r[k], expected_f[k] = a, b
        d = max(np.abs(rise[i] - expected_r).max(), np.abs(fall[i] - expected_f).max())
        if len(texel_runs) != 1 or texel_runs[0] != (0, steps):
            shadowed += 1
            exact += d == 0
        within_one += d <= 1
    n = len(runs)
    print(f"{shadowed} of {n} texels see the sphere pass; their endpoints are exact on {exact / shadowed:.2%} "
          f"(the mesh is an inscribed icosphere); all texels within one step: {within_one / n:.2%}")
    assert shadowed > 500
    # TECHNIQUES.md §4: endpoints agree within one step Δt.
    assert within_one == n and exact / shadowed >= 0.9

    # Objects without a bake count as lit: the sphere's own pixels see the sun fully.
    cam = cs.Camera.look_at((0, 2.5, 3.5), (0, 0.4, 0))
    frame = cs.Renderer(96, 72).render(scene, cam, cs.Recipe(shadows="intervals", sun_time=0.5))
    ids, vis = frame.aov("object_id"), frame.aov("visibility", light=0)
    assert (ids == 1).sum() > 200 and np.all(vis[ids == 1] == 1.0)
    assert (vis[ids == 0] < 0.5).sum() > 50  # and the ground does get the sphere's shadow


def caster_scene():
    scene = cs.Scene(background=(0, 0, 0))
    scene.add(cs.Mesh.plane((6, 6), name="ground"))
    scene.add(cs.Mesh.box((0.8, 1.6, 0.5), name="block"), transform=cs.math3d.translate((-0.6, 0.8, 0.2)))
    scene.add(cs.Mesh.torus(0.55, 0.12, 48, 16, name="ring"),
              transform=cs.math3d.compose(cs.math3d.translate((1.0, 0.7, -0.4)), cs.math3d.rotate((1, 0, 0), 75)))
    scene.add_light(cs.DirectionalLight(direction=(0, -1, 0)))
    scene.sun_path = SunPath(elevation=55.0, azimuth=30.0, light=0)
    return scene


def test_soft_visibility_matches_the_mean_of_256_ray_casts():
    """GPU V(t) against the mean of 256 directional ray casts over [t − dt/2, t + dt/2]: mean |Δ| < 0.02."""
    scene = caster_scene()
    bake = bake_intervals(scene, 128, 256)
    print(f"bake: {bake.rays_cast:,} rays in {bake.seconds:.2f} s = {bake.rays_per_second / 1e6:.1f} M rays/s")
    combined = trimesh.util.concatenate([o.mesh.to_trimesh().apply_transform(o.transform) for o in scene.objects])
    from trimesh.ray.ray_pyembree import RayMeshIntersector

    caster = RayMeshIntersector(combined)
    cam = cs.Camera.look_at((-3, 4, -4), (0, 0.3, 0))
    renderer = cs.Renderer(96, 72)
    for t, dt in ((0.35, 0.05), (0.72, 0.02)):
        frame = renderer.render(scene, cam, cs.Recipe(shadows="intervals", sun_time=t, sun_angular_size=dt))
        gpu = frame.aov("visibility", light=0)
        pos, nrm = frame.aov("position"), frame.aov("normal")
        covered = np.isfinite(pos[..., 0])
        p, n = pos[covered], nrm[covered]
        ts = t - dt / 2 + (np.arange(256) + 0.5) / 256 * dt
        dirs = oracle_to_sun(55.0, 30.0, ts)
        origins = np.repeat(p + 1e-3 * n, 256, axis=0)
        hit = caster.intersects_any(origins, np.tile(dirs, (len(p), 1))).reshape(len(p), 256)
        reference = 1.0 - hit.mean(axis=1)
        delta = np.abs(gpu[covered] - reference)
        penumbra = np.count_nonzero((gpu[covered] > 0.05) & (gpu[covered] < 0.95))
        shadowed = np.count_nonzero(reference < 0.5)
        print(f"t={t} dt={dt}: {covered.sum()} px, mean |Δ| = {delta.mean():.4f}, 95th pct {np.percentile(delta, 95):.3f}, "
              f"{shadowed} px in shadow, {penumbra} px in penumbra")
        assert shadowed > 200 and penumbra > 20  # shadows, and soft ones
        assert delta.mean() < 0.02


def test_bake_cache_hit_and_invalidation(cache, monkeypatch):
    from chiaroscuro.techniques.shadows import intervals as technique

    monkeypatch.setattr(technique, "DEFAULT_RESOLUTION", 16)  # what a render bakes when nothing is attached
    monkeypatch.setattr(technique, "DEFAULT_STEPS", 32)
    scene = caster_scene()
    first = bake_intervals(scene, 16, 32)
    assert not first.from_cache and first.rays_cast > 0
    files = list((cache / "intervals").glob("*.npz"))
    assert len(files) == 1
    again = bake_intervals(caster_scene(), 16, 32)  # a new scene with the same content
    assert again.from_cache and again.rays_cast == 0 and again.key == first.key
    for a, b in zip(first.objects, again.objects):
        assert np.array_equal(a.rise, b.rise) and np.array_equal(a.fall, b.fall)
    # A render uses the attached bake; with none attached it loads the cached one instead of casting rays.
    fresh = caster_scene()
    cs.Renderer(32, 24).render(fresh, cs.Camera.look_at((3, 3, 4), (0, 0, 0)), cs.Recipe(shadows="intervals"))
    used = bake_module.attached_intervals(fresh)
    assert used.from_cache and used.rays_cast == 0 and used.key == first.key
    # Moving a caster, changing a mesh or the path invalidates the entry.
    scene.objects[1].transform = cs.math3d.translate((-0.5, 0.8, 0.2))
    moved = bake_intervals(scene, 16, 32)
    assert not moved.from_cache and moved.rays_cast > 0 and moved.key != first.key
    other = caster_scene()
    other.sun_path = SunPath(elevation=40.0, azimuth=30.0)
    assert not bake_intervals(other, 16, 32).from_cache
    assert len(list((cache / "intervals").glob("*.npz"))) == 3
    # The render re-bakes when the geometry changed after the attached bake.
    scene.objects[1].transform = cs.math3d.translate((-0.4, 0.8, 0.2))
    cs.Renderer(32, 24).render(scene, cs.Camera.look_at((3, 3, 4), (0, 0, 0)), cs.Recipe(shadows="intervals"))
    assert bake_module.attached_intervals(scene).key not in (first.key, moved.key)


def test_overlapping_uvs_are_laid_out_again():
    """Mesh.box reuses the unit square on all six sides: the bake packs them apart, and every side is shadowed right."""
    box = cs.Mesh.box((1, 2, 1))
    uvs, repacked = bake_module.bake_layout(box, 64)
    assert repacked and uvs.min() >= 0 and uvs.max() <= 1
    tri, _, overlap = bake_module.rasterise_uvs(uvs[box.render.indices.astype(int)], 64)
    assert overlap == 0 and (tri >= 0).sum() > 0.3 * 64 * 64
    plane_uvs, plane_repacked = bake_module.bake_layout(cs.Mesh.plane((2, 2)), 64)
    assert not plane_repacked and np.array_equal(plane_uvs, cs.Mesh.plane((2, 2)).render.uvs)


def test_bad_inputs_have_clear_errors():
    scene = sphere_over_plane()
    with pytest.raises(cs.InputError, match="'ball' has no texture coordinates"):
        bake_intervals(scene, 16, 16)
    with pytest.raises(cs.InputError, match="'ball' has no texture coordinates"):
        bake_intervals(scene, 16, 16, receivers=["ground", "ball"])
    with pytest.raises(cs.InputError, match=r"resolution .* from 1 to 8192, got 0"):
        bake_intervals(scene, 0, receivers=["ground"])
    with pytest.raises(cs.InputError, match=r"steps .* from 2 to 4096, got 1"):
        bake_intervals(scene, 16, 1, receivers=["ground"])
    with pytest.raises(cs.InputError, match="no object named 'floor'"):
        bake_intervals(scene, 16, 16, receivers=["floor"])
    for dt in (0.0, -0.01):
        with pytest.raises(cs.InputError, match=r"sun_angular_size must be in \(0, 1\]"):
            cs.Recipe(sun_angular_size=dt)
    for t in (-0.1, 1.5):
        with pytest.raises(cs.InputError, match=r"sun_time must be in \[0, 1\]"):
            cs.Recipe(sun_time=t)
    with pytest.raises(cs.InputError, match=r"elevation must be in \(0, 90\]"):
        SunPath(elevation=0.0)
    no_path = cs.Scene()
    no_path.add(cs.Mesh.plane((1, 1)))
    no_path.add_light(cs.DirectionalLight())
    with pytest.raises(cs.InputError, match="scene.sun_path = SunPath"):
        bake_intervals(no_path, 8, 8)
    cam = cs.Camera.look_at((0, 2, 3), (0, 0, 0))
    with pytest.raises(cs.InputError, match="scene.sun_path = SunPath"):
        cs.Renderer(16, 16).render(no_path, cam, cs.Recipe(shadows="intervals"))
    point = flat_plane_scene()
    point.set_light(0, cs.PointLight(position=(0, 3, 0)))
    with pytest.raises(cs.InputError, match="must be the index of a DirectionalLight"):
        cs.Renderer(16, 16).render(point, cam, cs.Recipe(shadows="intervals"))
    two = flat_plane_scene()
    two.add_light(cs.PointLight(position=(0, 3, 0)))
    with pytest.raises(cs.InputError, match="shadow only the sun path's light 0; give light 1 another technique"):
        cs.Renderer(16, 16).render(two, cam, cs.Recipe(shadows="intervals"))
    baked = bake_intervals(caster_scene(), 8, 8)
    with pytest.raises(cs.InputError, match="baked for other geometry"):
        moved = caster_scene()
        moved.objects[2].transform = cs.math3d.translate((0, 2, 0))
        use_intervals(moved, baked)


def test_the_technique_sets_the_sun_from_the_path():
    scene = flat_plane_scene()
    cs.Renderer(16, 16).render(scene, cs.Camera.look_at((0, 2, 3), (0, 0, 0)), cs.Recipe(shadows="intervals", sun_time=0.2))
    assert np.allclose(scene.lights[0].direction, -oracle_to_sun(60.0, 0.0, 0.2))


def run_cli(capsys, *argv):
    rc_ = main(list(argv))
    out, err = capsys.readouterr()
    return rc_, out, err


def test_cli_bake_writes_a_loadable_file(tmp_path, capsys):
    out = tmp_path / "sundial.npz"
    code, stdout, _ = run_cli(capsys, "bake", "intervals", "sundial", "-o", str(out), "--resolution", "16", "--steps", "16")
    assert code == 0 and out.is_file() and "rays/s" in stdout
    bake = load_intervals(out)
    scene = cs.demo_scene("sundial")
    assert len(bake.objects) == len(scene.objects) and bake.resolution == 16 and bake.steps == 16
    use_intervals(scene, bake)  # the file matches the demo's content
    code, stdout, _ = run_cli(capsys, "bake", "intervals", "sundial", "-o", str(out), "--resolution", "16", "--steps", "16")
    assert code == 0 and "from the cache" in stdout


@pytest.mark.parametrize("argv, message", [
    (["bake", "intervals", "sundial", "--resolution", "0"], "resolution"),
    (["bake", "intervals", "spheres"], "'sphere' has no texture coordinates"),
    (["bake", "intervals", "sundial", "--elevation", "-5"], "elevation must be in"),
    (["bake", "intervals", "no-such-scene"], "unknown scene"),
    (["bake", "volumes", "sundial"], "invalid choice"),
])
def test_cli_bake_errors_exit_2_without_output(tmp_path, capsys, argv, message):
    out = tmp_path / "out.npz"
    code, stdout, err = run_cli(capsys, *argv, "-o", str(out))
    assert code == 2 and message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())
    code, _, err = run_cli(capsys, "bake", "intervals", "sundial", "-o", str(tmp_path / "out.png"))
    assert code == 2 and ".npz" in err and not list(tmp_path.iterdir())
