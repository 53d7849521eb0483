"""Ambient occlusion bake (TECHNIQUES.md §5) against analytic oracles (cosine weighting)."""

import math

import numpy as np
import pytest

import chiaroscuro as cs

from chiaroscuro import math3d
from chiaroscuro.bake.ambient import bake_ambient_occlusion, cosine_directions
from chiaroscuro.errors import InputError
from chiaroscuro.scene.mesh import Mesh
from chiaroscuro.scene.scene import Scene

N = 4096
E = 1e-3


def _receiver():
    """A tiny upward-facing triangle at the origin: its three vertices are the test points."""
    return Mesh.from_arrays([(-E, 0, E), (E, 0, E), (0, 0, -E)], [(0, 1, 2)], name="probe")


def _disk(radius, segments=256):
    a = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    v = np.concatenate([[(0, 0, 0)], np.stack([radius * np.cos(a), np.zeros_like(a), radius * np.sin(a)], 1)])
    f = [(0, 1 + (k + 1) % segments, 1 + k) for k in range(segments)]
    return Mesh.from_arrays(v, f, name="disk")


def _probe_result(occluder, transform, **kw):
    scene = Scene()
    scene.add(_receiver())
    scene.add(occluder, transform=transform)
    bake = bake_ambient_occlusion(scene, rays=N, **kw)
    probe = bake.objects[0]
    np.testing.assert_allclose(np.asarray(_receiver().render.normals)[:, 1], 1.0, atol=1e-6)
    return probe


def _check_mc(values, expected, what):
    sigma = math.sqrt(expected * (1 - expected) / N)
    err = np.abs(values - expected)
    print(f"{what}: A = {np.round(values, 5)} vs analytic {expected:.5f}, max |dA| = {err.max():.4f} (4 sigma = {4 * sigma:.4f})")
    assert np.all(err < 4 * sigma)


def test_cosine_directions_are_cosine_distributed():
    d = cosine_directions(np.random.default_rng(1), 1, 200000)[0]
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-12)
    # E[cos] = 2/3 and E[cos^2] = 1/2 for pdf cos/pi
    print("E[cos], E[cos^2] =", d[:, 2].mean(), (d[:, 2] ** 2).mean())
    assert abs(d[:, 2].mean() - 2 / 3) < 4e-3 and abs((d[:, 2] ** 2).mean() - 0.5) < 4e-3


def test_disk_oracle():
    R, h = 1.0, 0.7
    probe = _probe_result(_disk(R), math3d.translate((0, h, 0)))
    _check_mc(probe.accessibility, h * h / (h * h + R * R), "disk R=1 h=0.7")
    # symmetric occluder: the bent normal stays along N
    assert np.all(probe.bent_normals[:, 1] > math.cos(math.radians(5)))


def _F(a, b, c):
    A, B = a / c, b / c
    return (A / math.sqrt(1 + A * A) * math.atan(B / math.sqrt(1 + A * A))
            + B / math.sqrt(1 + B * B) * math.atan(A / math.sqrt(1 + B * B))) / (2 * math.pi)


def test_square_oracle():
    a, h = 0.5, 0.7
    expected = 1 - 4 * _F(a, a, h)
    assert abs(expected - 0.61035) < 1e-5
    probe = _probe_result(Mesh.plane((2 * a, 2 * a)), math3d.translate((0, h, 0)))
    _check_mc(probe.accessibility, expected, "square a=0.5 h=0.7")


def test_max_distance_ignores_far_occluders():
    probe = _probe_result(Mesh.plane((1, 1)), math3d.translate((0, 0.7, 0)), max_distance=0.5)
    print("square beyond max_distance: A =", probe.accessibility)
    assert np.all(probe.accessibility == 1.0)


def test_infinite_wall_oracle():
    wall = Mesh.plane((800, 800))  # a plane in x-z, turned to stand at x = 1 facing -x
    probe = _probe_result(wall, math3d.compose(math3d.translate((1, 0, 0)), math3d.rotate((0, 0, 1), 90)))
    _check_mc(probe.accessibility, 0.5, "floor beside an infinite wall")
    b = probe.bent_normals.astype(np.float64)
    tilt = np.degrees(np.arctan2(-b[:, 0], b[:, 1]))  # towards -x = away from the wall
    expected = math.degrees(math.atan(2 / math.pi))
    print(f"bent-normal tilt away from the wall: {np.round(tilt, 2)} deg vs {expected:.2f}")
    assert np.all(np.abs(tilt - expected) < 2.0)
    assert np.all(np.abs(b[:, 2]) < 0.05)


def test_closed_box_and_lone_plane():
    scene = Scene()
    scene.add(_receiver())
    scene.add(Mesh.box((2, 2, 2)))
    bake = bake_ambient_occlusion(scene, rays=512)
    print("inside a closed box: A =", bake.objects[0].accessibility)
    assert np.all(bake.objects[0].accessibility == 0.0)
    np.testing.assert_allclose(bake.objects[0].bent_normals[:, 1], 1.0, atol=1e-6)  # no open ray: keeps N

    lone = Scene()
    lone.add(Mesh.plane((3, 2), (4, 3)), transform=math3d.rotate((1, 0, 0), 30))
    bake = bake_ambient_occlusion(lone, rays=512)
    print("lone plane: A min =", bake.objects[0].accessibility.min())
    assert np.all(bake.objects[0].accessibility == 1.0) and np.all(bake.objects[0].back_accessibility == 1.0)
    # an open plane is seen from both sides: baked about N and about -N
    assert bake.rays_cast == 2 * 512 * len(bake.objects[0].accessibility) and bake.rays_per_second > 0


def test_cached_on_scene_version():
    scene = Scene()
    scene.add(_receiver())
    first = bake_ambient_occlusion(scene, rays=64)
    assert bake_ambient_occlusion(scene, rays=64) is first
    assert bake_ambient_occlusion(scene, rays=32) is not first
    scene.add(Mesh.box((2, 2, 2)))
    again = bake_ambient_occlusion(scene, rays=64)
    assert again is not first and np.all(again.objects[0].accessibility == 0.0)


@pytest.mark.parametrize("kw, match", [
    ({"rays": 0}, "number of ambient-occlusion rays"),
    ({"rays": -3}, "number of ambient-occlusion rays"),
    ({"rays": 2.5}, "number of ambient-occlusion rays"),
    ({"max_distance": -1.0}, "max_distance must be a positive"),
    ({"max_distance": 0}, "max_distance must be a positive"),
    ({"seed": -1}, "seed must be"),
])
def test_bad_inputs(kw, match):
    scene = Scene()
    scene.add(_receiver())
    with pytest.raises(InputError, match=match):
        bake_ambient_occlusion(scene, **kw)


def test_not_a_scene_or_empty():
    with pytest.raises(InputError, match="needs a chiaroscuro Scene"):
        bake_ambient_occlusion("scene")
    with pytest.raises(InputError, match="no objects"):
        bake_ambient_occlusion(Scene())


# -- the run-time half: Recipe(ambient_occlusion=True) ------------------------------------------------------

def _occluded_plane_scene():
    scene = cs.Scene(background=(0, 0, 0), ambient=(0.5, 0.5, 0.5))
    scene.add(cs.Mesh.plane((2, 2), (4, 4), name="floor"),
              material=cs.Material(diffuse=(0, 0, 0), ambient=(0.8, 0.6, 0.4)))
    # A wall along x = 1 occludes the floor near it.
    scene.add(cs.Mesh.box((0.2, 2, 2), name="wall"), material=cs.Material(diffuse=(0, 0, 0), ambient=(0, 0, 0)),
              transform=cs.math3d.translate((1.1, 1, 0)))
    return scene


def test_gpu_ambient_term_is_the_interpolated_baked_accessibility():
    from chiaroscuro.bake.ambient import bake_ambient_occlusion

    scene = _occluded_plane_scene()
    w = h = 96
    cam = cs.Camera.look_at((0, 5, 0), (0, 0, 0), up=(0, 0, -1), orthographic=True, ortho_height=2.0, near=1, far=10)
    frame = cs.Renderer(w, h).render(scene, cam, cs.Recipe(ambient_occlusion=True, color_format="rgba32float"))
    bake = bake_ambient_occlusion(scene)
    floor = scene.objects[0]
    acc = next(o for o in bake.objects if o.index == 0).accessibility.astype(np.float64)
    assert acc.min() < 0.8 < acc.max()  # the wall really occludes part of the floor
    r = floor.mesh.render
    xz = np.asarray(r.positions, np.float64)[:, [0, 2]]
    # Pixel centres of the top view: x to the right, z downwards (up = −z).
    px = (np.arange(w) + 0.5) / w * 2 - 1
    X, Z = np.meshgrid(px, px)
    points = np.stack([X.ravel(), Z.ravel()], 1)
    expected = np.full(len(points), np.nan)
    for tri in np.asarray(r.indices).reshape(-1, 3):
        a, b, c = xz[tri]
        m = np.array([[b[0] - a[0], c[0] - a[0]], [b[1] - a[1], c[1] - a[1]]])
        uv = np.linalg.solve(m, (points - a).T).T
        inside = (uv[:, 0] >= 1e-6) & (uv[:, 1] >= 1e-6) & (uv.sum(1) <= 1 - 1e-6)
        weights = np.stack([1 - uv[:, 0] - uv[:, 1], uv[:, 0], uv[:, 1]], 1)
        expected[inside] = (weights[inside] * acc[tri]).sum(1)
    expected = expected.reshape(h, w)
    ids = frame.aov("object_id")
    sel = np.isfinite(expected) & (ids == 0)
    got = frame.color[..., :3]
    ambient = np.array([0.8, 0.6, 0.4]) * 0.5
    err = np.abs(got[sel] - expected[sel][:, None] * ambient).max()
    print(f"AO on the GPU vs the interpolated bake: max |Δ| {err:.2e} over {int(sel.sum())} px")
    assert sel.sum() > 1000 and err < 1e-4


def test_ambient_occlusion_composes_with_shadow_maps_and_toon():
    scene = _occluded_plane_scene()
    scene.add_light(cs.DirectionalLight(direction=(-1, -2, -0.5), intensity=0.5))
    cam = cs.Camera.look_at((0, 3, 4), (0, 0, 0))
    r = cs.Renderer(64, 48)
    plain = r.render(scene, cam, cs.Recipe(shadows="map")).aov("visibility", light=0).copy()
    both = r.render(scene, cam, cs.Recipe(shadows="map", ambient_occlusion=True))
    assert "ambient occlusion" in both.steps
    assert np.array_equal(both.aov("visibility", light=0), plain)
    # Toon is a BRDF, AO the ambient slot: AO takes (1 − A)·ambient off whatever the BRDF (refused before
    # composable shading). Same change with toon as with Blinn-Phong, and not nothing.
    f32 = dict(color_format="rgba32float")
    change = {shading: r.render(scene, cam, cs.Recipe(shading=shading, ambient_occlusion=True, **f32)).color[..., :3]
              - r.render(scene, cam, cs.Recipe(shading=shading, **f32)).color[..., :3] for shading in ("toon", "blinn-phong")}
    print(f"AO's change: toon vs Blinn-Phong max |Δ| {np.abs(change['toon'] - change['blinn-phong']).max():.2e}, "
          f"largest change {np.abs(change['toon']).max():.3f}")
    assert np.abs(change["toon"] - change["blinn-phong"]).max() < 1e-5 and np.abs(change["toon"]).max() > 0.05
    with pytest.raises(cs.InputError, match="unlit shading has none"):
        r.render(scene, cam, cs.Recipe(shading="unlit", ambient_occlusion=True))
    with pytest.raises(cs.InputError, match="ambient_occlusion must be True or False"):
        cs.Recipe(ambient_occlusion="yes")
