"""Direct 8-bit frames (render/display.py): a frame no stage reads the linear colour of is drawn straight into
the 8-bit sRGB target.  Its image must be the HDR path's (linear target + present pass) within one 8-bit step and
the published tone curves applied in numpy to the linear colour within one step; its Frame.color must be the HDR
path's exactly; a stage that does not say it works on a direct frame, a frame driver or Recipe(direct=False)
keeps the HDR path."""

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.render import registry
from chiaroscuro.render.recipe import recipe_from_techniques

SIZE = (96, 72)


def srgb_encoded(c):
    """IEC 61966-2-1's sRGB curve."""
    c = np.clip(c, 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


CURVES = {  # tests/test_tone_mapping.py's: Reinhard et al. 2002 eq. 3, Narkowicz 2015
    "none": lambda x: x,
    "reinhard": lambda x: x / (1 + x),
    "aces": lambda x: x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14),
}


def _bright_backdrop():
    """A lit sphere before a background brighter than white: tone mapping and clipping both show."""
    scene = cs.Scene(background=(2.5, 0.4, 0.02), ambient=(0.1, 0.1, 0.1))
    scene.add(cs.Mesh.uv_sphere(1.0, 32, 16), material=cs.Material(diffuse=(0.8, 0.7, 0.2), specular=(1, 1, 1), shininess=40))
    scene.add_light(cs.PointLight((3, 4, 5), intensity=60.0))
    scene.camera = cs.Camera.look_at((0, 0, 4), (0, 0, 0))
    return scene


#: (scene, techniques): the demo (three lights, a texture), the peer scene, an environment's skybox, shadow maps,
#: image-space CSG, silhouette contours, and a background beyond white.
CASES = [("demo", ()), ("peer", ()), ("demo", ("unlit",)), ("environment", ()), ("shadows", ("shadow-map",)),
         ("csg", ()), ("npr", ("toon", "contours")), ("bright", ())]
#: (exposure, tone mapping)
DISPLAYS = [(1.0, "none"), (2.0, "aces"), (0.6, "reinhard")]


def _scene(name):
    return _bright_backdrop() if name == "bright" else cs.demo_scene(name)


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(*SIZE)


@pytest.mark.parametrize("name, techniques", CASES, ids=lambda v: "+".join(v) if isinstance(v, tuple) else v)
def test_direct_image_is_the_hdr_image_and_the_colour_is_exact(renderer, name, techniques):
    scene = _scene(name)
    for exposure, tone in DISPLAYS:
        recipe = recipe_from_techniques(techniques, cs.Recipe(exposure=exposure, tone_mapping=tone))
        direct = renderer.render(scene, scene.camera, recipe)
        hdr = renderer.render(scene, scene.camera, recipe.with_(direct=False))
        assert direct.direct and not hdr.direct, (name, techniques)
        image = direct.image_array().astype(np.int64)
        step = np.abs(image - hdr.image_array().astype(np.int64)).max()
        assert step <= 1, f"{name} {techniques} exposure {exposure} {tone}: {step} steps from the HDR path's image"
        np.testing.assert_array_equal(direct.color, hdr.color)  # rendered again in linear colour: the same pixels
        # The published curves in numpy on the linear colour (rgba16float rounds it: one step more at most).
        expected = srgb_encoded(CURVES[tone](np.maximum(exposure * hdr.color[..., :3].astype(np.float64), 0))) * 255
        assert np.abs(image[..., :3] - expected).max() <= 1.5, (name, techniques, exposure, tone)


def test_a_direct_frame_draws_no_linear_colour_target_and_no_present_pass(renderer):
    scene = cs.demo_scene("demo")
    frame = renderer.render(scene, scene.camera)
    assert frame.direct and frame._targets.hdr is None
    assert "present" not in frame.steps
    assert renderer.render(scene, scene.camera, cs.Recipe(direct=False))._targets.hdr is not None


@pytest.mark.parametrize("techniques", [("edges",), ("aa4",)])
def test_frames_reading_the_linear_colour_stay_hdr(renderer, techniques):
    """The Sobel lines multiply the linear colour (a stage without `direct`); accumulation is a frame driver."""
    scene = cs.demo_scene("npr")
    recipe = recipe_from_techniques(techniques)
    frame = renderer.render(scene, scene.camera, recipe)
    assert not frame.direct and frame._targets.hdr is not None


def test_a_recipe_choosing_a_float_target_or_no_direct_frame_renders_hdr(renderer):
    """Recipe(color_format="rgba32float") is chosen for the float colour: rendered once, into that target."""
    scene = cs.demo_scene("demo")
    for recipe in (cs.Recipe(color_format="rgba32float"), cs.Recipe(direct=False)):
        frame = renderer.render(scene, scene.camera, recipe)
        assert not frame.direct and frame._targets.hdr.format == recipe.color_format


def test_a_stage_that_does_not_say_direct_keeps_the_hdr_path(renderer):
    """The renderer asks each stage (Stage.direct), not a list of techniques: a new record's stage that says
    nothing (test_registry's toy: a grey full-screen pass, linear 0.5) gets the linear target, and its pass shows
    in the image through the present pass."""
    from test_registry import GREY, _toy_record

    ToyGrey, toy = _toy_record()
    scene = cs.demo_scene("demo")
    with registry.registered(toy):
        frame = renderer.render(scene, scene.camera, cs.Recipe(options=(ToyGrey(),), exposure=1 / GREY))
        assert not frame.direct
        assert (frame.image_array()[..., :3] == 255).all()  # linear 0.5 × exposure 2 = 1: white
        assert renderer.render(scene, scene.camera).direct


def test_colour_of_a_direct_frame_after_the_scene_changed_is_refused(renderer):
    scene = _bright_backdrop()
    frame = renderer.render(scene, scene.camera)
    frame.image_array()
    scene.add(cs.Mesh.box((0.5, 0.5, 0.5)), material=cs.Material(), transform=cs.math3d.translate((1.5, 0, 0)))
    with pytest.raises(cs.ChiaroscuroError, match=r"scene changed.*Recipe\(direct=False\)"):
        frame.color
    assert frame.image_array().shape == (SIZE[1], SIZE[0], 4)  # the image it drew stays readable


def _swap_environment(scene):
    scene.environment = cs.Environment.constant((4.0, 0.2, 0.2), 16)


def _replace_light(scene):
    scene.lights[0] = cs.DirectionalLight(direction=(0.3, -1.0, 0.4), color=(0.2, 1.0, 0.3))  # the list, not set_light


def _bake_again(scene):
    from chiaroscuro.bake.ambient import bake_ambient_occlusion

    bake_ambient_occlusion(scene, 8, 0.05, 1, cache=False)


@pytest.mark.parametrize("scene_name, techniques, change", [("demo", (), _swap_environment), ("spheres", (), _replace_light),
                                                             ("ambient", ("ao",), _bake_again)],
                         ids=["environment", "light-list", "ao-bake"])
def test_colour_of_a_direct_frame_after_a_change_its_version_missed_is_refused(renderer, scene_name, techniques, change):
    """Review finding: changes that move no Scene.version (an assigned environment, the light list edited in place, a
    newer AO bake) were rendered again and handed back as the frame's colour, a different picture from its image."""
    scene = cs.demo_scene(scene_name)
    frame = renderer.render(scene, scene.camera, recipe_from_techniques(techniques))
    image = frame.image_array().copy()
    change(scene)
    with pytest.raises(cs.ChiaroscuroError, match=r"scene changed.*Recipe\(direct=False\)"):
        frame.color
    np.testing.assert_array_equal(frame.image_array(), image)  # the image it drew stays readable


def test_colour_of_a_direct_frame_after_the_registered_techniques_changed_is_refused(renderer):
    """Rendering the colour again needs the techniques that made the frame: a record removed since is refused."""
    from test_registry import _toy_record

    _, toy = _toy_record()
    scene = cs.demo_scene("demo")
    with registry.registered(toy):
        kept = renderer.render(scene, scene.camera)
        inside = kept.color  # read while the record is there: rendered again now
        dropped = renderer.render(scene, scene.camera)
    np.testing.assert_array_equal(kept.color, inside)
    with pytest.raises(cs.ChiaroscuroError, match=r"registered techniques changed.*Recipe\(direct=False\)"):
        dropped.color


def test_direct_frames_stay_valid_when_their_targets_are_reused(renderer):
    """Three live frames on a two-target pool: the oldest copies its image out; its colour still renders exactly."""
    scene = cs.demo_scene("demo")
    first = renderer.render(scene, scene.camera, cs.Recipe(exposure=1.5))
    later = [renderer.render(scene, scene.camera, cs.Recipe(exposure=e)) for e in (0.5, 0.75, 1.25)]
    assert first._targets is None  # evicted
    reference = renderer.render(scene, scene.camera, cs.Recipe(exposure=1.5, direct=False))
    assert np.abs(first.image_array().astype(int) - reference.image_array().astype(int)).max() <= 1
    np.testing.assert_array_equal(first.color, reference.color)
    # Each exposure got its own pipelines (the bundle keys hold the display constants): darker with less exposure.
    means = [f.image_array()[..., :3].mean() for f in later]
    assert means[0] < means[1] < means[2]


@pytest.mark.parametrize("fmt", ["rgba8unorm-srgb", "bgra8unorm"])
def test_a_direct_frame_presents_to_a_window_texture_as_its_image(renderer, fmt):
    """Renderer.present (the window) of a direct frame copies its 8-bit image, with or without an -srgb format."""
    from chiaroscuro.gpu.flags import TU
    from chiaroscuro.gpu.readback import Readback

    scene = cs.demo_scene("environment")
    recipe = cs.Recipe(exposure=1.7, tone_mapping="aces")
    frame = renderer.render(scene, scene.camera, recipe)
    hdr = renderer.render(scene, scene.camera, recipe.with_(direct=False))
    gpu = renderer.gpu
    window = gpu.device.create_texture(size=(*SIZE, 1), format=fmt, usage=TU.RENDER_ATTACHMENT | TU.COPY_SRC | TU.TEXTURE_BINDING)
    renderer.present(frame, window)
    shown = Readback(gpu).texture(window).astype(np.int64)
    if fmt.startswith("bgra"):
        shown = shown[..., [2, 1, 0, 3]]
    assert frame.direct
    assert np.abs(shown[..., :3] - hdr.image_array()[..., :3].astype(np.int64)).max() <= 1


def test_direct_must_be_true_or_false():
    with pytest.raises(cs.InputError, match="direct must be True or False"):
        cs.Recipe(direct="yes")


@pytest.mark.parametrize("outputs, directs", [(["color.png"], [True]), (["color.npy", "depth.npy"], [False]),
                                              (["color.png", "color.npy"], [True, False])])
def test_a_batch_frame_writing_only_linear_colour_renders_it_once(tmp_path, monkeypatch, outputs, directs):
    """A job that writes the float colour and no PNG renders HDR, once per frame; one writing the PNG renders
    direct (its image is `chiaroscuro render`'s), and renders the colour again only if it writes that too."""
    from chiaroscuro.batch import worker
    from chiaroscuro.batch.job import load_job

    job = load_job({"scene": "spheres", "camera": {"turntable": {"frames": 1}}, "size": "48x32", "outputs": outputs,
                    "output": str(tmp_path / "job")})
    seen = []
    render = cs.Renderer.render

    def counted(self, scene, camera, recipe=None):
        frame = render(self, scene, camera, recipe)
        seen.append(frame.direct)
        return frame

    monkeypatch.setattr(cs.Renderer, "render", counted)
    (tmp_path / "job" / worker.FRAMES).mkdir(parents=True)
    records = worker.render_frames(job.key, job.scene, list(job.frames), job.outputs, str(tmp_path / "job"))
    assert seen == directs and len(records) == 1
    if "color.npy" in outputs:
        scene = cs.demo_scene("spheres")
        camera = job.frames[0].camera.camera(scene)
        expected = render(cs.Renderer(48, 32), scene, camera, cs.Recipe(direct=False)).color
        np.testing.assert_array_equal(np.load(tmp_path / "job" / records[0]["files"]["color.npy"]), expected)


def test_the_direct_field_keeps_the_recipes_earlier_fields_in_their_places():
    """Review finding: `direct` sat between tone_mapping and shadows, so every field from the fifth on moved by one
    for a caller giving them by position; it is the last field before `options` now."""
    import dataclasses

    names = [f.name for f in dataclasses.fields(cs.Recipe)]
    assert names[:6] == ["shading", "color_format", "exposure", "tone_mapping", "shadows", "shadow_map_size"]
    assert names[-2:] == ["direct", "options"]
