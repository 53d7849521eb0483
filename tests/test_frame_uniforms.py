"""SceneGpu.write_frame packs and uploads the frame uniforms only when the camera, the size or the scene changed:
a still view's frames skip it, and every change still reaches the picture."""

import numpy as np

import chiaroscuro as cs
from chiaroscuro.render import scene_gpu, uniforms


def _scene():
    scene = cs.Scene(background=(0.1, 0.1, 0.1), ambient=(0.2, 0.2, 0.2))
    scene.add(cs.Mesh.uv_sphere(1.0, 24, 12), material=cs.Material(diffuse=(0.8, 0.5, 0.3)))
    scene.add_light(cs.DirectionalLight(direction=(-0.3, -1.0, -0.5)))
    return scene


def _fresh(scene, camera, recipe=None):
    return cs.Renderer(48, 48).render(scene, camera, recipe).image_array().copy()


def test_a_still_view_packs_its_frame_uniforms_once(monkeypatch):
    packed = []
    pack = uniforms.pack_frame
    monkeypatch.setattr(scene_gpu.uniforms, "pack_frame", lambda *a: packed.append(1) or pack(*a))
    scene, camera = _scene(), cs.Camera.look_at((0, 1, 4), (0, 0, 0))
    r = cs.Renderer(48, 48)
    images = [r.render(scene, camera).image_array().copy() for _ in range(3)]
    assert len(packed) == 1
    assert all(np.array_equal(im, images[0]) for im in images)


def test_every_change_reaches_the_frame_uniforms():
    scene, camera = _scene(), cs.Camera.look_at((0, 1, 4), (0, 0, 0))
    r = cs.Renderer(48, 48)
    before = r.render(scene, camera).image_array().copy()
    scene.ambient = (0.6, 0.6, 0.6)  # the scene's version moves: the ambient term is in the frame uniforms
    brighter = r.render(scene, camera).image_array().copy()
    assert not np.array_equal(brighter, before) and np.array_equal(brighter, _fresh(scene, camera))
    scene.add_light(cs.PointLight(position=(2, 2, 2), intensity=0.7))
    lit = r.render(scene, camera).image_array().copy()
    assert not np.array_equal(lit, brighter) and np.array_equal(lit, _fresh(scene, camera))
    other = cs.Camera.look_at((3, 1, 2), (0, 0, 0))  # another camera object
    moved = r.render(scene, other).image_array().copy()
    assert np.array_equal(moved, _fresh(scene, other))
    assert np.array_equal(r.render(scene, camera).image_array(), lit)  # and back


def test_accumulated_frames_and_plain_frames_in_turns():
    """An accumulated frame copies its sub-frames' records into the frame buffer; the plain frame after it (same
    camera) writes its own again."""
    scene, camera = _scene(), cs.Camera.look_at((0, 1, 4), (0, 0, 0))
    r = cs.Renderer(48, 48)
    plain = r.render(scene, camera).image_array().copy()
    aa = r.render(scene, camera, cs.Recipe(samples=4)).image_array().copy()
    assert np.array_equal(r.render(scene, camera).image_array(), plain)
    assert np.array_equal(aa, _fresh(scene, camera, cs.Recipe(samples=4)))


def test_lights_edited_in_place_reach_the_frame_uniforms():
    """`scene.lights` is a plain list (the README clears it in place), and an edit of it moves no scene version:
    the record is compared by its lights too (a review found a replaced light shaded as the old one)."""
    scene, camera = _scene(), cs.Camera.look_at((0, 1, 4), (0, 0, 0))
    r = cs.Renderer(48, 48)
    before = r.render(scene, camera).image_array().copy()
    scene.lights[0] = cs.DirectionalLight(direction=(0.3, -1.0, 0.4), color=(1.0, 0.0, 0.0))
    red = r.render(scene, camera).image_array().copy()
    assert not np.array_equal(red, before) and np.array_equal(red, _fresh(scene, camera))
    scene.lights.append(cs.PointLight(position=(2, 2, 2), intensity=0.7))
    assert np.array_equal(r.render(scene, camera).image_array(), _fresh(scene, camera))


def test_a_frame_of_more_passes_than_one_query_set_times_them_all():
    """A moving CSG view accumulated over 16 sub-frames runs more passes than a timestamp query set holds (64): the
    timer takes more sets, and every listed pass is timed (a review found the tail of such frames untimed)."""
    import math

    scene = cs.demo_scene("csg-grid")
    eye = (3.0 * math.cos(0.1) - 4.5 * math.sin(0.1), 2.5, 3.0 * math.sin(0.1) + 4.5 * math.cos(0.1))
    frame = cs.Renderer(64, 64).render(scene, cs.Camera.look_at(eye, (0, 0, 0), fov_y=40.0, near=0.5, far=20.0),
                                       cs.Recipe(csg="scs", samples=16))
    timings = frame.timings
    assert len(frame.passes) > 64
    assert set(timings["passes"]) == set(frame.passes) and "resolve" in timings["passes"]
    assert timings["untimed_passes"] == 0
