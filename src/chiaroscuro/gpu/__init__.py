"""The only package that imports wgpu (an import-linter contract): device, flags, targets, pass state,
bounded caches, struct layouts, readback, timing."""

from .device import Gpu, get_gpu
from .flags import BufferUsage, MapMode, ShaderStage, TextureUsage
from .state import (
    Blend, ColorMask, Cull, Depth, PassState, Stencil, StencilFace,
)

__all__ = [
    "Gpu", "get_gpu", "Blend", "ColorMask", "Cull", "Depth", "PassState", "Stencil", "StencilFace",
    "BufferUsage", "MapMode", "ShaderStage", "TextureUsage",
]
