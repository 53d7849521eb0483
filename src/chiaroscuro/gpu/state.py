"""The pass-state vocabulary: depth, stencil, cull, blend, colour mask.

Each pass declares its GPU state as one frozen `PassState`, written the way
the lecture draws it, e.g. the z-fail volume pass is::

    PassState(depth=Depth("nearer", write=False),
              stencil=Stencil(front=StencilFace(depth_fail="decrement-wrap"),
                              back=StencilFace(depth_fail="increment-wrap")),
              color_mask=ColorMask.NONE, cull=Cull.NONE)

A PassState is hashable, so it is part of the pipeline cache key, and it
turns itself into the wgpu descriptor pieces (`primitive`, `depth_stencil`,
colour `targets`).  Passes never flip global state: every pipeline carries
its whole state.

Depth is reversed-Z (the one convention of the whole renderer, camera and
light maps alike): the projections (`math3d.reverse_depth`) put the near
plane at depth NEAR_DEPTH = 1 and the far plane, or infinity, at
FAR_DEPTH = 0, depth buffers are cleared to CLEAR_DEPTH = FAR_DEPTH, and a
float depth buffer then keeps about the same *relative* precision at every
distance, whatever the near plane.  Passes name depth tests by what they
mean ("nearer", "farther-or-equal", ...); `depth_compare` is the one table
turning those into wgpu compares, and wgpu's own names are refused, so no
pass can keep a test written for the other convention.  WGSL code reads the
same constants from render/shaders/depth_convention.wgsl.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from ..errors import ChiaroscuroError


class Cull(str, Enum):
    NONE = "none"
    BACK = "back"
    FRONT = "front"


class ColorMask(int, Enum):
    NONE = 0
    RGB = 0x7
    ALL = 0xF


#: Depth of the near plane and of the far plane (or infinity) under reversed-Z.
NEAR_DEPTH = 1.0
FAR_DEPTH = 0.0
#: Every depth buffer starts out "nothing drawn": as far as it gets.
CLEAR_DEPTH = FAR_DEPTH

#: Depth tests by meaning ("the fragment is nearer than what is stored") -> wgpu compares under reversed-Z.
DEPTH_COMPARES = {
    "nearer": "greater",
    "nearer-or-equal": "greater-equal",
    "farther": "less",
    "farther-or-equal": "less-equal",
    "equal": "equal",
    "not-equal": "not-equal",
    "always": "always",
    "never": "never",
}
#: wgpu's depth bias adds to the stored depth; under reversed-Z "away from the viewer" is negative.
_AWAY = -1.0 if FAR_DEPTH < NEAR_DEPTH else 1.0


def depth_compare(meaning: str) -> str:
    """The wgpu compare function for a depth test named by meaning (also for comparison samplers)."""
    try:
        return DEPTH_COMPARES[meaning]
    except KeyError:
        raise ChiaroscuroError(f"depth test {meaning!r} is not one of {', '.join(DEPTH_COMPARES)}; name depth "
                               "tests by meaning (\"nearer\", \"farther-or-equal\", ...), gpu/state.py maps them") from None


@dataclass(frozen=True)
class Depth:
    """Depth test (by meaning, see DEPTH_COMPARES) and write; `bias` pushes the stored depth away from the
    viewer in units of the depth format, `bias_slope_scale` per unit of depth slope, clamped by `bias_clamp`."""

    compare: str = "nearer"
    write: bool = True
    bias: int = 0
    bias_slope_scale: float = 0.0
    bias_clamp: float = 0.0

    def __post_init__(self):
        depth_compare(self.compare)  # a wgpu name ("less") or a typo fails here, when the state is declared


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
            "depth_compare": depth_compare(d.compare),
            "depth_bias": int(_AWAY * d.bias),
            "depth_bias_slope_scale": _AWAY * d.bias_slope_scale,
            "depth_bias_clamp": _AWAY * d.bias_clamp,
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
OPAQUE = PassState(depth=Depth("nearer", write=True), cull=Cull.BACK)
#: Opaque geometry of meshes that may be open or single-sided (ground planes seen from below).
OPAQUE_TWO_SIDED = PassState(depth=Depth("nearer", write=True), cull=Cull.NONE)
#: Full-screen passes: no depth test, every pixel written once.
FULLSCREEN = PassState(depth=None, cull=Cull.NONE)
