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
