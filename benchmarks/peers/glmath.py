"""Tiny camera matrices (OpenGL conventions, column vectors, right-handed)."""

from __future__ import annotations

import math

import numpy as np


def look_at(eye, target, up) -> np.ndarray:
    """World -> view matrix (4x4, column-vector convention, camera looks down -z)."""
    eye = np.asarray(eye, dtype=np.float64)
    f = np.asarray(target, dtype=np.float64) - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, np.asarray(up, dtype=np.float64))
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def camera_pose(eye, target, up) -> np.ndarray:
    """Camera -> world matrix (inverse of :func:`look_at`)."""
    return np.linalg.inv(look_at(eye, target, up))


def perspective(fov_y_deg, aspect, near, far) -> np.ndarray:
    """OpenGL perspective projection (clip z in [-w, w])."""
    f = 1.0 / math.tan(math.radians(fov_y_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m
