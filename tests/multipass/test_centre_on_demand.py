"""An accumulated frame's depth, stencil, visibility masks and AOVs are the centre sample's — the frame's own camera,
un-jittered, at time 0 — which the frame renders only when one of them is first read (techniques/multipass
accumulate.CENTRE_SAMPLE, render/frame.py).  Checked against analytic pixel-centre coverage (a wrong camera, a
jittered, moved-lens or later-time one, flips pixels along a slanted edge), against a plain frame of the same
camera (the same arrays, bit for bit, whatever is read first and after the frame's targets were reused), and the
refusals once the scene or the registered techniques changed."""

import numpy as np
import pytest

import chiaroscuro.techniques  # noqa: F401  (registers the multipass record)
from chiaroscuro import demo_scene
from chiaroscuro.errors import ChiaroscuroError
from chiaroscuro.render import registry
from chiaroscuro.render.recipe import Recipe, recipe_from_techniques
from chiaroscuro.render.renderer import Renderer
from chiaroscuro.scene.camera import Camera
from chiaroscuro.scene.lights import DirectionalLight
from chiaroscuro.scene.material import Material
from chiaroscuro.scene.mesh import Mesh
from chiaroscuro.scene.scene import Scene

W = H = 64
EYE_Z, PLANE_DEPTH = 5.0, 8.0  # the camera at z = 5 looking down −z; the triangle at view depth 8 (3 behind focus)
UNLIT = Recipe(shading="unlit")
# The triangle's corners in pixel coordinates (the A→B edge crosses every row at another fraction of a pixel).
CORNERS_PX = np.array([[10.3, -50.0], [40.77, 120.0], [-200.0, 30.0]])


@pytest.fixture(scope="module")
def renderer():
    return Renderer(W, H)


def cameras():
    ortho = Camera.look_at((0, 0, EYE_Z), (0, 0, 0), orthographic=True, ortho_height=2.0, near=0.5, far=20.0)
    perspective = Camera.look_at((0, 0, EYE_Z), (0, 0, 0), fov_y=40.0, near=0.5, far=20.0)  # focus at 5
    return ortho, perspective


def pixel_to_world(camera, px, py, depth):
    """The point at view depth `depth` seen through framebuffer pixel coordinates (px, py) by `camera` (looking down
    −z from (0, 0, EYE_Z)): orthographic half-height 1, or perspective tan(fov/2)·depth."""
    ndc_x, ndc_y = 2.0 * px / W - 1.0, 1.0 - 2.0 * py / H
    half = camera.ortho_height / 2.0 if camera.orthographic else np.tan(np.radians(camera.fov_y) / 2.0) * depth
    return (ndc_x * half * W / H, ndc_y * half, EYE_Z - depth)


def triangle_scene(camera):
    scene = Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    vertices = np.array([pixel_to_world(camera, px, py, PLANE_DEPTH) for px, py in CORNERS_PX])
    scene.add(Mesh.from_arrays(vertices, np.array([[0, 1, 2]])), material=Material(two_sided=True), name="triangle")
    return scene


def centre_coverage():
    """(pixels whose centre the triangle covers for the un-jittered camera, pixels clear of its edges by 1/64 px
    (the rasteriser's sub-pixel snapping decides closer ones)), the triangle's edges straight lines in pixels."""
    y, x = np.mgrid[0:H, 0:W] + 0.5
    inside, clear = np.ones((H, W), bool), np.ones((H, W), bool)
    for i in range(3):
        a, b, c = CORNERS_PX[i], CORNERS_PX[(i + 1) % 3], CORNERS_PX[(i + 2) % 3]
        normal = np.array([b[1] - a[1], a[0] - b[0]]) / np.hypot(*(b - a))
        distance = (x - a[0]) * normal[0] + (y - a[1]) * normal[1]
        inside &= distance * np.dot(c - a, normal) > 0
        clear &= np.abs(distance) > 1 / 64
    return inside, clear


@pytest.mark.parametrize("case", ["aa8", "aa8 + shadow map (per sub-frame)", "motion blur", "dof", "aa16, two groups"])
def test_depth_is_the_centre_samples_whatever_the_sub_frames_saw(renderer, case):
    ortho, perspective = cameras()
    camera = perspective if case == "dof" else ortho
    scene = triangle_scene(camera)
    recipe = {"aa8": UNLIT.with_(samples=8), "aa8 + shadow map (per sub-frame)": Recipe(samples=8, shadows="map"),
              "motion blur": UNLIT.with_(shutter=0.5), "dof": UNLIT.with_(aperture=0.4, samples=8),
              "aa16, two groups": UNLIT.with_(samples=16)}[case]
    if case == "motion blur":
        scene.objects[0].velocity = (0.9, 0.4, 0.0)  # 29 × 13 px per second: sub-frames at t > 0 are moved
    if "shadow" in case:
        scene.add_light(DirectionalLight(direction=(0.0, 0.0, -1.0)))
    frame = renderer.render(scene, camera, recipe)
    frame.image_array()
    depth = frame.depth
    inside, clear = centre_coverage()
    drawn = np.isfinite(depth)
    wrong = np.count_nonzero((drawn != inside) & clear)
    print(f"{case}: {np.count_nonzero(inside)} px covered at the centre sample, {wrong} differ; passes {frame.passes}")
    assert wrong == 0
    np.testing.assert_allclose(depth[inside & clear], PLANE_DEPTH, rtol=1e-5)
    assert np.array_equal(frame.aov("object_id") == 0, drawn)


def _reads(frame, lights):
    out = {"depth": frame.depth, "depth_ndc": frame.depth_ndc, "stencil": frame.aov("stencil"),
           **{name: frame.aov(name) for name in ("normal", "position", "object_id")}}
    out.update({f"visibility{i}": frame.aov("visibility", light=i) for i in range(lights)})
    return {key: np.array(value, copy=True) for key, value in out.items()}


@pytest.mark.parametrize("techniques", [("blinn-phong", "aa8"), ("blinn-phong", "shadow-map", "aa4"),
                                        ("blinn-phong", "motion-blur"), ("blinn-phong", "dof"),
                                        ("toon", "contours", "aa4"), ("planar", "motion-blur")])
def test_depth_and_aovs_are_a_plain_frames_whatever_is_read_first(renderer, techniques):
    """The same arrays as a plain frame of the camera (no accumulation) — read before the colour, after it, and
    after the frame's targets went to later frames — and the colour and image the same whether or not they were."""
    scene = demo_scene("multipass")
    recipe = recipe_from_techniques(techniques)
    accumulation = dict(samples=1, aperture=0.0, shutter=0.0)
    plain = _reads(renderer.render(scene, scene.camera, recipe.with_(**accumulation)), len(scene.lights))
    first = renderer.render(scene, scene.camera, recipe)
    read_first = _reads(first, len(scene.lights))
    colour_first, image_first = first.color.copy(), first.image_array().copy()
    later = renderer.render(scene, scene.camera, recipe)
    colour_later, image_later = later.color.copy(), later.image_array().copy()
    # The pool's two target sets of this format taken by frames still alive: `later` copied what it holds into numpy.
    held = [renderer.render(scene, scene.camera, recipe) for _ in range(2)]
    assert later._targets is None and all(frame._targets is not None for frame in held)
    read_later = _reads(later, len(scene.lights))
    unread = renderer.render(scene, scene.camera, recipe)
    assert np.array_equal(unread.color, colour_first) and np.array_equal(unread.image_array(), image_first)
    assert np.array_equal(colour_later, colour_first) and np.array_equal(image_later, image_first)
    for key, value in plain.items():
        for name, read in (("read first", read_first), ("read after reuse", read_later)):
            assert np.array_equal(read[key], value, equal_nan=True), f"{key}, {name}"


def test_the_centre_sample_is_rendered_once_and_only_when_read(renderer, monkeypatch):
    scene = demo_scene("multipass")
    recipe = recipe_from_techniques(("blinn-phong", "aa8"))
    renders = []
    original = Renderer._render
    monkeypatch.setattr(Renderer, "_render", lambda self, *a: renders.append(a[3]) or original(self, *a))
    frame = renderer.render(scene, scene.camera, recipe)
    frame.color, frame.image_array()
    assert len(renders) == 1 and frame.passes.count("scene") == 8 and frame.passes[-1] == "resolve"
    assert "depth" not in frame.passes  # the centre's depth pass was the frame's before it was rendered on demand
    frame.depth, frame.aov("stencil"), frame.aov("normal"), frame.coverage, frame.depth_ndc
    assert [driver.name for driver in renders[1:]] == ["the accumulation buffer's centre sample"]


def test_depth_after_the_scene_or_the_techniques_changed_is_refused(renderer):
    scene = demo_scene("multipass")
    recipe = recipe_from_techniques(("blinn-phong", "aa4"))
    frame = renderer.render(scene, scene.camera, recipe)
    frame.image_array()
    scene.objects[0].transform = scene.objects[0].transform  # any change moves the scene's version
    with pytest.raises(ChiaroscuroError, match="the scene changed after this frame was rendered with accumulation; "
                                               r"read Frame.depth and Frame.aov\(...\) before changing the scene"):
        frame.depth
    frame = renderer.render(scene, scene.camera, recipe)
    with registry.registered(registry.Technique("test: another record")):
        with pytest.raises(ChiaroscuroError, match="the registered techniques changed after this frame was rendered "
                                                   "with accumulation"):
            frame.aov("visibility", light=0)
    frame.aov("object_id")  # the records are the frame's again
