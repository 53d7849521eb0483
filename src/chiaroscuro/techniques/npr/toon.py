"""Toon shading (the lecture's "cartoon-style" slide): Recipe(shading="toon").

The forward "scene" pass draws with toon.wgsl's fs_toon instead of Blinn-Phong (a ShadingVariant, as the
shadow-map lookups use): each light's N·L is quantised into `Recipe.toon_bands` flat bands,
q(t) = min(floor(t·B), B−1)/(B−1), plus a hard-edged highlight; light i × its visibility mask, so every
shadow technique still darkens it.  Shadow maps looked up inside the Blinn-Phong pass are instead
written to their visibility masks first (their on-demand lookup pass) and multiplied in.
"""

from __future__ import annotations

import numpy as np
import wgpu

from ...render.context import VISIBILITY, ShadingVariant, Stage

SHADER = "techniques/npr/toon.wgsl"
TOON_LAYOUT = ((0, wgpu.ShaderStage.FRAGMENT, "uniform", False),)
#: The highlight is drawn where (N·H)^shininess exceeds this.
HIGHLIGHT = 0.5


def toon_band(t, bands: int):
    """numpy twin of toon.wgsl's toon_band: the band of max(N·L, 0) in [0, 1]."""
    t = np.maximum(np.asarray(t, np.float64), 0.0)
    return np.minimum(np.floor(t * bands), bands - 1) / (bands - 1)


def _group(gpu, bands: int):
    cache = gpu.cache("npr_toon")
    group = cache.get(bands)
    if group is None:
        from ...gpu.pipelines import bind_group_layout

        buffer = gpu.device.create_buffer_with_data(
            data=np.array([bands, HIGHLIGHT, 0, 0], np.float32).tobytes(), usage=wgpu.BufferUsage.UNIFORM)
        group = cache[bands] = gpu.device.create_bind_group(
            layout=bind_group_layout(gpu, TOON_LAYOUT), entries=[{"binding": 0, "resource": {"buffer": buffer}}])
    return group


def encode_toon(ctx):
    """After the visibility stages: make the shading pass toon-shaded."""
    if ctx.shading_variant is not None and ctx.shading_variant.lights:
        ctx.note_inline_step("toon: shadow-map lookups into the masks")
    ctx.take_over_shading(ShadingVariant(0, SHADER, "fs_toon", (), (TOON_LAYOUT, _group(ctx.gpu, ctx.recipe.toon_bands))), "toon shading")


def toon_stages(recipe, scene) -> list:
    if recipe.shading != "toon":
        return []
    return [Stage("toon", VISIBILITY + 5, encode_toon)]
