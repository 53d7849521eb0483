"""Render targets: colour (linear float and 8-bit sRGB), depth-stencil, AOVs, cube maps."""

from __future__ import annotations

from ..errors import InputError
from .flags import TU

#: Linear colour the techniques write: half floats are enough for 8-bit output and blend fast;
#: "rgba32float" is offered for accumulation and exact tests.
HDR_FORMATS = ("rgba16float", "rgba32float")
#: What image() reads: the presentation pass converts linear -> sRGB into this.
LDR_FORMAT = "rgba8unorm-srgb"


def check_size(gpu, width, height) -> tuple[int, int]:
    if any(isinstance(v, (bool, str, bytes)) for v in (width, height)):
        raise InputError(f"image size must be two integers, got {width!r}x{height!r}")
    try:
        w, h = int(width), int(height)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an infinite size
        raise InputError(f"image size must be two integers, got {width!r}x{height!r}") from None
    if w != width or h != height or w < 1 or h < 1:
        raise InputError(f"image size must be at least 1x1 pixels, got {width}x{height}")
    limit = gpu.max_texture_size
    if w > limit or h > limit:
        raise InputError(f"image size {w}x{h} exceeds this device's limit of {limit} pixels per side")
    return w, h


def color_texture(gpu, width, height, fmt, label, extra_usage=0):
    return gpu.device.create_texture(
        label=label,
        size=(width, height, 1),
        format=fmt,
        usage=TU.RENDER_ATTACHMENT | TU.TEXTURE_BINDING | TU.COPY_SRC | extra_usage,
    )


def depth_stencil_texture(gpu, width, height, label="depth-stencil", fmt=None):
    # TEXTURE_BINDING: depth and stencil are read back through a compute pass
    # (copy_texture_to_buffer ignores the aspect on wgpu-py 0.32 / lavapipe).
    return gpu.device.create_texture(
        label=label,
        size=(width, height, 1),
        format=fmt or gpu.depth_stencil_format,
        usage=TU.RENDER_ATTACHMENT | TU.TEXTURE_BINDING,
    )


def depth_view(texture):
    return texture.create_view(format="depth32float" if texture.format.startswith("depth32") else "depth24plus", aspect="depth-only")


def stencil_view(texture):
    return texture.create_view(format="stencil8", aspect="stencil-only")
