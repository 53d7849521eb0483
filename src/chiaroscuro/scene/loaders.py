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

__all__ = ["load_mesh", "load_scene", "MESH_FORMATS"]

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
    path = Path(path)
    label = name if name is not None else path.stem
    pieces = _read_pieces(path, label)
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


def _read_pieces(path: Path, label: str) -> list:
    """[(4×4 transform, trimesh.Trimesh)] of every triangle mesh in the file's scene graph."""
    import trimesh

    if not path.exists():
        raise InputError(f"no such file: {path}")
    if not path.is_file():
        raise InputError(f"not a file: {path}; give the path of a mesh file")
    suffix = path.suffix.lower()
    if suffix not in MESH_FORMATS:
        raise InputError(
            f"unknown mesh format '{path.suffix}'; chiaroscuro reads {', '.join(MESH_FORMATS)}"
        )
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
    return pieces


def _material_of(geometry):
    """A Blinn-Phong Material from a trimesh visual: glTF PBR base colour / texture, OBJ/MTL Kd / map_Kd,
    or per-face / per-vertex colours (their mean)."""
    from .material import Material

    visual = getattr(geometry, "visual", None)
    diffuse, texture, specular, shininess = (0.75, 0.72, 0.68), None, (0.2, 0.2, 0.2), 32.0
    if visual is not None and getattr(visual, "kind", None) == "texture" and getattr(visual, "material", None) is not None:
        mat = visual.material
        color = getattr(mat, "baseColorFactor", None)
        if color is None:
            color = getattr(mat, "diffuse", None)
        image = getattr(mat, "baseColorTexture", None) or getattr(mat, "image", None)
        if color is not None:
            c = np.asarray(color, dtype=np.float64).reshape(-1)[:3]
            diffuse = tuple(np.clip(c / 255.0 if c.max() > 1.0 else c, 0, 1))
        if image is not None and _uv_of(geometry) is not None:
            texture = image
        spec = getattr(mat, "specular", None)
        if spec is not None:
            c = np.asarray(spec, dtype=np.float64).reshape(-1)[:3]
            specular = tuple(np.clip(c / 255.0 if c.max() > 1.0 else c, 0, 1))
        gloss = getattr(mat, "glossiness", None)
        if gloss is not None and np.isfinite(gloss) and gloss > 0:
            shininess = float(gloss)
    elif visual is not None and getattr(visual, "kind", None) in ("face", "vertex"):
        c = np.asarray(visual.main_color, dtype=np.float64)[:3] / 255.0
        diffuse = tuple(c)
    return Material(diffuse=diffuse, texture=texture, specular=specular, shininess=shininess)


def load_scene(path, crease_angle: float = 40.0, *, ground: bool = False):
    """A Scene from a mesh file: one object per mesh of the file's scene graph, with its transform and
    material (glTF base colour and texture, OBJ/MTL diffuse colour and map), two default lights and a
    camera framing the whole (``scene.camera``, its near/far following the scene's bounds).

    ``ground=True`` adds a receiver plane (object "ground", the last) just under the model, four times
    its size, for shadows to fall on; the camera still frames the model alone."""
    from .framing import add_default_lights, add_ground, framing_camera
    from .scene import Scene

    if not isinstance(ground, bool):
        raise InputError(f"ground must be True or False, got {ground!r}")
    path = Path(path)
    pieces = _read_pieces(path, path.stem)
    scene = Scene(background=(0.05, 0.05, 0.08), ambient=(0.15, 0.15, 0.15), name=path.name)
    for i, (transform, geometry) in enumerate(pieces):
        name = getattr(geometry, "metadata", {}).get("name") or f"{path.stem}{i}"
        v = np.asarray(geometry.vertices, dtype=np.float64)
        if not np.isfinite(v).all():
            bad = int((~np.isfinite(v).all(axis=1)).sum())
            raise InputError(f"mesh {name!r} has {bad} vertices that are NaN or infinite (in {path})")
        try:
            mesh = Mesh(v, np.asarray(geometry.faces, dtype=np.int64), uvs=_uv_of(geometry), crease_angle=crease_angle, name=name)
        except InputError as exc:
            raise InputError(f"{exc} (in {path})") from None
        material = _material_of(geometry)
        if not mesh.is_closed:
            material = _two_sided(material)  # open surfaces are seen from both sides
        scene.add(mesh, material=material, transform=transform, name=name)
    add_default_lights(scene)
    scene.camera = framing_camera(scene)
    if ground:
        add_ground(scene)
    return scene


def _two_sided(material):
    from dataclasses import replace

    return replace(material, two_sided=True)


def _uv_of(geometry):
    visual = getattr(geometry, "visual", None)
    if visual is None or getattr(visual, "kind", None) != "texture":
        return None
    uv = getattr(visual, "uv", None)
    if uv is None or len(uv) != len(geometry.vertices):
        return None
    uv = np.asarray(uv, dtype=np.float64)
    return uv if np.isfinite(uv).all() else None
