"""Adapter choice, feature negotiation and the one device everything shares.

Adapter order: discrete GPU, integrated GPU, then CPU (lavapipe); the
environment variable CHIAROSCURO_ADAPTER picks the first adapter whose
name contains the given substring (case-insensitive).
"""

from __future__ import annotations

import os
import threading

import numpy as np
import wgpu

from ..errors import DeviceError
from .cache import CACHE_SIZES, DEFAULT_CACHE_SIZE, LruCache

#: Features we use when the adapter offers them, and why.
OPTIONAL_FEATURES = (
    "timestamp-query",  # per-pass GPU timings in Frame.timings and the bench
    "float32-blendable",  # additive accumulation into rgba32float targets
    "float32-filterable",  # linear filtering of float textures (prefiltered maps)
    "depth32float-stencil8",  # full-precision depth together with a stencil buffer
)

_ADAPTER_RANK = {"DiscreteGPU": 0, "IntegratedGPU": 1, "VirtualGPU": 2, "CPU": 3, "Unknown": 4}

_lock = threading.Lock()
_gpu: "Gpu | None" = None


class Gpu:
    """The adapter, the device and what they can do."""

    def __init__(self, adapter: wgpu.GPUAdapter):
        self.adapter = adapter
        self.features = frozenset(f for f in OPTIONAL_FEATURES if f in adapter.features)
        limits = {
            # Ask for the adapter's own maxima of the limits our targets depend on.
            "max-texture-dimension-2d": adapter.limits["max-texture-dimension-2d"],
            "max-buffer-size": adapter.limits["max-buffer-size"],
            "max-storage-buffer-binding-size": adapter.limits["max-storage-buffer-binding-size"],
            # Slot choices of one draw each bind their own textures (BRDF tables, tonal art maps, surface
            # maps, environment maps): the adapter's maxima, not WebGPU's default 16.
            "max-sampled-textures-per-shader-stage": adapter.limits["max-sampled-textures-per-shader-stage"],
            "max-samplers-per-shader-stage": adapter.limits["max-samplers-per-shader-stage"],
        }
        try:
            self.device = adapter.request_device_sync(
                required_features=sorted(self.features), required_limits=limits
            )
        except Exception as exc:  # the driver's own message is the useful part
            raise DeviceError(f"the WebGPU adapter {adapter.summary!r} refused to create a device: {exc}") from exc
        self.queue = self.device.queue
        self.limits = dict(self.device.limits)
        self.depth_stencil_format = (
            "depth32float-stencil8" if "depth32float-stencil8" in self.features else "depth24plus-stencil8"
        )
        self._caches: dict[str, LruCache] = {}

    # -- facts for `chiaroscuro info` ----------------------------------------
    @property
    def name(self) -> str:
        return self.adapter.info.get("device", "") or self.adapter.summary

    @property
    def adapter_type(self) -> str:
        return self.adapter.info.get("adapter_type", "Unknown")

    @property
    def backend(self) -> str:
        return self.adapter.info.get("backend_type", "Unknown")

    @property
    def max_texture_size(self) -> int:
        return int(self.limits["max-texture-dimension-2d"])

    @property
    def has_timestamps(self) -> bool:
        return "timestamp-query" in self.features

    def cache(self, name: str) -> LruCache:
        """A named per-device LRU cache shared by the modules that build GPU objects (sizes: gpu/cache.py)."""
        cache = self._caches.get(name)
        if cache is None:
            cache = self._caches[name] = LruCache(name, CACHE_SIZES.get(name, DEFAULT_CACHE_SIZE))
        return cache

    def cache_stats(self) -> dict:
        """{cache name: entries, size, hits, misses, evictions} of every named cache used so far."""
        return {name: cache.stats() for name, cache in self._caches.items()}

    # -- the wgpu call patterns modules outside gpu/ repeat -------------------
    def buffer(self, data=None, usage=0, size: int | None = None, label: str = ""):
        """A GPU buffer holding `data` (bytes or a numpy array), or an empty one of `size` bytes."""
        if data is None:
            return self.device.create_buffer(label=label, size=int(size), usage=usage)
        if isinstance(data, np.ndarray):
            data = np.ascontiguousarray(data).tobytes()
        return self.device.create_buffer_with_data(label=label, data=data, usage=usage)

    def uniform(self, data: bytes, label: str = "") -> dict:
        """The binding resource of a uniform buffer holding `data`, one per distinct value (cache "uniforms"):
        equal parameters of different materials, or of one rebuilt, share a buffer."""
        cache = self.cache("uniforms")
        hit = cache.get(data)
        if hit is None:
            buf = self.buffer(data, wgpu.BufferUsage.UNIFORM, label=label)
            hit = cache[data] = {"buffer": buf, "offset": 0, "size": buf.size}
        return hit

    def texture(self, texels: np.ndarray, fmt: str, label: str = ""):
        """A view of a sampled texture holding `texels`: H×W×C ("2d") or D×H×W×C ("3d", D layers along z),
        of the numpy dtype `fmt` stores (uint8 for *8unorm, float16 for *16float, float32 for *32float)."""
        texels = np.ascontiguousarray(texels)
        volume = texels.ndim == 4
        depth, h, w = (texels.shape[:3] if volume else (1,) + texels.shape[:2])
        tex = self.device.create_texture(label=label, size=(w, h, depth), format=fmt, dimension="3d" if volume else "2d",
                                         usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST)
        row = w * texels.shape[-1] * texels.dtype.itemsize
        self.queue.write_texture({"texture": tex}, texels.tobytes(), {"bytes_per_row": row, "rows_per_image": h}, (w, h, depth))
        return tex.create_view()

    def texture_layers(self, texels: np.ndarray, fmt: str, dimension: str = "2d-array", label: str = ""):
        """A view of a layered texture holding `texels` L×H×W×C: a "2d-array" of L layers, or a "cube-array"
        of L/6 cubes (layer 6k + f: face f of cube k, WebGPU's face order)."""
        texels = np.ascontiguousarray(texels)
        layers, h, w = texels.shape[:3]
        if dimension == "cube-array" and (layers % 6 or h != w):
            raise ValueError(f"a cube array needs 6k square layers, got {layers} of {w}×{h}")
        tex = self.device.create_texture(label=label, size=(w, h, layers), format=fmt, dimension="2d",
                                         usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST)
        row = w * texels.shape[-1] * texels.dtype.itemsize
        self.queue.write_texture({"texture": tex}, texels.tobytes(), {"bytes_per_row": row, "rows_per_image": h}, (w, h, layers))
        return tex.create_view(dimension=dimension, array_layer_count=layers)

    def read_mapped(self, staging, size: int | None = None) -> bytes:
        """The first `size` bytes (all by default) of a MAP_READ buffer, mapped, copied and unmapped."""
        size = staging.size if size is None else size
        staging.map_sync(wgpu.MapMode.READ, 0, size)
        try:
            return bytes(staging.read_mapped(0, size, copy=True))
        finally:
            staging.unmap()

    def describe(self) -> dict:
        return {
            "adapter": self.adapter.summary,
            "adapter_type": self.adapter_type,
            "backend": self.backend,
            "vendor": self.adapter.info.get("vendor", ""),
            "features": sorted(self.features),
            "all_adapter_features": sorted(self.adapter.features),
            "depth_stencil_format": self.depth_stencil_format,
            "limits": {k: self.limits[k] for k in sorted(self.limits)},
        }


def _choose_adapter() -> wgpu.GPUAdapter:
    try:
        adapters = list(wgpu.gpu.enumerate_adapters_sync())
    except Exception as exc:
        raise DeviceError(f"no WebGPU adapter could be listed ({exc}); install a Vulkan driver, e.g. `apt-get install mesa-vulkan-drivers libvulkan1`") from exc
    # Vulkan/Metal/D3D12 before OpenGL: the GL backend lacks features we rely on.
    adapters = [a for a in adapters if a.info.get("backend_type", "") != "OpenGL"] or adapters
    if not adapters:
        raise DeviceError(
            "no WebGPU adapter found; install a Vulkan driver (on Debian/Ubuntu: "
            "`apt-get install mesa-vulkan-drivers libvulkan1`, which gives the lavapipe CPU driver)"
        )
    wanted = os.environ.get("CHIAROSCURO_ADAPTER", "").strip().lower()
    if wanted:
        for a in adapters:
            if wanted in a.summary.lower():
                return a
        names = ", ".join(repr(a.summary) for a in adapters)
        raise DeviceError(f"CHIAROSCURO_ADAPTER={wanted!r} matches no adapter; available: {names}")
    return min(adapters, key=lambda a: _ADAPTER_RANK.get(a.info.get("adapter_type", "Unknown"), 4))


def get_gpu() -> Gpu:
    """The process-wide Gpu (created on first use)."""
    global _gpu
    with _lock:
        if _gpu is None:
            _gpu = Gpu(_choose_adapter())
        return _gpu
