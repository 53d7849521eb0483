"""Ambient occlusion (accessibility) and bent normals, baked per vertex (Pharr & Green, "Ambient
Occlusion", GPU Gems 1 ch. 17; TECHNIQUES.md §5).

For every render vertex of every object (world space, the object's transform applied) — and of a CSG
object, of every primitive its shading pass draws (render/shading.shaded_parts: the rows after the scene's
objects; the object's own stand-in box is not baked) — the bake casts
`rays` cosine-distributed rays (Malley's method: uniform points on the unit disk lifted onto the
hemisphere about the vertex normal N) with embree, all of a chunk in one batch.

Weighting: **cosine**.  Because the rays are cosine-distributed, the fraction of unoccluded rays is a
Monte Carlo estimate of A(p) = (1/π) ∫_Ω V(p,ω) (N·ω) dω, so A = 1 when fully open and 0 when closed.
The bent normal is normalize(mean of the unoccluded directions), the cosine-weighted mean; a vertex
with no unoccluded ray keeps N.  `max_distance` (None or inf: no limit) ignores occluders farther away.

Two sides: a surface the renderer draws from both sides (an open mesh, or a two-sided material: the
rule of render.renderer.object_state) is baked twice, about N and about −N; its back side's values are
`ObjectAmbient.back_accessibility` / `back_bent_normals` and the render picks the side facing the camera.
Every CSG primitive is baked on both sides (a subtracted one shows its inside through the cut).

Occluders are the scene's solids: every object's mesh, a CSG object's exact Boolean solid (manifold3d).  A
CSG primitive's vertex outside the Boolean result (a subtracted sphere's vertex in the open air beside the
box) still gets its ray-cast value there; the shading pass interpolates it across the triangles it shares
with vertices on the visible surface, so pixels within a triangle of a CSG edge mix the two.

Ray origins: a vertex often lies on another surface's plane (a floor's edge at the foot of a wall).  A
ray starting on that plane hits it at t = 0 or not, depending on embree's version (embree 4: A = 0,
embree 3: A ≈ 1; the truth is between).  So each origin moves off its own surface along the geometric
normal (area-weighted face normals) **and** a little into its own triangles (towards their centroids),
both by ε = OFFSET_FRACTION × the scene's diagonal: it then starts strictly inside the room.

Caching: the latest bake of a scene is kept in memory (on the scene's identity and `scene.version`, with
the bake parameters), so a render after `bake_ambient_occlusion(scene, rays=1024)` reuses it; and on disk
under $CHIAROSCURO_CACHE (default ~/.cache/chiaroscuro) in `ambient/`, keyed by a hash of every object's
geometry, normals, transform and sidedness, the ray count, the maximum distance and the seed; entries
are verified on load and written atomically (bake/cache.py): a damaged one is baked again, with a warning.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
import weakref
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..math3d import normal_matrix
from ..scene.parts import shaded_parts
from .cache import load_entry, meta_array, meta_of, store_entry

DEFAULT_RAYS = 256
MAX_RAYS = 1 << 16
#: Rays per embree batch (one progress-bar step).
RAYS_PER_BATCH = 1 << 20
#: Ray origins move off the surface (and into its triangles) by this fraction of the scene's diagonal.
OFFSET_FRACTION = 1e-5
#: Bumped whenever the bake's meaning or file layout changes (part of the disk cache key).
FORMAT_VERSION = 4
#: The bake's subfolder of the disk cache (bake/cache.py).
CACHE_FOLDER = "ambient"

#: scene -> its latest AmbientBake (weakly: the bake goes with the scene).
_LATEST: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


@dataclass(eq=False)
class ObjectAmbient:
    """One object's bake: per render vertex (in `obj.mesh.render` order) accessibility A in [0, 1] and the
    world-space unit bent normal, for the side N points to and, on two-sided surfaces, the other side.
    `index` is its row of render/shading.shaded_parts: the scene object's index, or a CSG primitive's row."""

    index: int
    name: str
    accessibility: np.ndarray  # V float32
    bent_normals: np.ndarray  # V×3 float32
    back_accessibility: np.ndarray | None = None  # V float32, about −N; None: single-sided
    back_bent_normals: np.ndarray | None = None  # V×3 float32

    @property
    def two_sided(self) -> bool:
        return self.back_accessibility is not None


@dataclass(eq=False)
class AmbientBake:
    """What `bake_ambient_occlusion` returns (cosine weighting, see the module docstring)."""

    objects: list = field(default_factory=list)
    rays: int = DEFAULT_RAYS
    max_distance: float | None = None
    seed: int = 0
    version: int = 0  # the scene.version it was made or loaded for
    rays_cast: int = 0
    seconds: float = 0.0
    weighting: str = "cosine"
    key: str | None = None  # the disk cache key (scene_key)
    from_cache: bool = False

    @property
    def rays_per_second(self) -> float:
        return self.rays_cast / self.seconds if self.seconds > 0 else float("nan")

    def file_arrays(self) -> dict:
        """The arrays of the bake's disk cache entry (bake/cache.py)."""
        meta = {"format": FORMAT_VERSION, "key": self.key, "rays": self.rays, "max_distance": self.max_distance,
                "seed": self.seed, "weighting": self.weighting, "rays_cast": self.rays_cast, "seconds": self.seconds,
                "objects": [[o.index, o.name, o.two_sided] for o in self.objects]}
        arrays = {"meta": meta_array(meta)}
        for k, o in enumerate(self.objects):
            arrays[f"access{k}"], arrays[f"bent{k}"] = o.accessibility, o.bent_normals
            if o.two_sided:
                arrays[f"back_access{k}"], arrays[f"back_bent{k}"] = o.back_accessibility, o.back_bent_normals
        return arrays


def seen_from_both_sides(obj) -> bool:
    """Whether the renderer draws this object's back faces (render.renderer.object_state culls only
    closed, single-sided meshes), so its back side needs accessibility of its own."""
    return not (obj.mesh.is_closed and not obj.material.two_sided)


# --------------------------------------------------------------------------- sampling


def _frames(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents per normal, orthogonal to it and to each other."""
    axis = np.zeros_like(normals)
    axis[np.arange(len(normals)), np.argmin(np.abs(normals), axis=1)] = 1.0
    t = np.cross(normals, axis)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    return t, np.cross(normals, t)


def cosine_directions(rng: np.random.Generator, count: int, rays: int) -> np.ndarray:
    """count×rays×3 cosine-distributed unit vectors about +z (local frame): pdf = cosθ/π."""
    u1 = rng.random((count, rays))
    u2 = rng.random((count, rays))
    r = np.sqrt(u1)
    phi = 2.0 * np.pi * u2
    return np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(np.maximum(0.0, 1.0 - u1))], axis=-1)


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(v, axis=1, keepdims=True)
    return np.where(length > 1e-12, v / np.maximum(length, 1e-300), fallback)


@dataclass
class _Samples:
    """One object's render vertices in world space, with what their ray origins need."""

    points: np.ndarray  # V×3
    normals: np.ndarray  # V×3 unit shading normals: the hemisphere's axis
    geometric: np.ndarray  # V×3 unit area-weighted face normals, on the shading normal's side
    inward: np.ndarray  # V×3 unit tangent towards the vertex's own triangles (0 where they surround it evenly)
    reach: np.ndarray  # V: distance to the nearest incident triangle's centroid (how far inward stays inside)


def _samples(part) -> _Samples:
    r = part.mesh.render
    m = part.transform
    points = np.asarray(r.positions, np.float64) @ m[:3, :3].T + m[:3, 3]
    normals = _unit(np.asarray(r.normals, np.float64) @ normal_matrix(m).T, np.array([0.0, 1.0, 0.0]))
    indices = np.asarray(r.indices, np.int64).reshape(-1, 3)
    corners = points[indices]  # T×3×3
    face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])  # length = twice the area
    centroid = corners.mean(axis=1)
    geometric = np.zeros_like(points)
    inward = np.zeros_like(points)
    reach = np.full(len(points), np.inf)
    for k in range(3):
        np.add.at(geometric, indices[:, k], face)
        towards = centroid - corners[:, k]
        distance = np.linalg.norm(towards, axis=1)
        np.add.at(inward, indices[:, k], towards / np.maximum(distance, 1e-300)[:, None])
        np.minimum.at(reach, indices[:, k], np.where(distance > 0, distance, np.inf))  # zero-area faces hold nothing
    geometric *= np.where(np.einsum("vd,vd->v", geometric, normals) < 0, -1.0, 1.0)[:, None]
    geometric = _unit(geometric, normals)
    inward -= np.einsum("vd,vd->v", inward, geometric)[:, None] * geometric  # within the surface's plane
    inward = _unit(inward, np.zeros(3))
    return _Samples(points, normals, geometric, inward, np.where(np.isfinite(reach), reach, 0.0))


def _cast(embree, rng, origins, normals, rays, max_distance, bar) -> tuple[np.ndarray, np.ndarray]:
    """Accessibility and bent normal per origin from `rays` cosine-distributed rays about its normal."""
    access = np.empty(len(origins), np.float32)
    bent = np.empty((len(origins), 3), np.float32)
    per_batch = max(1, RAYS_PER_BATCH // rays)
    for s in range(0, len(origins), per_batch):
        o, n = origins[s:s + per_batch], normals[s:s + per_batch]
        t, b = _frames(n)
        local = cosine_directions(rng, len(o), rays)  # C×R×3
        dirs = local[..., :1] * t[:, None] + local[..., 1:2] * b[:, None] + local[..., 2:] * n[:, None]
        flat = dirs.reshape(-1, 3).astype(np.float32)
        dists = None if max_distance is None else np.full(len(flat), max_distance, np.float32)
        hit = embree.run(np.repeat(o.astype(np.float32), rays, axis=0), flat, dists=dists, query="OCCLUDED")
        open_ = (np.asarray(hit) == -1).reshape(len(o), rays)
        access[s:s + per_batch] = open_.mean(axis=1)
        bent[s:s + per_batch] = _unit(np.einsum("cr,crd->cd", open_.astype(np.float64), dirs), n)
        bar.update(len(o) * rays)
    return access, bent


# --------------------------------------------------------------------------- parameters, keys, files


def check_rays(rays, what: str = "the number of ambient-occlusion rays per vertex") -> int:
    if isinstance(rays, bool) or not isinstance(rays, (int, np.integer)) or not 1 <= rays <= MAX_RAYS:
        raise InputError(f"{what} must be a whole number from 1 to {MAX_RAYS}, got {rays!r}")
    return int(rays)


def check_max_distance(max_distance, what: str = "the ambient-occlusion max_distance") -> float | None:
    """None or inf: no limit (returned as None); else a positive finite float."""
    if max_distance is None:
        return None
    if isinstance(max_distance, bool) or not isinstance(max_distance, (int, float, np.floating, np.integer)) \
            or math.isnan(max_distance) or max_distance <= 0:
        raise InputError(f"{what} must be a positive number (or None / math.inf for no limit), got {max_distance!r}")
    return None if math.isinf(max_distance) else float(max_distance)


def _check(rays, max_distance, seed):
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"the ambient-occlusion seed must be a whole number >= 0, got {seed!r}")
    return check_rays(rays), check_max_distance(max_distance), int(seed)


def scene_key(scene, rays: int, max_distance: float | None, seed: int) -> str:
    """The disk cache key: every object's receiving mesh, occluding solid (a CSG object's exact Boolean
    mesh), transform and sidedness, and the bake parameters (not materials' colours: they occlude nothing)."""
    from .intervals import _caster_mesh, _mesh_digest  # positions, triangles and uvs, kept on the mesh

    h = hashlib.sha256()
    h.update(json.dumps([FORMAT_VERSION, int(rays), max_distance, int(seed)]).encode())
    for obj in scene.objects:
        caster = _caster_mesh(obj)
        h.update(f"{_mesh_digest(obj.mesh)} {'empty' if caster is None else _mesh_digest(caster)} {seen_from_both_sides(obj)}".encode())
        h.update(np.ascontiguousarray(obj.mesh.render.normals).tobytes())  # the hemispheres' axes
        h.update(np.ascontiguousarray(obj.transform, np.float64).tobytes())
    for part in _baked_parts(scene)[len(scene.objects):]:  # the CSG primitives' receiving meshes
        h.update(f"{part.index} {_mesh_digest(part.mesh)}".encode())
        h.update(np.ascontiguousarray(part.mesh.render.normals).tobytes())
        h.update(np.ascontiguousarray(part.transform, np.float64).tobytes())
    return h.hexdigest()[:32]


def _baked_parts(scene) -> list:
    """Every row of the slots' per-object tables (scene/parts.shaded_parts), in row order."""
    return shaded_parts(scene)


def _two_sided(scene, part) -> bool:
    return part.two_sided or seen_from_both_sides(scene.objects[part.index])


def _from_file_arrays(arrays: dict, scene, key: str) -> AmbientBake:
    """The cached bake of `scene` that `AmbientBake.file_arrays` describes (ValueError, KeyError, ... if it is not one)."""
    meta = meta_of(arrays)
    parts = _baked_parts(scene)
    if meta.get("format") != FORMAT_VERSION or len(meta["objects"]) != sum(p.drawn for p in parts):
        raise ValueError("it describes another format or scene")
    objects = []
    for k, (index, name, two_sided) in enumerate(meta["objects"]):
        back = (arrays[f"back_access{k}"], arrays[f"back_bent{k}"]) if two_sided else (None, None)
        o = ObjectAmbient(int(index), name, arrays[f"access{k}"], arrays[f"bent{k}"], *back)
        if len(o.accessibility) != parts[o.index].mesh.render.vertex_count:
            raise ValueError(f"object {o.index} has another vertex count")
        objects.append(o)
    return AmbientBake(objects, meta["rays"], meta["max_distance"], meta["seed"], scene.version, 0, 0.0,
                       meta["weighting"], key, True)


# --------------------------------------------------------------------------- the rays, in ranges


@dataclass
class _Side:
    """One baked side of one row: ray origins (relative to the embree scene's centre) and hemisphere axes."""

    row: int
    origins: np.ndarray  # V×3
    normals: np.ndarray  # V×3
    back: bool


class AmbientPlan:
    """A bake's rays as sides (each row's front, and back where two-sided) whose vertex ranges can be cast
    apart, in any process, and joined into the bake one process makes (batch/ splits bakes this way).

    The single-process bake draws one random stream through every side in order, `rays` × 2 doubles per
    vertex; `cast` of a range starts at its place in that stream (PCG64.advance), and ranges start on
    the embree batches' boundaries (`chunk`), so every ray and every per-batch sum is the one the
    single-process bake computes: the joined arrays are bit-identical."""

    def __init__(self, scene, rays: int = DEFAULT_RAYS, max_distance: float | None = None, seed: int = 0):
        self.rays, self.max_distance, self.seed = _check(rays, max_distance, seed)
        self.scene = scene
        lo, hi = scene.bounds()
        self.centre = (lo + hi) / 2
        offset = OFFSET_FRACTION * max(float(np.linalg.norm(hi - lo)), 1e-6)
        self.parts = _baked_parts(scene)
        self.sides = []
        for row, part in enumerate(self.parts):
            if not part.drawn:
                continue
            s = _samples(part)
            # Into the vertex's own triangles, but never past the nearest centroid.
            along = s.points - self.centre + np.minimum(offset, 0.5 * s.reach)[:, None] * s.inward
            self.sides.append(_Side(row, along + offset * s.geometric, s.normals, False))
            if _two_sided(scene, part):
                self.sides.append(_Side(row, along - offset * s.geometric, -s.normals, True))
        #: Vertices per embree batch: a range must start on a multiple of it.
        self.chunk = max(1, RAYS_PER_BATCH // self.rays)
        self.total_rays = sum(len(s.origins) for s in self.sides) * self.rays
        self._embree = None

    def ranges(self, vertices_per_task: int) -> list[tuple[int, int, int]]:
        """(side, start, stop) covering every side, each at most about `vertices_per_task` vertices (a
        whole number of embree batches, at least one)."""
        step = max(1, round(vertices_per_task / self.chunk)) * self.chunk
        return [(k, a, min(a + step, len(s.origins))) for k, s in enumerate(self.sides) for a in range(0, len(s.origins), step)]

    def cast(self, side: int, start: int, stop: int, bar=None, rng=None) -> tuple[np.ndarray, np.ndarray]:
        """Accessibility and bent normals of vertices start..stop of one side; `rng`: the stream already at
        this range's place (the single-process bake), else a fresh one advanced to it."""
        if start % self.chunk:
            raise InputError(f"an ambient-occlusion range must start on a multiple of {self.chunk} vertices, got {start}")
        if rng is None:
            before = sum(len(s.origins) for s in self.sides[:side]) + start
            stream = np.random.PCG64(self.seed)  # what default_rng(seed) draws from
            stream.advance(2 * self.rays * before)  # u1 and u2: one 64-bit draw per double
            rng = np.random.Generator(stream)
        if self._embree is None:
            from .intervals import _embree_scene

            self._embree = _embree_scene(self.scene, self.centre)
        s = self.sides[side]
        return _cast(self._embree, rng, s.origins[start:stop], s.normals[start:stop], self.rays, self.max_distance,
                     bar if bar is not None else _NoBar())

    def objects(self, results) -> list:
        """The bake's ObjectAmbient rows from every side's (accessibility, bent normals), in `sides` order."""
        found = {}
        for s, (access, bent) in zip(self.sides, results):
            found.setdefault(s.row, [None, None, None, None])[2 * s.back: 2 * s.back + 2] = access, bent
        return [ObjectAmbient(row, self.parts[row].name, *values) for row, values in found.items()]

    def bake(self, results, seconds: float = 0.0, key: str | None = None) -> AmbientBake:
        """The AmbientBake of every side's results (what bake_ambient_occlusion returns), made the scene's bake."""
        key = key or scene_key(self.scene, self.rays, self.max_distance, self.seed)
        bake = AmbientBake(self.objects(results), self.rays, self.max_distance, self.seed, self.scene.version,
                           self.total_rays, seconds, key=key)
        _LATEST[self.scene] = bake
        return bake


class _NoBar:
    def update(self, n):
        pass


# --------------------------------------------------------------------------- the bake


def bake_ambient_occlusion(scene, rays: int = DEFAULT_RAYS, max_distance: float | None = None, seed: int = 0, *,
                           cache: bool = True, progress: bool | None = None) -> AmbientBake:
    """Bake per-vertex accessibility and bent normals of every object of `scene` (every object occludes;
    two-sided surfaces are baked on both sides).

    `rays` cosine-distributed rays per vertex; `max_distance` limits the occluder distance (None or
    math.inf: none); `seed` fixes the random directions.  `progress`: a tqdm bar (None: only on a terminal).
    The result becomes the scene's bake, which renders with Recipe(ambient_occlusion=True) use; it is kept
    in memory and (with `cache`) on disk, so an unchanged scene casts no rays again."""
    from ..scene.scene import Scene

    if not isinstance(scene, Scene):
        raise InputError(f"bake_ambient_occlusion needs a chiaroscuro Scene, got {type(scene).__name__}")
    rays, max_distance, seed = _check(rays, max_distance, seed)
    if not scene.objects:
        raise InputError("the scene has no objects to bake ambient occlusion onto")
    latest = _LATEST.get(scene)
    if latest is not None and (latest.version, latest.rays, latest.max_distance, latest.seed) == (scene.version, rays, max_distance, seed):
        return latest

    key = scene_key(scene, rays, max_distance, seed)
    t0 = time.perf_counter()
    bake = load_entry(CACHE_FOLDER, key, lambda arrays: _from_file_arrays(arrays, scene, key), "ambient-occlusion") if cache else None
    if bake is not None:
        bake.seconds = time.perf_counter() - t0
        _LATEST[scene] = bake
        return bake

    plan = AmbientPlan(scene, rays, max_distance, seed)
    rng = np.random.default_rng(seed)  # one stream through every side in order (AmbientPlan.cast skips ahead in it)

    from tqdm import tqdm

    bar = tqdm(total=plan.total_rays, unit="ray", unit_scale=True, desc="baking ambient occlusion",
               disable=None if progress is None else not progress)
    try:
        results = [plan.cast(side, 0, len(s.origins), bar, rng=rng) for side, s in enumerate(plan.sides)]
    finally:
        bar.close()
    bake = plan.bake(results, time.perf_counter() - t0, key)
    if cache:
        store_entry(CACHE_FOLDER, key, bake.file_arrays(), "ambient-occlusion")
    return bake


def latest_bake(scene) -> AmbientBake | None:
    """The scene's latest bake (made by bake_ambient_occlusion or a render), even if the scene changed since."""
    return _LATEST.get(scene)


def bench_bake(scene, rays: int = DEFAULT_RAYS) -> dict:
    """A bench figure: the bake's speed on a fresh "ambient" demo scene (techniques/ambient), the disk cache bypassed."""
    bake = bake_ambient_occlusion(scene, rays, progress=False, cache=False)
    return {"name": f"ambient-occlusion bake (ambient, {len(scene.objects)} objects, {rays} rays/vertex, "
                    f"{bake.rays_cast / 1e6:.1f} M rays in {bake.seconds:.2f} s)",
            "value": bake.rays_per_second / 1e6, "unit": "M rays/s"}
