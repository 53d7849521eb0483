"""Pen-and-ink hatching (the lecture's NPR slides; Praun, Hoppe, Webb & Finkelstein 2001): the tone slot
"hatching" (hatching.wgsl) draws each fragment's finished colour as ink strokes of a tonal art map
(tonal_art_map.py), the two tones around its darkness blended.

`cs.Hatching(...)` is both a material's own tone (`Material(tone=cs.Hatching())`) and a frame-wide style
(`Recipe(cs.Hatching(space="screen"))`, `-t hatching` / `-t hatching-screen`: stage "hatching" fills the tone
slot of every material with the material's own Hatching, else the recipe's).  Being the composition's last
step it sees every light, shadow, ambient and environment term, so it composes with each of them; contours
(OVERLAY) and Sobel edges (POST) draw over it, as a pen drawing's outlines.

Strokes live in texture space (the mesh's uv × scale: they stick to the surface; the map's explicit mip
levels keep their width in pixels as the surface recedes) or in screen space (pixel / scale, one level: they
stay still while the object moves under them, the "shower door").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ...gpu.flags import SS, TU
from ...gpu.pipelines import sampler
from ...render.context import VISIBILITY, Stage
from ...render.recipe import Options, is_real
from ...render.shading import MaterialSlot, Slot, SlotFill, shaded_parts
from ...scene.material import Tone, _rgb
from .tonal_art_map import COARSEST, tonal_art_map

SPACES = ("texture", "screen")
#: Hatching.scale when none is given: half a map tile per unit of length on the surface, one texel per pixel on the screen.
DEFAULT_SCALE = {"texture": 0.5, "screen": 1.0}

#: The tone range of group 3: parameters, the two RGB textures of three tones each (the paper's packing), sampler.
HATCHING_SLOT = Slot("tone", "hatching", "techniques/npr/hatching.wgsl",
                     layout=((40, SS.FRAGMENT, "uniform", False), (41, SS.FRAGMENT, "texture", "float"),
                             (42, SS.FRAGMENT, "texture", "float"), (43, SS.FRAGMENT, "sampler", "filtering")))


def _whole(value) -> bool:
    """A whole number (Python's or numpy's), not a bool."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


@dataclass(frozen=True)
class Hatching(Options, Tone):
    """Pen-and-ink hatching of the shaded colour: ink coverage = 1 − luminance, through a tonal art map.

    `space`: "texture" (strokes on the surface, read at uv × the mesh's length per unit of uv (Mesh.uv_scale) ×
    `scale`: `scale` map tiles per unit of length in the mesh's own units, the same stroke density on every
    object, rounded to whole tiles per unit of uv so that wrapping uvs meet; the mesh needs uvs) or "screen" (fixed to the image: `scale` pixels per map texel); scale None: ½
    tiles per unit of length, or 1 pixel per texel.  `ink`, `paper`: the colours of full and no coverage.
    `stroke_width`: texels at every mip level (≈ pixels); `stroke_length`: the longest stroke, in map tiles;
    `size`: level 0's texels (a power of two, 32–1024); `seed`: where the strokes fall."""

    space: str = "texture"
    scale: float | None = None
    ink: tuple = (0.0, 0.0, 0.0)
    paper: tuple = (1.0, 1.0, 1.0)
    stroke_width: float = 1.0
    stroke_length: float = 0.3
    size: int = 256
    seed: int = 1

    slot_name = "hatching"

    def __post_init__(self):
        if self.scale is None:
            object.__setattr__(self, "scale", DEFAULT_SCALE.get(self.space, 1.0))
        for name in ("ink", "paper"):
            object.__setattr__(self, name, _rgb(getattr(self, name), f"Hatching.{name}"))
        super().__post_init__()
        object.__setattr__(self, "size", int(self.size))  # numpy integers are accepted, kept as Python ints
        object.__setattr__(self, "seed", int(self.seed))

    def check(self, name):
        if self.space not in SPACES:
            raise InputError(f"{name['space']} must be 'texture' (strokes on the surface) or 'screen', got {self.space!r}")
        if not is_real(self.scale) or not 1e-3 <= self.scale <= 1e4:
            raise InputError(f"{name['scale']} must be a number from 0.001 to 10000 (map tiles per unit of length, or "
                             f"pixels per map texel in screen space), got {self.scale!r}")
        if not is_real(self.stroke_width) or not 0.25 <= self.stroke_width <= 8:
            raise InputError(f"{name['stroke_width']} must be a number of texels from 0.25 to 8, got {self.stroke_width!r}")
        if not is_real(self.stroke_length) or not 0.02 <= self.stroke_length <= 0.5:
            raise InputError(f"{name['stroke_length']} must be a fraction of the map tile from 0.02 to 0.5, "
                             f"got {self.stroke_length!r}")
        if not (_whole(self.size) and 32 <= self.size <= 1024 and int(self.size) & (int(self.size) - 1) == 0):
            raise InputError(f"{name['size']} must be a power of two from 32 to 1024 texels, got {self.size!r}")
        if not (_whole(self.seed) and self.seed >= 0):
            raise InputError(f"{name['seed']} must be a whole number ≥ 0, got {self.seed!r}")

    def tonal_art_map(self):
        """This choice's tonal art map (baked once per parameters, tonal_art_map.py)."""
        return tonal_art_map(self.size, float(self.stroke_width), float(self.stroke_length), self.seed)

    @property
    def screen_level(self) -> int:
        """Screen space: the mip level whose texels are closest to one pixel (level 0 when texels are ≥ a pixel)."""
        levels = int(np.log2(self.size // COARSEST))
        return int(np.clip(np.round(-np.log2(self.scale)), 0, levels))


def _map_textures(gpu, tam):
    """The map's two rgba8unorm textures (tones 1–3, 4–6 in rgb) with every level uploaded as drawn (mip
    consistency is the map's own, not a box filter's), one pair per distinct map (cached per device)."""
    cache = gpu.cache("npr_tonal_art_maps")
    views = cache.get(id(tam))
    if views is None:
        views = []
        for tones in (slice(0, 3), slice(3, 6)):
            tex = gpu.device.create_texture(label="tonal art map", size=(tam.size, tam.size, 1), format="rgba8unorm",
                                            mip_level_count=len(tam.levels), usage=TU.TEXTURE_BINDING | TU.COPY_DST)
            for level, stack in enumerate(tam.levels):
                n = stack.shape[1]
                rgba = np.concatenate([np.moveaxis(stack[tones], 0, -1), np.full((n, n, 1), 255, np.uint8)], axis=-1)
                gpu.queue.write_texture({"texture": tex, "mip_level": level}, np.ascontiguousarray(rgba).tobytes(),
                                        {"bytes_per_row": 4 * n, "rows_per_image": n}, (n, n, 1))
            views.append(tex.create_view())
        views = cache[id(tam)] = (tam, tuple(views))  # the map is held, so its id is not reused
    return views[1]


def hatching_fill(ctx, obj, hatching: Hatching) -> SlotFill:
    """The tone slot filled with `hatching` for scene object `obj` (texture space needs its mesh's uvs)."""
    mesh = getattr(obj, "mesh", None)
    if hatching.space == "texture" and mesh is not None and not mesh.has_uvs:
        raise InputError(f"object {obj.name!r} has no texture coordinates, which texture-space hatching needs: give "
                         "its mesh uvs, or hatch in screen space (Hatching(space='screen'), -t hatching-screen)")
    gpu = ctx.gpu
    tam = hatching.tonal_art_map()
    light, dark = _map_textures(gpu, tam)
    params = np.array([*hatching.ink, 1.0, *hatching.paper, 1.0, *tam.darkness[:3], 0.0, *tam.darkness[3:], 0.0],
                      np.float32)
    uniform = gpu.uniform(params.tobytes(), label="hatching")
    repeat = sampler(gpu, mag_filter="linear", min_filter="linear", mipmap_filter="linear",
                     address_mode_u="repeat", address_mode_v="repeat")
    # Whole tiles per unit of uv: where a mesh's uvs wrap around (spheres, tori, cylinders) the strokes meet.
    tiles = [max(1.0, round(hatching.scale * length)) for length in (mesh.uv_scale if mesh is not None else (1.0, 1.0))]
    constants = (("HATCH_IN_SCREEN", int(hatching.space == "screen")), ("HATCH_SCALE", float(hatching.scale)),
                 ("HATCH_TILES_U", float(tiles[0])), ("HATCH_TILES_V", float(tiles[1])),
                 ("HATCH_SCREEN_LEVEL", float(hatching.screen_level)), ("HATCH_TEXELS", float(tam.size)))
    return SlotFill(HATCHING_SLOT, constants, ((40, uniform), (41, light), (42, dark), (43, repeat)),
                    key=(uniform["buffer"], light, dark))


#: A material's own Hatching (Material(tone=cs.Hatching(...))) is drawn with the hatching slot (the npr record).
HATCHING_MATERIAL_SLOT = MaterialSlot("tone", "hatching", hatching_fill)


def encode_hatching(ctx):
    """Stage "hatching": every material's tone becomes hatching (its own Hatching, else the recipe's)."""
    style = ctx.recipe.option(Hatching)

    def provider(index, obj):
        own = obj.material.tone
        return hatching_fill(ctx, obj, own if isinstance(own, Hatching) else style)

    ctx.note_inline_step("hatching")
    ctx.fill_slot("tone", provider, "hatching")


def hatching_stages(recipe, scene) -> list:
    if recipe.shading == "unlit" and (recipe.option(Hatching) is not None
                                      or any(isinstance(p.material.tone, Hatching) for p in shaded_parts(scene))):
        raise InputError("hatching draws the lit intensity as ink; unlit shading has none (drop shading='unlit' or the Hatching)")
    if recipe.option(Hatching) is None:
        return []
    return [Stage("hatching", VISIBILITY + 6, encode_hatching, direct=True, camera_only=True)]  # a slot fill, no pass
