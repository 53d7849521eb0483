"""Triangle meshes: welded topology for shadow volumes and CSG, split render arrays for the GPU.

A ``Mesh`` keeps two views of the same surface:

- the *topology* (``vertices``, ``faces``, ``edges``): vertices with bit-identical
  positions are merged, so a mesh that arrives UV-seamed or flat-shaded (one
  vertex per face corner, as STL always does) still has the right adjacency —
  shadow-volume silhouettes and CSG depth-complexity need exactly that;
- the *render arrays* (``render``): vertices split wherever the normal or the
  texture coordinate changes, the way the vertex shader wants them.

Arrays are read-only; a changed mesh is a new ``Mesh`` (see ``transformed``), so
techniques may cache on the object's identity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from chiaroscuro.errors import InputError

__all__ = ["Mesh", "EdgeAdjacency", "RenderArrays"]


def _readonly(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


@dataclass(frozen=True, eq=False)
class EdgeAdjacency:
    """Undirected edges of the welded topology and the faces on either side.

    ``vertices[e] = (a, b)`` is edge ``e`` as it runs in its first face
    (lowest face index); ``faces[e] = (f0, f1)`` is that face and the first
    later face that runs the edge the other way, ``b -> a`` (``-1`` when there
    is none); ``halfedges[e]`` are the corners ``3*face + k`` whose directed
    edge (corner k -> corner k+1) is that edge in ``f0`` and ``f1`` (``-1``
    likewise); ``face_edges[f, k]`` is the edge running from corner k to
    corner k+1 of face f.
    """

    vertices: np.ndarray  # E x 2 int64
    faces: np.ndarray  # E x 2 int64, -1 where no opposite face
    halfedges: np.ndarray  # E x 2 int64, -1 where no opposite face
    face_edges: np.ndarray  # M x 3 int64
    open_edge_count: int  # edges used by exactly one face
    nonmanifold_edge_count: int  # edges used by > 2 faces, or by 2 faces in the same direction

    @property
    def count(self) -> int:
        return int(self.vertices.shape[0])


@dataclass(frozen=True, eq=False)
class RenderArrays:
    """What the vertex buffers hold: one entry per render vertex (K of them)."""

    positions: np.ndarray  # K x 3 float32
    normals: np.ndarray  # K x 3 float32, unit
    uvs: np.ndarray  # K x 2 float32, zeros when the mesh has none
    tangents: np.ndarray  # K x 4 float32, xyz unit and orthogonal to the normal, w = handedness
    indices: np.ndarray  # M x 3 uint32
    topology_vertex: np.ndarray  # K int64: the welded vertex each render vertex came from
    colors: np.ndarray | None = None  # K x 4 float32 linear RGB (alpha 1), None when the mesh has none

    @property
    def vertex_count(self) -> int:
        return int(self.positions.shape[0])


def _safe_normalize(vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors and lengths; zero vectors stay zero."""
    lengths = np.sqrt(np.einsum("ij,ij->i", vectors, vectors))
    out = np.zeros_like(vectors)
    nonzero = lengths > 0.0
    out[nonzero] = vectors[nonzero] / lengths[nonzero, None]
    return out, lengths


def _any_perpendicular(normals: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to each (unit) normal: cross with the least aligned axis."""
    axis = np.zeros_like(normals)
    axis[np.arange(len(normals)), np.argmin(np.abs(normals), axis=1)] = 1.0
    perpendicular, lengths = _safe_normalize(np.cross(normals, axis))
    # A zero normal has no perpendicular; any unit vector will do.
    perpendicular[lengths == 0.0] = (1.0, 0.0, 0.0)
    return perpendicular


def _tangent_frames(positions, normals, uvs, faces) -> np.ndarray:
    """Per-vertex tangent frames (N x 4 float64) by Lengyel's method.

    For each triangle with edges e1 = p1-p0, e2 = p2-p0 and texture deltas
    (du1, dv1), (du2, dv2), the surface derivatives are
    dP/du = (dv2*e1 - dv1*e2)/r and dP/dv = (du1*e2 - du2*e1)/r with
    r = du1*dv2 - du2*dv1; they are summed per vertex, the tangent is the
    Gram-Schmidt of dP/du against the normal, and w = sign(dot(cross(n, t), dP/dv))
    says whether the bitangent is cross(n, t) (w = +1) or its opposite (a
    mirrored uv layout). Triangles with degenerate texture coordinates
    contribute nothing; a vertex left without a tangent gets any unit vector
    perpendicular to its normal with w = +1.
    """
    positions = np.asarray(positions, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    uvs = np.asarray(uvs, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    n = len(positions)

    p0, p1, p2 = (positions[faces[:, k]] for k in range(3))
    t0, t1, t2 = (uvs[faces[:, k]] for k in range(3))
    e1, e2 = p1 - p0, p2 - p0
    d1, d2 = t1 - t0, t2 - t0
    r = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    # Degenerate in uv relative to the triangle's own uv extent.
    scale = np.maximum(np.abs(d1).max(axis=1), np.abs(d2).max(axis=1))
    good = np.abs(r) > 1e-12 * np.maximum(scale * scale, 1e-300)
    good &= scale > 0.0
    e1, e2, d1, d2, r, good_faces = e1[good], e2[good], d1[good], d2[good], r[good], faces[good]
    inv_r = (1.0 / r)[:, None]
    du_dir = (d2[:, 1, None] * e1 - d1[:, 1, None] * e2) * inv_r
    dv_dir = (d1[:, 0, None] * e2 - d2[:, 0, None] * e1) * inv_r

    tan_u = np.zeros((n, 3))
    tan_v = np.zeros((n, 3))
    for k in range(3):
        np.add.at(tan_u, good_faces[:, k], du_dir)
        np.add.at(tan_v, good_faces[:, k], dv_dir)

    unit_normals, _ = _safe_normalize(normals)
    projected = tan_u - unit_normals * np.einsum("ij,ij->i", unit_normals, tan_u)[:, None]
    tangents, lengths = _safe_normalize(projected)
    reference = np.maximum(np.sqrt(np.einsum("ij,ij->i", tan_u, tan_u)), 1e-300)
    missing = lengths <= 1e-9 * reference
    missing |= lengths == 0.0
    handedness = np.where(
        np.einsum("ij,ij->i", np.cross(unit_normals, tangents), tan_v) < 0.0, -1.0, 1.0
    )
    if np.any(missing):
        tangents[missing] = _any_perpendicular(unit_normals[missing])
        handedness[missing] = 1.0
    return np.concatenate([tangents, handedness[:, None]], axis=1)


def _corner_angles(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Interior angle at each corner (M x 3), robust via atan2(|cross|, dot)."""
    p = vertices[faces]  # M x 3 x 3
    angles = np.empty(faces.shape, dtype=np.float64)
    for k in range(3):
        a = p[:, (k + 1) % 3] - p[:, k]
        b = p[:, (k + 2) % 3] - p[:, k]
        cross = np.cross(a, b)
        angles[:, k] = np.arctan2(np.sqrt(np.einsum("ij,ij->i", cross, cross)), np.einsum("ij,ij->i", a, b))
    return angles


def _weld(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge rows (of any width) with bit-identical coordinates (after -0.0 -> 0.0).

    Returns (first, inverse): ``first[g]`` is the input row that represents
    group g (groups numbered by first appearance), ``inverse[i]`` the group of row i.
    """
    width = vertices.shape[1]
    keys = np.ascontiguousarray(vertices + 0.0, dtype=np.float64).view(np.int64).reshape(-1, width)
    order = np.lexsort(keys.T[::-1])
    ordered = keys[order]
    starts = np.ones(len(keys), dtype=bool)
    starts[1:] = np.any(ordered[1:] != ordered[:-1], axis=1)
    group_sorted = np.cumsum(starts) - 1
    first = order[starts]  # lexsort is stable, so this is the lowest row of each group
    rank = np.empty(len(first), dtype=np.int64)
    by_first = np.argsort(first, kind="stable")
    rank[by_first] = np.arange(len(first))
    inverse = np.empty(len(keys), dtype=np.int64)
    inverse[order] = rank[group_sorted]
    return first[by_first], inverse


def _as_float_array(value, name: str, what: str, columns: int, rows: int | None) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"mesh {name!r}: {what} must be numbers ({exc})") from None
    if array.ndim != 2 or array.shape[1] != columns:
        raise InputError(f"mesh {name!r}: {what} must be an N x {columns} array, got shape {array.shape}")
    if rows is not None and array.shape[0] != rows:
        raise InputError(
            f"mesh {name!r}: {what} has {array.shape[0]} rows but the mesh has {rows} vertices; give one per vertex"
        )
    return array


def _vertex_colors(value, label: str, rows: int) -> np.ndarray:
    """N x 3 linear RGB in [0, 1] from N x 3 / N x 4 floats (linear) or uint8 (sRGB, as files store them);
    alpha is dropped (the forward pass is opaque)."""
    raw = np.asarray(value)
    if raw.ndim != 2 or raw.shape[1] not in (3, 4):
        raise InputError(f"mesh {label!r}: colors must be an N x 3 or N x 4 array, got shape {raw.shape}")
    if raw.shape[0] != rows:
        raise InputError(f"mesh {label!r}: colors has {raw.shape[0]} rows but the mesh has {rows} vertices; give one per vertex")
    if raw.dtype == np.uint8:
        from .material import srgb_to_linear

        return srgb_to_linear(raw[:, :3] / 255.0)
    rgb = _as_float_array(raw[:, :3], label, "colors", 3, rows)
    if not np.isfinite(rgb).all() or rgb.min() < 0.0 or rgb.max() > 1.0:
        raise InputError(f"mesh {label!r}: float colors must be linear RGB in [0, 1] (or give uint8 sRGB)")
    return rgb


class Mesh:
    """An immutable triangle mesh, counter-clockwise seen from outside.

    ``Mesh(vertices, faces, normals=None, uvs=None, *, colors=None, crease_angle=40.0, name=None)``

    - ``vertices``: N x 3 finite floats; ``faces``: M x 3 integer indices.
    - ``normals`` (N x 3) and ``uvs`` (N x 2), optional, per input vertex.
      Without normals the render normals are smooth, split where adjacent
      faces meet at more than ``crease_angle`` degrees (180: fully smooth,
      0: flat) and at uv and colour seams.
    - ``colors`` (N x 3 or N x 4), optional, per input vertex: linear floats in
      [0, 1] or uint8 sRGB; interpolated across faces, they multiply the
      material's diffuse colour (alpha is ignored).

    Topology (``vertices``, ``faces``, ``edges``, ``volume``, ...) uses the
    welded vertices: bit-identical positions merged, faces that repeat a
    welded vertex dropped, vertices no face uses left out.
    """

    def __init__(self, vertices, faces, normals=None, uvs=None, *, colors=None, crease_angle: float = 40.0,
                 name: str | None = None):
        if name is not None and not isinstance(name, str):
            raise InputError(f"a mesh's name must be a string, got {type(name).__name__}")
        self.name = "mesh" if name is None else name
        label = self.name

        input_vertices = _as_float_array(vertices, label, "vertices", 3, None)
        bad = ~np.isfinite(input_vertices).all(axis=1)
        if bad.any():
            raise InputError(f"mesh {label!r} has {int(bad.sum())} vertices that are NaN or infinite")

        raw_faces = np.asarray(faces)
        if raw_faces.size == 0:
            raise InputError(f"mesh {label!r} has no triangles")
        if raw_faces.ndim != 2 or raw_faces.shape[1] != 3:
            raise InputError(
                f"mesh {label!r}: faces must be an M x 3 array of vertex indices (triangles), got shape {raw_faces.shape}"
            )
        if raw_faces.dtype.kind not in "iu":
            if raw_faces.dtype.kind == "f" and np.all(np.isfinite(raw_faces)) and np.all(raw_faces == np.round(raw_faces)):
                raw_faces = raw_faces.astype(np.int64)
            else:
                raise InputError(f"mesh {label!r}: faces must be integer vertex indices, got {raw_faces.dtype}")
        input_faces = raw_faces.astype(np.int64)
        vertex_count = len(input_vertices)
        out_of_range = (input_faces < 0) | (input_faces >= vertex_count)
        if out_of_range.any():
            worst = int(input_faces[out_of_range][0])
            raise InputError(
                f"mesh {label!r}: {int(out_of_range.any(axis=1).sum())} faces index vertices outside "
                f"0..{vertex_count - 1} (for example {worst})"
            )

        input_normals = None
        if normals is not None:
            input_normals = _as_float_array(normals, label, "normals", 3, vertex_count)
            if not np.isfinite(input_normals).all():
                raise InputError(f"mesh {label!r}: normals contain NaN or infinite values")
        input_uvs = None
        if uvs is not None:
            input_uvs = _as_float_array(uvs, label, "uvs", 2, vertex_count)
            if not np.isfinite(input_uvs).all():
                raise InputError(f"mesh {label!r}: uvs contain NaN or infinite values")
        input_colors = None if colors is None else _vertex_colors(colors, label, vertex_count)

        crease_angle = _real(crease_angle, f"mesh {label!r}: crease_angle")
        if not math.isfinite(crease_angle) or crease_angle < 0.0:
            raise InputError(f"mesh {label!r}: crease_angle must be a number of degrees >= 0, got {crease_angle}")
        self.crease_angle = crease_angle

        # Topology: weld, drop faces that collapse, keep only used vertices.
        first, inverse = _weld(input_vertices)
        welded_faces = inverse[input_faces]
        keep = (
            (welded_faces[:, 0] != welded_faces[:, 1])
            & (welded_faces[:, 1] != welded_faces[:, 2])
            & (welded_faces[:, 2] != welded_faces[:, 0])
        )
        if not keep.any():
            raise InputError(
                f"mesh {label!r} has no triangles: all {len(input_faces)} faces are degenerate (repeat a vertex)"
            )
        welded_faces = welded_faces[keep]
        used = np.zeros(len(first), dtype=bool)
        used[welded_faces.ravel()] = True
        compact = np.cumsum(used) - 1
        topology_faces = compact[welded_faces]
        topology_vertices = input_vertices[first[used]] + 0.0

        self._input_vertices = _readonly(input_vertices)
        self._input_faces = _readonly(input_faces[keep])  # surviving faces in input indices
        self._input_normals = None if input_normals is None else _readonly(input_normals)
        self._input_uvs = None if input_uvs is None else _readonly(input_uvs)
        self._input_colors = None if input_colors is None else _readonly(input_colors)
        # Input vertex -> topology vertex (-1 for vertices no surviving face uses).
        self._topology_of_input = _readonly(np.where(used[inverse], compact[inverse], -1))
        self.vertices = _readonly(topology_vertices)
        self.faces = _readonly(topology_faces)

        corners = self.vertices[self.faces]
        cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        unit, lengths = _safe_normalize(cross)
        self.face_normals = _readonly(unit)  # zero for zero-area faces
        self.face_areas = _readonly(0.5 * lengths)

    # ------------------------------------------------------------------ constructors

    @classmethod
    def from_arrays(cls, vertices, faces, normals=None, uvs=None, *, colors=None, crease_angle: float = 40.0,
                    name: str | None = None) -> "Mesh":
        return cls(vertices, faces, normals, uvs, colors=colors, crease_angle=crease_angle, name=name)

    @classmethod
    def from_trimesh(cls, tm, crease_angle: float = 40.0, name: str | None = None, *, use_file_normals: bool = False) -> "Mesh":
        """A Mesh from a ``trimesh.Trimesh``: its vertices, faces, ``visual.uv`` and its per-vertex or
        per-face colours when present (per-face colours give each face its own corners).

        Normals are crease-split smooth normals unless ``use_file_normals``, in
        which case ``tm.vertex_normals`` is used (the file's own normals when
        it had them and was loaded with ``process=False``; otherwise trimesh's
        area-weighted average).
        """
        import trimesh

        if not isinstance(tm, trimesh.Trimesh):
            raise InputError(f"Mesh.from_trimesh needs a trimesh.Trimesh, got {type(tm).__name__}")
        if name is None:
            name = (getattr(tm, "metadata", None) or {}).get("name") or None
        uvs = None
        visual = getattr(tm, "visual", None)
        uv = getattr(visual, "uv", None) if visual is not None and getattr(visual, "kind", None) == "texture" else None
        if uv is not None and len(uv) == len(tm.vertices):
            uvs = np.asarray(uv, dtype=np.float64)
        normals = np.asarray(tm.vertex_normals, dtype=np.float64) if use_file_normals else None
        vertices, faces, colors = colored_geometry(tm)
        if colors is not None and len(vertices) != len(tm.vertices):  # per-face colours: a corner per face
            corners = np.asarray(tm.faces).reshape(-1)
            normals = None if normals is None else normals[corners]
            uvs = None if uvs is None else uvs[corners]
        return cls(vertices, faces, normals, uvs, colors=colors, crease_angle=crease_angle, name=name)

    def to_trimesh(self):
        """The welded topology as a ``trimesh.Trimesh`` (no processing), for oracles and booleans."""
        import trimesh

        return trimesh.Trimesh(vertices=self.vertices.copy(), faces=self.faces.copy(), process=False)

    def transformed(self, matrix) -> "Mesh":
        """A new Mesh with every vertex moved by the 4x4 matrix (column vectors: ``M @ v``).

        Normals (if given) go through the inverse transpose; a mirroring
        matrix (negative determinant) reverses the winding so faces stay
        counter-clockwise seen from outside.
        """
        try:
            m = np.asarray(matrix, dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError(f"a transform must be a finite 4 x 4 matrix of numbers, got {matrix!r}") from None
        if m.shape != (4, 4) or not np.isfinite(m).all():
            raise InputError(f"a transform must be a finite 4 x 4 matrix, got shape {m.shape}")
        linear = m[:3, :3]
        # Transform each distinct position once, element by element, so inputs
        # that were bit-identical stay bit-identical (matmul kernels need not).
        first, inverse = _weld(self._input_vertices)
        v = self._input_vertices[first]
        moved = [v[:, 0] * m[r, 0] + v[:, 1] * m[r, 1] + v[:, 2] * m[r, 2] + m[r, 3] for r in range(4)]
        w = moved[3]
        if not np.allclose(m[3], (0.0, 0.0, 0.0, 1.0)):
            if np.any(np.abs(w) < 1e-300):
                raise InputError("the transform sends some vertices to infinity (w = 0)")
            moved = [c / w for c in moved[:3]]
        positions = np.stack(moved[:3], axis=1)[inverse]
        normals = None
        if self._input_normals is not None:
            try:
                normal_matrix = np.linalg.inv(linear).T
            except np.linalg.LinAlgError:
                raise InputError("the transform is singular, so normals cannot be transformed") from None
            normals, _ = _safe_normalize(self._input_normals @ normal_matrix.T)
        faces = self._input_faces
        if np.linalg.det(linear) < 0.0:
            faces = faces[:, ::-1]
        return Mesh(positions, faces, normals, self._input_uvs, colors=self._input_colors, crease_angle=self.crease_angle,
                    name=self.name)

    # ------------------------------------------------------------------ topology

    @property
    def triangle_count(self) -> int:
        return int(self.faces.shape[0])

    @property
    def vertex_count(self) -> int:
        return int(self.vertices.shape[0])

    @property
    def has_uvs(self) -> bool:
        return self._input_uvs is not None

    @cached_property
    def uv_scale(self) -> tuple:
        """World units per unit of u and per unit of v on this mesh (object space): the area-weighted mean of
        |∂P/∂u| and |∂P/∂v| over its triangles (exact on a uniformly mapped plane); the surface-detail slots
        turn height fields given in world units into texture units with it.  (1, 1) without uvs."""
        r = self.render
        if not self.has_uvs or len(r.indices) == 0:
            return (1.0, 1.0)
        p = r.positions.astype(np.float64)[r.indices]
        t = r.uvs.astype(np.float64)[r.indices]
        e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
        d1, d2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
        det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
        area = 0.5 * np.linalg.norm(np.cross(e1, e2), axis=1)
        keep = (np.abs(det) > 1e-12) & (area > 0)
        if not keep.any():
            return (1.0, 1.0)
        inv = 1.0 / det[keep, None]
        dp_du = (e1[keep] * d2[keep, 1:2] - e2[keep] * d1[keep, 1:2]) * inv
        dp_dv = (e2[keep] * d1[keep, 0:1] - e1[keep] * d2[keep, 0:1]) * inv
        w = area[keep] / area[keep].sum()
        return (float(w @ np.linalg.norm(dp_du, axis=1)), float(w @ np.linalg.norm(dp_dv, axis=1)))

    @property
    def has_colors(self) -> bool:
        return self._input_colors is not None

    @cached_property
    def edges(self) -> EdgeAdjacency:
        faces = self.faces
        m = len(faces)
        n = len(self.vertices)
        start = faces.ravel()  # half-edge h = 3 f + k runs corner k -> corner k+1
        end = faces[:, [1, 2, 0]].ravel()
        low = np.minimum(start, end)
        high = np.maximum(start, end)
        key = low * n + high
        order = np.argsort(key, kind="stable")  # stable: within an edge, by half-edge (face) order
        key_sorted = key[order]
        starts = np.ones(len(key), dtype=bool)
        starts[1:] = key_sorted[1:] != key_sorted[:-1]
        group_of_sorted = np.cumsum(starts) - 1
        edge_count = int(group_of_sorted[-1]) + 1
        first_half = order[starts]
        uses = np.diff(np.append(np.flatnonzero(starts), len(key)))

        face_edges = np.empty(3 * m, dtype=np.int64)
        face_edges[order] = group_of_sorted

        forward = start < end  # direction of each half-edge relative to (low, high)
        first_direction = forward[first_half]
        opposite = forward[order] != first_direction[group_of_sorted]
        candidates = np.flatnonzero(opposite)
        second_half = np.full(edge_count, -1, dtype=np.int64)
        if len(candidates):
            groups, first_index = np.unique(group_of_sorted[candidates], return_index=True)
            second_half[groups] = order[candidates[first_index]]

        vertices = np.stack([start[first_half], end[first_half]], axis=1)
        halfedges = np.stack([first_half, second_half], axis=1)
        edge_faces = np.where(halfedges >= 0, halfedges // 3, -1)
        open_edges = int(np.count_nonzero(uses == 1))
        nonmanifold = int(np.count_nonzero((uses > 2) | ((uses == 2) & (second_half < 0))))
        return EdgeAdjacency(
            vertices=_readonly(vertices),
            faces=_readonly(edge_faces),
            halfedges=_readonly(halfedges),
            face_edges=_readonly(face_edges.reshape(m, 3)),
            open_edge_count=open_edges,
            nonmanifold_edge_count=nonmanifold,
        )

    @property
    def open_edge_count(self) -> int:
        return self.edges.open_edge_count

    @property
    def is_closed(self) -> bool:
        """Every edge has exactly two faces, running it in opposite directions."""
        edges = self.edges
        return edges.open_edge_count == 0 and edges.nonmanifold_edge_count == 0

    @cached_property
    def volume(self) -> float:
        """Signed volume by the divergence theorem: sum of v0 . (v1 x v2) / 6 (about the origin)."""
        p = self.vertices[self.faces]
        return float(np.einsum("ij,ij->", p[:, 0], np.cross(p[:, 1], p[:, 2])) / 6.0)

    @cached_property
    def shells(self) -> tuple:
        """(count, shell of each face): the mesh's shells, faces joined across the edges they share."""
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        edges, m = self.edges, self.triangle_count
        graph = coo_matrix((np.ones(edges.count), (edges.faces[:, 0], edges.faces[:, 1])), shape=(m, m))
        return connected_components(graph, directed=False)

    @cached_property
    def shell_volumes(self) -> np.ndarray:
        """Each shell's signed volume (as `volume`, about the mean vertex: less cancellation than about a far origin)."""
        count, shell = self.shells
        p = self.vertices[self.faces].astype(np.float64) - self.vertices.mean(axis=0)
        return _readonly(np.bincount(shell, np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])), count) / 6.0)

    @cached_property
    def bounds(self) -> np.ndarray:
        """2 x 3: minimum and maximum corner of the axis-aligned bounding box (read-only; computed once: the
        vertices are read-only, and a shadow map's fit asks for every object's box whenever the scene moves)."""
        return _readonly(np.stack([self.vertices.min(axis=0), self.vertices.max(axis=0)]))

    @property
    def scale(self) -> float:
        """Length of the bounding-box diagonal."""
        low, high = self.bounds
        return float(np.linalg.norm(high - low))

    @cached_property
    def centroid(self) -> np.ndarray:
        """Centre of mass of the solid when closed with non-zero volume, else of the surface (area-weighted)."""
        p = self.vertices[self.faces]
        reference = self.bounds.mean(axis=0)
        q = p - reference
        six_volumes = np.einsum("ij,ij->i", q[:, 0], np.cross(q[:, 1], q[:, 2]))
        total = six_volumes.sum()
        if self.is_closed and abs(total) > 1e-12 * self.scale**3:
            # Each tetrahedron (reference, v0, v1, v2) has its centre at the mean of its four corners.
            centre = (six_volumes[:, None] * q.sum(axis=1)).sum(axis=0) / (4.0 * total)
            return _readonly(centre + reference)
        areas = self.face_areas
        if areas.sum() > 0.0:
            return _readonly((areas[:, None] * p.mean(axis=1)).sum(axis=0) / areas.sum())
        return _readonly(self.vertices.mean(axis=0))

    @cached_property
    def is_convex(self) -> bool:
        """True when the mesh bounds a convex solid.

        The test, all O(E) except the hull: the mesh is closed, its faces form
        one connected shell, every edge is locally convex (the far vertex of
        the second face lies no more than 1e-6 x scale above the first face's
        plane), and its volume equals the volume of the scipy ConvexHull of its
        vertices within a relative 1e-6. A closed connected surface that is
        convex at every edge is convex as long as it does not wrap around more
        than once; the volume check rules that out (and inside-out meshes).
        """
        if not self.is_closed or self.volume <= 0.0:
            return False
        edges = self.edges
        scale = self.scale
        tolerance = 1e-6 * scale

        if self.shells[0] != 1:
            return False

        f0, f1 = edges.faces[:, 0], edges.faces[:, 1]
        a, b = edges.vertices[:, 0], edges.vertices[:, 1]
        far = self.faces[f1].sum(axis=1) - a - b
        height = np.einsum("ij,ij->i", self.face_normals[f0], self.vertices[far] - self.vertices[a])
        if np.any(height > tolerance):
            return False

        from scipy.spatial import ConvexHull, QhullError

        centre = self.bounds.mean(axis=0)
        try:
            hull = ConvexHull(self.vertices - centre)
        except (QhullError, ValueError):
            return False
        q = self.vertices[self.faces] - centre
        volume = float(np.einsum("ij,ij->", q[:, 0], np.cross(q[:, 1], q[:, 2])) / 6.0)
        return abs(volume - hull.volume) <= 1e-6 * hull.volume

    # ------------------------------------------------------------------ render arrays

    @cached_property
    def render(self) -> RenderArrays:
        faces_in = self._input_faces
        m = len(faces_in)
        if self._input_normals is not None:
            # Given normals: one render vertex per input vertex that a face uses.
            used = np.zeros(len(self._input_vertices), dtype=bool)
            used[faces_in.ravel()] = True
            source = np.flatnonzero(used)
            remap = np.cumsum(used) - 1
            indices = remap[faces_in]
            positions = self._input_vertices[source]
            normals, lengths = _safe_normalize(self._input_normals[source])
            if np.any(lengths == 0.0):
                # A zero normal: fall back to the average of the faces around the vertex.
                fallback = np.zeros((len(source), 3))
                face_normals_in = self.face_normals
                for k in range(3):
                    np.add.at(fallback, indices[:, k], face_normals_in)
                fallback, _ = _safe_normalize(fallback)
                normals[lengths == 0.0] = fallback[lengths == 0.0]
        else:
            source, indices, normals = self._crease_split()
            positions = self._input_vertices[source]
        uvs = np.zeros((len(source), 2)) if self._input_uvs is None else self._input_uvs[source]
        tangents = _tangent_frames(positions, normals, uvs, indices)
        topology_vertex = self._topology_of_input[source]
        return RenderArrays(
            positions=_readonly(positions.astype(np.float32)),
            normals=_readonly(normals.astype(np.float32)),
            uvs=_readonly(uvs.astype(np.float32)),
            tangents=_readonly(tangents.astype(np.float32)),
            indices=_readonly(indices.reshape(m, 3).astype(np.uint32)),
            topology_vertex=_readonly(topology_vertex.astype(np.int64)),
            colors=None if self._input_colors is None else _readonly(
                np.concatenate([self._input_colors[source], np.ones((len(source), 1))], axis=1).astype(np.float32)),
        )

    def _crease_split(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Smooth normals split at creases and uv seams.

        Nodes are face corners (3 M). Across each interior edge (f1, f2) the
        corners of f1 and f2 at each end of the edge are joined when the face
        normals differ by less than the crease angle and both corners use the
        same input vertex or input vertices with identical position and uv
        (so uv seams stay split, while a triangle soup such as every STL file
        still shades smooth).
        Each connected component of corners is one render vertex whose normal
        is the angle-weighted sum of its corners' face normals.

        Returns (input vertex per render vertex, M x 3 render indices, K x 3 normals).
        """
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        faces_in = self._input_faces
        m = len(faces_in)
        corner_source = faces_in.ravel()  # corner c = 3 f + k -> input vertex
        edges = self.edges
        interior = edges.halfedges[:, 1] >= 0
        h1 = edges.halfedges[interior, 0]
        h2 = edges.halfedges[interior, 1]
        f1, f2 = h1 // 3, h2 // 3
        n1, n2 = self.face_normals[f1], self.face_normals[f2]
        if self.crease_angle >= 180.0:
            smooth = np.ones(len(h1), dtype=bool)
        else:
            cosine = np.clip(np.einsum("ij,ij->i", n1, n2), -1.0, 1.0)
            smooth = np.arccos(cosine) < math.radians(self.crease_angle)
            # A zero-area face has no normal of its own; let it blend with its neighbours.
            degenerate = (self.face_areas[f1] == 0.0) | (self.face_areas[f2] == 0.0)
            smooth |= degenerate & (self.crease_angle > 0.0)
        h1, h2, f1, f2 = h1[smooth], h2[smooth], f1[smooth], f2[smooth]
        # Edge a -> b in f1 at corner h1 (a) and its successor (b); in f2 it runs
        # b -> a: corner h2 is b and its successor is a.
        a_in_f1 = h1
        b_in_f1 = 3 * f1 + (h1 % 3 + 1) % 3
        b_in_f2 = h2
        a_in_f2 = 3 * f2 + (h2 % 3 + 1) % 3
        rows = np.concatenate([a_in_f1, b_in_f1])
        cols = np.concatenate([a_in_f2, b_in_f2])
        attributes = self._attribute_groups()
        same_attributes = attributes[corner_source[rows]] == attributes[corner_source[cols]]
        rows, cols = rows[same_attributes], cols[same_attributes]
        graph = coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(3 * m, 3 * m)).tocsr()
        count, labels = connected_components(graph, directed=False)

        # Number render vertices by their first corner, so output order is stable.
        first_corner = np.full(count, 3 * m, dtype=np.int64)
        np.minimum.at(first_corner, labels, np.arange(3 * m))
        by_first = np.argsort(first_corner, kind="stable")
        rank = np.empty(count, dtype=np.int64)
        rank[by_first] = np.arange(count)
        render_of_corner = rank[labels]
        source = corner_source[first_corner[by_first]]

        weights = _corner_angles(self.vertices, self.faces).ravel()
        contributions = np.repeat(self.face_normals, 3, axis=0) * weights[:, None]
        sums = np.zeros((count, 3))
        np.add.at(sums, render_of_corner, contributions)
        normals, lengths = _safe_normalize(sums)
        if np.any(lengths == 0.0):
            # Only zero-area faces (or exactly cancelling normals) around: use the
            # welded vertex's overall average, else any direction.
            topology = self._topology_of_input[source]
            around = np.zeros((self.vertex_count, 3))
            for k in range(3):
                np.add.at(around, self.faces[:, k], self.face_normals * self.face_areas[:, None])
            around, _ = _safe_normalize(around)
            normals[lengths == 0.0] = around[topology[lengths == 0.0]]
            still = np.einsum("ij,ij->i", normals, normals) == 0.0
            normals[still] = (0.0, 1.0, 0.0)
        return source, render_of_corner.reshape(m, 3), normals

    def _attribute_groups(self) -> np.ndarray:
        """Per input vertex, a number shared exactly by input vertices with the same position, uv and colour."""
        topology = self._topology_of_input.astype(np.float64)
        extra = [a for a in (self._input_uvs, self._input_colors) if a is not None]
        if not extra:
            return self._topology_of_input
        keys = np.concatenate([topology[:, None]] + extra, axis=1)
        _, inverse = _weld(keys)
        return inverse

    # ------------------------------------------------------------------ misc

    def __repr__(self) -> str:
        state = "closed" if self.is_closed else f"{self.open_edge_count} open edges"
        return f"Mesh({self.name!r}, {self.vertex_count} vertices, {self.triangle_count} triangles, {state})"

    # ------------------------------------------------------------------ procedural shapes
    # All are counter-clockwise seen from outside, with analytic normals where
    # the surface is smooth, and uv layouts with tangent handedness w = +1.

    @classmethod
    def box(cls, size=(1.0, 1.0, 1.0), *, name: str = "box") -> "Mesh":
        """An axis-aligned box centred at the origin; 24 vertices (4 per side) with flat normals and per-side uvs 0..1."""
        sx, sy, sz = _positive_triple(size, "box size")
        half = np.array([sx, sy, sz]) / 2.0
        # (normal, tangent = direction of +u); bitangent (+v) = cross(normal, tangent).
        sides = [
            ((1, 0, 0), (0, 0, -1)),
            ((-1, 0, 0), (0, 0, 1)),
            ((0, 1, 0), (1, 0, 0)),
            ((0, -1, 0), (1, 0, 0)),
            ((0, 0, 1), (1, 0, 0)),
            ((0, 0, -1), (-1, 0, 0)),
        ]
        positions, normals, uvs, faces = [], [], [], []
        corner_uv = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])
        for index, (normal, tangent) in enumerate(sides):
            normal = np.array(normal, dtype=np.float64)
            tangent = np.array(tangent, dtype=np.float64)
            bitangent = np.cross(normal, tangent)
            for u, v in corner_uv:
                positions.append((normal + (2 * u - 1) * tangent + (2 * v - 1) * bitangent) * half)
                normals.append(normal)
            uvs.extend(corner_uv)
            base = 4 * index
            faces += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
        return cls(np.array(positions), np.array(faces), np.array(normals), np.array(uvs), name=name)

    @classmethod
    def icosphere(cls, subdivisions: int = 3, radius: float = 1.0, *, name: str = "icosphere") -> "Mesh":
        """A subdivided icosahedron (trimesh.creation.icosphere) with smooth radial normals and no uvs."""
        import trimesh

        subdivisions = _count(subdivisions, "icosphere subdivisions", minimum=0)
        _within_budget(20 * 4**subdivisions, f"icosphere subdivisions {subdivisions}")
        radius = _positive(radius, "icosphere radius")
        tm = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
        vertices = np.asarray(tm.vertices, dtype=np.float64)
        faces = _outward(vertices, np.asarray(tm.faces, dtype=np.int64))
        normals, _ = _safe_normalize(vertices)
        return cls(vertices, faces, normals, name=name)

    @classmethod
    def uv_sphere(cls, radius: float = 1.0, segments: int = 32, rings: int = 16, *, name: str = "uv_sphere") -> "Mesh":
        """A latitude-longitude sphere about the y axis; u goes round (eastwards from +z toward +x), v from 0 at the south pole to 1 at the north."""
        radius = _positive(radius, "uv_sphere radius")
        segments = _count(segments, "uv_sphere segments", minimum=3)
        rings = _count(rings, "uv_sphere rings", minimum=2)
        _within_budget(2 * segments * rings, f"uv_sphere segments {segments} × rings {rings}")
        # Tables indexed modulo the period, so seam duplicates are bit-identical copies.
        phi = 2.0 * np.pi * np.arange(segments) / segments
        sin_phi, cos_phi = np.sin(phi), np.cos(phi)
        theta = np.pi * np.arange(rings + 1) / rings
        sin_theta, cos_theta = np.sin(theta), np.cos(theta)
        sin_theta[[0, -1]] = 0.0
        cos_theta[[0, -1]] = (1.0, -1.0)
        i, j = np.meshgrid(np.arange(rings + 1), np.arange(segments + 1), indexing="ij")
        jm = j % segments
        normals = np.stack([sin_theta[i] * sin_phi[jm], cos_theta[i], sin_theta[i] * cos_phi[jm]], axis=-1)
        u = j / segments
        # Pole vertices (one per column) sit at the middle of their column's triangle.
        u = np.where((i == 0) | (i == rings), (j + 0.5) / segments, u)
        v = 1.0 - i / rings
        uvs = np.stack([u, v], axis=-1).reshape(-1, 2)
        normals = normals.reshape(-1, 3) + 0.0
        positions = normals * radius

        def vid(r, c):
            return r * (segments + 1) + c

        faces = []
        for r in range(rings):
            for c in range(segments):
                upper_left, upper_right = vid(r, c), vid(r, c + 1)
                lower_left, lower_right = vid(r + 1, c), vid(r + 1, c + 1)
                if r == 0:
                    faces.append((lower_left, lower_right, upper_left))
                elif r == rings - 1:
                    faces.append((lower_left, upper_right, upper_left))
                else:
                    faces.append((lower_left, lower_right, upper_right))
                    faces.append((lower_left, upper_right, upper_left))
        return cls(positions, np.array(faces), normals, uvs, name=name)

    @classmethod
    def cylinder(cls, radius: float = 0.5, height: float = 1.0, sections: int = 32, *, name: str = "cylinder") -> "Mesh":
        """A capped cylinder about the y axis, centred at the origin; smooth sides, flat caps, uvs on both."""
        radius = _positive(radius, "cylinder radius")
        height = _positive(height, "cylinder height")
        sections = _count(sections, "cylinder sections", minimum=3)
        _within_budget(4 * sections, f"cylinder sections {sections}")
        phi = 2.0 * np.pi * np.arange(sections) / sections
        sin_phi, cos_phi = np.sin(phi), np.cos(phi)
        half = height / 2.0
        positions, normals, uvs, faces = [], [], [], []

        # Side: columns 0..sections (the last repeats the first), rows bottom (v=0) and top (v=1).
        for row, y in enumerate((-half, half)):
            for c in range(sections + 1):
                k = c % sections
                positions.append((radius * sin_phi[k], y, radius * cos_phi[k]))
                normals.append((sin_phi[k], 0.0, cos_phi[k]))
                uvs.append((c / sections, float(row)))
        for c in range(sections):
            bl, br = c, c + 1
            tl, tr = sections + 1 + c, sections + 2 + c
            faces += [(bl, br, tr), (bl, tr, tl)]

        # Caps: a centre and a ring each, uv a disc in the unit square.
        for y, ny in ((half, 1.0), (-half, -1.0)):
            centre = len(positions)
            positions.append((0.0, y, 0.0))
            normals.append((0.0, ny, 0.0))
            uvs.append((0.5, 0.5))
            for k in range(sections):
                positions.append((radius * sin_phi[k], y, radius * cos_phi[k]))
                normals.append((0.0, ny, 0.0))
                # Seen from outside the cap, u runs along +x; v along -z on top and +z below.
                uvs.append((0.5 + 0.5 * sin_phi[k], 0.5 - 0.5 * ny * cos_phi[k]))
            for k in range(sections):
                a, b = centre + 1 + k, centre + 1 + (k + 1) % sections
                # Going round with increasing phi is counter-clockwise seen from +y.
                faces.append((centre, a, b) if ny > 0 else (centre, b, a))
        return cls(np.array(positions), np.array(faces), np.array(normals), np.array(uvs), name=name)

    @classmethod
    def plane(cls, size=(1.0, 1.0), subdivisions=(1, 1), *, name: str = "plane") -> "Mesh":
        """A grid at y = 0 facing +y, centred at the origin: x across ``size[0]``, z across ``size[1]``.

        u runs along +x and v along -z (texture upright seen from above with -z
        up the screen), so tangent = +x, bitangent = -z = cross(+y, +x): w = +1.
        """
        width, depth = _positive_pair(size, "plane size")
        nx, nz = (_count(s, "plane subdivisions", minimum=1) for s in _pair(subdivisions, "plane subdivisions"))
        _within_budget(2 * nx * nz, f"plane subdivisions {nx} × {nz}")
        i, j = np.meshgrid(np.arange(nz + 1), np.arange(nx + 1), indexing="ij")  # i along z, j along x
        u = j / nx
        v = i / nz
        x = (u - 0.5) * width
        z = (0.5 - v) * depth
        positions = np.stack([x, np.zeros_like(x), z], axis=-1).reshape(-1, 3) + 0.0
        uvs = np.stack([u, v], axis=-1).reshape(-1, 2)
        normals = np.tile((0.0, 1.0, 0.0), (len(positions), 1))
        row = nx + 1
        a = (i[:-1, :-1] * row + j[:-1, :-1]).ravel()  # (u0, v0)
        b = a + 1  # (u1, v0)
        c = a + row + 1  # (u1, v1)
        d = a + row  # (u0, v1)
        faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
        return cls(positions, faces, normals, uvs, name=name)

    @classmethod
    def torus(
        cls,
        major_radius: float = 1.0,
        minor_radius: float = 0.25,
        major_segments: int = 48,
        minor_segments: int = 24,
        *,
        name: str = "torus",
    ) -> "Mesh":
        """A torus about the y axis; u goes round the y axis, v round the tube (from the outer equator upward)."""
        major_radius = _positive(major_radius, "torus major_radius")
        minor_radius = _positive(minor_radius, "torus minor_radius")
        major_segments = _count(major_segments, "torus major_segments", minimum=3)
        minor_segments = _count(minor_segments, "torus minor_segments", minimum=3)
        _within_budget(2 * major_segments * minor_segments, f"torus segments {major_segments} × {minor_segments}")
        phi = 2.0 * np.pi * np.arange(major_segments) / major_segments
        theta = 2.0 * np.pi * np.arange(minor_segments) / minor_segments
        i, j = np.meshgrid(np.arange(minor_segments + 1), np.arange(major_segments + 1), indexing="ij")
        im, jm = i % minor_segments, j % major_segments
        sin_p, cos_p = np.sin(phi)[jm], np.cos(phi)[jm]
        sin_t, cos_t = np.sin(theta)[im], np.cos(theta)[im]
        ring = major_radius + minor_radius * cos_t
        positions = np.stack([ring * sin_p, minor_radius * sin_t, ring * cos_p], axis=-1)
        normals = np.stack([cos_t * sin_p, sin_t, cos_t * cos_p], axis=-1)
        uvs = np.stack([j / major_segments, i / minor_segments], axis=-1)
        faces = _grid_faces(minor_segments, major_segments)
        return cls(positions.reshape(-1, 3), faces, normals.reshape(-1, 3), uvs.reshape(-1, 2), name=name)

    @classmethod
    def torus_knot(
        cls,
        p: int = 2,
        q: int = 3,
        radius: float = 1.0,
        tube: float = 0.3,
        segments: int = 256,
        sides: int = 24,
        *,
        name: str = "torus_knot",
    ) -> "Mesh":
        """A tube of radius ``tube`` along the (p, q) torus knot.

        The curve winds p times round the y axis and q times round the core
        of a torus with major radius ``radius`` and minor radius ``radius/2``:
        c(t) = ((R + a cos qt) cos pt, a sin qt, (R + a cos qt) sin pt), a = R/2.
        The tube's cross-section is carried by the Frenet frame, which is
        periodic because the curve is, so the surface closes on itself in both
        directions. u runs once along the knot, v once round the tube.
        """
        p = _count(p, "torus_knot p", minimum=1)
        q = _count(q, "torus_knot q", minimum=1)
        radius = _positive(radius, "torus_knot radius")
        tube = _positive(tube, "torus_knot tube")
        segments = _count(segments, "torus_knot segments", minimum=3)
        sides = _count(sides, "torus_knot sides", minimum=3)
        _within_budget(2 * segments * sides, f"torus_knot segments {segments} × sides {sides}")
        t = 2.0 * np.pi * np.arange(segments) / segments
        big, small = radius, radius / 2.0
        cp, sp, cq, sq = np.cos(p * t), np.sin(p * t), np.cos(q * t), np.sin(q * t)
        rho = big + small * cq
        rho1 = -small * q * sq
        rho2 = -small * q * q * cq
        centre = np.stack([rho * cp, small * sq, rho * sp], axis=1)
        d1 = np.stack([rho1 * cp - p * rho * sp, small * q * cq, rho1 * sp + p * rho * cp], axis=1)
        d2 = np.stack(
            [
                rho2 * cp - 2 * p * rho1 * sp - p * p * rho * cp,
                -small * q * q * sq,
                rho2 * sp + 2 * p * rho1 * cp - p * p * rho * sp,
            ],
            axis=1,
        )
        tangent, _ = _safe_normalize(d1)
        binormal, lengths = _safe_normalize(np.cross(d1, d2))
        if np.any(lengths <= 1e-12 * np.einsum("ij,ij->i", d1, d1) ** 1.5):
            raise InputError(f"torus_knot p={p}, q={q}: the curve has a straight stretch, so its Frenet frame is undefined")
        principal = np.cross(binormal, tangent)
        theta = 2.0 * np.pi * np.arange(sides) / sides
        # Round the tube as cos(theta) N - sin(theta) B so that (dP/du, dP/dv) x ... points outward.
        offset = (
            np.cos(theta)[None, :, None] * principal[:, None, :] - np.sin(theta)[None, :, None] * binormal[:, None, :]
        )  # segments x sides x 3
        grid = centre[:, None, :] + tube * offset
        i, j = np.meshgrid(np.arange(sides + 1), np.arange(segments + 1), indexing="ij")
        positions = grid[j % segments, i % sides]
        normals = offset[j % segments, i % sides]
        uvs = np.stack([j / segments, i / sides], axis=-1)
        faces = _grid_faces(sides, segments)
        mesh = cls(positions.reshape(-1, 3), faces, normals.reshape(-1, 3), uvs.reshape(-1, 2), name=name)
        if mesh.volume < 0.0:  # guard the orientation reasoning above
            mesh = cls(positions.reshape(-1, 3), faces[:, ::-1], normals.reshape(-1, 3), uvs.reshape(-1, 2), name=name)
        return mesh


# ---------------------------------------------------------------------- helpers for the shapes


def colored_geometry(tm) -> tuple:
    """(vertices, faces, colours or None) of a trimesh: its per-vertex colours (uint8), also those a
    material's visual carries (glTF COLOR_0 beside a base colour), or for per-face colours a corner per
    face so each face keeps its own colour (Mesh welds the positions again for topology).  Untouched
    default colours give None."""
    visual = getattr(tm, "visual", None)
    kind = getattr(visual, "kind", None)
    vertices, faces = np.asarray(tm.vertices), np.asarray(tm.faces)
    if kind == "vertex":
        return vertices, faces, np.asarray(visual.vertex_colors, dtype=np.uint8)
    if kind == "texture":
        colors = getattr(visual, "vertex_attributes", {}).get("color")
        if colors is not None and len(colors) == len(vertices) and np.asarray(colors).ndim == 2:
            return vertices, faces, np.asarray(colors, dtype=np.uint8)
        return vertices, faces, None
    if kind == "face":
        corners = faces.reshape(-1)
        colors = np.repeat(np.asarray(visual.face_colors, dtype=np.uint8), 3, axis=0)
        return vertices[corners], np.arange(len(corners)).reshape(-1, 3), colors
    return vertices, faces, None


def _grid_faces(rows: int, columns: int) -> np.ndarray:
    """Triangles of a (rows+1) x (columns+1) vertex grid, vertex (i, j) = i*(columns+1)+j with u ~ j, v ~ i,
    counter-clockwise in the (u, v) plane."""
    i, j = np.meshgrid(np.arange(rows), np.arange(columns), indexing="ij")
    a = (i * (columns + 1) + j).ravel()
    b = a + 1
    c = a + columns + 2
    d = a + columns + 1
    return np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])


def _outward(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Flip the winding if the closed surface has negative volume."""
    p = vertices[faces]
    if np.einsum("ij,ij->", p[:, 0], np.cross(p[:, 1], p[:, 2])) < 0.0:
        return faces[:, ::-1].copy()
    return faces


#: Triangles a built-in primitive may have: more would take minutes and gigabytes, which is never what was meant.
MAX_PRIMITIVE_TRIANGLES = 1 << 24


def _within_budget(triangles: int, what: str) -> None:
    if triangles > MAX_PRIMITIVE_TRIANGLES:
        raise InputError(f"{what} would make {triangles:,} triangles; at most {MAX_PRIMITIVE_TRIANGLES:,} are allowed")


def _real(value, what: str) -> float:
    """A real number (an int, float or numpy scalar; not a string or a bool) as a float, else one sentence."""
    if isinstance(value, (str, bytes, bool)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{what} must be a number, got {value!r}")
    return float(value)


def _positive(value, what: str) -> float:
    number = _real(value, what)
    if not math.isfinite(number) or number <= 0.0:
        raise InputError(f"{what} must be a positive number, got {value!r}")
    return number


def _count(value, what: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InputError(f"{what} must be a whole number >= {minimum}, got {value!r}")
    return int(value)


def _pair(value, what: str) -> tuple:
    if np.isscalar(value):
        return (value, value)
    value = _as_tuple(value, what)
    if len(value) != 2:
        raise InputError(f"{what} must be two numbers, got {value!r}")
    return value


def _as_tuple(value, what: str) -> tuple:
    try:
        return tuple(value)
    except TypeError:
        raise InputError(f"{what} must be numbers, got {value!r}") from None


def _positive_pair(value, what: str) -> tuple[float, float]:
    a, b = _pair(value, what)
    return _positive(a, what), _positive(b, what)


def _positive_triple(value, what: str) -> tuple[float, float, float]:
    if np.isscalar(value):
        value = (value, value, value)
    value = _as_tuple(value, what)
    if len(value) != 3:
        raise InputError(f"{what} must be three numbers, got {value!r}")
    return tuple(_positive(v, what) for v in value)
