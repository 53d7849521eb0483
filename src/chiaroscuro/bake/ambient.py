"""Ambient occlusion (accessibility) and bent normals, baked per vertex (Pharr & Green, "Ambient
Occlusion", GPU Gems 1 ch. 17; TECHNIQUES.md §5).

For every render vertex of every object (world space, the object's transform applied) the bake casts
`rays` cosine-distributed rays (Malley's method: uniform points on the unit disk lifted onto the
hemisphere about the vertex normal N) from p + ε·N with embree, all of a chunk in one batch.

Weighting: **cosine**.  Because the rays are cosine-distributed, the fraction of unoccluded rays is a
Monte Carlo estimate of A(p) = (1/π) ∫_Ω V(p,ω) (N·ω) dω, so A = 1 when fully open and 0 when closed.
The bent normal is normalize(mean of the unoccluded directions), the cosine-weighted mean; a vertex
with no unoccluded ray keeps N.  `max_distance` (None: infinite) ignores occluders farther away.

Results are cached in memory on the scene's identity and `scene.version` (and the bake parameters):
a second call on an unchanged scene casts no rays.
"""

from __future__ import annotations

import time
import weakref
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..math3d import normal_matrix

DEFAULT_RAYS = 256
#: Rays per embree batch (one progress-bar step).
RAYS_PER_BATCH = 1 << 20
#: Ray origins move off the surface by this fraction of the scene's diagonal (times N).
OFFSET_FRACTION = 1e-5

_CACHE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


@dataclass
class ObjectAmbient:
    """One object's bake: per render vertex (in `obj.mesh.render` order) accessibility A in [0, 1]
    and the world-space unit bent normal."""

    index: int
    name: str
    accessibility: np.ndarray  # V float32
    bent_normals: np.ndarray  # V×3 float32


@dataclass
class AmbientBake:
    """What `bake_ambient_occlusion` returns (cosine weighting, see the module docstring)."""

    objects: list = field(default_factory=list)
    rays: int = DEFAULT_RAYS
    max_distance: float | None = None
    seed: int = 0
    version: int = 0
    rays_cast: int = 0
    seconds: float = 0.0
    weighting: str = "cosine"

    @property
    def rays_per_second(self) -> float:
        return self.rays_cast / self.seconds if self.seconds > 0 else float("nan")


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


def _check(rays, max_distance, seed):
    if isinstance(rays, bool) or not isinstance(rays, (int, np.integer)) or not 1 <= rays <= 1 << 16:
        raise InputError(f"the number of ambient-occlusion rays per vertex must be a whole number from 1 to 65536, got {rays!r}")
    if max_distance is not None:
        if isinstance(max_distance, bool) or not isinstance(max_distance, (int, float, np.floating, np.integer)) \
                or not np.isfinite(max_distance) or max_distance <= 0:
            raise InputError(f"the ambient-occlusion max_distance must be a positive finite number (or None for no limit), got {max_distance!r}")
        max_distance = float(max_distance)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"the ambient-occlusion seed must be a whole number >= 0, got {seed!r}")
    return int(rays), max_distance, int(seed)


def bake_ambient_occlusion(scene, rays: int = DEFAULT_RAYS, max_distance: float | None = None, seed: int = 0, *,
                           progress: bool | None = None) -> AmbientBake:
    """Bake per-vertex accessibility and bent normals of every object of `scene` (every object occludes).

    `rays` cosine-distributed rays per vertex; `max_distance` limits the occluder distance (None: none);
    `seed` fixes the random directions.  `progress`: a tqdm bar (None: only on a terminal).
    Cached in memory on (scene, scene.version, rays, max_distance, seed)."""
    from ..scene.scene import Scene
    from .intervals import _embree_scene

    if not isinstance(scene, Scene):
        raise InputError(f"bake_ambient_occlusion needs a chiaroscuro Scene, got {type(scene).__name__}")
    rays, max_distance, seed = _check(rays, max_distance, seed)
    if not scene.objects:
        raise InputError("the scene has no objects to bake ambient occlusion onto")
    key = (scene.version, rays, max_distance, seed)
    cached = _CACHE.get(scene)
    if cached is not None and cached[0] == key:
        return cached[1]

    t0 = time.perf_counter()
    lo, hi = scene.bounds()
    centre = (lo + hi) / 2
    offset = OFFSET_FRACTION * max(float(np.linalg.norm(hi - lo)), 1e-6)
    embree = _embree_scene(scene, centre)
    rng = np.random.default_rng(seed)
    samples = []
    for i, obj in enumerate(scene.objects):
        r = obj.mesh.render
        m = obj.transform
        points = np.asarray(r.positions, np.float64) @ m[:3, :3].T + m[:3, 3]
        normals = np.asarray(r.normals, np.float64) @ normal_matrix(m).T
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
        samples.append((i, points, normals))
    total = sum(len(s[1]) for s in samples) * rays

    from tqdm import tqdm

    bar = tqdm(total=total, unit="ray", unit_scale=True, desc="baking ambient occlusion",
               disable=None if progress is None else not progress)
    per_batch = max(1, RAYS_PER_BATCH // rays)
    objects = []
    try:
        for index, points, normals in samples:
            access = np.empty(len(points), np.float32)
            bent = np.empty((len(points), 3), np.float32)
            for s in range(0, len(points), per_batch):
                p, n = points[s:s + per_batch], normals[s:s + per_batch]
                t, b = _frames(n)
                local = cosine_directions(rng, len(p), rays)  # C×R×3
                dirs = local[..., :1] * t[:, None] + local[..., 1:2] * b[:, None] + local[..., 2:] * n[:, None]
                origins = np.repeat((p + n * offset - centre).astype(np.float32), rays, axis=0)
                flat = dirs.reshape(-1, 3).astype(np.float32)
                dists = None if max_distance is None else np.full(len(flat), max_distance, np.float32)
                hit = embree.run(origins, flat, dists=dists, query="OCCLUDED")
                open_ = (np.asarray(hit) == -1).reshape(len(p), rays)
                access[s:s + per_batch] = open_.mean(axis=1)
                mean = np.einsum("cr,crd->cd", open_.astype(np.float64), dirs)
                length = np.linalg.norm(mean, axis=1, keepdims=True)
                bent[s:s + per_batch] = np.where(length > 1e-12, mean / np.maximum(length, 1e-300), n)
                bar.update(len(p) * rays)
            obj = scene.objects[index]
            objects.append(ObjectAmbient(index, obj.name, access, bent))
    finally:
        bar.close()
    bake = AmbientBake(objects, rays, max_distance, seed, scene.version, total, time.perf_counter() - t0)
    _CACHE[scene] = (key, bake)
    return bake


def bench_bake(rays: int = DEFAULT_RAYS) -> dict:
    """A bench figure: the bake's speed on the "ambient" demo scene (not cached: a fresh scene)."""
    from ..scene.demos import demo_scene

    scene = demo_scene("ambient")
    bake = bake_ambient_occlusion(scene, rays, progress=False)
    return {"name": f"ambient-occlusion bake (ambient, {len(scene.objects)} objects, {rays} rays/vertex, "
                    f"{bake.rays_cast / 1e6:.1f} M rays in {bake.seconds:.2f} s)",
            "value": bake.rays_per_second / 1e6, "unit": "M rays/s"}
