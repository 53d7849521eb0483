"""Cameras: perspective (finite or infinite far plane) and orthographic, with sub-pixel jitter.

`fov_y` is the full vertical field of view in degrees; the aspect ratio is
taken from the target at render time (width / height).  Pixel centres are
at half-integers and row 0 is the top of the image.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .. import math3d
from ..errors import InputError
from .frozen import frozen

#: Full vertical field of view, degrees: below 1e-3 or near 180 the projection's scale 1/tan(fov/2)
#: (or its inverse) leaves 32-bit float range or precision and nothing is drawn.
MIN_FOV, MAX_FOV = 1e-3, 179.9
#: Near/far distances, ortho heights, view-matrix entries: GPU uniforms and depth are 32-bit floats, so
#: products like near·far must stay far inside their ±3.4e38 range (far=1e300 gave NaN depth, issue #8).
MIN_DISTANCE, MAX_DISTANCE = 1e-15, 1e15
#: far / near of a finite far plane (reversed-Z float depth: near/d stays a normal float32 down to far).
MAX_DEPTH_RANGE = 1e12
VIEW_HINT = ("a camera's view matrix is read-only; make a new camera instead, e.g. Camera.look_at(eye, target) or "
             "dataclasses.replace(camera, view=new_view)")


def _number(value) -> bool:
    """A finite real number (not a bool, not a string)."""
    return isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool) and math.isfinite(value)


def _point(value, name: str) -> np.ndarray:
    """Three finite numbers, or one sentence naming the argument."""
    try:
        v = np.asarray(value, np.float64).reshape(-1)
    except (TypeError, ValueError):
        v = np.zeros(0)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(f"a camera's {name} must be three finite numbers, got {value!r}")
    return v


@dataclass(frozen=True)
class Camera:
    view: np.ndarray  # 4×4 world -> view (view space looks down −z)
    fov_y: float = 45.0
    near: float = 0.1
    far: float | None = 100.0  # None or inf: infinite far plane
    orthographic: bool = False
    ortho_height: float = 2.0  # full vertical extent of an orthographic view
    jitter: tuple = (0.0, 0.0)  # sub-pixel shift of the image in pixels (+x right, +y up)
    far_epsilon: float = 0.0  # Everitt–Kilgard nudge for the infinite far plane
    #: Distance from the eye to the look-at target (Camera.look_at): where depth of field focuses by default.
    target_distance: float | None = None
    #: True: near/far are refitted to the scene's bounds at every render (framing cameras), so objects
    #: added later are not clipped; False: near/far as given.
    fit_to_scene: bool = False

    def __post_init__(self):
        try:
            view = np.asarray(self.view, dtype=np.float64)
        except (TypeError, ValueError):
            view = np.zeros(0)
        if view.shape != (4, 4) or not np.all(np.isfinite(view)):
            raise InputError("a camera's view matrix must be a finite 4x4 matrix")
        if np.abs(view).max() > MAX_DISTANCE or abs(np.linalg.det(view[:3, :3])) < 1e-12:
            raise InputError(f"a camera's view matrix must be invertible with entries within ±{MAX_DISTANCE:g}; "
                             "build it with Camera.look_at(eye, target)")
        object.__setattr__(self, "view", frozen(view, VIEW_HINT))
        if not self.orthographic and not (_number(self.fov_y) and MIN_FOV <= self.fov_y <= MAX_FOV):
            raise InputError(f"fov_y must be between {MIN_FOV:g} and {MAX_FOV:g} degrees (the full vertical field of view), "
                             f"got {self.fov_y!r}")
        if not (_number(self.near) and self.near > 0.0):
            raise InputError(f"the near plane must be at a positive distance, got {self.near!r}")
        if not MIN_DISTANCE <= self.near <= MAX_DISTANCE:
            raise InputError(f"the near plane must be at a distance between {MIN_DISTANCE:g} and {MAX_DISTANCE:g}, got {self.near!r}")
        if self.far is not None:
            if not isinstance(self.far, (int, float, np.floating, np.integer)) or isinstance(self.far, bool) \
                    or math.isnan(self.far) or self.far == -math.inf:
                raise InputError(f"the far plane must be a distance or None/inf for an infinite far plane, got {self.far!r}")
            if math.isfinite(self.far) and not self.far > self.near:
                raise InputError(f"the far plane ({self.far}) must be farther than the near plane ({self.near})")
            if math.isfinite(self.far) and self.far > MAX_DISTANCE:
                raise InputError(f"the far plane must be at most {MAX_DISTANCE:g} away (32-bit floats on the GPU), got {self.far!r}; "
                                 "use far=None for an infinite far plane")
            if math.isfinite(self.far) and self.far / self.near > MAX_DEPTH_RANGE:
                raise InputError(f"far / near must be at most {MAX_DEPTH_RANGE:g}, got {self.far / self.near:.3g}; bring the near "
                                 "plane closer to the scene or use far=None for an infinite far plane")
        if self.orthographic and not (_number(self.ortho_height) and MIN_DISTANCE <= self.ortho_height <= MAX_DISTANCE):
            raise InputError(f"an orthographic camera needs a positive ortho_height between {MIN_DISTANCE:g} and "
                             f"{MAX_DISTANCE:g}, got {self.ortho_height!r}")
        if self.target_distance is not None and not (_number(self.target_distance) and 0 < self.target_distance <= MAX_DISTANCE):
            raise InputError(f"a camera's target distance must be a positive number up to {MAX_DISTANCE:g}, got {self.target_distance!r}")
        jitter = tuple(self.jitter) if isinstance(self.jitter, (tuple, list, np.ndarray)) else ()
        if len(jitter) != 2 or not all(_number(j) and abs(j) <= MAX_DISTANCE for j in jitter):
            raise InputError(f"a camera's jitter must be two finite numbers of pixels (dx, dy), got {self.jitter!r}")
        if not (_number(self.far_epsilon) and 0.0 <= self.far_epsilon < 1.0):
            raise InputError(f"a camera's far_epsilon must be a number in [0, 1), got {self.far_epsilon!r}")

    @staticmethod
    def look_at(eye, target, up=(0, 1, 0), fov_y=45.0, near=0.1, far=100.0, **kwargs) -> "Camera":
        """A camera at `eye` looking at `target` (remembered as `target_distance`)."""
        eye, target, up = (_point(v, name) for v, name in ((eye, "eye"), (target, "target"), (up, "up")))
        distance = float(np.linalg.norm(target - eye))
        kwargs.setdefault("target_distance", distance if distance > 0 and math.isfinite(distance) else None)
        return Camera(view=math3d.look_at(eye, target, up), fov_y=fov_y, near=near, far=far, **kwargs)

    @property
    def infinite(self) -> bool:
        return not self.orthographic and (self.far is None or math.isinf(self.far))

    @property
    def eye(self) -> np.ndarray:
        return np.linalg.inv(self.view)[:3, 3]

    @property
    def forward(self) -> np.ndarray:
        return -self.view[2, :3]

    def with_jitter(self, dx: float, dy: float) -> "Camera":
        return replace(self, jitter=(float(dx), float(dy)))

    def with_far(self, far) -> "Camera":
        """This camera with far plane `far`, kept as given (no longer fitted to the scene)."""
        return replace(self, far=far, fit_to_scene=False)

    def fitted_to(self, bounds, aspect: float) -> "Camera":
        """With fit_to_scene: near/far just around the part of the 2×3 world box `bounds` inside this camera's
        view (aspect = width / height), what the renderer does each frame; unchanged otherwise, or when
        none of the box is in view."""
        if not self.fit_to_scene:
            return self
        depths = _visible_box_depths(self.view, np.asarray(bounds, np.float64), self._side_planes(aspect))
        if depths.size == 0 or not depths.max() > 0.0:
            return self
        nearest, deepest = float(depths.min()), float(depths.max())
        margin = 0.02 * (deepest - nearest) + 1e-6 * deepest  # faces on the box (and a pixel of jitter) are kept
        far = deepest + margin
        # 1e-3 × far: the closest near plane that still leaves depth precision (eye inside the box).
        near = max(nearest - margin, far * 1e-3)
        return replace(self, near=near, far=far)

    def _side_planes(self, aspect: float) -> np.ndarray:
        """4×4: the view's left/right/bottom/top bounds as rows r with r·(x, y, depth, 1) <= 0 in view space."""
        if self.orthographic:
            hy = self.ortho_height / 2.0
            hx = hy * aspect
            return np.array([[1, 0, 0, -hx], [-1, 0, 0, -hx], [0, 1, 0, -hy], [0, -1, 0, -hy]], np.float64)
        ty = math.tan(math.radians(self.fov_y) / 2.0)
        tx = ty * aspect
        return np.array([[1, 0, -tx, 0], [-1, 0, -tx, 0], [0, 1, -ty, 0], [0, -1, -ty, 0]], np.float64)

    def projection(self, width: int, height: int) -> np.ndarray:
        """4×4 view -> clip (WebGPU, reversed-Z: near -> 1, far or infinity -> 0) for a width×height target,
        jitter included."""
        aspect = width / height
        if self.orthographic:
            h = self.ortho_height / 2.0
            far = self.far if self.far is not None and math.isfinite(self.far) else 1e4
            proj = math3d.orthographic(-h * aspect, h * aspect, -h, h, self.near, far)
        else:
            far = None if self.infinite else self.far
            proj = math3d.perspective(self.fov_y, aspect, self.near, far, epsilon=self.far_epsilon)
        # The renderer's one depth convention (gpu/state.py): reversed-Z, precision independent of near.
        proj = math3d.reverse_depth(proj)
        if self.jitter != (0.0, 0.0):
            proj = math3d.jitter_projection(proj, self.jitter[0], self.jitter[1], width, height)
        return proj

    def view_projection(self, width: int, height: int) -> np.ndarray:
        return self.projection(width, height) @ self.view

    @property
    def depth_mode(self) -> str:
        """How the readback linearises depth for this camera."""
        return "orthographic" if self.orthographic else ("infinite" if self.infinite else "perspective")

    @property
    def linear_far(self) -> float:
        if self.orthographic:
            return self.far if self.far is not None and math.isfinite(self.far) else 1e4
        return float("inf") if self.infinite else float(self.far)

    def pixel_rays(self, width: int, height: int):
        """World-space ray origins and unit directions through pixel centres (H×W×3 each)."""
        inv = np.linalg.inv(self.view_projection(width, height))
        xs = (np.arange(width) + 0.5) / width * 2 - 1
        ys = 1 - (np.arange(height) + 0.5) / height * 2
        x, y = np.meshgrid(xs, ys)
        # Reversed-Z: depth 1 is the near plane (0 would be infinity for an infinite far plane).
        near = np.stack([x, y, np.ones_like(x), np.ones_like(x)], -1) @ inv.T
        farp = np.stack([x, y, np.full_like(x, 0.5), np.ones_like(x)], -1) @ inv.T
        near = near[..., :3] / near[..., 3:]
        farp = farp[..., :3] / farp[..., 3:]
        d = farp - near
        return near, d / np.linalg.norm(d, axis=-1, keepdims=True)


def _visible_box_depths(view: np.ndarray, bounds: np.ndarray, side_planes: np.ndarray) -> np.ndarray:
    """View depths of the corners of (box ∩ view's sides ∩ in front of the eye), a convex polytope: every
    feasible intersection of three of its bounding planes (at most 11 planes, 165 triples)."""
    to_view = np.array([view[0], view[1], -view[2], [0.0, 0.0, 0.0, 1.0]])  # world -> (x, y, depth, 1)
    lo, hi = bounds
    rows = [np.r_[e, -h] for e, h in zip(np.eye(3), hi)] + [np.r_[-e, l] for e, l in zip(np.eye(3), lo)]
    rows += list(side_planes @ to_view) + [np.array([0, 0, -1.0, 0]) @ to_view]  # depth >= 0
    planes = np.array(rows)  # r·(p, 1) <= 0 for p in the polytope
    scale = max(float(np.abs(bounds).max()), float(np.abs(view[:3, 3]).max()), 1.0)
    points = []
    for i in range(len(planes)):
        for j in range(i + 1, len(planes)):
            for k in range(j + 1, len(planes)):
                a = planes[[i, j, k], :3]
                if abs(np.linalg.det(a)) < 1e-12:
                    continue
                p = np.linalg.solve(a, -planes[[i, j, k], 3])
                if np.all(planes[:, :3] @ p + planes[:, 3] <= 1e-9 * scale * np.linalg.norm(planes[:, :3], axis=1)):
                    points.append(p)
    if not points:
        return np.zeros(0)
    return -(np.c_[np.array(points), np.ones(len(points))] @ view[2])
