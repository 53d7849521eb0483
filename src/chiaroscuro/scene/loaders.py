"""Meshes from files, through trimesh: OBJ, PLY, STL, OFF, GLB and glTF.

A file holding a scene of several meshes becomes one Mesh: each piece is
moved by its scene-graph transform and the pieces are concatenated (they
stay separate shells in the topology).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from chiaroscuro.errors import InputError
from chiaroscuro.scene.mesh import Mesh

__all__ = ["load_mesh", "MESH_FORMATS"]

MESH_FORMATS = (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")


def load_mesh(path, crease_angle: float = 40.0, *, use_file_normals: bool = False, name: str | None = None) -> Mesh:
    """Read a triangle mesh from ``path``.

    Normals are crease-split smooth normals (see ``Mesh``) unless
    ``use_file_normals``, which takes the per-vertex normals trimesh holds
    (the file's, when it has them). Texture coordinates are kept when every
    piece has them. Raises ``InputError`` for a missing file, an unknown
    format, a file trimesh cannot parse, a file without triangles and
    vertices that are NaN or infinite.
    """
    import trimesh

    path = Path(path)
    if not path.exists():
        raise InputError(f"no such file: {path}")
    if not path.is_file():
        raise InputError(f"not a file: {path}; give the path of a mesh file")
    suffix = path.suffix.lower()
    if suffix not in MESH_FORMATS:
        raise InputError(
            f"unknown mesh format '{path.suffix}'; chiaroscuro reads {', '.join(MESH_FORMATS)}"
        )
    label = name if name is not None else path.stem

    try:
        # process=False: keep the file's vertices and normals as written; Mesh welds by itself.
        loaded = trimesh.load_scene(str(path), file_type=suffix[1:], process=False)
    except Exception as exc:  # trimesh raises many kinds; each means "could not parse"
        reason = str(exc).strip()
        if isinstance(exc, KeyError) or not reason:
            reason = f"{type(exc).__name__} {reason}".strip()
        raise InputError(f"could not read mesh from {path}: {reason}") from None

    pieces = []
    for node in loaded.graph.nodes_geometry:
        transform, geometry_name = loaded.graph[node]
        geometry = loaded.geometry.get(geometry_name)
        if not isinstance(geometry, trimesh.Trimesh) or len(geometry.faces) == 0:
            continue  # point clouds, paths and empty meshes have no triangles to draw
        pieces.append((np.asarray(transform, dtype=np.float64), geometry))
    if not pieces:
        raise InputError(f"mesh file {path} has no triangles")

    vertices, faces, normals, uvs = [], [], [], []
    all_have_uvs = all(_uv_of(g) is not None for _, g in pieces)
    offset = 0
    for transform, geometry in pieces:
        v = np.asarray(geometry.vertices, dtype=np.float64)
        if not np.isfinite(v).all():
            bad = int((~np.isfinite(v).all(axis=1)).sum())
            raise InputError(f"mesh {label!r} has {bad} vertices that are NaN or infinite (in {path})")
        linear = transform[:3, :3]
        vertices.append(v @ linear.T + transform[:3, 3])
        f = np.asarray(geometry.faces, dtype=np.int64)
        if np.linalg.det(linear) < 0.0:
            f = f[:, ::-1]  # a mirroring node transform would turn the piece inside out
        faces.append(f + offset)
        offset += len(v)
        if use_file_normals:
            n = np.asarray(geometry.vertex_normals, dtype=np.float64)
            normals.append(n @ np.linalg.inv(linear))  # inverse transpose, applied to row vectors
        if all_have_uvs:
            uvs.append(_uv_of(geometry))

    try:
        return Mesh(
            np.concatenate(vertices),
            np.concatenate(faces),
            np.concatenate(normals) if use_file_normals else None,
            np.concatenate(uvs) if all_have_uvs else None,
            crease_angle=crease_angle,
            name=label,
        )
    except InputError as exc:
        raise InputError(f"{exc} (in {path})") from None


def _uv_of(geometry):
    visual = getattr(geometry, "visual", None)
    if visual is None or getattr(visual, "kind", None) != "texture":
        return None
    uv = getattr(visual, "uv", None)
    if uv is None or len(uv) != len(geometry.vertices):
        return None
    uv = np.asarray(uv, dtype=np.float64)
    return uv if np.isfinite(uv).all() else None
