"""Occlusion interval maps, the offline half (Donnelly & Demers, "Generating Soft Shadows Using
Occlusion Interval Maps", GPU Gems 1 ch. 13; the lecture's "Soft shadows"; TECHNIQUES.md §4).

The scene is static and the sun moves along a fixed path, a `SunPath` parameterised by t in [0, 1].
For every texel of every receiver the bake casts `steps` rays (256, as in the lecture) towards the sun
at t_k = (k + 1/2) / steps with embree, all of a chunk in one batch, and keeps the runs of t in which
the sun is visible as intervals [R_i, F_i] ("rise" and "fall"): a run of visible samples a..b becomes
[a / steps, (b + 1) / steps].  Up to four intervals per texel are stored as two RGBA textures
(rise = the four starts, fall = the four ends, rgba16float: k/256 is exact in half floats; unused
slots hold R = F = 0).  A texel with more than four runs **drops the shortest ones** (the sun then
counts as hidden there); `IntervalBake.dropped_intervals` counts them.

Texels follow the receiver's uv layout: the uv triangles are rasterised on the CPU (texel centres,
barycentric), each covered texel centre gives a world point (and the triangle's normal, along which
the ray origin is nudged off the surface), and a gutter of two texels around every chart copies its
nearest covered texel so nearest-texel lookups at chart borders stay inside the bake.  When an
object's uvs overlap or leave [0, 1] (Mesh.box and Mesh.cylinder reuse the unit square per side),
its uv charts are laid out again, side by side at a common world-space density, and the run-time
draws with those coordinates (`ObjectIntervals.uvs`).

Bakes are cached on disk under $CHIAROSCURO_CACHE (default ~/.cache/chiaroscuro), in `intervals/`,
keyed by a hash of the scene content: every object's geometry, uvs and transform, the path, the
resolution and the number of steps.  A second bake of the same content casts no rays.  Entries are
verified on load and written atomically (bake/cache.py): a damaged one is baked again, with a warning.

CSG objects (obj.csg; their obj.mesh is a stand-in box) cast by their exact solid
(`render.scene_gpu.caster_mesh`, the Boolean mesh computed once per edit of the tree), which is
also what the cache key hashes; they are never receivers (they have no uv layout to bake onto),
so their pixels keep visibility 1 under shadows="intervals".
"""

from __future__ import annotations

import hashlib
import json
import math
import time
import weakref
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..math3d import normal_matrix
from .cache import DamagedBakeFile, load_entry, meta_array, meta_of, read_bake_file, store_entry, write_bake_file
from .cache import cache_dir  # noqa: F401  (where bakes are kept; imported from here before bake/cache.py)

#: Intervals per texel: one RGBA texture of starts, one of ends (the lecture's R_i / F_i).
MAX_INTERVALS = 4
DEFAULT_RESOLUTION = 256
#: Rays per texel, one per step along the path ("256 rays/px" in the lecture).
DEFAULT_STEPS = 256
#: Texels around each uv chart filled from the chart's nearest texel.
GUTTER_TEXELS = 2
#: Rays per embree batch (one progress-bar step).
RAYS_PER_BATCH = 1 << 20
#: Bumped whenever the bake's meaning or file layout changes (part of the cache key).
FORMAT_VERSION = 2
#: The bake's subfolder of the disk cache (bake/cache.py).
CACHE_FOLDER = "intervals"


# --------------------------------------------------------------------------- the sun's path


@dataclass(frozen=True)
class SunPath:
    """The sun's daily arc: half a great circle from the east horizon (t = 0) over its highest point
    (t = 0.5, `elevation` degrees above the horizon) to the west horizon (t = 1), at constant speed.

    With `azimuth` 0 the sun rises at +x, stands towards +z at noon and sets at −x; `azimuth` turns the
    whole path about the y axis (degrees, counter-clockwise seen from above).  The arc spans 180°, so a
    sun of angular diameter a degrees has dt = a / 180 in units of t (`dt_for_degrees`).

    `light` is the index, in scene.lights, of the DirectionalLight that follows the path: with
    Recipe(shadows="intervals") the renderer points it at `direction(recipe.sun_time)`.
    Tie a path to a scene with ``scene.sun_path = SunPath(...)``.
    """

    elevation: float = 60.0
    azimuth: float = 0.0
    light: int = 0

    def __post_init__(self):
        if not (isinstance(self.elevation, (int, float)) and 0.0 < self.elevation <= 90.0):
            raise InputError(f"a sun path's elevation must be in (0, 90] degrees, got {self.elevation!r}")
        if not (isinstance(self.azimuth, (int, float)) and math.isfinite(self.azimuth)):
            raise InputError(f"a sun path's azimuth must be a finite angle in degrees, got {self.azimuth!r}")
        if isinstance(self.light, bool) or not isinstance(self.light, int) or self.light < 0:
            raise InputError(f"a sun path's light must be the index of a light in scene.lights, got {self.light!r}")

    def _axes(self):
        a, e = math.radians(self.azimuth), math.radians(self.elevation)
        rot = np.array([[math.cos(a), 0.0, math.sin(a)], [0.0, 1.0, 0.0], [-math.sin(a), 0.0, math.cos(a)]])
        east = rot @ np.array([1.0, 0.0, 0.0])
        noon = rot @ np.array([0.0, math.sin(e), math.cos(e)])
        return east, noon

    def to_sun(self, t) -> np.ndarray:
        """Unit vector(s) from the ground towards the sun at t (shape (..., 3)): cos(πt)·east + sin(πt)·noon."""
        t = np.asarray(t, np.float64)
        east, noon = self._axes()
        angle = np.pi * t[..., None]
        return np.cos(angle) * east + np.sin(angle) * noon

    def direction(self, t) -> np.ndarray:
        """The direction the sunlight travels at t (a DirectionalLight's `direction`)."""
        return -self.to_sun(t)

    @staticmethod
    def dt_for_degrees(degrees: float) -> float:
        """The window width dt (units of t) of a sun `degrees` across (0.53 for the real sun)."""
        return float(degrees) / 180.0


# --------------------------------------------------------------------------- the run-time formula


def interval_window(t: float, dt: float) -> tuple:
    """The shader's uniforms (the lecture's "t−dt/2", "t+dt/2", "1/dt"), float32 as the GPU sees them:
    start = f32(t − dt/2), end = f32(t + dt/2) (widened to one float32 step if they coincide) and
    1 / (end − start), so a texel lit over the whole window gets exactly 1."""
    start = np.float32(t - dt / 2.0)
    end = np.float32(t + dt / 2.0)
    if not end > start:
        end = np.nextafter(start, np.float32(np.inf))
    return float(start), float(end), float(np.float32(1.0 / (float(end) - float(start))))


def interval_visibility(rise, fall, t: float, dt: float) -> np.ndarray:
    """The lecture's V(t) = Σ_i max(0, min(t + dt/2, F_i) − max(t − dt/2, R_i)) / dt over the last axis,
    on the window of `interval_window` (float64 arithmetic)."""
    start, end, _ = interval_window(t, dt)
    rise = np.asarray(rise, np.float64)
    fall = np.asarray(fall, np.float64)
    overlap = np.maximum(0.0, np.minimum(fall, end) - np.maximum(rise, start))
    return overlap.sum(axis=-1) / (end - start)


def visible_runs(visible: np.ndarray, max_intervals: int = MAX_INTERVALS):
    """Runs of True along axis 1 of an N×S boolean array as (rise, fall, dropped): N×K arrays of
    start / S and (end + 1) / S sorted by start, the longest K runs kept; `dropped` counts the others."""
    n, steps = visible.shape
    padded = np.zeros((n, steps + 2), np.int8)
    padded[:, 1:-1] = visible
    edges = np.diff(padded, axis=1)
    rows, start = np.nonzero(edges == 1)
    _, end = np.nonzero(edges == -1)  # row-major order pairs each start with its end
    length = end - start
    order = np.lexsort((start, -length, rows))
    ranked_rows = rows[order]
    rank = np.arange(len(order)) - np.searchsorted(ranked_rows, ranked_rows, side="left")
    keep = order[rank < max_intervals]
    keep = keep[np.lexsort((start[keep], rows[keep]))]
    kept_rows = rows[keep]
    slot = np.arange(len(keep)) - np.searchsorted(kept_rows, kept_rows, side="left")
    rise = np.zeros((n, max_intervals), np.float64)
    fall = np.zeros((n, max_intervals), np.float64)
    rise[kept_rows, slot] = start[keep] / steps
    fall[kept_rows, slot] = end[keep] / steps
    return rise, fall, int(len(order) - len(keep))


# --------------------------------------------------------------------------- uv layout and rasterisation


def rasterise_uvs(uv_triangles: np.ndarray, resolution: int):
    """Which triangle covers each texel centre, and where: (triangle H×W int64, −1 where none;
    barycentric H×W×3; overlapping texels, centres strictly inside two or more triangles).

    Texel (row r, column c) has its centre at u = (c + ½)/W, v = 1 − (r + ½)/H: row 0 is the top of
    the texture (v = 1), as the shader's lookup texel = floor((u, 1 − v) · size) expects."""
    size = resolution
    x = uv_triangles[..., 0].astype(np.float64) * size - 0.5  # M×3 texel-space coordinates
    y = (1.0 - uv_triangles[..., 1].astype(np.float64)) * size - 0.5
    area = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    good = np.abs(area) > 1e-12
    c0 = np.clip(np.ceil(x.min(1)), 0, size).astype(np.int64)
    c1 = np.clip(np.floor(x.max(1)), -1, size - 1).astype(np.int64)
    r0 = np.clip(np.ceil(y.min(1)), 0, size).astype(np.int64)
    r1 = np.clip(np.floor(y.max(1)), -1, size - 1).astype(np.int64)
    nw = np.where(good, np.maximum(c1 - c0 + 1, 0), 0)
    nh = np.where(good, np.maximum(r1 - r0 + 1, 0), 0)
    counts = nw * nh
    triangle = np.full((size, size), -1, np.int64)
    bary = np.zeros((size, size, 3), np.float64)
    total = int(counts.sum())
    if total == 0:
        _claim_centroid_texels(triangle, bary, x, y)
        return triangle, bary, 0
    tri = np.repeat(np.arange(len(counts)), counts)
    local = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
    col = c0[tri] + local % nw[tri]
    row = r0[tri] + local // nw[tri]
    px, py = col.astype(np.float64), row.astype(np.float64)
    xs, ys = x[tri], y[tri]

    def edge(a, b):  # twice the signed area of (vertex a, vertex b, texel centre)
        return (xs[:, b] - xs[:, a]) * (py - ys[:, a]) - (ys[:, b] - ys[:, a]) * (px - xs[:, a])

    w = np.stack([edge(1, 2), edge(2, 0), edge(0, 1)], axis=1) / area[tri, None]
    inside_weight = w.min(axis=1)
    inside = inside_weight >= -1e-9
    strictly = inside_weight > 1e-6
    flat = row * size + col
    overlap = int(np.count_nonzero(np.bincount(flat[strictly], minlength=size * size) > 1))
    # Where several triangles claim a centre (shared edges), the one it lies deepest inside wins.
    sel = np.flatnonzero(inside)
    sel = sel[np.argsort(inside_weight[sel], kind="stable")]
    triangle.reshape(-1)[flat[sel]] = tri[sel]
    bary.reshape(-1, 3)[flat[sel]] = np.clip(w[sel], 0.0, 1.0) / np.clip(w[sel], 0.0, 1.0).sum(1, keepdims=True)
    _claim_centroid_texels(triangle, bary, x, y)
    return triangle, bary, overlap


def _claim_centroid_texels(triangle, bary, x, y):
    """A triangle too small to hold a texel centre still gets the texel under its centroid, if that one is free."""
    size = triangle.shape[0]
    col = np.clip(np.round(x.mean(1)), 0, size - 1).astype(np.int64)
    row = np.clip(np.round(y.mean(1)), 0, size - 1).astype(np.int64)
    holds = np.zeros(len(x), bool)
    holds[triangle[triangle >= 0]] = True
    free = np.flatnonzero(~holds & (triangle[row, col] < 0))
    triangle[row[free], col[free]] = free
    bary[row[free], col[free]] = 1.0 / 3.0


def _uv_charts(indices: np.ndarray, vertex_count: int) -> np.ndarray:
    """Chart label of every triangle: triangles sharing a render vertex (same position and uv) belong together."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    a = np.concatenate([indices[:, 0], indices[:, 1]])
    b = np.concatenate([indices[:, 1], indices[:, 2]])
    graph = coo_matrix((np.ones(len(a), np.int8), (a, b)), shape=(vertex_count, vertex_count))
    _, labels = connected_components(graph, directed=False)
    return labels[indices[:, 0]]


def _triangle_areas(points: np.ndarray) -> np.ndarray:
    """Areas of M×3×D triangles (D = 2 or 3)."""
    e1, e2 = points[:, 1] - points[:, 0], points[:, 2] - points[:, 0]
    if points.shape[-1] == 2:
        return 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    return 0.5 * np.linalg.norm(np.cross(e1, e2), axis=1)


def _shelf_pack(sizes: np.ndarray, pad: float, width: float):
    """Lower-left corners of rectangles (w, h) packed in shelves of the given width, tallest first."""
    corners = np.zeros_like(sizes)
    x = y = shelf = 0.0
    used_width = 0.0
    for i in np.argsort(-sizes[:, 1], kind="stable"):
        w, h = sizes[i]
        if x > 0.0 and x + w + pad > width:
            x, y, shelf = 0.0, y + shelf, 0.0
        corners[i] = (x + pad / 2, y + pad / 2)
        x += w + pad
        shelf = max(shelf, h + pad)
        used_width = max(used_width, x)
    return corners, max(used_width, y + shelf)


def atlas_uvs(positions: np.ndarray, uvs: np.ndarray, indices: np.ndarray, resolution: int) -> np.ndarray:
    """New per-vertex uvs in [0, 1]: every uv chart scaled to a common world-space texel density and
    packed in shelves, with 2·GUTTER_TEXELS + 1 texels between charts."""
    charts = _uv_charts(indices, len(uvs))
    labels = np.unique(charts)
    world_area = np.bincount(charts, _triangle_areas(positions[indices]))
    uv_area = np.bincount(charts, _triangle_areas(uvs[indices].astype(np.float64)))
    lo = np.full((charts.max() + 1, 2), np.inf)
    hi = np.full((charts.max() + 1, 2), -np.inf)
    corner_uv = uvs[indices].astype(np.float64)  # M×3×2
    np.minimum.at(lo, charts, corner_uv.min(axis=1))
    np.maximum.at(hi, charts, corner_uv.max(axis=1))
    extent = np.maximum(hi - lo, 1e-12)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(uv_area > 1e-18, np.sqrt(world_area / np.maximum(uv_area, 1e-300)), 0.0)
    scale = np.where(scale > 0, scale, np.sqrt(np.maximum(world_area, 1e-12)) / extent.max(axis=1))
    sizes = (extent * scale[:, None])[labels]
    side = max(math.sqrt(float((sizes[:, 0] * sizes[:, 1]).sum())) * 1.15, float(sizes.max()))
    for _ in range(64):
        pad = (2 * GUTTER_TEXELS + 1) * side / resolution
        corners, needed = _shelf_pack(sizes, pad, max(side, float(sizes[:, 0].max()) + pad))
        if needed <= side:
            break
        side = needed * 1.02
    place = np.zeros((charts.max() + 1, 2))
    place[labels] = corners
    out = np.zeros((len(uvs), 2), np.float64)
    for k in range(3):
        v, c = indices[:, k], charts
        out[v] = ((uvs[v] - lo[c]) * scale[c, None] + place[c]) / side
    return out.astype(np.float32)


def bake_layout(mesh, resolution: int) -> tuple:
    """(per-render-vertex uvs the texels follow, True when they were re-packed into an atlas)."""
    store = mesh.__dict__.setdefault("_interval_layouts", {})
    if resolution in store:
        return store[resolution]
    r = mesh.render
    uvs = np.asarray(r.uvs, np.float32)
    indices = np.asarray(r.indices, np.int64)
    outside = bool(np.any(uvs < -1e-6) or np.any(uvs > 1 + 1e-6))
    repack = outside
    if not repack:
        triangle, _, overlap = rasterise_uvs(uvs[indices], resolution)
        repack = overlap > 0.005 * max(1, np.count_nonzero(triangle >= 0))
    if repack:
        uvs = atlas_uvs(np.asarray(r.positions, np.float64), uvs, indices, resolution)
    store[resolution] = (uvs, repack)
    return store[resolution]


# --------------------------------------------------------------------------- content hash and cache


def _mesh_digest(mesh) -> str:
    digest = mesh.__dict__.get("_interval_digest")
    if digest is None:
        r = mesh.render
        h = hashlib.sha256()
        for a in (r.positions, r.indices, r.uvs):
            h.update(np.ascontiguousarray(a).tobytes())
        digest = mesh.__dict__["_interval_digest"] = h.hexdigest()
    return digest


def scene_key(scene, path: SunPath, resolution: int, steps: int, receivers) -> str:
    """The cache key: a hash of every object's geometry, uvs and transform, which ones receive, the
    path, the resolution and the steps (not materials or lights: they do not change visibility)."""
    h = hashlib.sha256()
    h.update(json.dumps([FORMAT_VERSION, resolution, steps, float(path.elevation), float(path.azimuth),
                         sorted(receivers)]).encode())
    for obj in scene.objects:
        mesh = _caster_mesh(obj)  # a CSG object's exact solid: its stand-in box says nothing of its holes
        h.update(b"empty" if mesh is None else _mesh_digest(mesh).encode())
        h.update(np.ascontiguousarray(obj.transform, np.float64).tobytes())
    return h.hexdigest()[:32]


# --------------------------------------------------------------------------- the bake's result


@dataclass(eq=False)
class ObjectIntervals:
    """One receiver's interval textures (rows from v = 1 at the top, as the GPU texture)."""

    object_index: int
    name: str
    rise: np.ndarray  # N×N×4 float16: starts R_1..R_4 (R = F = 0 in unused slots)
    fall: np.ndarray  # N×N×4 float16: ends F_1..F_4
    uvs: np.ndarray  # K×2 float32, one per render vertex: the coordinates the texels follow
    covered: np.ndarray  # N×N bool: texel centres inside a uv triangle (before the gutter)

    @property
    def resolution(self) -> int:
        return int(self.rise.shape[0])


@dataclass(eq=False)
class IntervalBake:
    """Occlusion intervals of a scene's receivers for one sun path."""

    key: str | None  # scene content hash (None for bakes made from arrays)
    path: SunPath
    resolution: int
    steps: int
    objects: list = field(default_factory=list)  # ObjectIntervals
    rays_cast: int = 0
    seconds: float = 0.0
    from_cache: bool = False
    dropped_intervals: int = 0

    @property
    def rays_per_second(self) -> float:
        return self.rays_cast / self.seconds if self.seconds > 0 else float("nan")

    def for_object(self, object_index: int):
        return next((o for o in self.objects if o.object_index == object_index), None)

    def visibility(self, object_index: int, t: float, dt: float) -> np.ndarray:
        """V(t) of every texel of one receiver on the CPU (the formula the shader evaluates)."""
        o = self.for_object(object_index)
        if o is None:
            raise InputError(f"object {object_index} has no baked occlusion intervals")
        return interval_visibility(o.rise, o.fall, t, dt)

    @classmethod
    def from_arrays(cls, scene, path: SunPath, textures: dict) -> "IntervalBake":
        """A bake from given intervals: {object index: (rise, fall)}, each N×N×4 (rounded to float16);
        texels follow the object's layout at N texels (`bake_layout`)."""
        objects = []
        for index, (rise, fall) in sorted(textures.items()):
            rise, fall = np.asarray(rise), np.asarray(fall)
            if rise.ndim != 3 or rise.shape[0] != rise.shape[1] or rise.shape[2] != MAX_INTERVALS or fall.shape != rise.shape:
                raise InputError(f"interval textures must both be N×N×{MAX_INTERVALS}, got {rise.shape} and {fall.shape}")
            obj = scene.objects[index]
            uvs, _ = bake_layout(obj.mesh, rise.shape[0])
            objects.append(ObjectIntervals(index, obj.name, rise.astype(np.float16), fall.astype(np.float16), uvs,
                                           np.ones(rise.shape[:2], bool)))
        res = objects[0].resolution if objects else 0
        return cls(None, path, res, 0, objects)

    # -- files ---------------------------------------------------------------
    def file_arrays(self) -> dict:
        """The arrays of the bake's .npz file (IntervalBake.save, the disk cache)."""
        meta = {"format": FORMAT_VERSION, "key": self.key, "elevation": self.path.elevation, "azimuth": self.path.azimuth,
                "light": self.path.light, "resolution": self.resolution, "steps": self.steps,
                "rays_cast": self.rays_cast, "seconds": self.seconds, "dropped_intervals": self.dropped_intervals,
                "objects": [[o.object_index, o.name] for o in self.objects]}
        arrays = {"meta": meta_array(meta)}
        for k, o in enumerate(self.objects):
            arrays[f"rise{k}"], arrays[f"fall{k}"] = o.rise, o.fall
            arrays[f"uvs{k}"], arrays[f"covered{k}"] = o.uvs, o.covered
        return arrays

    @classmethod
    def from_file_arrays(cls, arrays: dict) -> "IntervalBake":
        """The bake `file_arrays` describes (KeyError, ValueError, ... when they are not one)."""
        meta = meta_of(arrays)
        if meta.get("format") != FORMAT_VERSION:
            raise InputError("it holds occlusion intervals of another format version")
        objects = [ObjectIntervals(int(i), name, arrays[f"rise{k}"], arrays[f"fall{k}"], arrays[f"uvs{k}"], arrays[f"covered{k}"])
                   for k, (i, name) in enumerate(meta["objects"])]
        path = SunPath(meta["elevation"], meta["azimuth"], meta["light"])
        return cls(meta["key"], path, meta["resolution"], meta["steps"], objects, meta["rays_cast"],
                   meta["seconds"], False, meta["dropped_intervals"])

    def save(self, path) -> Path:
        """Write the bake to an .npz file, with its integrity record, atomically: a failed write leaves
        the old file (or none) and raises OSError."""
        return write_bake_file(path, self.key, self.file_arrays())


def load_intervals(path) -> IntervalBake:
    """Read a bake written by IntervalBake.save or `chiaroscuro bake intervals` (its integrity checked)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"no occlusion-interval bake file at {path}")
    try:
        return IntervalBake.from_file_arrays(read_bake_file(path)[1])
    except (DamagedBakeFile, KeyError, IndexError, TypeError, ValueError) as exc:
        raise InputError(f"cannot read occlusion intervals from {path}: {exc}; bake again") from None


# --------------------------------------------------------------------------- the bake


def _check_count(value, what: str, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not lo <= value <= hi:
        raise InputError(f"{what} must be a whole number from {lo} to {hi}, got {value!r}")
    return int(value)


#: Rays one bake may cast (texels × steps × receivers, at most): 2^33 is 512 times the default bake of one object
#: and already minutes of work; each limit alone (8192 texels, 4096 steps) allows bakes that would run for days.
MAX_BAKE_RAYS = 1 << 33


def _check_work(resolution: int, steps: int, receivers: int) -> None:
    rays = resolution * resolution * steps * receivers
    if rays > MAX_BAKE_RAYS:
        raise InputError(f"a bake of {receivers} objects at {resolution}² texels and {steps} steps would cast {rays:.3g} rays, "
                         f"more than the {MAX_BAKE_RAYS:.3g} one bake may; lower the resolution or the steps")


def _caster_mesh(obj):
    from ..render.scene_gpu import caster_mesh

    return caster_mesh(obj)


def _receiver_indices(scene, receivers) -> list:
    if receivers is None:
        return [i for i, o in enumerate(scene.objects) if o.csg is None]  # CSG objects: casters only
    out = []
    for item in receivers:
        if isinstance(item, str):
            found = [i for i, o in enumerate(scene.objects) if o.name == item]
            if not found:
                raise InputError(f"no object named {item!r} in the scene; objects: {', '.join(o.name for o in scene.objects)}")
            out.append(found[0])
        elif isinstance(item, (int, np.integer)) and not isinstance(item, bool):
            if not 0 <= item < len(scene.objects):
                raise InputError(f"receiver index {item} is out of range for a scene of {len(scene.objects)} objects")
            out.append(int(item))
        elif item in scene.objects:
            out.append(scene.objects.index(item))
        else:
            raise InputError(f"receivers must be object indices, names or the scene's objects, got {item!r}")
    for i in out:
        if scene.objects[i].csg is not None:
            raise InputError(f"object {scene.objects[i].name!r} is a CSG object, which casts occlusion-interval shadows "
                             "but cannot receive them (it has no uv layout to bake onto); leave it out of receivers=[...]")
    return sorted(set(out))


def scene_sun_path(scene, path=None) -> SunPath:
    path = path if path is not None else getattr(scene, "sun_path", None)
    if path is None:
        raise InputError("occlusion intervals need the sun's path: set scene.sun_path = SunPath(elevation=..., azimuth=..., light=...)")
    if not isinstance(path, SunPath):
        raise InputError(f"scene.sun_path must be a chiaroscuro SunPath, got {type(path).__name__}")
    return path


def _texel_samples(obj, resolution: int):
    """World points, ray-offset normals and the covered mask of one receiver's texels."""
    r = obj.mesh.render
    uvs, _ = bake_layout(obj.mesh, resolution)
    indices = np.asarray(r.indices, np.int64)
    triangle, bary, _ = rasterise_uvs(uvs[indices], resolution)
    covered = triangle >= 0
    m = obj.transform
    world = np.asarray(r.positions, np.float64) @ m[:3, :3].T + m[:3, 3]
    corners = world[indices[triangle[covered]]]  # T×3×3
    w = bary[covered]
    points = np.einsum("tk,tkd->td", w, corners)
    face_normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    shading = np.einsum("tk,tkd->td", w, np.asarray(r.normals, np.float64)[indices[triangle[covered]]]) @ normal_matrix(m).T
    face_normal *= np.where(np.einsum("td,td->t", face_normal, shading) < 0, -1.0, 1.0)[:, None]
    face_normal /= np.maximum(np.linalg.norm(face_normal, axis=1, keepdims=True), 1e-300)
    return points, face_normal, covered


def _embree_scene(scene, centre):
    from embreex import rtcore_scene
    from embreex.mesh_construction import TriangleMesh

    vertices, faces, offset = [], [], 0
    for obj in scene.objects:
        mesh = _caster_mesh(obj)
        if mesh is None:
            continue
        r = mesh.render
        m = obj.transform
        vertices.append(np.asarray(r.positions, np.float64) @ m[:3, :3].T + m[:3, 3] - centre)
        faces.append(np.asarray(r.indices, np.int64) + offset)
        offset += len(r.positions)
    embree = rtcore_scene.EmbreeScene()
    TriangleMesh(scene=embree, vertices=np.concatenate(vertices).astype(np.float32),
                 indices=np.concatenate(faces).astype(np.int32))
    return embree


class IntervalPlan:
    """A bake's rays as texel ranges of each receiver that can be cast apart, in any process, and joined into
    the bake one process makes (batch/ splits bakes this way; no randomness: each texel's rays are fixed).
    Ranges start on the embree batches' boundaries (`chunk`), so every batch is the single-process bake's."""

    def __init__(self, scene, resolution: int = DEFAULT_RESOLUTION, steps: int = DEFAULT_STEPS, *, path: SunPath | None = None,
                 receivers=None):
        from ..scene.scene import Scene

        if not isinstance(scene, Scene):
            raise InputError(f"bake_intervals needs a chiaroscuro Scene, got {type(scene).__name__}")
        self.resolution = _check_count(resolution, "the bake resolution (texels per side)", 1, 8192)
        self.steps = _check_count(steps, "the number of steps along the sun path (rays per texel)", 2, 4096)
        self.path = scene_sun_path(scene, path)
        if not scene.objects:
            raise InputError("the scene has no objects to bake occlusion intervals onto")
        self.receivers = _receiver_indices(scene, receivers)
        _check_work(self.resolution, self.steps, len(self.receivers))
        for i in self.receivers:
            obj = scene.objects[i]
            if not obj.mesh.has_uvs:
                raise InputError(f"object {obj.name!r} has no texture coordinates, so occlusion intervals cannot be baked onto it; "
                                 "give its mesh uvs (Mesh.plane, box, cylinder, torus and uv_sphere have them) or leave it out "
                                 "with receivers=[...]")
        self.scene = scene
        self.key = scene_key(scene, self.path, self.resolution, self.steps, self.receivers)
        #: Texels per embree batch: a range must start on a multiple of it.
        self.chunk = max(1, RAYS_PER_BATCH // self.steps)
        self._rays = None

    def _prepare(self):
        """The embree scene, the sun's directions and every receiver's texels (once, on first use)."""
        if self._rays is None:
            lo, hi = self.scene.bounds()
            centre = (lo + hi) / 2
            offset = 1e-4 * max(float(np.linalg.norm(hi - lo)), 1e-6)
            to_sun = self.path.to_sun((np.arange(self.steps) + 0.5) / self.steps).astype(np.float32)  # S×3
            samples = [_texel_samples(self.scene.objects[i], self.resolution) for i in self.receivers]
            origins = [(points + normals * offset - centre).astype(np.float32) for points, normals, _ in samples]
            self._rays = (_embree_scene(self.scene, centre), to_sun, origins, [covered for _, _, covered in samples])
        return self._rays

    @property
    def texel_counts(self) -> list[int]:
        """Covered texels of each receiver (in `receivers` order)."""
        return [len(o) for o in self._prepare()[2]]

    @property
    def total_rays(self) -> int:
        return sum(self.texel_counts) * self.steps

    def ranges(self, texels_per_task: int) -> list[tuple[int, int, int]]:
        """(receiver position, start, stop) covering every covered texel, each at most about `texels_per_task`
        texels (a whole number of embree batches, at least one)."""
        step = max(1, round(texels_per_task / self.chunk)) * self.chunk
        return [(k, a, min(a + step, n)) for k, n in enumerate(self.texel_counts) for a in range(0, n, step)]

    def cast(self, receiver: int, start: int, stop: int, bar=None) -> np.ndarray:
        """texels × steps bool: whether the sun is visible from covered texels start..stop of one receiver."""
        if start % self.chunk:
            raise InputError(f"an occlusion-interval range must start on a multiple of {self.chunk} texels, got {start}")
        embree, to_sun, origins, _ = self._prepare()
        part = origins[receiver][start:stop]
        visible = np.empty((len(part), self.steps), bool)
        for s in range(0, len(part), self.chunk):
            chunk = part[s:s + self.chunk]
            hit = embree.run(np.repeat(chunk, self.steps, axis=0), np.tile(to_sun, (len(chunk), 1)), query="OCCLUDED")
            visible[s:s + self.chunk] = (hit == -1).reshape(len(chunk), self.steps)
            if bar is not None:
                bar.update(len(chunk) * self.steps)
        return visible

    def bake(self, visible, seconds: float = 0.0) -> IntervalBake:
        """The IntervalBake of every receiver's visibility (`cast` over all its texels), attached to the scene."""
        covered_masks = self._prepare()[3]
        objects, dropped = [], 0
        for index, covered, seen in zip(self.receivers, covered_masks, visible):
            rise_c, fall_c, d = visible_runs(seen)
            dropped += d
            rise = np.zeros((self.resolution, self.resolution, MAX_INTERVALS), np.float64)
            fall = np.zeros_like(rise)
            rise[covered], fall[covered] = rise_c, fall_c
            _fill_gutter(covered, rise, fall)
            obj = self.scene.objects[index]
            objects.append(ObjectIntervals(index, obj.name, rise.astype(np.float16), fall.astype(np.float16),
                                           bake_layout(obj.mesh, self.resolution)[0], covered))
        bake = IntervalBake(self.key, self.path, self.resolution, self.steps, objects, self.total_rays, seconds, False, dropped)
        _ATTACHED[self.scene] = bake
        return bake


def bake_intervals(scene, resolution: int = DEFAULT_RESOLUTION, steps: int = DEFAULT_STEPS, *, path: SunPath | None = None,
                   receivers=None, cache: bool = True, progress: bool | None = None) -> IntervalBake:
    """Bake the occlusion intervals of `receivers` (default: every object) for the scene's sun path
    (`scene.sun_path`, or `path`), `resolution`² texels each, `steps` rays per texel; every object casts.

    The result is cached on disk (see `cache_dir`) and used by this scene's renders with
    Recipe(shadows="intervals").  `progress`: a tqdm bar (None: only on a terminal)."""
    plan = IntervalPlan(scene, resolution, steps, path=path, receivers=receivers)
    if cache:
        t0 = time.perf_counter()
        bake = load_entry(CACHE_FOLDER, plan.key, IntervalBake.from_file_arrays, "occlusion-interval")
        if bake is not None:
            bake.path, bake.rays_cast, bake.from_cache = plan.path, 0, True
            bake.seconds = time.perf_counter() - t0
            _ATTACHED[scene] = bake
            return bake

    t0 = time.perf_counter()
    from tqdm import tqdm

    bar = tqdm(total=plan.total_rays, unit="ray", unit_scale=True, desc="baking occlusion intervals",
               disable=None if progress is None else not progress)
    try:
        visible = [plan.cast(k, 0, n, bar) for k, n in enumerate(plan.texel_counts)]
    finally:
        bar.close()
    bake = plan.bake(visible, time.perf_counter() - t0)
    if cache:
        store_entry(CACHE_FOLDER, plan.key, bake.file_arrays(), "occlusion-interval")
    return bake


def _fill_gutter(covered, rise, fall):
    """Texels within GUTTER_TEXELS (chessboard distance) of a chart take their nearest covered texel's intervals."""
    if covered.all() or not covered.any():
        return
    from scipy.ndimage import distance_transform_cdt

    distance, (rows, cols) = distance_transform_cdt(~covered, metric="chessboard", return_indices=True)
    gutter = (~covered) & (distance <= GUTTER_TEXELS)
    rise[gutter] = rise[rows[gutter], cols[gutter]]
    fall[gutter] = fall[rows[gutter], cols[gutter]]


# --------------------------------------------------------------------------- scenes and their bakes

_ATTACHED: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def use_intervals(scene, bake: IntervalBake) -> IntervalBake:
    """Use `bake` (e.g. from load_intervals) for this scene's renders; it must match the scene's content."""
    if not isinstance(bake, IntervalBake):
        raise InputError(f"use_intervals needs an IntervalBake, got {type(bake).__name__}")
    for o in bake.objects:
        if not 0 <= o.object_index < len(scene.objects) or len(o.uvs) != scene.objects[o.object_index].mesh.render.vertex_count:
            raise InputError(f"these occlusion intervals were baked for other objects (object {o.object_index}, {o.name!r}); "
                             "bake again with bake_intervals(scene)")
    if bake.key is not None:
        key = scene_key(scene, bake.path, bake.resolution, bake.steps, [o.object_index for o in bake.objects])
        if key != bake.key:
            raise InputError("these occlusion intervals were baked for other geometry, transforms or sun path; "
                             "bake again with bake_intervals(scene)")
    _ATTACHED[scene] = bake
    return bake


def attached_intervals(scene):
    """The bake a scene's renders use, or None."""
    return _ATTACHED.get(scene)
