"""Surface detail meeting the other passes (found by review; each failed before its fix): shadow maps of
every light kind and of mirrored objects over a distance map, the light's view fitted to what a distance map
carves, unlit shading over a traced pre-pass, mirrored objects in dynamic cube maps and shadow volumes, and
the surface caches under many materials.  Expectations are geometric (a flat carved floor with nothing above
it is lit everywhere; a mirror-symmetric object looks the same mirrored)."""

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.techniques.surface import height_fields as hf

CAMERA = cs.Camera.look_at((0.0, 1.9, 1.35), (0.0, -0.1, 0.0), fov_y=50.0, near=0.1, far=20.0)
LIGHTS = {"point": cs.PointLight(position=(0.1, 3.0, 0.05)), "directional": cs.DirectionalLight(direction=(-0.1, -1.0, -0.05)),
          "spot": cs.SpotLight(position=(0.1, 3.0, 0.05), direction=(-0.03, -1.0, -0.01), inner_angle=50.0, outer_angle=60.0)}
MIRROR = np.diag([-1.0, 1.0, 1.0, 1.0])


def _carved_floor(light, transform=np.eye(4)):
    """A flat floor carved 0.3 below a 2 × 1.5 plane (32² texels: the light pass's push is 1 texel, 0.0625)."""
    scene = cs.Scene(ambient=(0.1, 0.1, 0.1))
    scene.add(cs.Mesh.plane((2.0, 1.5)), cs.Material(surface=cs.DistanceMapped(np.zeros((32, 32)), depth=0.3)),
              transform=transform, name="floor")
    scene.add_light(light)
    return scene


@pytest.mark.parametrize("mirrored", [False, True], ids=["", "mirrored"])
@pytest.mark.parametrize("kind", list(LIGHTS))
def test_nothing_above_a_carved_floor_shadows_it(kind, mirrored):
    """Point lights' cube faces mirror the view (front_facing flips): the light pass must still trace the
    floor, not write its hull (which left the floor 0 % lit under a point light)."""
    frame = cs.Renderer(64, 64).render(_carved_floor(LIGHTS[kind], MIRROR if mirrored else np.eye(4)), CAMERA,
                                       cs.Recipe(shadows="map"))
    floor = frame.aov("object_id") == 0
    assert floor.sum() > 1000
    assert np.mean(frame.aov("visibility", light=0)[floor] > 0.5) > 0.99


def test_a_steep_sun_keeps_casting_onto_a_deep_carved_ground():
    """The light's view is fitted to the scene's bounds, which include what a distance map carves below its
    mesh: the traced floor was beyond the fitted far plane, clamped, and lost every shadow cast on it."""
    scene = _carved_floor(cs.DirectionalLight(direction=(-0.1, -1.0, -0.05)))
    scene.add(cs.Mesh.box((0.5, 0.1, 0.5)), transform=cs.math3d.translate((0.3, 0.6, 0.1)), name="box")
    frame = cs.Renderer(96, 72).render(scene, CAMERA, cs.Recipe(shadows="map", shadow_map_size=1024))
    floor = frame.aov("object_id") == 0
    shadowed = np.mean(frame.aov("visibility", light=0)[floor] < 0.5)
    assert shadowed > 0.05, "the box's shadow (0.25 m² of the 3 m² floor, partly hidden by the box) must fall on it"


def test_unlit_shading_over_a_traced_pre_pass_draws_the_object():
    """A point light's shadow map takes the full-screen lookup, so a pre-pass holds the traced depth; unlit
    shading draws the mesh (vs_position) and its `equal` test drew none of it."""
    scene = _carved_floor(LIGHTS["point"])
    frame = cs.Renderer(64, 64).render(scene, CAMERA, cs.Recipe(shading="unlit", shadows="map"))
    floor = frame.aov("object_id") == 0
    assert floor.sum() > 1000
    assert np.mean(frame.color[floor][:, :3].sum(-1) > 1.0) > 0.98  # the albedo (0.8 each), not the background


def _mirror_sphere_scene(transform):
    scene = cs.Scene(background=(0.1, 0.1, 0.1), ambient=(0.3, 0.3, 0.3))
    scene.environment = cs.Environment.constant((0.2, 0.3, 0.5))
    scene.add(cs.Mesh.icosphere(3, 0.6), cs.Material(reflectivity=1.0, dynamic_environment=True), name="mirror")
    scene.add(cs.Mesh.box((0.6, 0.3, 0.4)), cs.Material(diffuse=(0.9, 0.3, 0.1)), name="box",
              transform=cs.math3d.translate((1.2, 0.0, 0.0)) @ transform)
    scene.add_light(cs.DirectionalLight(direction=(-0.3, -1.0, -0.6)))
    return scene


def test_a_mirrored_object_shows_its_outside_in_a_dynamic_cube_map():
    """The box is symmetric about its centre, so mirrored it must look the same, in the mirror sphere too
    (the cube faces flipped the winding to 'cw' whatever the object's own, drawing it inside out)."""
    camera = cs.Camera.look_at((-0.5, 0.8, 3.0), (0.3, 0.0, 0.0), near=0.1, far=20.0)
    renderer = cs.Renderer(96, 96)
    plain = renderer.render(_mirror_sphere_scene(np.eye(4)), camera).color[..., :3]
    mirrored = renderer.render(_mirror_sphere_scene(np.diag([-1.0, 1.0, 1.0, 1.0])), camera).color[..., :3]
    assert np.abs(plain - mirrored).max() < 0.02


def test_shadow_volumes_light_a_mirrored_boxs_lit_faces():
    """The volumes' private depth pass culled a mirrored closed box's front faces, so its lit top was shadowed."""
    def frame(transform):
        scene = cs.Scene()
        scene.add(cs.Mesh.box((1.0, 1.0, 1.0)), transform=transform, name="box")
        scene.add_light(cs.DirectionalLight(direction=(-0.2, -1.0, -0.3)))
        f = cs.Renderer(64, 64).render(scene, cs.Camera.look_at((1.5, 2.5, 2.5), (0.0, 0.0, 0.0)), cs.Recipe(shadows="volumes"))
        top = (f.aov("object_id") == 0) & (f.aov("normal")[..., 1] > 0.9)
        return np.mean(f.aov("visibility", light=0)[top] > 0.5), top.sum()
    (plain, n), (mirrored, m) = frame(np.eye(4)), frame(MIRROR)
    assert n > 100 and m > 100
    assert plain > 0.99 and mirrored > 0.99


def test_many_detailed_materials_are_uploaded_once():
    """70 normal-mapped materials: the second frame finds every map, uniform and slot spec (the LRU of 64
    evicted them every frame: re-uploads, new bind groups and slot specs growing each frame)."""
    scene = cs.Scene()
    rng = np.random.default_rng(1)
    for k in range(70):
        scene.add(cs.Mesh.plane((0.2, 0.2)), cs.Material(normal_map=rng.random((4, 4, 3))),
                  transform=cs.math3d.translate((0.25 * (k % 10) - 1.1, 0.0, 0.25 * (k // 10) - 0.8)))
    scene.add_light(cs.DirectionalLight(direction=(0.0, -1.0, 0.0)))
    renderer = cs.Renderer(32, 32)
    camera = cs.Camera.look_at((0.0, 3.0, 0.5), (0.0, 0.0, 0.0))
    renderer.render(scene, camera).image_array()
    specs = len(renderer.scene_gpu(scene).slot_specs)
    renderer.render(scene, camera).image_array()
    assert len(renderer.scene_gpu(scene).slot_specs) == specs


def test_a_new_material_with_the_same_values_reuses_its_uniform():
    """Rebuilding an equal Material each frame must not grow the caches (the uniform was keyed by the
    Material's identity, and the loaded maps were copied, so each new Material uploaded them again)."""
    scene = cs.Scene()
    normals = np.full((4, 4, 3), 0.5, np.float32)
    obj = scene.add(cs.Mesh.plane((1, 1)), cs.Material(normal_map=normals))
    scene.add_light(cs.DirectionalLight(direction=(0.0, -1.0, 0.0)))
    renderer, camera = cs.Renderer(32, 32), cs.Camera.look_at((0.0, 2.0, 0.5), (0.0, 0.0, 0.0))
    renderer.render(scene, camera).image_array()
    specs = len(renderer.scene_gpu(scene).slot_specs)
    for _ in range(3):
        obj.material = cs.Material(normal_map=obj.material.normal_map)
        renderer.render(scene, camera).image_array()
    assert len(renderer.scene_gpu(scene).slot_specs) == specs
