"""Spatially varying Lafortune BRDFs (McAllister, "Spatial BRDFs", GPU Gems 1 ch. 18; the lecture's
implementation slide): the lobes' maps (scene/lobe_maps.py) as the Lafortune slot's texture arrays.

    binding 12  albedo layers, rgba8unorm-srgb: layer j = lobe j's albedo_texture (sRGB, decoded by the
                format), white where lobe j has none (its uniform ρs alone)
    binding 13  parameter layers, rgba16float: layer j = lobe j's parameter_texture (Ct, Cn, Cb, n), or a
                constant layer of its uniform (grey) values where it has none

Filled through lafortune.OPTIONAL_PARTS at import; each returns None for a BRDF without maps of its kind
(the slot then leaves that texture out).  One layered texture per distinct set of sources (the lobes' read-only
arrays by identity, constant layers by value), cached per device: materials sharing maps share the upload.
Both are single-level and bilinearly filtered (why: scene/lobe_maps.py); the slot samples them with implicit
derivatives inside non-uniform control flow, which is harmless with one level (give them mips and it must
switch to textureSampleLevel).  A constant layer has the maps' size (an array's layers share one).
"""

from __future__ import annotations

import numpy as np

from ...gpu.cache import by_identity
from ...scene.lafortune import Lafortune
from ...scene.lobe_maps import constant_layer
from . import lafortune

#: Texture formats: sRGB albedo as the Material's own textures; half floats for (C, n) (signed, n up to 10⁴).
ALBEDO_FORMAT = "rgba8unorm-srgb"
PARAMETER_FORMAT = "rgba16float"
WHITE = (255, 255, 255, 255)


def _layers(gpu, brdf: Lafortune, field: str, fmt: str, constant, texels):
    """The 2-D-array view of the lobes' `field` maps (None when no lobe has one): `constant(lobe)` is the
    hashable value of a lobe without a map, `texels(sources, h, w)` the L×H×W×4 array uploaded on a miss."""
    maps = [getattr(lobe, field) for lobe in brdf.lobes]
    shapes = [m.shape[:2] for m in maps if m is not None]
    if not shapes:
        return None
    sources = tuple(m if m is not None else constant(lobe) for m, lobe in zip(maps, brdf.lobes))
    h, w = shapes[0]
    return by_identity(gpu.cache("lobe_maps"), sources, (field, h, w),
                       lambda: gpu.texture_layers(texels(sources, h, w), fmt, "2d-array", f"lafortune {field}"))


def _stack(sources, h, w, dtype):
    """Maps as they are, constants spread over h × w."""
    return np.stack([s if isinstance(s, np.ndarray) else np.broadcast_to(np.asarray(s), (h, w, 4)) for s in sources]).astype(dtype)


def albedo_layers(gpu, brdf: Lafortune):
    return _layers(gpu, brdf, "albedo_texture", ALBEDO_FORMAT, lambda lobe: WHITE,
                   lambda sources, h, w: _stack(sources, h, w, np.uint8))


def parameter_layers(gpu, brdf: Lafortune):
    return _layers(gpu, brdf, "parameter_texture", PARAMETER_FORMAT, constant_layer,
                   lambda sources, h, w: _stack(sources, h, w, np.float16))


lafortune.OPTIONAL_PARTS["albedo"] = albedo_layers
lafortune.OPTIONAL_PARTS["parameters"] = parameter_layers
