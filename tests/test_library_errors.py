"""Every bad input a user can give raises a ChiaroscuroError (InputError) whose message says what is wrong.

DESIGN.md "Testing": each case checks the message with pytest.raises(match=...).
The cases at the end are inputs that once escaped as a plain IndexError/ValueError
or were accepted silently.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import chiaroscuro as cs


def _m(text):
    return re.escape(text)


# --------------------------------------------------------------------------- error hierarchy


def test_input_error_is_a_chiaroscuro_error_and_a_value_error():
    assert issubclass(cs.InputError, cs.ChiaroscuroError)
    assert issubclass(cs.InputError, ValueError)


# --------------------------------------------------------------------------- mesh files


def test_missing_mesh_file(tmp_path):
    path = tmp_path / "missing.obj"
    with pytest.raises(cs.InputError, match=_m(f"no such file: {path}")):
        cs.load_mesh(path)


def test_mesh_path_is_a_directory(tmp_path):
    with pytest.raises(cs.InputError, match="not a file: .*give the path of a mesh file"):
        cs.load_mesh(tmp_path)


def test_unknown_mesh_format(tmp_path):
    path = tmp_path / "model.xyz"
    path.write_text("0 0 0\n")
    with pytest.raises(cs.InputError, match=r"unknown mesh format '\.xyz'; chiaroscuro reads \.obj, \.ply"):
        cs.load_mesh(path)


def test_mesh_file_without_triangles(tmp_path):
    path = tmp_path / "points.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    with pytest.raises(cs.InputError, match="has no triangles"):
        cs.load_mesh(path)


def test_unparseable_mesh_file(tmp_path):
    path = tmp_path / "broken.glb"
    path.write_bytes(b"this is not a glb file\x00\x01\x02")
    with pytest.raises(cs.InputError, match=_m(f"could not read mesh from {path}")):
        cs.load_mesh(path)


def test_mesh_file_with_nan_vertex(tmp_path):
    path = tmp_path / "nan.obj"
    path.write_text("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(cs.InputError, match=r"1 vertices that are NaN or infinite"):
        cs.load_mesh(path)


# --------------------------------------------------------------------------- mesh arrays


def test_empty_mesh():
    with pytest.raises(cs.InputError, match="has no triangles"):
        cs.Mesh(np.zeros((0, 3)), np.zeros((0, 3), np.int64))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_vertices(bad):
    with pytest.raises(cs.InputError, match=r"has 1 vertices that are NaN or infinite"):
        cs.Mesh([[0, 0, 0], [1, 0, 0], [0, bad, 0]], [[0, 1, 2]])


def test_face_index_out_of_range():
    with pytest.raises(cs.InputError, match=r"faces index vertices outside 0\.\.2 \(for example 3\)"):
        cs.Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 3]])


def test_all_faces_degenerate():
    with pytest.raises(cs.InputError, match="all 1 faces are degenerate"):
        cs.Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 1]])


# --------------------------------------------------------------------------- renderer size


@pytest.mark.parametrize("size", [(0, 10), (10, 0), (-5, 10)])
def test_renderer_size_zero_or_negative(size):
    with pytest.raises(cs.InputError, match="image size must be at least 1x1 pixels"):
        cs.Renderer(*size)


def test_renderer_size_not_an_integer():
    with pytest.raises(cs.InputError, match="image size must be at least 1x1 pixels, got 10.5x10"):
        cs.Renderer(10.5, 10)


def test_renderer_size_over_device_limit():
    with pytest.raises(cs.InputError, match=r"image size 100000x10 exceeds this device's limit of \d+ pixels per side"):
        cs.Renderer(100000, 10)


# --------------------------------------------------------------------------- names


def test_unknown_demo_scene():
    with pytest.raises(cs.InputError, match=r"unknown scene 'nope'; built-in scenes: .*spheres"):
        cs.demo_scene("nope")


def test_unknown_technique():
    with pytest.raises(cs.InputError, match=r"unknown technique 'nope'; available: .*blinn-phong"):
        cs.render.recipe_from_techniques(["nope"])


def test_unknown_shading_model_and_colour_format():
    with pytest.raises(cs.InputError, match=r"unknown shading model 'watercolor'; choose one of blinn-phong, unlit, toon"):
        cs.Recipe(shading="watercolor")
    with pytest.raises(cs.InputError, match=r"unknown colour format 'rgba8unorm'; choose one of rgba16float, rgba32float"):
        cs.Recipe(color_format="rgba8unorm")


# --------------------------------------------------------------------------- cameras


@pytest.mark.parametrize("fov", [0.0, -10.0, 180.0, 200.0])
def test_camera_bad_fov(fov):
    with pytest.raises(cs.InputError, match=_m(f"fov_y must be between 0.001 and 179.9 degrees (the full vertical field of view), got {fov}")):
        cs.Camera.look_at((0, 0, 5), (0, 0, 0), fov_y=fov)


@pytest.mark.parametrize("near", [0.0, -1.0])
def test_camera_near_not_positive(near):
    with pytest.raises(cs.InputError, match=_m(f"the near plane must be at a positive distance, got {near}")):
        cs.Camera.look_at((0, 0, 5), (0, 0, 0), near=near)


@pytest.mark.parametrize("far", [0.5, 1.0])
def test_camera_far_not_beyond_near(far):
    with pytest.raises(cs.InputError, match=_m(f"the far plane ({far}) must be farther than the near plane (1.0)")):
        cs.Camera.look_at((0, 0, 5), (0, 0, 0), near=1.0, far=far)


def test_camera_eye_equals_target():
    with pytest.raises(cs.InputError, match="eye and target to be different points"):
        cs.Camera.look_at((0, 0, 5), (0, 0, 5))


def test_camera_up_parallel_to_view():
    with pytest.raises(cs.InputError, match="up vector that is not parallel to the view direction"):
        cs.Camera.look_at((0, 5, 0), (0, 0, 0), up=(0, 1, 0))


# --------------------------------------------------------------------------- scenes, lights, materials


def test_scene_add_rejects_non_mesh():
    with pytest.raises(cs.InputError, match="Scene.add needs a chiaroscuro Mesh, got str"):
        cs.Scene().add("sphere.obj")


def test_scene_add_rejects_singular_transform():
    with pytest.raises(cs.InputError, match=r"transform must be invertible \(its 3x3 part has determinant 0\)"):
        cs.Scene().add(cs.Mesh.plane(), transform=np.diag([1.0, 0.0, 1.0, 1.0]))


def test_too_many_lights():
    scene = cs.Scene()
    for _ in range(16):
        scene.add_light(cs.PointLight())
    with pytest.raises(cs.InputError, match="a scene can hold at most 16 lights"):
        scene.add_light(cs.PointLight())


def test_bad_lights():
    with pytest.raises(cs.InputError, match="attenuation must be three non-negative numbers"):
        cs.PointLight(attenuation=(0.0, 0.0, 0.0))
    with pytest.raises(cs.InputError, match=r"a spot light needs 0 <= inner_angle < outer_angle < 90 degrees"):
        cs.SpotLight(inner_angle=40.0, outer_angle=30.0)
    with pytest.raises(cs.InputError, match=r"inner_angle < outer_angle"):
        cs.SpotLight(inner_angle=30.0, outer_angle=30.0)  # smoothstep(low, high) needs low < high
    with pytest.raises(cs.InputError, match="intensity must be a non-negative number"):
        cs.PointLight(intensity=float("nan"))
    with pytest.raises(cs.InputError, match="intensity must be a non-negative number"):
        cs.DirectionalLight(intensity=-1.0)
    with pytest.raises(cs.InputError, match="a directional light's direction must not be the zero vector"):
        cs.DirectionalLight(direction=(0, 0, 0))


def test_bad_material():
    with pytest.raises(cs.InputError, match=r"a material's diffuse colour must be three non-negative numbers"):
        cs.Material(diffuse=(-1.0, 0.0, 0.0))
    with pytest.raises(cs.InputError, match="no such texture file"):
        cs.Material(texture="/nonexistent/checker.png")


def test_render_rejects_wrong_argument_types():
    renderer = cs.Renderer(8, 8)
    cam = cs.Camera.look_at((0, 2, 2), (0, 0, 0))
    with pytest.raises(cs.InputError, match="render needs a chiaroscuro Scene, got str"):
        renderer.render("scene", cam)
    with pytest.raises(cs.InputError, match="render needs a chiaroscuro Camera, got tuple"):
        renderer.render(cs.Scene(), (0, 2, 2))


# --------------------------------------------------------------------------- frames and AOVs


@pytest.fixture(scope="module")
def frame():
    scene = cs.Scene()
    scene.add(cs.Mesh.plane((2, 2)))
    scene.add_light(cs.PointLight(position=(0, 2, 0)))
    return cs.Renderer(16, 16).render(scene, cs.Camera.look_at((0, 2, 2), (0, 0, 0)))


def test_unknown_aov(frame):
    with pytest.raises(cs.InputError, match=r"unknown AOV 'albedo'; available: normal, position, object_id, depth"):
        frame.aov("albedo")


@pytest.mark.parametrize("light", [None, 1, -1, 99])
def test_visibility_with_bad_light_index(frame, light):
    with pytest.raises(cs.InputError, match=r"visibility needs light=i with 0 <= i < 1 \(the scene's number of lights\)"):
        frame.aov("visibility", light=light)


def test_visibility_with_good_light_index(frame):
    vis = frame.aov("visibility", light=0)
    assert vis.shape == (16, 16) and vis.max() == 1.0


# --------------------------------------------------------------------------- inputs that used to escape as IndexError/ValueError


def _plane_scene(**kwargs):
    scene = cs.Scene(**kwargs)
    scene.add(cs.Mesh.plane())
    return scene


def test_scene_background_must_be_rgb():
    with pytest.raises(cs.InputError, match="background"):
        scene = _plane_scene(background=(1.0, 1.0))
        cs.Renderer(8, 8).render(scene, cs.Camera.look_at((0, 2, 2), (0, 0, 0)))


def test_scene_ambient_must_be_rgb():
    with pytest.raises(cs.InputError, match="ambient"):
        scene = _plane_scene(ambient=(1.0, 1.0))
        cs.Renderer(8, 8).render(scene, cs.Camera.look_at((0, 2, 2), (0, 0, 0)))


def test_light_attenuation_must_have_three_terms():
    with pytest.raises(cs.InputError, match="attenuation"):
        light = cs.PointLight(attenuation=(1.0, 0.0))
        scene = _plane_scene()
        scene.add_light(light)
        cs.Renderer(8, 8).render(scene, cs.Camera.look_at((0, 2, 2), (0, 0, 0)))


def test_orthographic_height_must_be_positive():
    with pytest.raises(cs.InputError, match="positive ortho_height"):
        cs.Camera.look_at((0, 0, 5), (0, 0, 0), orthographic=True, ortho_height=0.0)


def test_visibility_light_index_must_be_an_integer():
    scene = _plane_scene()
    scene.add_light(cs.PointLight())
    frame = cs.Renderer(8, 8).render(scene, cs.Camera.look_at((0, 2, 2), (0, 0, 0)))
    for bad in ("a", 0.5, True, -1, 1):
        with pytest.raises(cs.InputError, match="visibility needs light=i"):
            frame.aov("visibility", light=bad)


def test_camera_far_nan_rejected_at_construction():
    with pytest.raises(cs.InputError, match="far"):
        cs.Camera.look_at((0, 0, 5), (0, 0, 0), far=float("nan"))
