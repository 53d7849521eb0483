"""Planar projected shadows (TECHNIQUES.md §1) against embree ray casts from the oracle's own hit points."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import trimesh

import chiaroscuro as cs
from chiaroscuro.gpu.state import Stencil, StencilFace
from chiaroscuro.techniques.shadows import planar

from .oracle import SURFACE_OFFSET, boundary_band, visibility_raycast

W, H = 160, 120


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def receiver_agreement(frame, scene, camera, light, receivers, threshold=0.5):
    """Fraction of receiver pixels, outside 1-px bands around silhouettes and shadow boundaries, where
    the GPU mask (> threshold = lit) agrees with the ray cast; also returns the oracle's arrays."""
    visible, covered, points, normals, ids = visibility_raycast(scene, camera, W, H, light)
    vis = frame.aov("visibility", light=light)
    on_receiver = np.isin(ids, receivers)
    keep = on_receiver & ~boundary_band(ids, 1) & ~boundary_band(visible, 1)
    agree = float(((vis > threshold) == visible)[keep].mean())
    print(f"light {light}: {agree:.5f} agreement on {keep.sum()} receiver pixels "
          f"({(~visible[keep]).sum()} in shadow, {(on_receiver & ~keep).sum()} in bands)")
    return agree, (visible, covered, points, normals, ids, keep)


def scene_with_lights(scene, indices):
    """The same objects with only the lights `indices`."""
    out = cs.Scene(background=scene.background, ambient=scene.ambient)
    for o in scene.objects:
        out.add(o.mesh, material=o.material, transform=o.transform, name=o.name)
    for i in indices:
        out.add_light(scene.lights[i])
    return out


def test_receivers_are_the_flat_objects():
    scene = cs.demo_scene("shadows")
    setup = planar.planar_setup(scene, (0, 1), 1.0)
    assert [scene.objects[i].name for i in setup.receivers] == ["ground"]
    assert set(setup.casters) == {1, 2, 3}
    # The receiver's world plane is y = 0, oriented towards both lights (both are above it).
    for rec, light in zip(setup.records, scene.lights):
        assert np.allclose(rec["plane"], (0, 1, 0, 0), atol=1e-6) and rec["plane"] @ planar.homogeneous_light(light) > 0
    tilted = cs.Mesh.plane((2, 1)).transformed(cs.math3d.compose(cs.math3d.translate((0, 1, 0)), cs.math3d.rotate((1, 0, 0), 30)))
    normal, offset = planar.mesh_plane(tilted)
    assert abs(normal @ (0, 1, 0) - np.cos(np.radians(30))) < 1e-9 and abs(offset + np.cos(np.radians(30))) < 1e-9
    assert planar.mesh_plane(cs.Mesh.box((1, 1e-3, 1))) is None  # a thin box is not flat: it is a caster


def test_opaque_planar_matches_ray_cast_for_point_and_directional_lights(renderer):
    scene = cs.demo_scene("shadows")
    assert [type(light).__name__ for light in scene.lights] == ["DirectionalLight", "PointLight"]
    frame = renderer.render(scene, scene.camera, cs.Recipe(shadows="planar"))
    assert "planar shadows 0" in frame.passes and "planar shadows 1" in frame.passes
    for light in (0, 1):
        agree, (visible, *_rest, keep) = receiver_agreement(frame, scene, scene.camera, light, [0])
        assert (~visible[keep]).sum() > 300  # the shadows are really there
        assert agree >= 0.995
        vis = frame.aov("visibility", light=light)
        assert set(np.unique(vis)) <= {0.0, 1.0}  # opaque: nothing in between
    # Planar shadows only darken receivers: casters keep visibility 1 (not even where shadows lie behind them).
    ids = frame.aov("object_id")
    assert np.all(frame.aov("visibility", light=1)[ids > 0] == 1.0)


def shadow_crossings(scene, points, normals, mask, light, casters):
    """Number of caster surfaces the segment from each masked receiver point to the light crosses."""
    items = [scene.objects[i] for i in casters]
    vertices, faces, offset = [], [], 0
    for o in items:
        v = o.mesh.vertices @ o.transform[:3, :3].T + o.transform[:3, 3]
        vertices.append(v)
        faces.append(o.mesh.faces + offset)
        offset += len(v)
    combined = trimesh.Trimesh(np.concatenate(vertices), np.concatenate(faces), process=False)
    from trimesh.ray.ray_pyembree import RayMeshIntersector

    origins = points[mask] + SURFACE_OFFSET * normals[mask]
    to_light = np.asarray(light.position) - origins
    distance = np.linalg.norm(to_light, axis=1)
    locations, ray, _ = RayMeshIntersector(combined).intersects_location(origins, to_light / distance[:, None],
                                                                         multiple_hits=True)
    before_light = np.linalg.norm(locations - origins[ray], axis=1) < distance[ray]
    counts = np.bincount(ray[before_light], minlength=len(origins))
    out = np.zeros(mask.shape, int)
    out[mask] = counts
    return out


def test_semi_transparent_shadow_darkens_every_pixel_once(renderer, monkeypatch):
    """Every shadowed receiver pixel is 1 − opacity, also where several caster triangles project onto it;
    the negative control (stencil not zeroed) blends once per overlapping triangle: (1 − opacity)^k."""
    scene = cs.demo_scene("shadows")
    opacity = 0.5
    recipe = cs.Recipe(shadows=(None, "planar"), planar_opacity=opacity, color_format="rgba32float")
    frame = renderer.render(scene, scene.camera, recipe)
    vis = frame.aov("visibility", light=1).copy()
    color = frame.color.copy()
    agree, (visible, covered, points, normals, ids, keep) = receiver_agreement(frame, scene, scene.camera, 1, [0])
    assert agree >= 0.995
    shadowed = keep & ~visible
    crossings = shadow_crossings(scene, points, normals, shadowed, scene.lights[1], [1, 2, 3])
    overlapped = shadowed & (crossings >= 2)
    print(f"{shadowed.sum()} shadowed pixels, {overlapped.sum()} under >= 2 caster layers, "
          f"{(crossings >= 4).sum()} under >= 4")
    assert overlapped.sum() >= 0.95 * shadowed.sum() and (crossings >= 4).sum() > 20
    on_receiver_shadow = (ids == 0) & (vis < 1)
    assert np.all(np.abs(vis[on_receiver_shadow] - (1 - opacity)) < 1e-6), np.unique(vis[on_receiver_shadow])
    print("std of the shadowed mask values:", float(np.std(vis[on_receiver_shadow])))

    # The final colour: light 1's contribution scaled by 1 − opacity exactly once (ambient + light 0 intact).
    plain = cs.Recipe(color_format="rgba32float")
    full = renderer.render(scene, scene.camera, plain).color.copy()
    without = renderer.render(scene_with_lights(scene, [0]), scene.camera, plain).color.copy()
    expected = without + vis[..., None] * (full - without)
    err = np.abs(color - expected)[..., :3][covered & keep].max()
    print("max colour error against ambient + light 0 + (1 - opacity) x light 1:", float(err))
    assert err < 1e-5

    # Negative control: keep the stencil instead of zeroing it -> one blend per covering triangle.
    double = replace(planar.CASTER_FLATTENED, stencil=Stencil.both(StencilFace("not-equal", pass_op="keep")))
    monkeypatch.setattr(planar, "caster_state", lambda gpu: double)
    blended = renderer.render(scene, scene.camera, recipe).aov("visibility", light=1)
    layers = np.rint(np.log(np.maximum(blended, 1e-30)) / np.log(1 - opacity)).astype(int)
    matches = (layers == crossings)[shadowed].mean()
    print(f"negative control: (1 - opacity)^k with k = the ray-cast crossing count on {matches:.4f} of shadowed pixels; "
          f"min value {blended[shadowed].min():.4f} instead of {1 - opacity}")
    assert matches >= 0.98 and blended[overlapped].max() <= (1 - opacity) ** 2 + 1e-6


def test_without_float_blending_the_stencil_still_writes_once(renderer, monkeypatch):
    scene = cs.demo_scene("shadows")
    monkeypatch.setattr(planar, "caster_state", lambda gpu: planar.CASTER_FLATTENED_UNBLENDED)
    frame = renderer.render(scene, scene.camera, cs.Recipe(shadows="planar", planar_opacity=0.3))
    agree, (visible, *_rest, keep) = receiver_agreement(frame, scene, scene.camera, 1, [0], threshold=0.85)
    assert agree >= 0.995
    vis = frame.aov("visibility", light=1)
    assert np.allclose(vis[keep & ~visible], 0.7, atol=1e-6)


def anti_shadow_scene():
    """A point light 2.5 above the ground; a sphere beyond the light, one below the ground, one legitimate."""
    scene = cs.Scene(background=(0, 0, 0), ambient=(0.1, 0.1, 0.1))
    scene.add(cs.Mesh.plane((10, 10)), material=cs.Material(diffuse=(0.8, 0.8, 0.8)), name="ground")
    sphere = cs.Mesh.icosphere(3, 0.4)
    for name, centre in (("beyond the light", (1.0, 3.5, 0.0)), ("below the ground", (2.0, -1.0, 0.0)),
                         ("between", (-1.0, 1.0, 1.0))):
        scene.add(sphere, material=cs.Material(diffuse=(0.7, 0.3, 0.2)), transform=cs.math3d.translate(centre), name=name)
    scene.add_light(cs.PointLight(position=(0.0, 2.5, 0.0)))
    scene.add_light(cs.DirectionalLight(direction=(0.3, -1.0, 0.2)))
    return scene, cs.Camera.look_at((0, 7, 6), (0, 0, 0.3))


def test_no_anti_shadows_from_geometry_beyond_the_light_or_below_the_plane(renderer):
    scene, camera = anti_shadow_scene()
    frame = renderer.render(scene, camera, cs.Recipe(shadows="planar"))
    agree, (visible, covered, points, normals, ids, keep) = receiver_agreement(frame, scene, camera, 0, [0])
    assert agree >= 0.995
    vis = frame.aov("visibility", light=0)
    ground = ids == 0

    def near(x, z, r=0.25):
        return ground & (np.hypot(points[..., 0] - x, points[..., 2] - z) < r)

    # Where M sends the sphere beyond the light (x = -2.5) and the one below the ground (x ≈ 1.43): lit.
    for x, z in ((-2.5, 0.0), (2.5 / 3.5 * 2.0, 0.0)):
        assert near(x, z).sum() > 5 and np.all(vis[near(x, z)] == 1.0)
    # The sphere between the ground and the light does shadow (at 2.5/1.5 of its offset).
    assert near(-2.5 / 1.5, 2.5 / 1.5).sum() > 5 and np.all(vis[near(-2.5 / 1.5, 2.5 / 1.5)] == 0.0)

    # The directional light: the sphere below the ground would land at X + L (P·X = -1, P·L = 1): lit;
    # the one between lands at X - L: shadowed.
    agree, _ = receiver_agreement(frame, scene, camera, 1, [0])
    assert agree >= 0.995
    vis = frame.aov("visibility", light=1)
    assert near(1.7, -0.2).sum() > 5 and np.all(vis[near(1.7, -0.2)] == 1.0)
    assert near(-0.7, 1.2).sum() > 5 and np.all(vis[near(-0.7, 1.2)] == 0.0)


def test_several_receivers_each_get_their_own_stencil_value(renderer):
    scene = cs.Scene(background=(0, 0, 0), ambient=(0.1, 0.1, 0.1))
    scene.add(cs.Mesh.plane((8, 8)), name="ground")
    scene.add(cs.Mesh.plane((8, 4)), transform=cs.math3d.compose(cs.math3d.translate((0, 2, -2.5)),
                                                                  cs.math3d.rotate((1, 0, 0), 90)), name="wall")
    scene.add(cs.Mesh.torus(0.5, 0.18), transform=cs.math3d.compose(cs.math3d.translate((-0.6, 1.2, -0.5)),
                                                                     cs.math3d.rotate((1, 0, 0), 60)), name="torus")
    scene.add(cs.Mesh.box((0.6, 0.6, 0.6)), transform=cs.math3d.translate((1.0, 0.8, -1.2)), name="box")
    scene.add_light(cs.PointLight(position=(0.5, 3.5, 2.5)))
    camera = cs.Camera.look_at((0.5, 3, 6.5), (0, 1, -1))
    for i in range(9):  # eleven receivers: two passes of up to eight stencil bits
        scene.add(cs.Mesh.plane((0.3, 0.3)), transform=cs.math3d.translate((-3.5 + 0.4 * i, 0.01, 2.5)), name=f"tile {i}")
    assert planar.planar_setup(scene, (0,), 1.0).receivers == tuple([0, 1] + list(range(4, 13)))
    frame = renderer.render(scene, camera, cs.Recipe(shadows="planar"))
    assert frame.passes.count("planar shadows 0") == 2
    agree, (visible, covered, points, normals, ids, keep) = receiver_agreement(frame, scene, camera, 0, [0, 1] + list(range(4, 13)))
    assert agree >= 0.995
    for receiver in (0, 1):
        assert (~visible[keep & (ids == receiver)]).sum() > 50  # both receivers really carry shadows


def test_planar_shadows_follow_a_moved_caster(renderer):
    scene = cs.demo_scene("shadows")
    renderer.render(scene, scene.camera, cs.Recipe(shadows="planar")).aov("visibility", light=1)
    scene.objects[3].transform = cs.math3d.translate((1.2, 1.0, 1.5))
    frame = renderer.render(scene, scene.camera, cs.Recipe(shadows="planar"))
    agree, _ = receiver_agreement(frame, scene, scene.camera, 1, [0])
    assert agree >= 0.995


# -- bad input -------------------------------------------------------------------------------------
def test_light_inside_a_closed_caster_is_an_error(renderer):
    scene = cs.Scene()
    scene.add(cs.Mesh.plane((6, 6)), name="ground")
    scene.add(cs.Mesh.box((1, 1, 1)), transform=cs.math3d.translate((0, 2, 0)), name="lantern")
    scene.add_light(cs.PointLight(position=(0.1, 2.2, 0.0)))
    with pytest.raises(cs.InputError, match=r"light 0 is inside the closed caster 'lantern'.*shadows='map'"):
        renderer.render(scene, cs.Camera.look_at((0, 3, 6), (0, 0, 0)), cs.Recipe(shadows="planar"))
    # A directional light, or the same light outside the box, is fine.
    scene.set_light(0, cs.PointLight(position=(0.1, 3.2, 0.0)))
    renderer.render(scene, cs.Camera.look_at((0, 3, 6), (0, 0, 0)), cs.Recipe(shadows="planar"))


def test_planar_needs_a_flat_receiver(renderer):
    scene = cs.Scene()
    scene.add(cs.Mesh.icosphere(2))
    scene.add_light(cs.PointLight(position=(0, 3, 0)))
    with pytest.raises(cs.InputError, match="planar shadows need a flat receiver object"):
        renderer.render(scene, cs.Camera.look_at((0, 1, 5), (0, 0, 0)), cs.Recipe(shadows="planar"))
    # Another technique for that light is fine.
    renderer.render(scene, cs.Camera.look_at((0, 1, 5), (0, 0, 0)), cs.Recipe(shadows="map"))


def test_light_in_the_receiver_plane_is_an_error(renderer):
    scene = cs.Scene()
    scene.add(cs.Mesh.plane((6, 6)), name="ground")
    scene.add(cs.Mesh.icosphere(2, 0.5), transform=cs.math3d.translate((0, 1, 0)))
    scene.add_light(cs.DirectionalLight(direction=(1, 0, 0)))
    with pytest.raises(cs.InputError, match="light 0 lies in the plane of the receiver 'ground'"):
        renderer.render(scene, cs.Camera.look_at((0, 3, 6), (0, 0, 0)), cs.Recipe(shadows="planar"))


def test_bad_opacity():
    with pytest.raises(cs.InputError, match=r"planar_opacity must be in \[0, 1\]"):
        cs.Recipe(shadows="planar", planar_opacity=1.5)
