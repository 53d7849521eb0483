"""Meshes from files, through trimesh: OBJ, PLY, STL, OFF, GLB and glTF.

A file holding a scene of several meshes becomes one Mesh: each piece is
moved by its scene-graph transform and the pieces are concatenated (they
stay separate shells in the topology).  Per-vertex and per-face colours are
kept (glTF's COLOR_0 is linear, other formats' colours are sRGB).  A texture
or material library the file names but that is not there is a
MissingAssetWarning naming it; Windows-style paths (``.\\tex.png``) are read
as relative paths; glTF files whose meshes need Draco or meshopt decoding
are an InputError.
"""

from __future__ import annotations

import functools
import importlib.util
import json
import os
import struct
import warnings
from pathlib import Path

import numpy as np

from chiaroscuro.errors import ChiaroscuroWarning, InputError
from chiaroscuro.scene.mesh import Mesh, colored_geometry

__all__ = ["load_mesh", "load_scene", "MESH_FORMATS", "MissingAssetWarning"]

MESH_FORMATS = (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")
#: glTF extensions that compress mesh data: without a decoder trimesh reads zeros ("all faces are degenerate");
#: it decodes Draco when DracoPy is installed, meshopt never.
COMPRESSION_EXTENSIONS = {"KHR_draco_mesh_compression": "Draco", "EXT_meshopt_compression": "meshopt"}


class MissingAssetWarning(ChiaroscuroWarning):
    """A file that a mesh file refers to (a texture, a material library) was not found; loading went on without it."""


def load_mesh(path, crease_angle: float = 40.0, *, use_file_normals: bool = False, name: str | None = None) -> Mesh:
    """Read a triangle mesh from ``path``.

    Normals are crease-split smooth normals (see ``Mesh``) unless
    ``use_file_normals``, which takes the per-vertex normals trimesh holds
    (the file's, when it has them). Texture coordinates are kept when every
    piece has them. Raises ``InputError`` for a missing file, an unknown
    format, a file trimesh cannot parse, a file without triangles and
    vertices that are NaN or infinite.
    """
    path = _mesh_path(path)
    label = name if name is not None else path.stem
    pieces = _read_pieces(path, label)
    vertices, faces, normals, uvs, colors = [], [], [], [], []
    all_have_uvs = all(_uv_of(g) is not None for _, g in pieces)
    any_colors = any(colored_geometry(g)[2] is not None for _, g in pieces)
    offset = 0
    for transform, geometry in pieces:
        v, f, c = colored_geometry(geometry)
        v = np.asarray(v, dtype=np.float64)
        if not np.isfinite(v).all():
            bad = int((~np.isfinite(v).all(axis=1)).sum())
            raise InputError(f"mesh {label!r} has {bad} vertices that are NaN or infinite (in {path})")
        linear = transform[:3, :3]
        vertices.append(v @ linear.T + transform[:3, 3])
        f = np.asarray(f, dtype=np.int64)
        if np.linalg.det(linear) < 0.0:
            f = f[:, ::-1]  # a mirroring node transform would turn the piece inside out
        faces.append(f + offset)
        offset += len(v)
        if use_file_normals:
            n = np.asarray(geometry.vertex_normals, dtype=np.float64)
            if len(n) != len(v):  # per-face colours: a corner per face
                n = n[np.asarray(geometry.faces).reshape(-1)]
            normals.append(n @ np.linalg.inv(linear))  # inverse transpose, applied to row vectors
        if all_have_uvs:
            uvs.append(_uv_of(geometry))
        if any_colors:  # pieces without colours are white, so they keep their material's colour
            colors.append(np.ones((len(v), 3)) if c is None else _linear_colors(c, path))

    try:
        return Mesh(
            np.concatenate(vertices),
            np.concatenate(faces),
            np.concatenate(normals) if use_file_normals else None,
            np.concatenate(uvs) if all_have_uvs else None,
            colors=np.concatenate(colors) if any_colors else None,
            crease_angle=crease_angle,
            name=label,
        )
    except InputError as exc:
        raise InputError(f"{exc} (in {path})") from None


def _mesh_path(path) -> Path:
    """`path` (a str or os.PathLike naming a file) as a Path, else one sentence."""
    if isinstance(path, bytes) or not isinstance(path, (str, os.PathLike)):
        raise InputError(f"a mesh file's path must be a string or a Path, got {type(path).__name__}")
    if str(path) == "":
        raise InputError("a mesh file's path must not be empty")
    return Path(path)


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
    if suffix in (".glb", ".gltf"):
        _check_gltf_compression(path)
    resolver = _asset_resolver(path)
    try:
        # process=False: keep the file's vertices and normals as written; Mesh welds by itself.
        loaded = trimesh.load_scene(str(path), file_type=suffix[1:], process=False, resolver=resolver)
    except Exception as exc:  # trimesh raises many kinds; each means "could not parse"
        reason = str(exc).strip()
        if isinstance(exc, KeyError) or not reason:
            reason = f"{type(exc).__name__} {reason}".strip()
        raise InputError(f"could not read mesh from {path}: {reason}") from None
    _warn_missing(path, resolver, stacklevel=4)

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


@functools.cache
def _asset_resolver_class():
    """Built on first use: trimesh is imported only when a file is read."""
    from trimesh.resolvers import FilePathResolver

    class AssetResolver(FilePathResolver):
        """trimesh's resolver for the files a mesh file names, reading `.\\tex.png` as `./tex.png` and
        remembering the names it could not find (trimesh drops them silently)."""

        def __init__(self, source):
            super().__init__(source)
            self.missing: list = []

        def get(self, name):
            try:
                return super().get(name.replace("\\", "/"))
            except (FileNotFoundError, ValueError):  # ValueError: a path leading out of the file's folder
                self.missing.append(name)
                raise

    return AssetResolver


def _asset_resolver(path):
    return _asset_resolver_class()(str(path))


def _warn_missing(path: Path, resolver, stacklevel: int):
    """One MissingAssetWarning per file the mesh file named and the resolver could not find."""
    for name in dict.fromkeys(resolver.missing):
        warnings.warn(f"{path} refers to {name!r}, which is not in {path.parent}; it is drawn without that file",
                      MissingAssetWarning, stacklevel=stacklevel)


def _gltf_document(path: Path) -> dict:
    """The JSON of a .gltf or .glb file ({} when it is not readable as glTF: trimesh reports what is wrong)."""
    try:
        data = path.read_bytes()
        if data[:4] == b"glTF":  # binary glTF: 12-byte header, then the JSON chunk (length, type, bytes)
            length, kind = struct.unpack_from("<I4s", data, 12)
            document = json.loads(data[20:20 + length]) if kind == b"JSON" else {}
        else:
            document = json.loads(data)
    except (OSError, ValueError, struct.error):
        return {}
    return document if isinstance(document, dict) else {}


def _check_gltf_compression(path: Path):
    """An InputError when the glTF file requires a mesh-compression extension trimesh cannot decode."""
    document = _gltf_document(path)
    required = document.get("extensionsRequired", [])
    for extension in required:
        if extension == "KHR_draco_mesh_compression" and importlib.util.find_spec("DracoPy") is not None:
            continue  # trimesh decodes Draco itself when DracoPy is installed
        if extension in COMPRESSION_EXTENSIONS:
            hint = "install DracoPy (pip install DracoPy) or " if extension == "KHR_draco_mesh_compression" else ""
            raise InputError(
                f"{path} stores its meshes with {COMPRESSION_EXTENSIONS[extension]} compression ({extension}), which chiaroscuro "
                f"cannot decode here; {hint}export it again without mesh compression")


def _linear_colors(colors, path: Path):
    """Vertex colours as linear floats: glTF's COLOR_0 is linear already, other formats store sRGB bytes."""
    if path.suffix.lower() in (".glb", ".gltf"):
        return np.asarray(colors, dtype=np.float64)[:, :3] / 255.0
    from .material import srgb_to_linear

    return srgb_to_linear(np.asarray(colors, dtype=np.float64)[:, :3] / 255.0)


#: OBJ/MTL per-term maps (trimesh keeps them, unread, in the material's kwargs) and the Material field each
#: fills: map_Ks × Ks, map_Ns's red × Ns, map_Ke × Ke.
MTL_TERM_MAPS = (("map_ks", "specular_texture"), ("map_ns", "shininess_texture"), ("map_ke", "emissive_texture"))


def _mtl_map_file(arguments) -> str:
    """The file an MTL map statement names: its arguments, or the last one after options such as `-bm 1`."""
    return arguments[-1] if arguments[0].startswith("-") else " ".join(arguments)


def _read_image(name: str, resolver):
    """The PIL image of a file the mesh file names (None when missing: the resolver remembers it for the warning)."""
    from io import BytesIO

    from PIL import Image

    try:
        data = resolver.get(name)
    except (FileNotFoundError, ValueError):
        return None
    try:
        image = Image.open(BytesIO(data))
        image.load()  # decode now: a broken file is reported here, naming it, not later on the GPU upload
        return image
    except Image.UnidentifiedImageError:
        raise InputError(f"could not read texture {name!r} named by the mesh file: it is not an image file "
                         "(PNG, JPEG, ...); replace it or remove it from the material") from None
    except Exception as exc:  # PIL raises several kinds for a file that is not an image it reads
        raise InputError(f"could not read texture {name!r} named by the mesh file: {exc}") from None


def _term_fields(mat, resolver, with_maps: bool) -> dict:
    """Material fields of the emissive colour and (`with_maps`: the mesh has uvs) the per-term textures: glTF
    emissiveTexture × emissiveFactor (linear, default 0 as the glTF spec says), OBJ/MTL map_Ks, map_Ns and
    map_Ke × Ke (Ke = 1 when the MTL gives map_Ke without it)."""
    fields = {}
    if hasattr(mat, "emissiveFactor"):  # glTF PBR
        factor = mat.emissiveFactor
        if factor is not None:
            fields["emissive"] = tuple(float(c) for c in np.clip(np.asarray(factor, np.float64).reshape(-1)[:3], 0, None))
        if with_maps and mat.emissiveTexture is not None:
            fields["emissive_texture"] = mat.emissiveTexture
        return fields
    extra = getattr(mat, "kwargs", None) or {}
    for key, field in MTL_TERM_MAPS:
        if with_maps and extra.get(key) and resolver is not None:
            image = _read_image(_mtl_map_file(extra[key]), resolver)
            if image is not None:
                fields[field] = image
    try:
        ke = [float(c) for c in extra.get("ke", [])][:3]
    except ValueError:
        ke = []
    if len(ke) == 3:
        fields["emissive"] = tuple(max(c, 0.0) for c in ke)
    elif "emissive_texture" in fields:
        fields["emissive"] = (1.0, 1.0, 1.0)
    return fields


#: The height of h = 1 of an MTL bump map (map_Bump / bump holding a height image) per unit of its -bm
#: multiplier: this fraction of the mesh's size (its bounding-box diagonal), so bumps read the same at any scale.
MTL_BUMP_HEIGHT = 0.01


def _mtl_option(arguments, option: str, default: float) -> float:
    """The number after `option` (e.g. `-bm 0.5`) in an MTL map statement's arguments, else `default`."""
    for i, word in enumerate(arguments[:-1]):
        if word.lower() == option:
            try:
                return float(arguments[i + 1])
            except ValueError:
                raise InputError(f"the material library's {option} option must be a number, got {arguments[i + 1]!r}") from None
    return default


def _is_grey(image) -> bool:
    """A one-channel image, or one whose red, green and blue are equal everywhere (a height map, not a normal map)."""
    if image.mode in ("1", "L", "LA", "I", "I;16", "I;16B", "I;16L"):
        return True
    rgb = np.asarray(image.convert("RGB"))
    return bool(np.all(rgb[..., 0] == rgb[..., 1]) and np.all(rgb[..., 1] == rgb[..., 2]))


def _gltf_normal_scales(document: dict) -> dict:
    """glTF material name -> its normalTexture.scale (trimesh keeps the texture, not the scale)."""
    scales = {}
    for mat in document.get("materials", []) if isinstance(document.get("materials"), list) else []:
        normal = mat.get("normalTexture") if isinstance(mat, dict) else None
        if isinstance(normal, dict) and isinstance(mat.get("name"), str):
            scale = normal.get("scale", 1.0)
            scales[mat["name"]] = float(scale) if isinstance(scale, (int, float)) and np.isfinite(scale) else 1.0
    return scales


def _surface_fields(mat, geometry, resolver, with_maps: bool, normal_scales: dict) -> dict:
    """Material fields of the surface detail (`with_maps`: the mesh has uvs, which every map needs):
    glTF normalTexture with its scale (`normal_scales`, by material name); OBJ/MTL `norm` as a normal map
    (normal_scale = its -bm), `map_Bump` / `bump` as a height field (BumpMap, h = 1 at -bm × MTL_BUMP_HEIGHT of
    the mesh's size) when the image is grey, else as a normal map (exporters such as Blender write normal maps
    there).  A `norm` map wins over a `map_Bump` (a material has one shading normal)."""
    if not with_maps:
        return {}
    if hasattr(mat, "normalTexture"):  # glTF PBR
        if mat.normalTexture is None:
            return {}
        return {"normal_map": mat.normalTexture, "normal_scale": normal_scales.get(getattr(mat, "name", None), 1.0)}
    extra = getattr(mat, "kwargs", None) or {}
    for key in ("norm", "map_bump", "bump"):
        arguments = extra.get(key)
        if not arguments or resolver is None:
            continue
        image = _read_image(_mtl_map_file(arguments), resolver)
        if image is None:
            continue
        multiplier = _mtl_option(arguments, "-bm", 1.0)
        if key == "norm" or not _is_grey(image):
            return {"normal_map": image, "normal_scale": multiplier}
        from .material import BumpMap

        height = multiplier * MTL_BUMP_HEIGHT * float(geometry.scale)
        if not height > 0:
            raise InputError(f"the material library's {key} map {_mtl_map_file(arguments)!r} has a bump multiplier "
                             f"-bm {multiplier:g}; a height map needs a positive one")
        return {"surface": BumpMap(image, scale=height)}
    return {}


def _material_of(geometry, resolver=None, normal_scales=None):
    """A Blinn-Phong Material from a trimesh visual: glTF PBR base colour / texture / emissive factor and texture /
    normal texture, OBJ/MTL Kd / map_Kd / Ks / Ns / Ke, the per-term maps (map_Ks, map_Ns, map_Ke: `resolver`
    finds their files) and the normal or bump map (norm, map_Bump, bump; _surface_fields); white under per-face /
    per-vertex colours (which the mesh keeps and multiply the diffuse colour)."""
    from .material import Material

    visual = getattr(geometry, "visual", None)
    diffuse, texture, specular, shininess = (0.75, 0.72, 0.68), None, (0.2, 0.2, 0.2), 32.0
    terms = {}
    if visual is not None and getattr(visual, "kind", None) == "texture" and getattr(visual, "material", None) is not None:
        mat = visual.material
        terms = _term_fields(mat, resolver, _uv_of(geometry) is not None)
        terms.update(_surface_fields(mat, geometry, resolver, _uv_of(geometry) is not None, normal_scales or {}))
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
        diffuse = (1.0, 1.0, 1.0)
    return Material(diffuse=diffuse, texture=texture, specular=specular, shininess=shininess, **terms)


def load_scene(path, crease_angle: float = 40.0, *, lights: bool = True, ground: bool = False):
    """A Scene from a mesh file: one object per mesh of the file's scene graph, with its transform,
    vertex colours and material (glTF base colour and texture, emissive factor and texture, normal texture and
    its scale; OBJ/MTL Kd, Ks, Ns, Ke and their maps map_Kd, map_Ks, map_Ns, map_Ke: scene/material.py's per-term
    textures, and norm / map_Bump / bump: a normal map, or a BumpMap for a grey map_Bump), a camera
    framing the whole (``scene.camera``, its near/far following the scene's bounds) and, unless
    ``lights=False``, two default lights in ``scene.lights`` (framing.add_default_lights: a directional
    key light of intensity 0.9 and a point light of 0.4; ``scene.lights.clear()`` removes them before
    adding your own).

    ``ground=True`` adds a receiver plane (object "ground", the last) just under the model, four times
    its size, for shadows to fall on; the camera still frames the model alone."""
    from .framing import add_default_lights, add_ground, framing_camera
    from .scene import Scene

    if not isinstance(ground, bool):
        raise InputError(f"ground must be True or False, got {ground!r}")
    if not isinstance(lights, bool):
        raise InputError(f"lights must be True or False, got {lights!r}")
    path = _mesh_path(path)
    pieces = _read_pieces(path, path.stem)
    resolver = _asset_resolver(path)  # the files of the per-term maps, which trimesh does not read
    normal_scales = _gltf_normal_scales(_gltf_document(path)) if path.suffix.lower() in (".glb", ".gltf") else {}
    scene = Scene(background=(0.05, 0.05, 0.08), ambient=(0.15, 0.15, 0.15), name=path.name)
    for i, (transform, geometry) in enumerate(pieces):
        name = getattr(geometry, "metadata", {}).get("name") or f"{path.stem}{i}"
        v, faces, colors = colored_geometry(geometry)
        v = np.asarray(v, dtype=np.float64)
        if not np.isfinite(v).all():
            bad = int((~np.isfinite(v).all(axis=1)).sum())
            raise InputError(f"mesh {name!r} has {bad} vertices that are NaN or infinite (in {path})")
        colors = None if colors is None else _linear_colors(colors, path)
        try:
            mesh = Mesh(v, np.asarray(faces, dtype=np.int64), uvs=_uv_of(geometry), colors=colors, crease_angle=crease_angle,
                        name=name)
        except InputError as exc:
            raise InputError(f"{exc} (in {path})") from None
        material = _material_of(geometry, resolver, normal_scales)
        if not mesh.is_closed:
            material = _two_sided(material)  # open surfaces are seen from both sides
        scene.add(mesh, material=material, transform=transform, name=name)
    _warn_missing(path, resolver, stacklevel=3)
    if lights:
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
