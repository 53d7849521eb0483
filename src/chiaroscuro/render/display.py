"""Direct 8-bit frames: which frames skip the linear colour target, and the display transform they apply.

A frame normally shades into the linear colour target (Recipe.color_format) and a present pass maps it to
the 8-bit sRGB image (render/present.wgsl).  When no stage of the frame reads or blends with the linear
colour, the frame is drawn straight into the 8-bit sRGB target instead: each pass that draws colour applies
the display transform (render/shaders/display.wgsl: exposure, tone mapping, clip) itself, the clear colour is
the background through the same transform, and the hardware sRGB-encodes on store.  The image equals the
HDR path's within 1 LSB (the HDR target rounds to half floats first).  Frame.color of such a frame renders
the same frame again into the linear target when it is read (render/frame.py).
"""

from __future__ import annotations

import numpy as np

from ..gpu.targets import LDR_FORMAT
from .recipe import TONE_MAPPINGS, Recipe

#: The colour format of a recipe that did not choose one (Recipe.color_format).
DEFAULT_COLOR_FORMAT = Recipe.color_format


def renders_direct(recipe, stages, driver) -> bool:
    """Whether a frame goes straight into the 8-bit target: the recipe allows it (Recipe.direct, and the default
    colour format: a recipe choosing rgba32float chose it for the float colour it will read), no frame driver
    composes sub-frames (they average linear colour), and every stage says it works on a direct frame
    (Stage.direct: it reads no linear colour and draws its colour through the display transform)."""
    return (recipe.direct and recipe.color_format == DEFAULT_COLOR_FORMAT and driver is None
            and all(stage.direct for stage in stages))


def tone_constants(recipe) -> tuple:
    """display.wgsl's EXPOSURE and TONE_MAPPING override constants for the recipe (the present pass's too)."""
    return (("EXPOSURE", float(recipe.exposure)), ("TONE_MAPPING", TONE_MAPPINGS.index(recipe.tone_mapping)))


def display_constants(recipe, color_format) -> tuple:
    """The display.wgsl override constants of a pipeline drawing the frame's colour into `color_format`: the
    display transform for the 8-bit sRGB target of a direct frame, none (linear output) for a float target."""
    if color_format != LDR_FORMAT:
        return ()
    return (("DISPLAY_OUTPUT", 1),) + tone_constants(recipe)


def display_color(recipe, linear) -> np.ndarray:
    """display.wgsl's display_color on the CPU (float32, as the shader computes it): for a direct frame's clear
    colour, the background as the present pass would show it."""
    c = np.maximum(np.asarray(linear, np.float32) * np.float32(recipe.exposure), np.float32(0))
    if recipe.tone_mapping == "reinhard":
        c = c / (np.float32(1) + c)
    elif recipe.tone_mapping == "aces":
        c = (c * (np.float32(2.51) * c + np.float32(0.03))) / (c * (np.float32(2.43) * c + np.float32(0.59)) + np.float32(0.14))
    return np.clip(c, 0.0, 1.0).astype(np.float32)


def direct_vs_hdr(scene_name: str, width: int = 1024, height: int = 768, frames: int = 15, warmup: int = 3) -> dict:
    """A bench figure: the same plain Blinn-Phong frame of demo scene `scene_name` drawn direct and HDR + present
    (Recipe(direct=False)) on one Renderer, alternately (direct, HDR, HDR, direct, …), each read back as the 8-bit
    image.  value = the median over frame pairs of direct / HDR process CPU time (on a software rasteriser the
    GPU's work runs in this process, and the HDR frame's present pass runs at readback, outside its timestamps);
    the name carries wall, CPU and GPU-timestamp medians with their p25–p75."""
    from .comparison import interleaved_samples, quartiles
    from .recipe import Recipe
    from .registry import demo_scene

    scene = demo_scene(scene_name)
    samples, _ = interleaved_samples({"direct": scene, "hdr": scene}, {"direct": Recipe(), "hdr": Recipe(direct=False)},
                                     width, height, frames, warmup)
    direct, hdr = (np.asarray(samples[side])[:, :3] for side in ("direct", "hdr"))
    ratio = quartiles(list(direct[:, 1] / hdr[:, 1]))

    def spread(column):
        mid, lo, hi = quartiles(list(column))
        return f"{mid:.1f} ({lo:.1f}–{hi:.1f})"

    sides = "; ".join(f"{side} wall {spread(a[:, 0])}, CPU {spread(a[:, 1])}, GPU {spread(a[:, 2])} ms"
                      for side, a in (("direct", direct), ("HDR", hdr)))
    return {"name": f"core / direct 8-bit frame vs HDR + present, {scene_name} scene {width}x{height}, {frames} pairs "
                    f"interleaved ({sides}; HDR GPU excludes its present pass): CPU ratio, p25–p75 "
                    f"{ratio[1]:.3f}–{ratio[2]:.3f}",
            "value": float(ratio[0]), "unit": "× HDR + present"}
