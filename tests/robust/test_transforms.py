"""In-place edits of the arrays a scene or camera keeps raise an error saying what to assign (issue #8).

Before, `obj.transform[...] = ...` was accepted silently and the next render was stale (836 of 3072 px):
the scene's version, which the GPU uploads and the techniques' caches follow, moves only on assignment.
"""

import re

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro import math3d


def _scene(transform):
    s = cs.Scene(background=(0, 0, 0))
    s.add(cs.Mesh.plane((4, 4)), material=cs.Material(two_sided=True))
    box = s.add(cs.Mesh.box(1.0), transform=transform, material=cs.Material(diffuse=(0.9, 0.2, 0.1)))
    s.add_light(cs.DirectionalLight(direction=(-0.3, -1, -0.4)))
    return s, box


CAMERA = cs.Camera.look_at((0, 2.5, 4), (0, 0.3, 0))
MOVED = math3d.translate((0.9, 0.5, 0))


@pytest.mark.parametrize("edit", [
    lambda t: t.__setitem__((slice(None, 3), 3), (0.9, 0.5, 0)),
    lambda t: t[:3, 3].__setitem__(0, 0.9),
    lambda t: t.__iadd__(np.eye(4)),
    lambda t: np.add(t, 1.0, out=t),
], ids=["setitem", "view-setitem", "iadd", "ufunc-out"])
def test_editing_a_transform_in_place_raises_and_says_what_to_assign(edit):
    scene, box = _scene(math3d.translate((0, 0.5, 0)))
    version, before = scene.version, box.transform.copy()
    with pytest.raises(cs.InputError, match=re.escape("an object's transform is read-only") + ".*obj.transform = "):
        edit(box.transform)
    assert np.array_equal(box.transform, before) and scene.version == version


def test_assigning_a_transform_renders_like_a_scene_built_with_it():
    renderer = cs.Renderer(64, 48)
    scene, box = _scene(math3d.translate((0, 0.5, 0)))
    renderer.render(scene, CAMERA).image_array()
    edited = box.transform.copy()  # a plain, writable copy
    edited[:3, 3] = MOVED[:3, 3]
    box.transform = edited
    fresh, _ = _scene(MOVED)
    assert np.array_equal(renderer.render(scene, CAMERA).image_array(), renderer.render(fresh, CAMERA).image_array())


def test_the_array_given_is_copied_not_kept():
    given = np.array(math3d.translate((0, 0.5, 0)))
    scene, box = _scene(given)
    given[:3, 3] = (5, 5, 5)  # the caller's array stays theirs
    assert np.array_equal(box.transform[:3, 3], (0, 0.5, 0))
    assert type(box.transform @ np.eye(4)) is np.ndarray and type(box.transform.copy()) is np.ndarray


def test_velocity_and_camera_view_are_read_only_too():
    scene, box = _scene(None)
    with pytest.raises(cs.InputError, match=re.escape("an object's velocity is read-only")):
        box.velocity[0] = 1.0
    version = scene.version
    box.velocity = (1.0, 0.0, 0.0)
    assert scene.version > version and np.array_equal(box.velocity, (1, 0, 0))
    with pytest.raises(cs.InputError, match=re.escape("a camera's view matrix is read-only")):
        CAMERA.view[0, 3] = 2.0


def test_a_texture_array_is_copied_and_read_only():
    """The material keeps its own read-only copy of a texture array: the caller's later edits neither reach
    the GPU texture made from it nor go stale silently."""
    texels = np.zeros((4, 4, 4), np.uint8)  # RGBA uint8: the form that used to be kept as given
    material = cs.Material(texture=texels)
    texels[...] = 255
    assert material.texture.max() == 0
    with pytest.raises(ValueError):
        material.texture[0, 0, 0] = 1
