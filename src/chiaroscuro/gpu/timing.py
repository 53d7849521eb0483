"""Timestamp queries -> per-pass GPU milliseconds.

Each pass asks `pass_timestamps(name)` for its `timestamp_writes`; at the end
of the frame `resolve(encoder)` copies the query results into a staging
buffer, and `read()` maps it (lazily, when Frame.timings is asked for).
"""

from __future__ import annotations

import numpy as np

from .flags import BU


class PassTimer:
    """Timestamp pairs for a frame's passes, `capacity` pairs a query set; a frame with more passes (an accumulated
    frame of a moving CSG view: every sub-frame's sequence is found in passes of its own) gets more sets, up to
    MAX_SETS (beyond it a pass goes untimed and is counted in `untimed`)."""

    MAX_SETS = 64

    def __init__(self, gpu, capacity: int = 64):
        self.gpu = gpu
        self.enabled = gpu.has_timestamps
        self.capacity = capacity
        self.names: list[str] = []
        self.untimed = 0
        self.query_sets: list = []
        self.resolve_buffer = self.staging = None
        if self.enabled:
            self._buffers(1)
        self._resolved = 0

    def _buffers(self, sets: int):
        """Query sets, and a resolve and a staging buffer, for `sets` sets of `capacity` pairs."""
        while len(self.query_sets) < sets:
            self.query_sets.append(self.gpu.device.create_query_set(type="timestamp", count=2 * self.capacity))
        size = 16 * self.capacity * sets
        if self.resolve_buffer is None or self.resolve_buffer.size < size:
            self.resolve_buffer = self.gpu.device.create_buffer(size=size, usage=BU.QUERY_RESOLVE | BU.COPY_SRC)
            self.staging = self.gpu.device.create_buffer(size=size, usage=BU.MAP_READ | BU.COPY_DST)

    def reset(self):
        self.names = []
        self.untimed = 0
        self._resolved = 0

    def pass_timestamps(self, name: str):
        """`timestamp_writes` for a new pass (None when the device has no timestamps or MAX_SETS are full)."""
        if not self.enabled:
            return None
        i = len(self.names)
        chunk, k = divmod(i, self.capacity)
        if chunk >= self.MAX_SETS:
            self.untimed += 1
            return None
        if chunk >= len(self.query_sets):
            self.query_sets.append(self.gpu.device.create_query_set(type="timestamp", count=2 * self.capacity))
        self.names.append(name)
        return {"query_set": self.query_sets[chunk], "beginning_of_pass_write_index": 2 * k,
                "end_of_pass_write_index": 2 * k + 1}

    def pass_index(self, timestamp_writes) -> int:
        """The pass (its place in `names`) that pass_timestamps gave these timestamp_writes to."""
        chunk = next(c for c, q in enumerate(self.query_sets) if q is timestamp_writes["query_set"])
        return chunk * self.capacity + timestamp_writes["beginning_of_pass_write_index"] // 2

    def resolve(self, encoder):
        if not self.enabled or not self.names:
            return
        n = 2 * len(self.names)
        sets = -(-len(self.names) // self.capacity)
        self._buffers(sets)
        for c in range(sets):  # set c's pairs at byte 16·capacity·c: the passes' pairs in order
            count = min(2 * self.capacity, n - 2 * self.capacity * c)
            encoder.resolve_query_set(self.query_sets[c], 0, count, self.resolve_buffer, 16 * self.capacity * c)
        encoder.copy_buffer_to_buffer(self.resolve_buffer, 0, self.staging, 0, 8 * n)
        self._resolved = n

    def read(self) -> dict:
        """{pass name: GPU ms}; names repeated across passes are summed."""
        if not self._resolved:
            return {}
        n = self._resolved
        ticks = np.frombuffer(self.gpu.read_mapped(self.staging, 8 * n), dtype=np.uint64).astype(np.int64)
        out: dict = {}
        for i, name in enumerate(self.names):
            # Timestamps are nanoseconds in WebGPU; clamp reordering noise at zero.
            ms = max(0, int(ticks[2 * i + 1] - ticks[2 * i])) / 1e6
            out[name] = out.get(name, 0.0) + ms
        return out
