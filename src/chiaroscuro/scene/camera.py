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

    def __post_init__(self):
        view = np.asarray(self.view, dtype=np.float64)
        if view.shape != (4, 4) or not np.all(np.isfinite(view)):
            raise InputError("a camera's view matrix must be a finite 4x4 matrix")
        object.__setattr__(self, "view", view)
        if not self.orthographic and not (0.0 < self.fov_y < 180.0):
            raise InputError(f"fov_y must be between 0 and 180 degrees, got {self.fov_y}")
        if not self.near > 0.0:
            raise InputError(f"the near plane must be at a positive distance, got {self.near}")
        if self.far is not None:
            if math.isnan(self.far) or self.far == -math.inf:
                raise InputError(f"the far plane must be a distance or None/inf for an infinite far plane, got {self.far}")
            if math.isfinite(self.far) and not self.far > self.near:
                raise InputError(f"the far plane ({self.far}) must be farther than the near plane ({self.near})")
        if self.orthographic and not (math.isfinite(self.ortho_height) and self.ortho_height > 0):
            raise InputError(f"an orthographic camera needs a positive ortho_height, got {self.ortho_height}")

    @staticmethod
    def look_at(eye, target, up=(0, 1, 0), fov_y=45.0, near=0.1, far=100.0, **kwargs) -> "Camera":
        """A camera at `eye` looking at `target`."""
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
        return replace(self, far=far)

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
