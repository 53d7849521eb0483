"""Stencil shadow volumes (z-fail and z-pass) against independent oracles (TECHNIQUES.md §3).

Oracles: embree ray casts from the oracle's own primary hit points (tests/shadows/oracle.py)
for visibility and for the number of convex casters a segment p -> L crosses (= the number
of volumes containing p, what the stencil must count); exact combinatorics for the closedness
of the generated volumes; the P∞ formulas in numpy.  Silhouette bands (1 px around changes of
the oracle's object id) are excluded everywhere, and the visibility comparisons also exclude
1 px around the oracle's own shadow boundaries, as TECHNIQUES.md §0.2 allows.
"""

from collections import Counter

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro import math3d
from chiaroscuro.errors import ChiaroscuroError, InputError
from chiaroscuro.techniques.shadows import volume
from chiaroscuro.techniques.shadows.scenes import box_frame
from oracles import raycast as rc

from .oracle import SURFACE_OFFSET, boundary_band, visibility_raycast

W, H = 160, 120


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def convex_scene():
    """Convex casters whose shadows overlap (counts up to 3), a floating flat card (a sheet caster),
    a mirrored box (two-sided material, so the forward pass draws its outside), a ground plane."""
    scene = cs.Scene(background=(0, 0, 0), ambient=(0.1, 0.1, 0.1))
    grey = cs.Material(diffuse=(0.7, 0.7, 0.7))
    scene.add(cs.Mesh.plane((7, 7), (4, 4), name="ground"), material=grey)
    scene.add(cs.Mesh.icosphere(3, 0.6, name="sphere"), material=grey, transform=math3d.translate((-0.7, 0.8, 0.0)))
    scene.add(cs.Mesh.box((0.7, 0.7, 0.7), name="box"), material=grey,
              transform=math3d.compose(math3d.translate((0.8, 0.5, 0.4)), math3d.rotate((0, 1, 0), 30)))
    scene.add(cs.Mesh.icosphere(2, 0.3, name="small sphere"), material=grey, transform=math3d.translate((0.1, 1.9, 0.3)))
    scene.add(cs.Mesh.plane((0.8, 0.8), name="card"), material=cs.Material(diffuse=(0.7, 0.7, 0.7), two_sided=True),
              transform=math3d.compose(math3d.translate((-0.3, 1.6, 1.1)), math3d.rotate((1, 0, 0), 25)))
    scene.add(cs.Mesh.box((0.5, 0.9, 0.5), name="mirrored box"), material=cs.Material(diffuse=(0.7, 0.7, 0.7), two_sided=True),
              transform=math3d.compose(math3d.translate((-1.7, 0.45, 1.3)), np.diag([-1.0, 1.0, 1.0, 1.0])))
    scene.add_light(cs.PointLight(position=(1.2, 4.5, 2.0)))
    camera = cs.Camera.look_at((0.3, 3.4, 5.6), (0, 0.5, 0), fov_y=50)
    return scene, camera


def oracle_counts(scene, camera, light_index):
    """Per pixel: how many casters the segment from the oracle's hit point (offset along its
    camera-facing normal) to the light crosses; also covered, object ids."""
    visible, covered, points, normals, ids = visibility_raycast(scene, camera, W, H, light_index)
    light = scene.lights[light_index]
    start = points[covered] + SURFACE_OFFSET * normals[covered]
    dirs = np.asarray(light.position) - start
    counts = np.zeros((H, W), np.int64)
    for obj in scene.objects:
        t = rc.cast_meshes([(obj.mesh.to_trimesh(), obj.transform)], start, dirs, require_embree=True)["t"]
        counts[covered] += t < 1.0
    return counts, visible, covered, ids


def agreement(gpu_visible, visible, band):
    ok = (gpu_visible == visible)[~band]
    return ok.mean(), int((~ok).sum())


# -- P∞ and geometry (numpy) -------------------------------------------------------------------

def test_infinite_projection_with_epsilon():
    n, eps = 0.1, volume.EPSILON
    p = math3d.perspective(45.0, 4 / 3, n, None, epsilon=eps)
    for d in (n, 1.0, 37.0, 1e6):
        clip = p @ np.array([0.3, -0.2, -d, 1.0])
        expected = (1 - eps) * (1 - n / d)
        assert abs(clip[2] / clip[3] - expected) < 1e-9, d
    assert (p @ np.array([0, 0, -n, 1.0]))[2] == 0.0  # z(n) = 0
    # A point at infinity lands at 1 − ε in fp32 too, strictly inside the clip volume (z < w).
    p32 = p.astype(np.float32)
    for direction in ([0, 0, -1, 0], [0.4, -0.3, -1, 0], [3, 2, -0.5, 0]):
        clip = p32 @ np.asarray(direction, np.float32)
        z = np.float32(clip[2]) / np.float32(clip[3])
        assert abs(float(z) - (1 - eps)) < 1.2e-7 and z < 1.0 and clip[2] < clip[3]
    # The technique's projection keeps the camera's x, y and w rows (same pixels, jitter included).
    for camera in (cs.Camera.look_at((1, 2, 3), (0, 0, 0)), cs.Camera.look_at((1, 2, 3), (0, 0, 0)).with_jitter(0.3, -0.2)):
        finite = camera.projection(W, H)
        infinite = cs.Camera(view=camera.view, fov_y=camera.fov_y, near=camera.near, far=None,
                             far_epsilon=volume.EPSILON, jitter=camera.jitter).projection(W, H)
        assert np.array_equal(finite[[0, 1, 3]], infinite[[0, 1, 3]])


def closed_meshes():
    return [cs.Mesh.icosphere(2), cs.Mesh.box((1, 2, 0.5)), cs.Mesh.torus(0.6, 0.2, 24, 12),
            cs.Mesh.torus_knot(segments=96, sides=12), box_frame(1.0, 0.2)]


@pytest.mark.parametrize("light_object", [(0.7, 2.5, 1.9, 1.0), (0.3, -1.0, 0.45, 0.0)], ids=["point", "directional"])
def test_generated_volumes_are_closed(light_object):
    light_object = np.asarray(light_object, np.float32)
    meshes = closed_meshes() + [cs.Mesh.plane((2, 1), (3, 2))]  # the last one is a sheet
    for mesh in meshes:
        topology = volume.caster_topology(mesh)
        n = len(topology.positions)
        triangles = volume.shadow_volume_triangles(topology, light_object)
        if light_object[3] == 0:
            # McGuire: every vertex at infinity is the same point; no back cap.
            triangles = np.where(triangles >= n, n, triangles)
            assert not np.any((triangles >= n).all(axis=1))
        directed = Counter()
        for a, b, c in triangles:
            for e in ((a, b), (b, c), (c, a)):
                directed[e] += 1
        edges = volume.silhouette_edges(topology, light_object)
        per_vertex = np.bincount(edges.ravel(), minlength=n)
        # Where silhouette loops touch (a vertex on 4 or 6 silhouette edges) the edge v -> v∞ is used
        # by two (three) side quads, each time with its reverse; everywhere else exactly once.
        pinched = set(np.flatnonzero(per_vertex > 2).tolist()) | set((np.flatnonzero(per_vertex > 2) + n).tolist()) | {n}
        unmatched = [e for e, k in directed.items() if k != directed.get(e[::-1])
                     or (k != 1 and not {int(e[0]), int(e[1])} <= pinched)]
        print(f"{mesh.name}: {len(triangles)} volume triangles, {len(edges)} silhouette edges, "
              f"{len(unmatched)} unmatched directed edges, {int((per_vertex > 2).sum())} pinch vertices")
        assert len(edges) > 0 and not unmatched
        assert np.all(per_vertex % 2 == 0)
        # z-pass draws exactly the sides.
        assert len(volume.shadow_volume_triangles(topology, light_object, zpass=True)) == \
            len(edges) * (1 if light_object[3] == 0 else 2)


# -- GPU against the ray cast ------------------------------------------------------------------

@pytest.mark.parametrize("technique", ["volumes", "volumes-zpass"])
def test_visibility_matches_raycast_on_shadows_scene(renderer, technique):
    scene = cs.demo_scene("shadows")  # holes and self-shadowing; a directional and a point light
    for silhouettes in ("cpu", "gpu", "compute"):
        frame = renderer.render(scene, scene.camera, cs.Recipe(shadows=technique, volume_silhouettes=silhouettes))
        for light in range(len(scene.lights)):
            visible, covered, _, _, ids = visibility_raycast(scene, scene.camera, W, H, light)
            band = boundary_band(ids, 1) | boundary_band(visible, 1)
            gpu = frame.aov("visibility", light=light)
            assert set(np.unique(gpu)) <= {0.0, 1.0}
            score, wrong = agreement(gpu > 0.5, visible, band)
            print(f"{technique} {silhouettes} light {light}: {score:.5f} agree, {wrong} pixels differ, "
                  f"{(~visible[covered]).mean():.3f} of covered pixels shadowed, band {band.mean():.3f}")
            assert score >= 0.995
            assert (~visible[covered & ~band]).any() and visible[covered & ~band].any()


def test_stencil_counts_volumes_containing_each_point(renderer):
    scene, camera = convex_scene()
    counts, visible, covered, ids = oracle_counts(scene, camera, 0)
    band = boundary_band(ids, 1)
    for technique in ("volumes", "volumes-zpass"):
        frame = renderer.render(scene, camera, cs.Recipe(shadows=technique))
        stencil = frame.aov("shadow_volume_count").astype(np.int64)
        ok = (stencil == counts)[covered & ~band]
        print(f"{technique}: stencil = count on {ok.mean():.5f} of covered pixels off silhouettes "
              f"({int((~ok).sum())} differ); counts present {np.bincount(counts[covered]).tolist()}")
        assert ok.mean() >= 0.999
        assert counts[covered].max() >= 2  # overlapping volumes are really counted
        vis_score, _ = agreement(frame.aov("visibility", light=0) > 0.5, visible, band | boundary_band(visible, 1))
        assert vis_score >= 0.995


def test_zpass_and_zfail_identical_with_eye_outside(renderer):
    scene, camera = convex_scene()
    stencils = {}
    for technique in ("volumes", "volumes-zpass"):
        for silhouettes in ("cpu", "gpu", "compute"):
            frame = renderer.render(scene, camera, cs.Recipe(shadows=technique, volume_silhouettes=silhouettes))
            stencils[technique, silhouettes] = frame.aov("shadow_volume_count").copy()
    reference = stencils["volumes", "cpu"]
    for key, stencil in stencils.items():
        differ = int((stencil != reference).sum())
        print(f"{key}: {differ} stencil values differ from z-fail/cpu")
        assert differ == 0


def eye_in_shadow_scene():
    scene = cs.Scene(background=(0, 0, 0))
    scene.add(cs.Mesh.plane((12, 12), (2, 2), name="ground"), material=cs.Material())
    scene.add(cs.Mesh.box((3, 0.2, 3), name="slab"), material=cs.Material(), transform=math3d.translate((0, 2.5, 0)))
    scene.add_light(cs.PointLight(position=(0.2, 6.0, 0.1)))
    # Under the slab, inside its shadow volume, looking out over the ground.
    camera = cs.Camera.look_at((0.3, 1.2, 0.2), (3.0, 0.0, 2.5), fov_y=70)
    return scene, camera


def test_eye_inside_a_volume_zfail_right_zpass_wrong(renderer):
    scene, camera = eye_in_shadow_scene()
    counts, visible, covered, ids = oracle_counts(scene, camera, 0)
    band = boundary_band(ids, 1) | boundary_band(visible, 1)
    assert (~visible[covered]).mean() > 0.1 and visible[covered].mean() > 0.1
    scores = {}
    for technique in ("volumes", "volumes-zpass"):
        for silhouettes in ("cpu", "gpu", "compute"):
            frame = renderer.render(scene, camera, cs.Recipe(shadows=technique, volume_silhouettes=silhouettes))
            score, wrong = agreement(frame.aov("visibility", light=0) > 0.5, visible, band)
            stencil = frame.aov("shadow_volume_count").astype(np.int64)
            off_by_one = ((stencil - counts) % 256 == 255)[covered & ~band].mean()
            scores[technique, silhouettes] = score
            print(f"eye in shadow, {technique} {silhouettes}: visibility agrees on {score:.4f} ({wrong} px differ); "
                  f"stencil = true count − 1 on {off_by_one:.4f}")
            if technique == "volumes":
                assert score >= 0.995
            else:
                # The near plane cuts the volume the eye is in: z-pass misses its entry, every count is one short.
                assert off_by_one >= 0.99 and score < 0.5


def test_cpu_gpu_and_compute_silhouettes_give_identical_stencil(renderer):
    scene = cs.demo_scene("shadows")
    for light in range(len(scene.lights)):
        shadows = tuple("volumes" if i == light else None for i in range(len(scene.lights)))
        out = {}
        for silhouettes in ("cpu", "gpu", "compute"):
            frame = renderer.render(scene, scene.camera, cs.Recipe(shadows=shadows, volume_silhouettes=silhouettes))
            out[silhouettes] = (frame.aov("shadow_volume_count").copy(), frame.aov("visibility", light=light).copy())
        for path in ("gpu", "compute"):
            differ = int((out["cpu"][0] != out[path][0]).sum())
            print(f"light {light}: CPU vs {path} silhouettes, {differ} stencil values differ; "
                  f"counts {np.bincount(out['cpu'][0].ravel()).tolist()}")
            assert differ == 0 and np.array_equal(out["cpu"][1], out[path][1])
        assert out["cpu"][0].max() >= 1


def test_silhouettes_cached_per_light_position(renderer, monkeypatch):
    scene, camera = convex_scene()
    calls = []
    original = volume.shadow_volume_triangles
    monkeypatch.setattr(volume, "shadow_volume_triangles", lambda *a, **k: calls.append(1) or original(*a, **k))
    recipe = cs.Recipe(shadows="volumes")
    renderer.render(scene, camera, recipe)
    first = len(calls)
    renderer.render(scene, camera, recipe)
    renderer.render(scene, cs.Camera.look_at((1, 3, 5), (0, 0.5, 0)), recipe)  # the camera does not matter
    assert first == len(scene.objects) and len(calls) == first
    scene.set_light(0, cs.PointLight(position=(1.0, 4.5, 2.0)))
    renderer.render(scene, camera, recipe)
    assert len(calls) == 2 * first


def test_count_aov_of_a_reused_frame_raises(renderer):
    scene, camera = convex_scene()
    recipe = cs.Recipe(shadows="volumes")
    first = renderer.render(scene, camera, recipe)
    second = renderer.render(scene, camera, recipe)
    expected = second.aov("shadow_volume_count").copy()
    third = renderer.render(scene, camera, recipe)  # both earlier frames alive: takes the first one's targets
    with pytest.raises(ChiaroscuroError, match="shadow_volume_count.*later frame"):
        first.aov("shadow_volume_count")
    assert np.array_equal(third.aov("shadow_volume_count"), expected)
    assert first.aov("visibility", light=0).shape == (H, W)  # the built-in outputs were kept


# -- bad input ---------------------------------------------------------------------------------

def test_open_mesh_is_refused_with_its_open_edge_count(renderer):
    box = cs.Mesh.box()
    open_box = cs.Mesh(box.vertices, box.faces[2:], name="open box")  # one square side missing
    scene = cs.Scene()
    scene.add(open_box, name="lidless")
    scene.add_light(cs.PointLight(position=(0, 3, 0)))
    camera = cs.Camera.look_at((2, 2, 3), (0, 0, 0))
    assert open_box.open_edge_count == 4
    for technique in ("volumes", "volumes-zpass"):
        with pytest.raises(InputError, match=r"shadow volumes .*'lidless' has 4 open edges"):
            renderer.render(scene, camera, cs.Recipe(shadows=technique))
    # Other techniques for that light are unaffected.
    renderer.render(scene, camera, cs.Recipe())


def test_light_inside_a_caster_is_refused(renderer):
    scene = cs.Scene()
    scene.add(cs.Mesh.plane((6, 6)), name="ground")
    scene.add(cs.Mesh.icosphere(2, 0.3), name="bulb", transform=math3d.translate((0.5, 2.0, 0)))
    scene.add_light(cs.DirectionalLight(direction=(0, -1, 0)))
    scene.add_light(cs.PointLight(position=(0.55, 2.05, 0.0)))
    camera = cs.Camera.look_at((0, 3, 5), (0, 0.5, 0))
    renderer.render(scene, camera, cs.Recipe(shadows=("volumes", None)))  # the directional light is fine
    with pytest.raises(InputError, match=r"light 1 .* inside the closed mesh of 'bulb'"):
        renderer.render(scene, camera, cs.Recipe(shadows="volumes"))
    scene.set_light(1, cs.PointLight(position=(0.5, 2.4, 0.0)))  # just outside the bulb: fine
    frame = renderer.render(scene, camera, cs.Recipe(shadows="volumes"))
    assert frame.aov("visibility", light=1).min() == 0.0


def test_orthographic_camera_is_refused(renderer):
    scene, _ = convex_scene()
    camera = cs.Camera(view=math3d.look_at((0, 3, 5), (0, 0.5, 0), (0, 1, 0)), orthographic=True, ortho_height=6)
    with pytest.raises(InputError, match="shadow volumes need a perspective camera"):
        renderer.render(scene, camera, cs.Recipe(shadows="volumes"))


def test_silhouette_bench_builds_the_same_volume_on_every_path():
    # Speed is the bench's business; here only that its measurement runs and compares like with like.
    report = volume.bench_silhouette_extraction(segments=48, sides=8, repeats=2)
    print(report)
    assert report["triangles"] == 48 * 8 * 2 and report["volume_indices"] > 0
    assert all(np.isfinite(report[k]) and report[k] >= 0 for k in ("cpu_ms", "compute_ms"))
