"""Bugs an independent review of issue 11's change found, each a test that failed before its fix:
hatching silently dropped under unlit shading; a normal map silently dropped beside an explicit VertexNormal;
Lafortune lobes whose values overflow fp32 (inf/NaN pixels); the lobe table's scratch buffer allocated every
frame; lobe maps read at uv 0 on a mesh without uvs; Environment.prefilter_size changed after the first render
(ignored, unchecked); numpy integers refused by Hatching; the dynamic cube map hatched by a material's own tone
but not by the frame-wide one."""

from __future__ import annotations

import numpy as np
import pytest

import chiaroscuro as cs


def _sphere_scene(material, uvs=True):
    scene = cs.Scene(background=(0, 0, 0), ambient=(0.05, 0.05, 0.05))
    mesh = cs.Mesh.uv_sphere(1.0, 24, 12) if uvs else cs.Mesh.icosphere(2, 1.0)
    scene.add(mesh, material=material)
    scene.add_light(cs.DirectionalLight(direction=(-0.3, -0.4, -1.0)))
    return scene


CAMERA = cs.Camera.look_at((0, 0, 3.2), (0, 0, 0), fov_y=50)


@pytest.mark.parametrize("framewide", [False, True])
def test_hatching_with_unlit_shading_is_refused(framewide):
    material = cs.Material(tone=None if framewide else cs.Hatching(space="screen"))
    recipe = cs.Recipe(cs.Hatching(space="screen"), shading="unlit") if framewide else cs.Recipe(shading="unlit")
    with pytest.raises(cs.InputError, match="unlit"):
        cs.Renderer(32, 32).render(_sphere_scene(material), CAMERA, recipe)


def test_a_normal_map_beside_an_explicit_vertex_normal_is_refused():
    flat = np.zeros((4, 4, 3), np.float32) + (0.5, 0.5, 1.0)
    for surface in (cs.VertexNormal(), cs.VertexNormal(tangent_frame=True), cs.VertexNormal(normalise="cube")):
        with pytest.raises(cs.InputError, match="normal map"):
            cs.Material(normal_map=flat, surface=surface)


def test_lobes_that_overflow_fp32_are_refused():
    with pytest.raises(cs.InputError, match="overflow|too large|float"):
        cs.LafortuneLobe(ct=-1.2, cn=1.2, cb=-1.2, n=1000, albedo=(1, 0, 0))
    cs.LafortuneLobe(ct=-1.1, cn=1.1, cb=-1.1, n=201)  # clay's largest: fine


def test_the_lobe_table_allocates_nothing_after_the_first_frame():
    from chiaroscuro.gpu.device import Gpu

    scene = cs.Scene(background=(0, 0, 0))
    scene.environment = cs.Environment.constant((1, 1, 1), 8, prefilter_size=32)
    scene.add(cs.Mesh.uv_sphere(1.0, 24, 12), material=cs.Material(brdf=cs.Lafortune.preset("clay"), environment_lighting=1.0))
    renderer = cs.Renderer(48, 48)
    renderer.render(scene, CAMERA)
    made = []
    original = Gpu.buffer

    def counting(self, *args, **kwargs):
        made.append(kwargs.get("label", ""))
        return original(self, *args, **kwargs)

    Gpu.buffer = counting
    try:
        renderer.render(scene, CAMERA)
        renderer.render(scene, CAMERA)
    finally:
        Gpu.buffer = original
    assert "lafortune lobe profiles" not in made


@pytest.mark.parametrize("kind", ["albedo", "parameters"])
def test_lobe_maps_on_a_mesh_without_uvs_are_refused(kind):
    texels = np.full((4, 4, 3), 0.5, np.float32)
    params = np.tile(np.array([-1.0, 1.0, -1.0, 20.0], np.float32), (4, 4, 1))
    lobe = (cs.LafortuneLobe(-1.0, 1.0, -1.0, 20.0, albedo_texture=texels) if kind == "albedo"
            else cs.LafortuneLobe(-1.0, 1.0, -1.0, 20.0, parameter_texture=params))
    scene = cs.Scene()
    with pytest.raises(cs.InputError, match="texture coordinates|uvs"):
        scene.add(cs.Mesh.icosphere(2, 1.0), material=cs.Material(brdf=cs.Lafortune(lobes=(lobe,))))


def test_prefilter_size_cannot_be_changed_behind_the_cache():
    env = cs.Environment.constant((1, 1, 1), 8, prefilter_size=32)
    with pytest.raises((AttributeError, cs.InputError)):
        env.prefilter_size = 100
    assert env.prefilter_size == 32


def test_hatching_takes_numpy_integers():
    h = cs.Hatching(size=np.int64(64), seed=np.int32(3))
    assert h.size == 64 and h.seed == 3


def test_the_dynamic_cube_draws_the_other_objects_untoned():
    """The dynamic cube's passes see the other objects untoned, whichever way a tone was chosen (the mirror
    itself is toned in the camera's pass): a box with its own Hatching leaves the mirror as without it."""
    def scene(own):
        s = cs.Scene(background=(1, 1, 1), ambient=(0.2, 0.2, 0.2))
        s.environment = cs.Environment.constant((0.2, 0.2, 0.2), 8, prefilter_size=32)
        s.add(cs.Mesh.uv_sphere(0.8, 32, 16), material=cs.Material(diffuse=(0, 0, 0), reflectivity=1.0, dynamic_environment=True),
              transform=cs.math3d.translate((0.9, 0, 0)))
        s.add(cs.Mesh.box((1.2, 1.2, 1.2)), material=cs.Material(
            diffuse=(0.6, 0.6, 0.6), tone=cs.Hatching(space="screen", scale=2.0) if own else None), transform=cs.math3d.translate((-1.2, 0, 0)))
        s.add_light(cs.DirectionalLight(direction=(0.3, -0.5, -1.0)))
        return s

    camera = cs.Camera.look_at((0, 0, 4.5), (0, 0, 0), fov_y=50)
    renderer = cs.Renderer(128, 64)
    recipe = cs.Recipe(color_format="rgba32float")
    own = renderer.render(scene(True), camera, recipe).color[..., :3]
    plain = renderer.render(scene(False), camera, recipe).color[..., :3]
    mirror = (slice(0, 64), slice(66, 128))
    np.testing.assert_allclose(own[mirror], plain[mirror], atol=1e-5)
