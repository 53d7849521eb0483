"""GPU textures -> numpy through persistent, reused staging buffers.

Colour textures are copied straight into a MAP_READ staging buffer (rows
padded to 256 bytes).  Depth and stencil go through a compute pass over
aspect views into a storage buffer first (wgpu-py 0.32's
copy_texture_to_buffer ignores the aspect of combined depth-stencil
textures); depth is linearised on the way to eye-space distance.
"""

from __future__ import annotations

import numpy as np

from .flags import BU, SS, MapMode
from .pipelines import bind_group_layout, compute_pipeline
from .targets import depth_view, stencil_view

#: Bytes per texel of the formats this package reads back or sizes targets by.
BYTES_PER_TEXEL = {
    "rgba8unorm": 4, "rgba8unorm-srgb": 4, "bgra8unorm": 4, "bgra8unorm-srgb": 4,
    "rgba16float": 8, "rgba32float": 16, "r32float": 4, "r32uint": 4, "rg32float": 8,
    "r32sint": 4, "rgba32uint": 16,
}
_NUMPY = {
    "rgba8unorm": (np.uint8, 4), "rgba8unorm-srgb": (np.uint8, 4), "bgra8unorm": (np.uint8, 4),
    "rgba16float": (np.float16, 4), "rgba32float": (np.float32, 4), "r32float": (np.float32, 1),
    "r32uint": (np.uint32, 1), "r32sint": (np.int32, 1), "rg32float": (np.float32, 2),
    "rgba32uint": (np.uint32, 4),
}

DEPTH_LAYOUT = (
    (0, SS.COMPUTE, "uniform", False),
    (1, SS.COMPUTE, "depth-texture", None),
    (2, SS.COMPUTE, "storage", False),
)
STENCIL_LAYOUT = (
    (0, SS.COMPUTE, "uniform", False),
    (3, SS.COMPUTE, "uint-texture", None),
    (4, SS.COMPUTE, "storage", False),
)
DEPTH_MODES = {"perspective": 0, "infinite": 1, "orthographic": 2, "raw": 3}


#: Largest staging/storage buffer one readback band uses: bigger images are read in bands of rows, so any
#: size the device can render can be read back (a 16384² float image is 2–4 GiB, over max-buffer-size, and
#: the depth pass's storage binding is limited to max-storage-buffer-binding-size) at a bounded memory cost.
BAND_BYTES = 64 << 20


class Readback:
    """Staging buffers reused from frame to frame, one per purpose, at most one band in size."""

    def __init__(self, gpu):
        self.gpu = gpu
        self._staging: dict = {}
        self._storage: dict = {}
        self._params = gpu.device.create_buffer(size=32, usage=BU.UNIFORM | BU.COPY_DST)

    def _buffer(self, pool, key, size, usage):
        buf = pool.get(key)
        if buf is None or buf.size < size:
            buf = self.gpu.device.create_buffer(size=size, usage=usage)
            pool[key] = buf
        return buf

    def _band_rows(self, row_bytes: int, height: int, storage: bool = False) -> int:
        """Rows per band: each band's buffer within BAND_BYTES and the device's buffer (and binding) limits."""
        limit = min(BAND_BYTES, int(self.gpu.limits["max-buffer-size"]))
        if storage:
            limit = min(limit, int(self.gpu.limits["max-storage-buffer-binding-size"]))
        return max(1, min(height, limit // row_bytes))

    def _map_into(self, staging, nbytes, out, row=None, used=None):
        """Copy the first `nbytes` of a staging buffer into the uint8 array `out` — one copy out of the
        mapping; with `row`/`used` the row padding is dropped in that same copy."""
        staging.map_sync(MapMode.READ, 0, nbytes)
        try:
            mapped = np.frombuffer(staging.read_mapped(0, nbytes, copy=False), dtype=np.uint8)
            out[...] = mapped.reshape(out.shape) if row is None or used == row else mapped.reshape(-1, row)[:, :used]
        finally:
            staging.unmap()

    def texture(self, texture, encoder=None, layer: int = 0, mip_level: int = 0) -> np.ndarray:
        """H×W×C numpy array of a colour texture or one layer of an array texture (row 0 = top), at a mip level."""
        fmt = texture.format
        w, h = max(1, texture.size[0] >> mip_level), max(1, texture.size[1] >> mip_level)
        bpp = BYTES_PER_TEXEL[fmt]
        row = (w * bpp + 255) // 256 * 256
        band = self._band_rows(row, h)
        staging = self._buffer(self._staging, ("texture", fmt), row * band, BU.MAP_READ | BU.COPY_DST)
        out = np.empty((h, w * bpp), np.uint8)
        for y0 in range(0, h, band):
            rows = min(band, h - y0)
            # An encoder passed in (e.g. holding the presentation pass) is finished and submitted with band 0.
            enc = encoder if y0 == 0 and encoder is not None else self.gpu.device.create_command_encoder(label="readback")
            enc.copy_texture_to_buffer(
                {"texture": texture, "mip_level": mip_level, "origin": (0, y0, layer)},
                {"buffer": staging, "offset": 0, "bytes_per_row": row, "rows_per_image": rows},
                (w, rows, 1),
            )
            self.gpu.queue.submit([enc.finish()])
            self._map_into(staging, row * rows, out[y0:y0 + rows], row, w * bpp)
        dtype, channels = _NUMPY[fmt]
        return out.view(dtype).reshape(h, w, channels)

    def _aspect(self, texture, layout, entry, view, mode, near, far):
        """H×W 32-bit words of a depth or stencil aspect, computed band by band (rows first_row.. of each)."""
        w, h = texture.size[0], texture.size[1]
        band = self._band_rows(w * 4, h, storage=True)
        size = w * band * 4
        storage = self._buffer(self._storage, entry, size, BU.STORAGE | BU.COPY_SRC)
        staging = self._buffer(self._staging, entry, size, BU.MAP_READ | BU.COPY_DST)
        pipeline = compute_pipeline(self.gpu, "gpu/shaders/readback.wgsl", entry, (layout,))
        slots = [b for b, *_ in layout]
        group = self.gpu.device.create_bind_group(
            layout=bind_group_layout(self.gpu, layout),
            entries=[
                {"binding": slots[0], "resource": {"buffer": self._params, "offset": 0, "size": 32}},
                {"binding": slots[1], "resource": view},
                {"binding": slots[2], "resource": {"buffer": storage, "offset": 0, "size": size}},
            ],
        )
        out = np.empty((h, w * 4), np.uint8)
        for y0 in range(0, h, band):
            rows = min(band, h - y0)
            params = np.zeros(8, np.uint32)
            params[0], params[1], params[2], params[3] = w, rows, DEPTH_MODES.get(mode, 3), y0
            params[4:6] = np.array([near, far], np.float32).view(np.uint32)
            self.gpu.queue.write_buffer(self._params, 0, params.tobytes())  # takes effect at the next submit
            nbytes = w * rows * 4
            enc = self.gpu.device.create_command_encoder(label=f"readback {entry}")
            cp = enc.begin_compute_pass()
            cp.set_pipeline(pipeline)
            cp.set_bind_group(0, group)
            cp.dispatch_workgroups((w + 7) // 8, (rows + 7) // 8, 1)
            cp.end()
            enc.copy_buffer_to_buffer(storage, 0, staging, 0, nbytes)
            self.gpu.queue.submit([enc.finish()])
            self._map_into(staging, nbytes, out[y0:y0 + rows])
        return out, w, h

    def depth(self, texture, mode="raw", near=0.0, far=1.0, layer=None) -> np.ndarray:
        """H×W float32: raw z (mode "raw") or eye-space distance ("perspective", "infinite", "orthographic");
        `layer`: that layer of an array texture."""
        view = depth_view(texture) if layer is None else texture.create_view(
            format="depth32float" if texture.format.startswith("depth32") else "depth24plus", aspect="depth-only",
            dimension="2d", base_array_layer=layer, array_layer_count=1)
        raw, w, h = self._aspect(texture, DEPTH_LAYOUT, "read_depth", view, mode, near, far)
        return raw.view(np.float32).reshape(h, w)

    def stencil(self, texture) -> np.ndarray:
        """H×W uint8 stencil values."""
        raw, w, h = self._aspect(texture, STENCIL_LAYOUT, "read_stencil", stencil_view(texture), "raw", 0, 0)
        return raw.view(np.uint32).reshape(h, w).astype(np.uint8)
