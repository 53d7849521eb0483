"""The oracle geometry of the normal-map and bump-map tests: a square uv chart on the plane y = 0 (object
space), a sum-of-sines height field h(u, v) on it with its analytic gradient, the *real* surface P + a·h·N as a
dense numpy mesh, the exact normal of that surface at any uv, and per-pixel uvs by casting the camera's rays
at the flat plane.  Nothing here calls the code under test (no Mesh.plane, no tangent frames, no shader)."""

from __future__ import annotations

import numpy as np

import chiaroscuro as cs
from oracles import raycast as rc

#: The chart's side (object units); u runs along `u_axis`, v along `v_axis`, N = +y.
SIZE = 2.0
#: World height of h = 1 (the bumps' amplitude): slopes up to ~16°.
AMPLITUDE = 0.15
UP = np.array([0.0, 1.0, 0.0])
#: u along +x, v along −z (Mesh.plane's layout) and the mirrored layout (u along −x: handedness −1).
PLAIN = (np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, -1.0]))
MIRRORED_UVS = (np.array([-1.0, 0.0, 0.0]), np.array([0.0, 0.0, -1.0]))


def height(u, v):
    """h in [0.1, 0.9], periodic in u and v with period 1 (integer frequencies: the tiling is seamless)."""
    return 0.5 + 0.2 * np.sin(2 * np.pi * 2 * u) + 0.2 * np.sin(2 * np.pi * (u + 2 * v) + 1.0)


def height_gradient(u, v):
    """(∂h/∂u, ∂h/∂v), exact."""
    c = 0.2 * 2 * np.pi * np.cos(2 * np.pi * (u + 2 * v) + 1.0)
    return 0.2 * 4 * np.pi * np.cos(2 * np.pi * 2 * u) + c, 2 * c


def tangent_normal(u, v, amplitude=AMPLITUDE):
    """The displaced surface's unit normal in tangent space (x = +u, y = +v, z = N): ∂P/∂u = SIZE·e_u."""
    hu, hv = height_gradient(u, v)
    n = np.stack([-amplitude * hu / SIZE, -amplitude * hv / SIZE, np.ones_like(hu)], -1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def object_normal(u, v, axes=PLAIN, amplitude=AMPLITUDE):
    """The displaced surface's unit normal in object space: normalize(∂P/∂u × ∂P/∂v), turned to +y."""
    hu, hv = height_gradient(u, v)
    pu = SIZE * axes[0] + (amplitude * hu)[..., None] * UP
    pv = SIZE * axes[1] + (amplitude * hv)[..., None] * UP
    n = np.cross(pu, pv)
    n *= np.sign(n[..., 1:2])
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def texel_centres(size):
    """(u, v) of the texel centres of a size×size map, row 0 the image's top (v near 1: OpenGL uvs)."""
    k = (np.arange(size) + 0.5) / size
    return np.meshgrid(k, 1.0 - k)


def encode(normals):
    """Unit normals -> rgb8 texels (n = 2·rgb − 1), rounded."""
    return np.round((np.asarray(normals) + 1.0) / 2.0 * 255.0).astype(np.uint8)


def tangent_normal_map(size=256, amplitude=AMPLITUDE):
    return encode(tangent_normal(*texel_centres(size), amplitude))


def object_normal_map(size=256, axes=PLAIN, amplitude=AMPLITUDE):
    return encode(object_normal(*texel_centres(size), axes, amplitude))


def height_map(size=256):
    return height(*texel_centres(size)).astype(np.float32)


def chart_mesh(cells=1, axes=PLAIN, amplitude=0.0, name="chart"):
    """The chart as a cells×cells grid, raised amplitude·h(u, v) along +y with its exact normals (amplitude 0:
    the flat plane with uvs)."""
    k = np.linspace(0.0, 1.0, cells + 1)
    u, v = (g.ravel() for g in np.meshgrid(k, k))
    p = ((u - 0.5) * SIZE)[:, None] * axes[0] + ((v - 0.5) * SIZE)[:, None] * axes[1]
    p = p + (amplitude * height(u, v))[:, None] * UP
    n = object_normal(u, v, axes, amplitude) if amplitude else np.tile(UP, (len(u), 1))
    row = cells + 1
    i, j = np.meshgrid(np.arange(cells), np.arange(cells), indexing="ij")
    a = (i * row + j).ravel()
    quads = np.stack([a, a + 1, a + row + 1, a + row], 1)
    faces = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    # Counter-clockwise seen from +y whichever way u and v run.
    e = np.cross(p[faces[:, 1]] - p[faces[:, 0]], p[faces[:, 2]] - p[faces[:, 0]])
    faces = np.where((e[:, 1] < 0)[:, None], faces[:, ::-1], faces)
    return cs.Mesh(p, faces, normals=n, uvs=np.stack([u, v], 1), name=name)


def chart_hits(camera, width, height_px, transform=np.eye(4), axes=PLAIN):
    """Per pixel: the chart's (u, v) where the camera's ray meets the flat plane (object y = 0) under
    `transform`, and whether it meets the chart at all."""
    origins, dirs, _ = rc.camera_rays(camera, width, height_px)
    inv = np.linalg.inv(np.asarray(transform, np.float64))
    o = origins @ inv[:3, :3].T + inv[:3, 3]
    d = dirs @ inv[:3, :3].T
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -o[..., 1] / d[..., 1]
    p = o + np.where(np.isfinite(t), t, 0.0)[..., None] * d
    u = 0.5 + (p @ axes[0]) / SIZE
    v = 0.5 + (p @ axes[1]) / SIZE
    hit = np.isfinite(t) & (t > 0) & (u >= 0) & (u <= 1) & (v >= 0) & (v <= 1)
    return u, v, hit, dirs


def world_normal(n_object, transform):
    """Object-space normals through the inverse transpose of `transform`, unit."""
    m = np.linalg.inv(np.asarray(transform, np.float64)[:3, :3]).T
    n = n_object @ m.T
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def angles_deg(a, b):
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(a * b, -1), -1.0, 1.0)))


def top_down_camera(ortho_height=SIZE * 1.1):
    """Orthographic, straight down at the chart: each pixel sees the same (x, z), hence the same uv, on the
    flat plane and on the raised surface (no parallax between the two renders)."""
    from chiaroscuro import math3d

    view = math3d.look_at(np.array([0.0, 5.0, 0.0]), np.zeros(3), np.array([0.0, 0.0, -1.0]))
    return cs.Camera(view=view, orthographic=True, ortho_height=ortho_height, near=1.0, far=10.0)


def rotation(axis, degrees):
    axis = np.asarray(axis, np.float64) / np.linalg.norm(axis)
    x, y, z = axis
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    m = np.eye(4)
    m[:3, :3] = np.eye(3) + s * k + (1 - c) * k @ k
    return m
