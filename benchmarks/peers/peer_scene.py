"""The "peer scene": one fixed scene, built once as plain numpy arrays.

Every peer runner (vispy, pygfx, pyrender, chiaroscuro) imports
:func:`build_peer_scene` so that all of them draw byte-identical geometry.

Scene (y up, right-handed, units are arbitrary):

* ground: a 10 x 10 quad at y = 0, subdivided 50 x 50 (5 000 triangles), normal +y
* icosphere r = 1.0, 5 subdivisions (20 480 tris) at (-1.6, 1.0, 0.0)
* icosphere r = 1.0, 5 subdivisions (20 480 tris) at ( 1.6, 1.0, 0.0)
* icosphere r = 0.6, 4 subdivisions ( 5 120 tris) at ( 0.0, 0.6, 2.2)
* four cubes, edge 0.8 (12 tris each, unshared vertices -> flat normals)
  centred at (+-3, 0.4, -2) and (+-3, 0.4, 2.5)

Total: 51 128 triangles.

Light: one white directional light placed at (5, 10, 5) shining towards the
origin, i.e. travel direction (-5, -10, -5) (normalised in ``light["direction"]``).

Camera: eye (0, 5, 10), target (0, 0.5, 0), up +y, vertical fov 45 deg,
near 0.1, far 100, image 1024 x 768.
"""

from __future__ import annotations

import numpy as np

DEFAULT_WIDTH = 1024
DEFAULT_HEIGHT = 768


def _ground(size: float = 10.0, divisions: int = 50):
    n = divisions + 1
    lin = np.linspace(-size / 2.0, size / 2.0, n, dtype=np.float64)
    xx, zz = np.meshgrid(lin, lin, indexing="xy")  # row index = z, column = x
    vertices = np.stack([xx.ravel(), np.zeros(n * n), zz.ravel()], axis=1)
    idx = np.arange(n * n, dtype=np.uint32).reshape(n, n)
    a = idx[:-1, :-1].ravel()  # (x0, z0)
    b = idx[:-1, 1:].ravel()  # (x1, z0)
    c = idx[1:, :-1].ravel()  # (x0, z1)
    d = idx[1:, 1:].ravel()  # (x1, z1)
    # Counter-clockwise seen from +y: (x0,z0) -> (x0,z1) -> (x1,z0) ...
    faces = np.concatenate(
        [np.stack([a, c, b], axis=1), np.stack([b, c, d], axis=1)], axis=0
    )
    normals = np.tile(np.array([[0.0, 1.0, 0.0]]), (n * n, 1))
    return vertices, faces, normals


def _icosphere(radius: float, subdivisions: int, center):
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    vertices = np.asarray(m.vertices, dtype=np.float64)
    normals = vertices / np.linalg.norm(vertices, axis=1, keepdims=True)
    vertices = vertices + np.asarray(center, dtype=np.float64)
    return vertices, np.asarray(m.faces), normals


def _cube(edge: float, center):
    import trimesh

    m = trimesh.creation.box(extents=(edge, edge, edge))
    # Unshare vertices so that every face has its own flat normal (24 -> here
    # 36 vertices, one triple per triangle): smooth-normal peers then still
    # shade the cube flat.
    tri = np.asarray(m.vertices)[np.asarray(m.faces)]  # (12, 3, 3)
    fn = np.asarray(m.face_normals)  # (12, 3)
    vertices = tri.reshape(-1, 3) + np.asarray(center, dtype=np.float64)
    faces = np.arange(len(vertices), dtype=np.uint32).reshape(-1, 3)
    normals = np.repeat(fn, 3, axis=0)
    return vertices, faces, normals


def _obj(name, vnf, color, specular=(0.3, 0.3, 0.3), shininess=32.0):
    v, f, n = vnf
    v = np.ascontiguousarray(v, dtype=np.float32)
    f = np.ascontiguousarray(f, dtype=np.uint32)
    n = np.asarray(n, dtype=np.float64)
    n = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    return {
        "name": name,
        "vertices": v,
        "faces": f,
        "normals": np.ascontiguousarray(n, dtype=np.float32),
        "color": tuple(float(c) for c in color),
        "specular": tuple(float(s) for s in specular),
        "shininess": float(shininess),
    }


def build_peer_scene(width: int = DEFAULT_WIDTH, height: int = DEFAULT_HEIGHT) -> dict:
    """Return the peer scene as a dict of plain numpy arrays / tuples.

    Keys: ``objects`` (list of dicts with ``name``, ``vertices`` float32 Nx3,
    ``faces`` uint32 Mx3, ``normals`` float32 Nx3, ``color`` rgb in 0..1,
    ``specular`` rgb, ``shininess``), ``light`` (``position``, ``target``,
    ``direction`` (unit, travel direction), ``color``, ``intensity``),
    ``camera`` (``eye``, ``target``, ``up``, ``fov_y`` degrees, ``near``,
    ``far``), ``width``, ``height``, ``background`` rgb and
    ``triangle_count``.
    """
    objects = [
        _obj("ground", _ground(10.0, 50), (0.55, 0.55, 0.52), specular=(0.05, 0.05, 0.05), shininess=8.0),
        _obj("sphere_left", _icosphere(1.0, 5, (-1.6, 1.0, 0.0)), (0.85, 0.25, 0.2)),
        _obj("sphere_right", _icosphere(1.0, 5, (1.6, 1.0, 0.0)), (0.2, 0.45, 0.85)),
        _obj("sphere_small", _icosphere(0.6, 4, (0.0, 0.6, 2.2)), (0.9, 0.8, 0.25), specular=(0.6, 0.6, 0.6), shininess=64.0),
    ]
    cube_colors = [(0.3, 0.75, 0.35), (0.75, 0.35, 0.75), (0.9, 0.55, 0.2), (0.35, 0.75, 0.8)]
    centers = [(-3.0, 0.4, -2.0), (3.0, 0.4, -2.0), (-3.0, 0.4, 2.5), (3.0, 0.4, 2.5)]
    for i, (c, col) in enumerate(zip(centers, cube_colors)):
        objects.append(_obj(f"cube_{i}", _cube(0.8, c), col, specular=(0.2, 0.2, 0.2), shininess=16.0))

    light_pos = np.array([5.0, 10.0, 5.0])
    light_dir = -light_pos / np.linalg.norm(light_pos)
    return {
        "objects": objects,
        "light": {
            "position": tuple(light_pos.tolist()),
            "target": (0.0, 0.0, 0.0),
            "direction": tuple(light_dir.tolist()),
            "color": (1.0, 1.0, 1.0),
            "intensity": 1.0,
        },
        "ambient": (0.15, 0.15, 0.15),
        "camera": {
            "eye": (0.0, 5.0, 10.0),
            "target": (0.0, 0.5, 0.0),
            "up": (0.0, 1.0, 0.0),
            "fov_y": 45.0,
            "near": 0.1,
            "far": 100.0,
        },
        "width": int(width),
        "height": int(height),
        "background": (0.08, 0.08, 0.1),
        "triangle_count": int(sum(len(o["faces"]) for o in objects)),
    }


if __name__ == "__main__":  # pragma: no cover - quick sanity print
    s = build_peer_scene()
    for o in s["objects"]:
        print(f"{o['name']:14s} verts={len(o['vertices']):6d} tris={len(o['faces']):6d}")
    print("total triangles:", s["triangle_count"])
