"""Named per-device caches of GPU objects: least-recently-used, bounded, counting hits, misses and evictions.

Like pygfx's small named LRU caches: a long session that keeps making new pipeline variants (recipes,
slot choices, formats) must not keep every one it ever built.  An evicted object is simply built again
the next time it is asked for; objects already handed out stay valid (wgpu keeps them alive).
"""

from __future__ import annotations

import threading

import numpy as np

#: Entries per named cache, sized well above what one session of every technique uses (so eviction is
#: the exception that keeps memory bounded, not a cost paid every frame).
CACHE_SIZES = {
    "shader_modules": 64,  # one per WGSL file
    "render_pipelines": 512,  # one per (shader, pass state, formats, overrides): the largest family
    "compute_pipelines": 64,
    "bind_group_layouts": 128,
    "samplers": 32,
    # techniques/surface: one map per material's normal map, height field and distance volume: scenes with many
    # detailed objects must not thrash (re-uploads every frame)
    "surface_maps": 1024,
    # techniques/brdf/spatial.py: one layered texture per distinct set of lobe maps (albedo, parameters)
    "lobe_maps": 256,
    # Gpu.uniform: one small uniform buffer per distinct value (a slot's per-material parameters: surface detail,
    # Lafortune lobes), shared by every technique
    "uniforms": 1024,
    # techniques/brdf/lafortune.py: how many frames each lobe set was drawn in (a set gets its pipeline constants
    # from its second); an evicted count only starts again
    "lafortune_lobe_set_frames": 1024,
}
#: A cache not named above (a technique's own: a few fixed keys).
DEFAULT_CACHE_SIZE = 64


class LruCache:
    """A bounded mapping: a lookup (`get`, `in`, `[]`) makes its entry the most recently used one; storing
    past `size` entries evicts the least recently used.  `get` and `in` count a hit or a miss.

    Each entry carries the tick of its last use, so a hit costs one hash of the key (pipeline keys are big
    tuples of frozen dataclasses, and a frame looks up hundreds); the rare eviction scans for the oldest."""

    def __init__(self, name: str, size: int):
        if size < 1:
            raise ValueError(f"cache {name!r} needs a size of at least 1, got {size}")
        self.name, self.size = name, int(size)
        self._entries: dict = {}  # key -> [value, tick of last use]
        self._tick = 0
        # Renderers in several threads share a device's caches: storing and evicting change the dict's size.
        self._lock = threading.Lock()
        self.hits = self.misses = self.evictions = 0

    def _use(self, entry: list) -> list:
        self._tick += 1
        entry[1] = self._tick
        return entry

    def get(self, key, default=None):
        entry = self._entries.get(key)
        if entry is None:
            self.misses += 1
            return default
        self.hits += 1
        return self._use(entry)[0]

    def __contains__(self, key) -> bool:
        entry = self._entries.get(key)
        if entry is None:
            self.misses += 1
            return False
        self.hits += 1
        self._use(entry)
        return True

    def __getitem__(self, key):
        # No count: `[]` follows an `in` that counted already (`if k not in cache: cache[k] = ...`).
        return self._use(self._entries[key])[0]

    def __setitem__(self, key, value):
        with self._lock:
            entry = self._entries.get(key)
            if entry is None:
                self._entries[key] = self._use([value, 0])
                self._evict()
            else:
                entry[0] = value
                self._use(entry)

    def __len__(self) -> int:
        return len(self._entries)

    def keys(self) -> list:
        """Keys from least to most recently used."""
        with self._lock:
            return [k for k, _ in sorted(self._entries.items(), key=lambda item: item[1][1])]

    def resize(self, size: int):
        """A new size; entries beyond it are evicted now, least recently used first."""
        if size < 1:
            raise ValueError(f"cache {self.name!r} needs a size of at least 1, got {size}")
        with self._lock:
            self.size = int(size)
            self._evict()

    def _evict(self):
        while len(self._entries) > self.size:
            oldest = min(self._entries.items(), key=lambda item: item[1][1])[0]
            del self._entries[oldest]
            self.evictions += 1

    def stats(self) -> dict:
        return {"entries": len(self._entries), "size": self.size, "hits": self.hits, "misses": self.misses,
                "evictions": self.evictions}


def by_identity(cache: LruCache, sources: tuple, tag, build):
    """What `build()` makes of `sources` — read-only arrays, found by their identity, and hashable constants,
    by value — made once per distinct sources and kept in `cache` (keyed by `tag` and the sources; the hit
    holds the arrays, so an id reused by a new array after the old one died is not taken for it)."""
    key = (tag,) + tuple(("array", id(s)) if isinstance(s, np.ndarray) else s for s in sources)
    hit = cache.get(key)
    if hit is None or any(a is not b for a, b in zip(hit[1], sources) if isinstance(b, np.ndarray)):
        hit = cache[key] = (build(), sources)
    return hit[0]


def format_cache_stats(stats: dict) -> str:
    """One line: each cache's hits/misses/evictions and fill, e.g. for `chiaroscuro bench`."""
    parts = [f"{name} {s['hits']}/{s['misses']}/{s['evictions']} ({s['entries']}/{s['size']})"
             for name, s in sorted(stats.items())]
    return "GPU caches hits/misses/evictions (entries/size): " + (", ".join(parts) or "none used")
