"""The interactive window: orbit a scene with the mouse, any recipe.

    chiaroscuro view demo            # or: python -m chiaroscuro.viewer demo
    cs.Viewer(scene).run()

Left drag orbits around the scene (the centre of its bounds, seen along
the camera's view axis), right drag (or shift + left) pans, the wheel zooms
by a factor per step; pan, zoom limits and clip planes scale with the
scene's bounding radius, so a model 24 units away behaves like one 2 units
away.  The title shows the frames per second.  The window comes from rendercanvas (glfw, Qt, ...; the
`window` extra installs rendercanvas and glfw); the same Viewer draws into
rendercanvas's offscreen canvas, which is how it is tested.
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .render import Recipe, Renderer
from .scene import Camera


def orbit_target(camera: Camera, bounds) -> np.ndarray:
    """The point the viewer orbits: the centre of the scene's bounds (2×3) moved onto the camera's view
    axis, so the first frame shows exactly what the camera sees (a framing camera looks at the centre
    itself).  A centre behind the camera (or on it) falls back to the bounding radius in front."""
    lo, hi = np.asarray(bounds, float)
    centre = (lo + hi) / 2
    depth = float(np.dot(centre - camera.eye, camera.forward))
    if depth <= 1e-9:
        depth = max(bounding_radius(bounds), 1e-3)
    return camera.eye + camera.forward * depth


def bounding_radius(bounds) -> float:
    """Half the diagonal of a 2×3 box (never 0, so rates stay finite for a single point)."""
    lo, hi = np.asarray(bounds, float)
    return max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)


@dataclass
class OrbitControl:
    """A camera on a sphere around `target`: yaw about +y, pitch above the horizon, distance.

    `radius` is the scene's bounding radius: zoom stays within [radius/1000, radius·1000] and the clip
    planes follow the distance, so the scene is never cut away however far one zooms (None keeps the
    near/far planes as given)."""

    target: np.ndarray
    distance: float
    yaw: float  # radians, 0 = looking down −z
    pitch: float  # radians
    fov_y: float = 45.0
    near: float = 0.1
    far: float | None = 100.0
    degrees_per_pixel: float = 0.4
    radius: float | None = None
    zoom_factor: float = 1.1  # distance × this per wheel step

    @staticmethod
    def from_camera(camera: Camera, target=None, radius: float | None = None) -> "OrbitControl":
        eye = camera.eye
        fwd = camera.forward
        target = np.asarray(target if target is not None else eye + fwd * max(np.linalg.norm(eye), 1.0), float)
        offset = eye - target
        dist = float(np.linalg.norm(offset))
        yaw = math.atan2(offset[0], offset[2])
        pitch = math.asin(max(-1.0, min(1.0, offset[1] / dist)))
        return OrbitControl(target, dist, yaw, pitch, camera.fov_y, camera.near, camera.far, radius=radius)

    @staticmethod
    def for_scene(camera: Camera, bounds) -> "OrbitControl":
        """Orbit about the scene's bounds (orbit_target) at rates scaled to its bounding radius."""
        return OrbitControl.from_camera(camera, orbit_target(camera, bounds), bounding_radius(bounds))

    @property
    def eye(self) -> np.ndarray:
        cp = math.cos(self.pitch)
        return self.target + self.distance * np.array([cp * math.sin(self.yaw), math.sin(self.pitch), cp * math.cos(self.yaw)])

    def clip_planes(self) -> tuple:
        """(near, far): the given ones, or with a radius, the eye's distance range to the bounding sphere."""
        if self.radius is None:
            return self.near, self.far
        d, r = self.distance, self.radius
        return max(d - 1.5 * r, (d + r) * 1e-4), d + 2.0 * r

    def camera(self) -> Camera:
        near, far = self.clip_planes()
        return Camera.look_at(tuple(self.eye), tuple(self.target), (0, 1, 0), fov_y=self.fov_y, near=near, far=far)

    def rotate(self, dx_pixels: float, dy_pixels: float):
        step = math.radians(self.degrees_per_pixel)
        self.yaw -= dx_pixels * step
        self.pitch = max(-1.5, min(1.5, self.pitch + dy_pixels * step))

    def pan(self, dx_pixels: float, dy_pixels: float, height_pixels: int):
        """Move the target so the point under the cursor at the target's depth follows the cursor."""
        view = self.camera().view
        right, up = view[0, :3], view[1, :3]
        scale = 2 * self.distance * math.tan(math.radians(self.fov_y) / 2) / max(height_pixels, 1)
        self.target = self.target - right * dx_pixels * scale + up * dy_pixels * scale

    def zoom(self, wheel_steps: float):
        """Multiply the distance by zoom_factor per step (positive: away), within the radius's limits."""
        low, high = (1e-3, math.inf) if self.radius is None else (self.radius * 1e-3, self.radius * 1e3)
        self.distance = min(high, max(low, self.distance * self.zoom_factor ** wheel_steps))


class FrameRate:
    """Frames per second over the last `window` seconds of draws (times from time.perf_counter)."""

    def __init__(self, window: float = 1.0):
        self.window = window
        self._times: list[float] = []

    def tick(self, now: float | None = None) -> float | None:
        """Record one frame drawn at `now`; the rate, or None until two frames were drawn."""
        now = time.perf_counter() if now is None else now
        self._times.append(now)
        while len(self._times) > 2 and now - self._times[0] > self.window:
            self._times.pop(0)
        if len(self._times) < 2 or now <= self._times[0]:
            return None
        return (len(self._times) - 1) / (now - self._times[0])


def window_title(title: str, fps: float | None) -> str:
    return title if fps is None else f"{title} — {fps:.1f} fps"


class Viewer:
    def __init__(self, scene, recipe: Recipe | None = None, camera: Camera | None = None, canvas=None,
                 size=(960, 640), title="chiaroscuro"):
        _check_viewer_arguments(scene, recipe, camera, size)
        self.scene = scene
        self.recipe = recipe or Recipe()
        camera = camera or scene.camera
        if camera is None:
            raise InputError("the viewer needs a camera: pass camera= or give the scene a default camera")
        if scene.objects:
            self.orbit = OrbitControl.for_scene(camera, scene.bounds())
        else:  # nothing to frame: orbit a point in front of the camera
            self.orbit = OrbitControl.from_camera(camera, camera.eye + camera.forward)
        if canvas is None:
            canvas = _window_canvas(size, title)
        self.canvas = canvas
        self.title = title
        self.frame_rate = FrameRate()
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
        fps = self.frame_rate.tick()
        if fps is not None:
            self.canvas.set_title(window_title(self.title, fps))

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


def _check_viewer_arguments(scene, recipe, camera, size):
    """Wrong types are one sentence here, not an AttributeError from deep inside the first frame."""
    from .scene import Scene

    if not isinstance(scene, Scene):
        raise InputError(f"the viewer needs a chiaroscuro Scene (e.g. cs.demo_scene('demo')), got {type(scene).__name__}")
    if recipe is not None and not isinstance(recipe, Recipe):
        raise InputError(f"the viewer's recipe must be a chiaroscuro Recipe, got {type(recipe).__name__}")
    if camera is not None and not isinstance(camera, Camera):
        raise InputError(f"the viewer's camera must be a chiaroscuro Camera, got {type(camera).__name__}")
    ok = isinstance(size, (tuple, list)) and len(size) == 2 and all(
        isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= 16384 for n in size)
    if not ok:
        raise InputError(f"the window size must be two whole numbers of pixels from 1 to 16384, got {size!r}")


def _window_canvas(size, title):
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise InputError("no screen found (neither DISPLAY nor WAYLAND_DISPLAY is set); use `chiaroscuro render` to write images")
    try:
        from rendercanvas.auto import RenderCanvas
    except ImportError:
        raise InputError("the window needs rendercanvas and glfw: pip install 'chiaroscuro[window]'") from None
    return RenderCanvas(size=size, title=title)
