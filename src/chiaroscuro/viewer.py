"""The interactive window: orbit a scene with the mouse, any recipe.

    chiaroscuro view demo            # or: python -m chiaroscuro.viewer demo
    cs.Viewer(scene).run()

Left drag orbits around the target, right drag (or shift + left) pans,
the wheel zooms.  The window comes from rendercanvas (glfw, Qt, ...; the
`window` extra installs rendercanvas and glfw); the same Viewer draws into
rendercanvas's offscreen canvas, which is how it is tested.
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .render import Recipe, Renderer
from .scene import Camera


@dataclass
class OrbitControl:
    """A camera on a sphere around `target`: yaw about +y, pitch above the horizon, distance."""

    target: np.ndarray
    distance: float
    yaw: float  # radians, 0 = looking down −z
    pitch: float  # radians
    fov_y: float = 45.0
    near: float = 0.1
    far: float | None = 100.0
    degrees_per_pixel: float = 0.4

    @staticmethod
    def from_camera(camera: Camera, target=None) -> "OrbitControl":
        eye = camera.eye
        fwd = camera.forward
        target = np.asarray(target if target is not None else eye + fwd * max(np.linalg.norm(eye), 1.0), float)
        offset = eye - target
        dist = float(np.linalg.norm(offset))
        yaw = math.atan2(offset[0], offset[2])
        pitch = math.asin(max(-1.0, min(1.0, offset[1] / dist)))
        return OrbitControl(target, dist, yaw, pitch, camera.fov_y, camera.near, camera.far)

    @property
    def eye(self) -> np.ndarray:
        cp = math.cos(self.pitch)
        return self.target + self.distance * np.array([cp * math.sin(self.yaw), math.sin(self.pitch), cp * math.cos(self.yaw)])

    def camera(self) -> Camera:
        return Camera.look_at(tuple(self.eye), tuple(self.target), (0, 1, 0), fov_y=self.fov_y, near=self.near, far=self.far)

    def rotate(self, dx_pixels: float, dy_pixels: float):
        step = math.radians(self.degrees_per_pixel)
        self.yaw -= dx_pixels * step
        self.pitch = max(-1.5, min(1.5, self.pitch + dy_pixels * step))

    def pan(self, dx_pixels: float, dy_pixels: float, height_pixels: int):
        view = self.camera().view
        right, up = view[0, :3], view[1, :3]
        scale = 2 * self.distance * math.tan(math.radians(self.fov_y) / 2) / max(height_pixels, 1)
        self.target = self.target - right * dx_pixels * scale + up * dy_pixels * scale

    def zoom(self, wheel_steps: float):
        self.distance = max(1e-3, self.distance * 1.1 ** wheel_steps)


class Viewer:
    def __init__(self, scene, recipe: Recipe | None = None, camera: Camera | None = None, canvas=None,
                 size=(960, 640), title="chiaroscuro"):
        self.scene = scene
        self.recipe = recipe or Recipe()
        camera = camera or scene.camera
        if camera is None:
            raise InputError("the viewer needs a camera: pass camera= or give the scene a default camera")
        target = camera.eye + camera.forward * 5.0
        self.orbit = OrbitControl.from_camera(camera, target)
        if canvas is None:
            canvas = _window_canvas(size, title)
        self.canvas = canvas
        self.context = canvas.get_context("wgpu")
        self._renderer = None
        self._format = None
        self._drag = None
        canvas.add_event_handler(self._on_event, "pointer_down", "pointer_up", "pointer_move", "wheel", "resize")
        canvas.request_draw(self.draw)

    def _configure(self, width, height):
        if self._renderer is None or (self._renderer.width, self._renderer.height) != (width, height):
            self._renderer = Renderer(width, height)
            gpu = self._renderer.gpu
            self._format = self.context.get_preferred_format(gpu.adapter)
            self.context.configure(device=gpu.device, format=self._format)

    def draw(self):
        w, h = self.canvas.get_physical_size()
        if w < 1 or h < 1:
            return
        self._configure(int(w), int(h))
        frame = self._renderer.render(self.scene, self.orbit.camera(), self.recipe)
        self._renderer.present(frame, self.context.get_current_texture())
        self.last_frame = frame

    def _on_event(self, event):
        kind = event["event_type"]
        if kind == "pointer_down":
            pan = event.get("button") in (2, 3) or "Shift" in event.get("modifiers", ())
            self._drag = (event["x"], event["y"], pan)
        elif kind == "pointer_up":
            self._drag = None
        elif kind == "pointer_move" and self._drag is not None:
            x0, y0, pan = self._drag
            dx, dy = event["x"] - x0, event["y"] - y0
            if pan:
                self.orbit.pan(dx, dy, self.canvas.get_logical_size()[1])
            else:
                self.orbit.rotate(dx, dy)
            self._drag = (event["x"], event["y"], pan)
        elif kind == "wheel":
            self.orbit.zoom(np.sign(event.get("dy", 0.0)))
        self.canvas.request_draw(self.draw)

    def run(self):
        from rendercanvas.auto import loop

        loop.run()


def _window_canvas(size, title):
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise InputError("no screen found (neither DISPLAY nor WAYLAND_DISPLAY is set); use `chiaroscuro render` to write images")
    try:
        from rendercanvas.auto import RenderCanvas
    except ImportError:
        raise InputError("the window needs rendercanvas and glfw: pip install 'chiaroscuro[window]'") from None
    return RenderCanvas(size=size, title=title)
