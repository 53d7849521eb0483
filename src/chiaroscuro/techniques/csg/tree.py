"""CSG trees: primitives (any closed mesh), union `|`, intersection `&`, difference `-`.

A tree is immutable, like a Mesh: `.transformed(M)` and the operators build
new nodes, so techniques cache their prepared data on the node's identity.

    import chiaroscuro as cs
    logo = (cs.csg.box(2) & cs.csg.sphere(1.35)) - cs.csg.cylinder(3, 0.6) \
        - cs.csg.cylinder(3, 0.6).transformed(cs.math3d.rotate((1, 0, 0), 90))
    scene.add(logo, material=cs.Material(diffuse=(0.9, 0.7, 0.2)))

Every primitive knows whether it is convex and its *convexity* — the most
front faces any ray crosses — computed from the mesh (never asked from the
user; a declared value is only a lower bound).  Tessellation of the built-in
solids follows OpenSCAD exactly (`$fn`, `$fa`, `$fs`), so an OpenSCAD model
and its Python twin produce the same triangles.
"""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np

from ...errors import InputError
from ...scene.material import Material
from ...scene.mesh import Mesh

__all__ = [
    "CsgNode", "Primitive", "Union", "Intersection", "Difference",
    "box", "sphere", "cylinder", "polyhedron", "solid", "union", "intersection", "difference",
    "fragments", "sphere_mesh", "cylinder_mesh", "cube_mesh", "sphere_triangle_count", "cylinder_triangle_count",
]

#: OpenSCAD's GRID_FINE: radii below it get 3 fragments.
_GRID_FINE = 0.00000095367431640625
_ids = itertools.count(1)


def _matrix(value, what="a CSG transform") -> np.ndarray:
    m = np.asarray(value, dtype=np.float64)
    if m.shape != (4, 4) or not np.isfinite(m).all():
        raise InputError(f"{what} must be a finite 4x4 matrix, got shape {m.shape}")
    (a, b, c, _), (d, e, f, _), (g, h, i, _), last = m.tolist()  # plain floats: this runs once per primitive
    if not all(abs(x - y) <= 1e-8 + 1e-5 * abs(y) for x, y in zip(last, (0.0, 0.0, 0.0, 1.0))):  # np.allclose
        raise InputError(f"{what} must be affine (last row 0 0 0 1); projective transforms do not keep solids closed")
    if abs(a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)) < 1e-300:
        raise InputError(f"{what} is singular (its 3x3 part has determinant 0), so it would flatten the solid")
    return m


def _corners(bounds: np.ndarray) -> np.ndarray:
    lo, hi = bounds
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def _box_of(points: np.ndarray) -> np.ndarray:
    return np.stack([points.min(axis=0), points.max(axis=0)])


def _transform_bounds(bounds: np.ndarray, m: np.ndarray) -> np.ndarray:
    c = _corners(bounds) @ m[:3, :3].T + m[:3, 3]
    return _box_of(c)


def _overlap(a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    lo, hi = np.maximum(a[0], b[0]), np.minimum(a[1], b[1])
    return None if np.any(lo > hi) else np.stack([lo, hi])


class CsgNode:
    """A solid: a primitive or a Boolean combination.  Add it to a scene like a mesh."""

    #: Lets Scene.add recognise a CSG node without importing this package.
    is_csg_node = True

    name: str | None = None
    #: Where the node came from (e.g. "model.csg:12:3"), for messages.
    source: str | None = None

    # -- operators ------------------------------------------------------------------
    def __or__(self, other):
        return Union(self, _node(other, "|"))

    def __and__(self, other):
        return Intersection(self, _node(other, "&"))

    def __sub__(self, other):
        return Difference(self, _node(other, "-"))

    def transformed(self, matrix) -> "CsgNode":
        """The same solid moved by the 4×4 affine matrix (column vectors: M @ v)."""
        return self._transformed(_matrix(matrix))

    def with_material(self, material: Material) -> "CsgNode":
        """The same solid with `material` on every primitive that has none of its own."""
        if not isinstance(material, Material):
            raise InputError("with_material needs a chiaroscuro Material")
        return self._with_material(material)

    # -- facts ----------------------------------------------------------------------
    @property
    def primitives(self) -> tuple:
        """Every distinct primitive of the tree, in first-use order."""
        seen: dict = {}
        for p in self._leaves():
            seen.setdefault(id(p), p)
        return tuple(seen.values())

    @property
    def triangle_count(self) -> int:
        return sum(p.mesh.triangle_count for p in self.primitives)

    def bounds(self) -> np.ndarray:
        """2×3 conservative world box of the solid (of all primitives if the solid is empty)."""
        b = self._bounds()
        if b is None:
            b = _box_of(np.concatenate([p.world_bounds for p in self.primitives]))
        return b

    def stand_in_mesh(self) -> Mesh:
        """A box Mesh over the solid's bounds: what Scene.bounds and techniques unaware of CSG see."""
        cache = self.__dict__.get("_stand_in")
        if cache is None:
            lo, hi = self.bounds()
            size = np.maximum(hi - lo, 1e-9 * max(1.0, float(np.abs(np.concatenate([lo, hi])).max())))
            cache = Mesh.box(tuple(size), name=self.name or f"csg {type(self).__name__.lower()}").transformed(
                np.array([[1, 0, 0, (lo[0] + hi[0]) / 2], [0, 1, 0, (lo[1] + hi[1]) / 2], [0, 0, 1, (lo[2] + hi[2]) / 2], [0, 0, 0, 1]]))
            self.__dict__["_stand_in"] = cache
        return cache

    def normal_form(self):
        """Goldfeather's normal form of the tree (normalize.normalize), computed once per node and kept on it
        (trees are immutable): the CSG passes' products and the primitives the shading pass draws."""
        cached = self.__dict__.get("_normal_form")
        if cached is None:
            from .normalize import normalize

            cached = self.__dict__["_normal_form"] = normalize(self)
        return cached

    def shaded_parts(self):
        """(mesh, transform in the tree's coordinates, material or None) of every primitive the shading pass
        draws, in the order of the CSG record table (normal_form().primitives): the slots' per-object tables
        (render/shading.shaded_parts) list them after the scene's objects."""
        return tuple((p.mesh, p.transform, p.material) for p in self.normal_form().primitives)

    def exact_mesh(self) -> Mesh | None:
        """The solid's exact Boolean mesh (manifold3d) in the tree's coordinates, None when empty: what the
        object casts shadows with (render.scene_gpu.caster_mesh).  Computed on first use, kept on the node."""
        from .boolean import exact_mesh

        return exact_mesh(self)

    @property
    def label(self) -> str:
        kind = type(self).__name__.lower()
        text = kind if self.name is None else f"{kind} {self.name!r}"
        return text if self.source is None else f"{text} at {self.source}"

    def _named(self, name, source):
        self.name = None if name is None else str(name)
        self.source = source
        return self

    def __repr__(self):
        return f"<csg {self.label}: {len(self.primitives)} primitives>"


def _node(value, op) -> CsgNode:
    if isinstance(value, CsgNode):
        return value
    if isinstance(value, Mesh) or (hasattr(value, "vertices") and hasattr(value, "faces")):
        return solid(value)
    raise InputError(f"the CSG operator {op!r} needs two solids (CSG nodes or closed meshes), got {type(value).__name__}")


class Primitive(CsgNode):
    """A closed mesh placed by a 4×4 transform, with an optional material of its own."""

    def __init__(self, mesh: Mesh, transform=None, material: Material | None = None, *, convex: bool | None = None,
                 convexity: int | None = None, name: str | None = None, source: str | None = None):
        if not isinstance(mesh, Mesh):
            raise InputError(f"a CSG primitive needs a chiaroscuro Mesh, got {type(mesh).__name__}")
        label = name or mesh.name
        edges = mesh.edges
        if edges.open_edge_count or edges.nonmanifold_edge_count:
            raise InputError(
                f"CSG primitive {label!r} is not a closed solid ({edges.open_edge_count} open and "
                f"{edges.nonmanifold_edge_count} non-manifold edges); image-space CSG needs watertight meshes — close the holes first")
        if mesh.volume < 0:
            # Inside out (e.g. OpenSCAD polyhedron faces are clockwise): flip so faces are CCW from outside.
            mesh = Mesh(mesh.vertices, mesh.faces[:, ::-1], crease_angle=mesh.crease_angle, name=mesh.name)
        if material is not None and not isinstance(material, Material):
            raise InputError("a CSG primitive's material must be a chiaroscuro Material")
        if convexity is not None and (not isinstance(convexity, (int, np.integer)) or convexity < 1):
            raise InputError(f"convexity must be a whole number >= 1, got {convexity!r}")
        self.mesh = mesh
        self.transform = np.eye(4) if transform is None else _matrix(transform)
        self.material = material
        self._convex = convex
        self.declared_convexity = None if convexity is None else int(convexity)
        self.uid = next(_ids)
        self._named(name, source)

    # -- facts ----------------------------------------------------------------------
    @property
    def convex(self) -> bool:
        if self._convex is None:
            self._convex = bool(self.mesh.is_convex)
        return self._convex

    @property
    def convexity(self) -> int:
        """The most front faces one ray crosses (1 for convex solids); computed, a declared value only raises it."""
        computed = 1 if self.convex else mesh_convexity(self.mesh)
        return max(computed, self.declared_convexity or 1)

    @property
    def world_bounds(self) -> np.ndarray:
        return _transform_bounds(self.mesh.bounds, self.transform)

    def _bounds(self):
        return self.world_bounds

    def _leaves(self):
        yield self

    def _transformed(self, m):
        p = Primitive(self.mesh, m @ self.transform, self.material, convex=self._convex,
                      convexity=self.declared_convexity, name=self.name, source=self.source)
        return p

    def _with_material(self, material):
        if self.material is not None:
            return self
        return Primitive(self.mesh, self.transform, material, convex=self._convex, convexity=self.declared_convexity,
                         name=self.name, source=self.source)

    @property
    def label(self) -> str:
        text = f"primitive {self.name or self.mesh.name!r}"
        return text if self.source is None else f"{text} at {self.source}"


class _Operation(CsgNode):
    symbol = "?"

    def __init__(self, *children, name: str | None = None, source: str | None = None):
        if not children:
            raise InputError(f"a CSG {type(self).__name__.lower()} needs at least one solid; it was given none (an empty product)")
        flat = []
        for c in children:
            c = _node(c, self.symbol)
            # (a | b) | c == a | b | c and (a & b) & c == a & b & c: keep operations n-ary.
            if type(c) is type(self) and type(self) is not Difference and c.name is None:
                flat.extend(c.children)
            else:
                flat.append(c)
        if type(self) is Difference and type(flat[0]) is Difference and flat[0].name is None:
            flat = list(flat[0].children) + flat[1:]  # (a - b) - c == a - b - c
        self.children = tuple(flat)
        self._named(name, source)

    def _leaves(self):
        for c in self.children:
            yield from c._leaves()

    def _transformed(self, m):
        return type(self)(*(c._transformed(m) for c in self.children), name=self.name, source=self.source)

    def _with_material(self, material):
        return type(self)(*(c._with_material(material) for c in self.children), name=self.name, source=self.source)


class Union(_Operation):
    symbol = "|"

    def _bounds(self):
        boxes = [b for b in (c._bounds() for c in self.children) if b is not None]
        return _box_of(np.concatenate(boxes)) if boxes else None


class Intersection(_Operation):
    symbol = "&"

    def _bounds(self):
        box = None
        for i, c in enumerate(self.children):
            b = c._bounds()
            if b is None:
                return None
            box = b if i == 0 else _overlap(box, b)
            if box is None:
                return None
        return box


class Difference(_Operation):
    """The first child minus every other child."""

    symbol = "-"

    def _bounds(self):
        return self.children[0]._bounds()


# --------------------------------------------------------------------------- convexity of a mesh


def mesh_convexity(mesh: Mesh, directions: int = 48, grid: int = 40) -> int:
    """The most front faces a ray crosses, sampled by embree over many directions (cached on the mesh).

    1 for convex meshes.  Rays: `directions` Fibonacci directions plus the 13
    axis/diagonal directions, each a grid×grid bundle over the mesh's bounding
    sphere (jittered by a fixed seed, so the result is deterministic).
    """
    cached = mesh.__dict__.get("_csg_convexity")
    if cached is not None:
        return cached
    if mesh.is_convex:
        mesh.__dict__["_csg_convexity"] = 1
        return 1
    import trimesh

    tm = trimesh.Trimesh(vertices=mesh.vertices, faces=mesh.faces, process=False)
    if trimesh.ray.has_embree:
        from trimesh.ray.ray_pyembree import RayMeshIntersector
    else:  # pragma: no cover - embree is a dependency
        from trimesh.ray.ray_triangle import RayMeshIntersector
    caster = RayMeshIntersector(tm)
    centre = mesh.bounds.mean(axis=0)
    radius = 0.5 * mesh.scale * 1.01 + 1e-12
    k = np.arange(directions) + 0.5
    phi = np.arccos(1 - 2 * k / directions)
    theta = math.pi * (1 + 5 ** 0.5) * k
    dirs = np.stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)], 1)
    extra = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [1, -1, 0], [1, 0, 1], [1, 0, -1], [0, 1, 1], [0, 1, -1],
                      [1, 1, 1], [1, 1, -1], [1, -1, 1], [-1, 1, 1]], float)
    dirs = np.concatenate([dirs, extra / np.linalg.norm(extra, axis=1, keepdims=True)])
    rng = np.random.default_rng(1234)
    u = (np.arange(grid) + 0.5) / grid * 2 - 1
    best = 1
    for d in dirs:
        a = np.cross(d, [0.0, 0.0, 1.0] if abs(d[2]) < 0.9 else [1.0, 0.0, 0.0])
        a /= np.linalg.norm(a)
        b = np.cross(d, a)
        su, sv = np.meshgrid(u, u)
        jitter = rng.uniform(-0.5, 0.5, (2, grid, grid)) * (2.0 / grid)
        su, sv = (su + jitter[0]).ravel(), (sv + jitter[1]).ravel()
        origins = centre + radius * (su[:, None] * a + sv[:, None] * b) - 2 * radius * d
        index_tri, index_ray, where = caster.intersects_id(origins, np.broadcast_to(d, origins.shape),
                                                           multiple_hits=True, return_locations=True)
        if len(index_tri) == 0:
            continue
        front = (mesh.face_normals[index_tri] @ d) < 0
        # A ray through an edge or vertex hits every triangle there: count each crossing once.
        t = (where - origins[index_ray]) @ d
        key = np.stack([index_ray[front], np.round(t[front] / (1e-7 * mesh.scale + 1e-30))], axis=1)
        rays = np.unique(key, axis=0)[:, 0].astype(np.int64) if len(key) else np.zeros(0, np.int64)
        counts = np.bincount(rays, minlength=len(origins))
        best = max(best, int(counts.max()))
    mesh.__dict__["_csg_convexity"] = best
    return best


# --------------------------------------------------------------------------- OpenSCAD tessellation


def _sin_degrees(x: float) -> float:
    """OpenSCAD's sin_degrees: exact at multiples of 30 and 45 degrees."""
    x = math.fmod(x, 360.0)
    if x < 0:
        x += 360.0
    oppose = x >= 180.0
    if oppose:
        x -= 180.0
    if x > 90.0:
        x = 180.0 - x
    if x < 45.0:
        v = 0.5 if x == 30.0 else math.sin(math.radians(x))
    elif x == 45.0:
        v = math.sqrt(0.5)
    elif x == 60.0:
        v = math.sqrt(3.0) / 2.0
    else:
        v = math.cos(math.radians(90.0 - x))
    return -v if oppose else v


def _cos_degrees(x: float) -> float:
    return _sin_degrees(x + 90.0)


def fragments(r: float, fn: float = 0.0, fa: float = 12.0, fs: float = 2.0) -> int:
    """OpenSCAD's Calc::get_fragments_from_r: polygon sides of a circle of radius r."""
    if r < _GRID_FINE or not math.isfinite(fn):
        return 3
    if fn > 0.0:
        return int(fn) if fn >= 3 else 3
    if not (fa > 0 and fs > 0):
        raise InputError(f"$fa and $fs must be positive, got $fa={fa}, $fs={fs}")
    return int(math.ceil(max(min(360.0 / fa, r * 2 * math.pi / fs), 5)))


def _circle(r: float, n: int) -> np.ndarray:
    return np.array([[r * _cos_degrees(360.0 * i / n), r * _sin_degrees(360.0 * i / n)] for i in range(n)])


def _mesh_from_polygons(points: np.ndarray, polygons, name: str, crease_angle: float = 40.0) -> Mesh:
    """Fan-triangulate convex planar polygons (CCW from outside) into a Mesh."""
    tris = [(poly[0], poly[k], poly[k + 1]) for poly in polygons for k in range(1, len(poly) - 1)]
    return Mesh(points, np.array(tris, np.int64), crease_angle=crease_angle, name=name)


@functools.lru_cache(maxsize=512)
def _cached(kind, *args):
    """Meshes are immutable: equal solids share one Mesh (and so one set of GPU buffers)."""
    return {"cube": _cube_mesh, "sphere": _sphere_mesh, "cylinder": _cylinder_mesh}[kind](*args)


def cube_mesh(size, center: bool = True, name: str = "cube") -> Mesh:
    """OpenSCAD's cube(size, center): 8 corners, 6 quads."""
    s = np.broadcast_to(np.asarray(size, np.float64), (3,))
    if not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise InputError(f"a cube's size must be three positive finite numbers, got {size!r}")
    return _cached("cube", tuple(float(x) for x in s), bool(center), name)


def sphere_mesh(r: float, n_fragments: int, name: str = "sphere") -> Mesh:
    """OpenSCAD's sphere: (fragments+1)//2 rings at phi = 180·(i + 0.5)/rings, each a `fragments`-gon."""
    if not (math.isfinite(r) and r > 0):
        raise InputError(f"a sphere's radius must be a positive number, got {r!r}")
    return _cached("sphere", float(r), max(3, int(n_fragments)), name)


def cylinder_mesh(h: float, r1: float, r2: float, n_fragments: int, center: bool = True, name: str = "cylinder") -> Mesh:
    """OpenSCAD's cylinder(h, r1, r2, center): two `fragments`-gons joined by quads (triangles at a cone's apex)."""
    if not (math.isfinite(h) and h > 0):
        raise InputError(f"a cylinder's height must be a positive number, got {h!r}")
    if not (math.isfinite(r1) and math.isfinite(r2) and r1 >= 0 and r2 >= 0 and (r1 > 0 or r2 > 0)):
        raise InputError(f"a cylinder's radii must be >= 0 and not both 0, got r1={r1!r}, r2={r2!r}")
    return _cached("cylinder", float(h), float(r1), float(r2), max(3, int(n_fragments)), bool(center), name)


def sphere_triangle_count(n_fragments: int) -> int:
    """Triangles of sphere_mesh(r, n) without building it: two n-gon caps and (rings - 1)·n quads."""
    n = max(3, int(n_fragments))
    return 2 * (n - 2) + ((n + 1) // 2 - 1) * n * 2


def cylinder_triangle_count(n_fragments: int, cone: bool = False) -> int:
    """Triangles of cylinder_mesh(…, n) without building it: n side quads (triangles for a cone) and its caps."""
    n = max(3, int(n_fragments))
    return n + (n - 2) if cone else 2 * n + 2 * (n - 2)


def _cube_mesh(s, center, name) -> Mesh:
    s = np.asarray(s)
    lo = -s / 2 if center else np.zeros(3)
    hi = lo + s
    p = np.array([[x, y, z] for z in (lo[2], hi[2]) for y in (lo[1], hi[1]) for x in (lo[0], hi[0])])
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    return _mesh_from_polygons(p, quads, name)


def _sphere_mesh(r, n, name) -> Mesh:
    rings = (n + 1) // 2
    pts, ring_start = [], []
    for i in range(rings):
        phi = 180.0 * (i + 0.5) / rings
        ring_start.append(len(pts))
        z = r * _cos_degrees(phi)
        pts.extend([(x, y, z) for x, y in _circle(r * _sin_degrees(phi), n)])
    polys = []
    top = [ring_start[0] + i for i in range(n)]
    polys.append(tuple(top))  # CCW seen from +z (outside of the top cap)
    for i in range(rings - 1):
        a, b = ring_start[i], ring_start[i + 1]
        for k in range(n):
            k1 = (k + 1) % n
            polys.append((a + k, b + k, b + k1, a + k1))  # planar trapezoid, CCW from outside
    bottom = [ring_start[-1] + i for i in range(n)]
    polys.append(tuple(bottom[::-1]))  # CCW seen from -z
    return _mesh_from_polygons(np.array(pts), polys, name)


def _cylinder_mesh(h, r1, r2, n, center, name) -> Mesh:
    z1, z2 = (-h / 2, h / 2) if center else (0.0, h)
    pts, polys = [], []
    bottom = top = None
    if r1 > 0:
        bottom = list(range(len(pts), len(pts) + n))
        pts.extend([(x, y, z1) for x, y in _circle(r1, n)])
    else:
        bottom = [len(pts)] * n
        pts.append((0.0, 0.0, z1))
    if r2 > 0:
        top = list(range(len(pts), len(pts) + n))
        pts.extend([(x, y, z2) for x, y in _circle(r2, n)])
    else:
        top = [len(pts)] * n
        pts.append((0.0, 0.0, z2))
    for k in range(n):
        k1 = (k + 1) % n
        quad = [bottom[k], bottom[k1], top[k1], top[k]]
        quad = [v for i, v in enumerate(quad) if v != quad[i - 1]]  # a cone's apex: drop the repeat
        polys.append(tuple(quad))
    if r1 > 0:
        polys.append(tuple(bottom[::-1]))
    if r2 > 0:
        polys.append(tuple(top))
    return _mesh_from_polygons(np.array(pts), polys, name)


# --------------------------------------------------------------------------- the public constructors


#: Sides per ring a constructor accepts: a sphere of n has n²/2 faces, so more only exhausts memory.
MAX_SEGMENTS = 2048


def _segments(r, segments, fn, fa, fs):
    if segments is not None:
        if isinstance(segments, bool) or not (isinstance(segments, (int, np.integer)) and 3 <= segments <= MAX_SEGMENTS):
            raise InputError(f"segments must be a whole number from 3 to {MAX_SEGMENTS}, got {segments!r}")
        return int(segments)
    return fragments(r, fn, fa, fs)


def _number(value, what: str) -> float:
    """A constructor's number argument as a float (a string or None is one sentence, not a TypeError)."""
    if isinstance(value, (bool, str, bytes)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{what} must be a number, got {value!r}")
    return float(value)


def _box_size(size):
    try:
        return np.broadcast_to(np.asarray(size, np.float64), (3,))
    except (TypeError, ValueError):
        raise InputError(f"a box's size must be a number or three numbers (x, y, z), got {size!r}") from None


def box(size=1.0, center: bool = True, material: Material | None = None, name: str | None = None) -> Primitive:
    """A box of `size` (a number or (x, y, z)), centred on the origin (or from the origin when center=False)."""
    return Primitive(cube_mesh(_box_size(size), center), material=material, convex=True, name=name or "box")


def sphere(r: float = 1.0, segments: int | None = 48, material: Material | None = None, name: str | None = None,
           *, fn: float = 0.0, fa: float = 12.0, fs: float = 2.0) -> Primitive:
    """A sphere tessellated like OpenSCAD's: `segments` sides per ring (None: from fn/fa/fs as OpenSCAD does)."""
    r = _number(r, "a sphere's radius")
    n = _segments(r, segments, fn, fa, fs)
    return Primitive(sphere_mesh(r, n), material=material, convex=True, name=name or "sphere")


def cylinder(h: float = 1.0, r1: float = 0.5, r2: float | None = None, center: bool = True, segments: int | None = 48,
             material: Material | None = None, name: str | None = None, *, fn: float = 0.0, fa: float = 12.0,
             fs: float = 2.0) -> Primitive:
    """A cylinder along z of height h and radii r1 (bottom) and r2 (top; defaults to r1; 0 makes a cone)."""
    h, r1 = _number(h, "a cylinder's height"), _number(r1, "a cylinder's radius r1")
    r2 = r1 if r2 is None else _number(r2, "a cylinder's radius r2")
    n = _segments(max(r1, r2), segments, fn, fa, fs)
    return Primitive(cylinder_mesh(h, r1, r2, n, center), material=material, convex=True, name=name or "cylinder")


def polyhedron(points, faces, material: Material | None = None, name: str | None = None, convexity: int | None = None) -> Primitive:
    """A closed polyhedron from points and planar polygon faces (either winding; fixed so faces point out)."""
    try:
        pts = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"a polyhedron's points must be a list of [x, y, z] numbers, got {points!r}") from None
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 4:
        raise InputError(f"a polyhedron needs at least 4 points given as [x, y, z], got shape {pts.shape}")
    if isinstance(faces, (str, bytes)) or not hasattr(faces, "__iter__"):
        raise InputError(f"a polyhedron's faces must be a list of point-index lists, got {faces!r}")
    polys = []
    for f in faces:
        try:
            f = [int(i) for i in f]
        except (TypeError, ValueError):
            raise InputError(f"a polyhedron face must be a list of point indices, got {f!r}") from None
        if len(f) < 3:
            raise InputError(f"a polyhedron face needs at least 3 points, got {f}")
        if min(f) < 0 or max(f) >= len(pts):
            raise InputError(f"a polyhedron face {f} refers to points outside 0..{len(pts) - 1}")
        polys.append(tuple(f))
    mesh = _mesh_from_polygons(pts, polys, name or "polyhedron")
    return Primitive(mesh, material=material, convexity=convexity, name=name or "polyhedron")


def solid(mesh, material: Material | None = None, name: str | None = None, transform=None) -> Primitive:
    """Any closed mesh (a chiaroscuro Mesh or a trimesh) as a CSG primitive."""
    if not isinstance(mesh, Mesh):
        if hasattr(mesh, "vertices") and hasattr(mesh, "faces"):
            mesh = Mesh.from_trimesh(mesh)
        else:
            raise InputError(f"a CSG solid needs a chiaroscuro Mesh or a trimesh, got {type(mesh).__name__}")
    return Primitive(mesh, transform, material, name=name)


def union(*children, name: str | None = None) -> Union:
    return Union(*children, name=name)


def intersection(*children, name: str | None = None) -> Intersection:
    return Intersection(*children, name=name)


def difference(*children, name: str | None = None) -> Difference:
    return Difference(*children, name=name)
