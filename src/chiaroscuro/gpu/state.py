"""The pass-state vocabulary: depth, stencil, cull, blend, colour mask.

Each pass declares its GPU state as one frozen `PassState`, written the way
the lecture draws it, e.g. the z-fail volume pass is::

    PassState(depth=Depth("less", write=False),
              stencil=Stencil(front=StencilFace(depth_fail="decrement-wrap"),
                              back=StencilFace(depth_fail="increment-wrap")),
              color_mask=ColorMask.NONE, cull=Cull.NONE)

A PassState is hashable, so it is part of the pipeline cache key, and it
turns itself into the wgpu descriptor pieces (`primitive`, `depth_stencil`,
colour `targets`).  Passes never flip global state: every pipeline carries
its whole state.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import wgpu


class Cull(str, Enum):
    NONE = "none"
    BACK = "back"
    FRONT = "front"


class ColorMask(int, Enum):
    NONE = 0
    RGB = 0x7
    ALL = 0xF


@dataclass(frozen=True)
class Depth:
    """Depth test and write; bias in the units of the depth format (slope-scaled too)."""

    compare: str = "less"
    write: bool = True
    bias: int = 0
    bias_slope_scale: float = 0.0
    bias_clamp: float = 0.0


@dataclass(frozen=True)
class StencilFace:
    compare: str = "always"
    fail: str = "keep"
    depth_fail: str = "keep"
    pass_op: str = "keep"

    def descriptor(self) -> dict:
        return {"compare": self.compare, "fail_op": self.fail, "depth_fail_op": self.depth_fail, "pass_op": self.pass_op}


@dataclass(frozen=True)
class Stencil:
    """Two-sided stencil; the reference value is set per draw (set_stencil_reference)."""

    front: StencilFace = StencilFace()
    back: StencilFace = StencilFace()
    read_mask: int = 0xFF
    write_mask: int = 0xFF

    @staticmethod
    def both(face: StencilFace, read_mask: int = 0xFF, write_mask: int = 0xFF) -> "Stencil":
        return Stencil(face, face, read_mask, write_mask)


@dataclass(frozen=True)
class Blend:
    """One colour target's blend equation (colour and alpha)."""

    src: str = "one"
    dst: str = "zero"
    op: str = "add"
    src_alpha: str = "one"
    dst_alpha: str = "zero"
    op_alpha: str = "add"

    def descriptor(self) -> dict:
        return {
            "color": {"src_factor": self.src, "dst_factor": self.dst, "operation": self.op},
            "alpha": {"src_factor": self.src_alpha, "dst_factor": self.dst_alpha, "operation": self.op_alpha},
        }


#: Adds the fragment to what is there (light contributions, accumulation).
ADDITIVE = Blend("one", "one", "add", "one", "one", "add")
#: Classic transparency ("over").
ALPHA_OVER = Blend("src-alpha", "one-minus-src-alpha", "add", "one", "one-minus-src-alpha", "add")
#: Accumulation-buffer emulation: each sub-frame adds colour × blend constant (1/N).
ACCUMULATE_CONSTANT = Blend("constant", "one", "add", "constant", "one", "add")


@dataclass(frozen=True)
class PassState:
    """Everything fixed-function about one pipeline."""

    depth: Depth | None = Depth()
    stencil: Stencil | None = None
    cull: Cull = Cull.BACK
    blend: Blend | None = None
    color_mask: ColorMask = ColorMask.ALL
    topology: str = "triangle-list"
    front_face: str = "ccw"

    def primitive(self) -> dict:
        return {"topology": self.topology, "front_face": self.front_face, "cull_mode": self.cull.value}

    def depth_stencil(self, depth_format: str | None) -> dict | None:
        if depth_format is None:
            return None
        d = self.depth or Depth(compare="always", write=False)
        desc = {
            "format": depth_format,
            "depth_write_enabled": d.write,
            "depth_compare": d.compare,
            "depth_bias": d.bias,
            "depth_bias_slope_scale": d.bias_slope_scale,
            "depth_bias_clamp": d.bias_clamp,
        }
        if self.stencil is not None and "stencil" in depth_format:
            desc.update(
                stencil_front=self.stencil.front.descriptor(),
                stencil_back=self.stencil.back.descriptor(),
                stencil_read_mask=self.stencil.read_mask,
                stencil_write_mask=self.stencil.write_mask,
            )
        return desc

    def targets(self, color_formats) -> list[dict]:
        out = []
        for i, fmt in enumerate(color_formats):
            t = {"format": fmt, "write_mask": int(self.color_mask) if i == 0 else int(ColorMask.ALL)}
            if self.blend is not None and i == 0:
                t["blend"] = self.blend.descriptor()
            out.append(t)
        return out


# The states shared by many passes, each with the reason it looks the way it does.

#: Ordinary opaque geometry: nearest surface wins, back faces of closed meshes skipped.
OPAQUE = PassState(depth=Depth("less", write=True), cull=Cull.BACK)
#: Opaque geometry of meshes that may be open or single-sided (ground planes seen from below).
OPAQUE_TWO_SIDED = PassState(depth=Depth("less", write=True), cull=Cull.NONE)
#: Full-screen passes: no depth test, every pixel written once.
FULLSCREEN = PassState(depth=None, cull=Cull.NONE)
