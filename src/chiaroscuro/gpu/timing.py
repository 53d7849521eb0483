"""Timestamp queries -> per-pass GPU milliseconds.

Each pass asks `pass_timestamps(name)` for its `timestamp_writes`; at the end
of the frame `resolve(encoder)` copies the query results into a staging
buffer, and `read()` maps it (lazily, when Frame.timings is asked for).
"""

from __future__ import annotations

import numpy as np

from .flags import BU


class PassTimer:
    def __init__(self, gpu, capacity: int = 64):
        self.gpu = gpu
        self.enabled = gpu.has_timestamps
        self.capacity = capacity
        self.names: list[str] = []
        if self.enabled:
            self.query_set = gpu.device.create_query_set(type="timestamp", count=2 * capacity)
            self.resolve_buffer = gpu.device.create_buffer(size=16 * capacity, usage=BU.QUERY_RESOLVE | BU.COPY_SRC)
            self.staging = gpu.device.create_buffer(size=16 * capacity, usage=BU.MAP_READ | BU.COPY_DST)
        self._resolved = 0

    def reset(self):
        self.names = []
        self._resolved = 0

    def pass_timestamps(self, name: str):
        """`timestamp_writes` for a new pass (None when the device has no timestamps or we are full)."""
        if not self.enabled or len(self.names) >= self.capacity:
            return None
        i = len(self.names)
        self.names.append(name)
        return {"query_set": self.query_set, "beginning_of_pass_write_index": 2 * i, "end_of_pass_write_index": 2 * i + 1}

    def resolve(self, encoder):
        if not self.enabled or not self.names:
            return
        n = 2 * len(self.names)
        encoder.resolve_query_set(self.query_set, 0, n, self.resolve_buffer, 0)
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
