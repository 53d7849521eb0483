"""Scenes from files: one object per mesh of the file, transforms and materials kept."""

import numpy as np
import pytest
import trimesh
from PIL import Image

import chiaroscuro as cs


def two_part_glb(path):
    box = trimesh.creation.box((1, 1, 1))
    box.visual = trimesh.visual.TextureVisuals(material=trimesh.visual.material.PBRMaterial(baseColorFactor=[255, 0, 0, 255]))
    ball = trimesh.creation.icosphere(3, 0.5)
    ball.visual = trimesh.visual.TextureVisuals(material=trimesh.visual.material.PBRMaterial(baseColorFactor=[0, 0, 255, 255]))
    s = trimesh.Scene()
    s.add_geometry(box, node_name="box", geom_name="box", transform=trimesh.transformations.translation_matrix((-1, 0, 0)))
    s.add_geometry(ball, node_name="ball", geom_name="ball", transform=trimesh.transformations.translation_matrix((1, 0, 0)))
    s.export(path)


def test_glb_objects_transforms_and_colours(tmp_path):
    path = tmp_path / "two.glb"
    two_part_glb(path)
    scene = cs.load_scene(path)
    assert len(scene.objects) == 2 and len(scene.lights) == 2 and scene.camera is not None
    by_colour = {tuple(np.round(o.material.diffuse, 3)): o for o in scene.objects}
    red, blue = by_colour[(1.0, 0.0, 0.0)], by_colour[(0.0, 0.0, 1.0)]
    assert np.allclose(red.transform[:3, 3], (-1, 0, 0)) and np.allclose(blue.transform[:3, 3], (1, 0, 0))
    # Unlit colour is the diffuse colour itself: the left half is red, the right half blue.
    cam = cs.Camera.look_at((0, 0, 6), (0, 0, 0), near=1, far=20)
    frame = cs.Renderer(96, 48).render(scene, cam, cs.Recipe(shading="unlit", color_format="rgba32float"))
    # x = -1 and x = +1 project to columns 48 ∓ 48/(6·tan 22.5°·2) ≈ 38 and 58.
    assert np.allclose(frame.color[24, 38, :3], (1, 0, 0), atol=1e-3)
    assert np.allclose(frame.color[24, 58, :3], (0, 0, 1), atol=1e-3)
    # Geometry agrees with load_mesh (which concatenates the same pieces).
    single = cs.Scene()
    single.add(cs.load_mesh(path))
    depth_single = cs.Renderer(96, 48).render(single, cam).depth
    assert np.array_equal(np.isfinite(depth_single), np.isfinite(frame.depth))
    both = np.isfinite(depth_single)
    assert np.abs(depth_single[both] - frame.depth[both]).max() < 1e-5


def test_obj_with_texture(tmp_path):
    plane = trimesh.Trimesh(vertices=[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], faces=[[0, 1, 2], [0, 2, 3]], process=False)
    texels = np.zeros((2, 2, 3), np.uint8)
    texels[:, 0] = (255, 255, 0)  # left column yellow
    texels[:, 1] = (0, 255, 255)  # right column cyan
    plane.visual = trimesh.visual.TextureVisuals(uv=[[0, 0], [1, 0], [1, 1], [0, 1]], image=Image.fromarray(texels))
    path = tmp_path / "quad.obj"
    plane.export(path)
    scene = cs.load_scene(path)
    (obj,) = scene.objects
    assert obj.material.texture is not None and obj.material.two_sided  # an open quad is seen from both sides
    cam = cs.Camera.look_at((0.5, 0.5, 2), (0.5, 0.5, 0), fov_y=20, near=0.5, far=5)
    frame = cs.Renderer(64, 64).render(scene, cam, cs.Recipe(shading="unlit", color_format="rgba32float"))
    left, right = frame.color[32, 20, :3], frame.color[32, 44, :3]
    # The MTL's Kd (0.4, trimesh's export default) times a bilinear blend of yellow (R) and cyan (B):
    # R + B = 0.4 everywhere, R dominates on the left, B on the right.
    kd = obj.material.diffuse[0]
    assert abs(left[0] + left[2] - kd) < 0.01 and abs(right[0] + right[2] - kd) < 0.01
    assert left[0] > 2 * left[2] and right[2] > 2 * right[0]


def test_load_scene_errors(tmp_path):
    with pytest.raises(cs.InputError, match="no such file"):
        cs.load_scene(tmp_path / "nope.glb")
    bad = tmp_path / "x.dae"
    bad.write_text("<x/>")
    with pytest.raises(cs.InputError, match="unknown mesh format"):
        cs.load_scene(bad)
