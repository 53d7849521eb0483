"""Named per-device caches of GPU objects: least-recently-used, bounded, counting hits, misses and evictions.

Like pygfx's small named LRU caches: a long session that keeps making new pipeline variants (recipes,
slot choices, formats) must not keep every one it ever built.  An evicted object is simply built again
the next time it is asked for; objects already handed out stay valid (wgpu keeps them alive).
"""

from __future__ import annotations

from collections import OrderedDict

#: Entries per named cache, sized well above what one session of every technique uses (so eviction is
#: the exception that keeps memory bounded, not a cost paid every frame).
CACHE_SIZES = {
    "shader_modules": 64,  # one per WGSL file
    "render_pipelines": 512,  # one per (shader, pass state, formats, overrides): the largest family
    "compute_pipelines": 64,
    "bind_group_layouts": 128,
    "samplers": 32,
}
#: A cache not named above (a technique's own: a few fixed keys).
DEFAULT_CACHE_SIZE = 64


class LruCache:
    """A bounded mapping: a lookup (`get`, `in`, `[]`) makes its entry the most recently used one; storing
    past `size` entries evicts the least recently used.  `get` and `in` count a hit or a miss."""

    def __init__(self, name: str, size: int):
        if size < 1:
            raise ValueError(f"cache {name!r} needs a size of at least 1, got {size}")
        self.name, self.size = name, int(size)
        self._entries: OrderedDict = OrderedDict()
        self.hits = self.misses = self.evictions = 0

    def get(self, key, default=None):
        try:
            value = self._entries[key]
        except KeyError:
            self.misses += 1
            return default
        self._entries.move_to_end(key)
        self.hits += 1
        return value

    def __contains__(self, key) -> bool:
        try:
            self._entries.move_to_end(key)
        except KeyError:
            self.misses += 1
            return False
        self.hits += 1
        return True

    def __getitem__(self, key):
        # No count: `[]` follows an `in` that counted already (`if k not in cache: cache[k] = ...`).
        value = self._entries[key]
        self._entries.move_to_end(key)
        return value

    def __setitem__(self, key, value):
        self._entries[key] = value
        self._entries.move_to_end(key)
        self._evict()

    def __len__(self) -> int:
        return len(self._entries)

    def keys(self) -> list:
        """Keys from least to most recently used."""
        return list(self._entries)

    def resize(self, size: int):
        """A new size; entries beyond it are evicted now, least recently used first."""
        if size < 1:
            raise ValueError(f"cache {self.name!r} needs a size of at least 1, got {size}")
        self.size = int(size)
        self._evict()

    def _evict(self):
        while len(self._entries) > self.size:
            self._entries.popitem(last=False)
            self.evictions += 1

    def stats(self) -> dict:
        return {"entries": len(self._entries), "size": self.size, "hits": self.hits, "misses": self.misses,
                "evictions": self.evictions}


def format_cache_stats(stats: dict) -> str:
    """One line: each cache's hits/misses/evictions and fill, e.g. for `chiaroscuro bench`."""
    parts = [f"{name} {s['hits']}/{s['misses']}/{s['evictions']} ({s['entries']}/{s['size']})"
             for name, s in sorted(stats.items())]
    return "GPU caches hits/misses/evictions (entries/size): " + (", ".join(parts) or "none used")
