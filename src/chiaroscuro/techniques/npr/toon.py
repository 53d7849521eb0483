"""Toon shading (the lecture's "cartoon-style" slide): the BRDF slot "toon" (toon.wgsl).

A material chooses it itself (`Material(brdf=cs.Toon(bands=4))`, or a ramp of its own), or a frame-wide style
chooses it for every material (`Recipe(shading="toon")`, `-t toon`: stage "toon" fills the BRDF slot with
each material's own Toon, else `Toon(bands=Recipe.toon_bands)`).  Being a BRDF, it composes with every other
slot: shadows multiply each light in, ambient occlusion scales the ambient term, environment reflection and
refraction are added (render/forward.wgsl's composition).  The ramp is a 1-D rgba16float texture read with
nearest filtering; the specular is ks where (N·H)^shininess exceeds the highlight threshold.
"""

from __future__ import annotations

import functools

import numpy as np

from ...gpu.flags import SS, TU
from ...gpu.pipelines import sampler
from ...render.context import VISIBILITY, Stage
from ...render.shading import MaterialSlot, Slot, SlotFill
from ...scene.material import Toon

#: Fragment-stage bindings of the ramp texture and its sampler (the BRDF range of group 3).
TOON_SLOT = Slot("brdf", "toon", "techniques/npr/toon.wgsl",
                 layout=((8, SS.FRAGMENT, "texture", "float"), (9, SS.FRAGMENT, "sampler", "filtering")))


def _ramp_view(gpu, toon: Toon):
    """The ramp as a 1-row rgba16float texture, one per distinct ramp (cached per device)."""
    cache = gpu.cache("npr_toon_ramps")
    key = toon.ramp.tobytes()
    view = cache.get(key)
    if view is None:
        n = len(toon.ramp)
        texels = np.concatenate([toon.ramp, np.ones((n, 1), np.float32)], axis=1).astype(np.float16)
        tex = gpu.device.create_texture(label="toon ramp", size=(n, 1, 1), format="rgba16float",
                                        usage=TU.TEXTURE_BINDING | TU.COPY_DST)
        gpu.queue.write_texture({"texture": tex}, texels.tobytes(), {"bytes_per_row": 8 * n, "rows_per_image": 1}, (n, 1, 1))
        view = cache[key] = tex.create_view()
    return view


def toon_fill(gpu, toon: Toon) -> SlotFill:
    """The BRDF slot filled with `toon`: its ramp (nearest filtering, as the lecture says) and threshold."""
    nearest = sampler(gpu, mag_filter="nearest", min_filter="nearest", address_mode_u="clamp-to-edge")
    view = _ramp_view(gpu, toon)
    return SlotFill(TOON_SLOT, (("TOON_HIGHLIGHT", toon.highlight),), ((8, view), (9, nearest)), key=view)


#: A material's own Toon (Material(brdf=cs.Toon(...))) is drawn with the toon slot (listed in the npr record).
TOON_MATERIAL_SLOT = MaterialSlot("brdf", "toon", lambda ctx, obj, toon: toon_fill(ctx.gpu, toon))


@functools.lru_cache(maxsize=16)
def frame_style(bands: int) -> Toon:
    """The frame-wide style's Toon for `bands` (made once, not per frame)."""
    return Toon(bands=bands)


def encode_toon(ctx):
    """Stage "toon": every material's BRDF becomes toon (its own Toon, else the recipe's bands)."""
    style = frame_style(ctx.recipe.toon_bands)

    def provider(index, obj):
        brdf = obj.material.brdf
        return toon_fill(ctx.gpu, brdf if isinstance(brdf, Toon) else style)

    ctx.note_inline_step("toon")
    ctx.fill_slot("brdf", provider, "toon shading")


def toon_stages(recipe, scene) -> list:
    if recipe.shading != "toon":
        return []
    return [Stage("toon", VISIBILITY + 5, encode_toon, direct=True, camera_only=True)]  # a slot fill, no pass
