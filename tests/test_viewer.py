"""The window, driven through rendercanvas's offscreen canvas (same code path as a real window)."""

import math

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.viewer import OrbitControl, Viewer

offscreen = pytest.importorskip("rendercanvas.offscreen", reason="the window extra (rendercanvas) is not installed")


def test_viewer_draws_what_the_renderer_renders():
    scene = cs.demo_scene("spheres")
    canvas = offscreen.RenderCanvas(size=(96, 64))
    viewer = Viewer(scene, canvas=canvas)
    shown = np.asarray(canvas.draw())
    assert shown.shape[:2] == (64, 96)
    reference = cs.Renderer(96, 64).render(scene, viewer.orbit.camera()).image_array()
    # Same linear colour, same sRGB encoding (hardware or shader): within one 8-bit step.
    assert np.abs(shown[..., :3].astype(int) - reference[..., :3].astype(int)).max() <= 1


def test_orbit_control_geometry():
    cam = cs.Camera.look_at((0, 0, 5), (0, 0, 0))
    orbit = OrbitControl.from_camera(cam, target=(0, 0, 0))
    assert np.allclose(orbit.eye, (0, 0, 5))
    orbit.degrees_per_pixel = 1.0
    orbit.rotate(-90, 0)  # dragging left by 90 px turns the eye 90° about +y
    assert np.allclose(orbit.eye, (5, 0, 0), atol=1e-9)
    orbit.rotate(0, 30)
    assert math.isclose(orbit.eye[1], 5 * math.sin(math.radians(30)), rel_tol=1e-9)
    d = orbit.distance
    orbit.zoom(1)
    assert math.isclose(orbit.distance, d * 1.1)
    before = orbit.target.copy()
    orbit.pan(10, 0, 100)
    assert np.linalg.norm(orbit.target - before) > 0 and math.isclose(np.linalg.norm(orbit.eye - orbit.target), orbit.distance)


def test_drag_events_move_the_camera():
    scene = cs.demo_scene("spheres")
    canvas = offscreen.RenderCanvas(size=(48, 32))
    viewer = Viewer(scene, canvas=canvas)
    first = np.asarray(canvas.draw()).copy()
    yaw = viewer.orbit.yaw
    for ev in ({"event_type": "pointer_down", "x": 10, "y": 10, "button": 1, "modifiers": ()},
               {"event_type": "pointer_move", "x": 40, "y": 10, "button": 1, "modifiers": ()},
               {"event_type": "pointer_up", "x": 40, "y": 10, "button": 1, "modifiers": ()}):
        viewer._on_event(ev)
    assert viewer.orbit.yaw != yaw
    second = np.asarray(canvas.draw())
    assert np.abs(second.astype(int) - first.astype(int)).max() > 10


def test_no_screen_is_a_clear_error(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    from chiaroscuro.cli import main

    assert main(["view", "spheres"]) == 2
    assert "no screen found" in capsys.readouterr().err


def _screen_of(camera, point, width=96, height=64):
    clip = camera.projection(width, height) @ camera.view @ np.append(point, 1.0)
    return clip[:3] / clip[3]


def test_viewer_orbits_about_a_far_model_and_keeps_it_in_view():
    scene = cs.Scene()
    obj = scene.add(cs.Mesh.icosphere(2, radius=2.0))
    obj.transform = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, -24.0], [0, 0, 0, 1]])
    centre = scene.bounds().mean(axis=0)
    cam = cs.Camera.look_at((0, 0, 0), (0, 0, -1))
    viewer = Viewer(scene, camera=cam, canvas=offscreen.RenderCanvas(size=(96, 64)))
    assert np.allclose(viewer.orbit.target, centre, atol=1e-9)  # the bounds' centre, on the view axis
    for ev in ({"event_type": "pointer_down", "x": 0, "y": 30, "button": 1, "modifiers": ()},
               {"event_type": "pointer_move", "x": 150, "y": 10, "button": 1, "modifiers": ()},
               {"event_type": "pointer_up", "x": 150, "y": 10, "button": 1, "modifiers": ()}):
        viewer._on_event(ev)
    moved = viewer.orbit.camera()
    assert not np.allclose(moved.eye, cam.eye)
    ndc = _screen_of(moved, centre)
    assert np.allclose(ndc[:2], 0, atol=1e-6) and 0 < ndc[2] < 1  # still in the middle of the view, not clipped
    # Wheel: the distance to the model grows by one factor per step, not by a step sized for 5 units.
    d = np.linalg.norm(moved.eye - centre)
    viewer._on_event({"event_type": "wheel", "dy": 1.0})
    assert math.isclose(np.linalg.norm(viewer.orbit.eye - centre), d * viewer.orbit.zoom_factor, rel_tol=1e-9)


def test_orbit_target_is_the_bounds_centre_seen_along_the_view_axis():
    from chiaroscuro.viewer import bounding_radius, orbit_target

    bounds = np.array([[-1.0, -1.0, -30.0], [1.0, 3.0, -20.0]])
    cam = cs.Camera.look_at((0, 1, 0), (0, 1, -25))
    assert np.allclose(orbit_target(cam, bounds), (0, 1, -25))
    off_axis = cs.Camera.look_at((5, 1, 0), (5, 1, -1))  # the centre 5 units to the left of the view axis
    assert np.allclose(orbit_target(off_axis, bounds), (5, 1, -25))
    behind = cs.Camera.look_at((0, 0, -40), (0, 0, -50))
    assert np.allclose(orbit_target(behind, bounds), (0, 0, -40 - bounding_radius(bounds)))


def test_orbit_rates_and_clip_planes_scale_with_the_scene():
    small = OrbitControl.for_scene(cs.Camera.look_at((0, 0, 2), (0, 0, 0)), np.array([[-0.5] * 3, [0.5] * 3]))
    large = OrbitControl.for_scene(cs.Camera.look_at((0, 0, 2000), (0, 0, 0)), np.array([[-500.0] * 3, [500.0] * 3]))
    for orbit, scale in ((small, 1.0), (large, 1000.0)):
        before = orbit.target.copy()
        orbit.pan(10, 0, 100)
        assert math.isclose(np.linalg.norm(orbit.target - before), scale * 2 * 2 * math.tan(math.radians(22.5)) / 10, rel_tol=1e-9)
        near, far = orbit.clip_planes()
        assert near < orbit.distance - orbit.radius and far > orbit.distance + orbit.radius
        orbit.zoom(1000)  # clamped to a thousand bounding radii
        assert math.isclose(orbit.distance, orbit.radius * 1e3)
        near, far = orbit.clip_planes()
        assert near < orbit.distance - orbit.radius and far > orbit.distance + orbit.radius


def test_frame_rate_and_title():
    from chiaroscuro.viewer import FrameRate, window_title

    rate = FrameRate(window=1.0)
    assert rate.tick(10.0) is None
    for k in range(1, 11):
        fps = rate.tick(10.0 + k * 0.05)
    assert math.isclose(fps, 20.0, rel_tol=1e-9)
    for k in range(1, 41):  # slower frames push the old ones out of the one-second window
        fps = rate.tick(10.5 + k * 0.1)
    assert math.isclose(fps, 10.0, rel_tol=1e-9)
    assert window_title("chiaroscuro", 12.345) == "chiaroscuro — 12.3 fps"


def test_viewer_shows_fps_in_the_title():
    titles = []
    canvas = offscreen.RenderCanvas(size=(32, 24))
    canvas.set_title = titles.append
    viewer = Viewer(cs.demo_scene("spheres"), canvas=canvas, title="spheres")
    canvas.draw()
    canvas.draw()
    assert titles and titles[-1].startswith("spheres — ") and titles[-1].endswith(" fps")


def test_viewer_is_exported():
    assert cs.Viewer is Viewer and "Viewer" in cs.__all__
