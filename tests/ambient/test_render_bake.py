"""Which bake a render uses (issue #7): the user's own bake is reused, the Recipe's ray count and maximum
distance choose the bake otherwise, and bakes are cached on disk under a key that sees all of them."""

import math

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.bake.ambient import bake_ambient_occlusion
from chiaroscuro.errors import CacheWarning, InputError

from .test_ambient import _occluded_plane_scene as _scene  # a floor, and a wall along x = 1 occluding it

W = H = 64
CAMERA = dict(eye=(0, 5, 0), target=(0, 0, 0), up=(0, 0, -1), orthographic=True, ortho_height=2.0, near=1, far=10)
AMBIENT = np.array([0.8, 0.6, 0.4]) * 0.5


def _floor_accessibility(scene, recipe):
    """The rendered accessibility of the floor's pixels (top view) and the world points they show."""
    frame = cs.Renderer(W, H).render(scene, cs.Camera.look_at(**CAMERA), recipe.with_(color_format="rgba32float"))
    sel = frame.aov("object_id") == 0
    return frame.color[..., :3][sel] / AMBIENT, frame.aov("position")[sel]


def _interpolated(scene, accessibility, points):
    """The floor's per-vertex values interpolated at world points (the 4×4 grid's triangles, on the CPU)."""
    r = scene.objects[0].mesh.render
    xz = np.asarray(r.positions, np.float64)[:, [0, 2]]
    out = np.full(len(points), np.nan)
    for tri in np.asarray(r.indices).reshape(-1, 3):
        a, b, c = xz[tri]
        uv = np.linalg.solve(np.array([b - a, c - a]).T, (points[:, [0, 2]] - a).T).T
        w = np.stack([1 - uv.sum(1), uv[:, 0], uv[:, 1]], 1)
        inside = np.all(w >= -1e-6, axis=1)
        out[inside] = w[inside] @ np.asarray(accessibility, np.float64)[tri]
    return out


@pytest.fixture
def no_rays(monkeypatch):
    """Makes any further ray casting an error: what runs after it must reuse a bake."""
    from embreex import rtcore_scene

    def refuse(*_, **__):
        raise AssertionError("a bake cast rays where an existing bake should have been reused")

    return lambda: monkeypatch.setattr(rtcore_scene, "EmbreeScene", refuse)


def test_the_render_reuses_the_users_bake(no_rays):
    scene = _scene()
    users = bake_ambient_occlusion(scene, rays=1024, seed=3)
    default = bake_ambient_occlusion(_scene(), progress=False)  # what a 256-ray re-bake would give
    no_rays()
    got, points = _floor_accessibility(scene, cs.Recipe(ambient_occlusion=True))
    mine = _interpolated(scene, users.objects[0].accessibility, points)
    other = _interpolated(scene, default.objects[0].accessibility, points)
    print(f"render vs the user's 1024-ray bake: {np.abs(got - mine[:, None]).max():.2e}; "
          f"the 1024- and 256-ray bakes differ by up to {np.abs(mine - other).max():.3f}")
    assert np.abs(got - mine[:, None]).max() < 1e-4
    assert np.abs(mine - other).max() > 0.01  # so the comparison above tells them apart
    assert bake_ambient_occlusion(scene, rays=1024, seed=3) is users  # still the scene's bake


def test_recipe_ray_count_and_distance_choose_the_bake(no_rays):
    scene = _scene()
    recipe = cs.Recipe(ambient_occlusion=True, ambient_occlusion_rays=64, ambient_occlusion_distance=0.3)
    got, points = _floor_accessibility(scene, recipe)
    no_rays()
    bake = bake_ambient_occlusion(scene, rays=64, max_distance=0.3)  # the render's own bake, reused
    assert bake.rays == 64 and bake.max_distance == 0.3
    expected = _interpolated(scene, bake.objects[0].accessibility, points)
    assert np.abs(got - expected[:, None]).max() < 1e-4
    # With the wall 0.1 beyond the floor's edge and rays cut at 0.3, the floor's middle is open.
    middle = np.abs(points[:, 0]) < 0.5
    assert np.all(got[middle] > 0.999)


def test_recipe_fields_left_out_follow_the_scenes_bake(no_rays):
    scene = _scene()
    users = bake_ambient_occlusion(scene, rays=128, max_distance=0.5)
    no_rays()
    # rays from the recipe, distance from the user's bake: a new bake would be needed (refused here)
    with pytest.raises(AssertionError, match="cast rays"):
        _floor_accessibility(scene, cs.Recipe(ambient_occlusion=True, ambient_occlusion_rays=64))
    got, points = _floor_accessibility(scene, cs.Recipe(ambient_occlusion=True, ambient_occlusion_distance=0.5))
    assert np.abs(got - _interpolated(scene, users.objects[0].accessibility, points)[:, None]).max() < 1e-4


@pytest.mark.parametrize("field, value, match", [
    ("ambient_occlusion_rays", 0, "ambient_occlusion_rays must be a whole number"),
    ("ambient_occlusion_rays", 70000, "ambient_occlusion_rays must be a whole number"),
    ("ambient_occlusion_rays", 2.5, "ambient_occlusion_rays must be a whole number"),
    ("ambient_occlusion_rays", True, "ambient_occlusion_rays must be a whole number"),
    ("ambient_occlusion_distance", 0.0, "ambient_occlusion_distance must be a positive"),
    ("ambient_occlusion_distance", -1, "ambient_occlusion_distance must be a positive"),
    ("ambient_occlusion_distance", math.nan, "ambient_occlusion_distance must be a positive"),
    ("ambient_occlusion_distance", "far", "ambient_occlusion_distance must be a positive"),
])
def test_bad_recipe_values(field, value, match):
    with pytest.raises(InputError, match=match):
        cs.Recipe(**{field: value})


def test_no_distance_limit_is_infinity():
    scene = _scene()
    assert bake_ambient_occlusion(scene, max_distance=math.inf).max_distance is None
    cs.Recipe(ambient_occlusion_distance=math.inf)  # accepted: explicitly no limit


def test_disk_cache_hit_and_key(ambient_cache, no_rays):
    first = bake_ambient_occlusion(_scene(), rays=64)
    assert not first.from_cache and first.rays_cast > 0
    files = list((ambient_cache / "ambient").glob("*.npz"))
    assert len(files) == 1 and first.key in files[0].name
    # another scene with the same content: read from disk, no rays
    no_rays()
    again = bake_ambient_occlusion(_scene(), rays=64)
    assert again.from_cache and again.rays_cast == 0 and again.key == first.key
    for a, b in zip(first.objects, again.objects):
        assert a.two_sided == b.two_sided and a.name == b.name
        np.testing.assert_array_equal(a.accessibility, b.accessibility)
        np.testing.assert_array_equal(a.bent_normals, b.bent_normals)
        if a.two_sided:
            np.testing.assert_array_equal(a.back_accessibility, b.back_accessibility)
    # and a render of a fresh scene uses it
    got, points = _floor_accessibility(_scene(), cs.Recipe(ambient_occlusion=True, ambient_occlusion_rays=64))
    assert np.abs(got - _interpolated(_scene(), first.objects[0].accessibility, points)[:, None]).max() < 1e-4


def test_disk_cache_key_sees_rays_distance_seed_geometry_and_sides():
    from chiaroscuro.bake.ambient import scene_key

    base = _scene()
    key = scene_key(base, 64, None, 0)
    assert scene_key(_scene(), 64, None, 0) == key
    assert len({key, scene_key(base, 65, None, 0), scene_key(base, 64, 1.0, 0), scene_key(base, 64, None, 1)}) == 4
    moved = _scene()
    moved.objects[1].transform = cs.math3d.translate((1.2, 1, 0))
    assert scene_key(moved, 64, None, 0) != key
    sides = _scene()
    sides.objects[1].material = cs.Material(two_sided=True)  # the closed wall now drawn and baked from inside too
    assert scene_key(sides, 64, None, 0) != key


def test_a_corrupt_cache_file_is_baked_again(ambient_cache):
    first = bake_ambient_occlusion(_scene(), rays=16)
    path = next((ambient_cache / "ambient").glob("*.npz"))
    path.write_bytes(b"not an npz file")
    with pytest.warns(CacheWarning, match="is damaged .it is not an .npz file.; baking it again"):
        again = bake_ambient_occlusion(_scene(), rays=16)
    assert not again.from_cache and again.rays_cast == first.rays_cast
    np.testing.assert_array_equal(again.objects[0].accessibility, first.objects[0].accessibility)
