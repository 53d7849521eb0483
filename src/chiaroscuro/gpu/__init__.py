"""The only package that imports wgpu: device, targets, pass state, caches, readback, timing."""

from .device import Gpu, get_gpu
from .state import (
    Blend, ColorMask, Cull, Depth, PassState, Stencil, StencilFace,
)

__all__ = [
    "Gpu", "get_gpu", "Blend", "ColorMask", "Cull", "Depth", "PassState", "Stencil", "StencilFace",
]
