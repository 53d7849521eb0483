"""Wrap lighting (the lecture's "wrap lighting" slides; Green, GPU Gems 1 ch. 16.2): the BRDF slot "wrap"
(wrap.wgsl).

The diffuse cosine is wrapped past the terminator, d = max(0, N·L + w)/(1 + w), so light reaches the side
turned away from it as if it had scattered through the solid; the tinted wrap adds scatter_color around the
wrapped terminator, s = smoothstep(0, sw, d)·(1 − smoothstep(sw, 2sw, d)) (the chapter's listing).  The
specular is the material's Blinn-Phong lobe (render/shaders/lighting.wgsl), lit only where N·L > 0.

`cs.Wrap(...)` is both a material's own BRDF (`Material(brdf=cs.Wrap(wrap=0.4))`) and a frame-wide style
(`Recipe(cs.Wrap())`, `-t wrap`, `-t tinted-wrap`): stage "wrap" fills the BRDF slot of every material with
the material's own Wrap, else the recipe's.  As the frame-wide toon style does, it replaces every other BRDF
for that frame (a material's own Toon or Lafortune is drawn wrapped too): the style is a look chosen for
the whole image.  Being a BRDF it composes with every other slot: shadows multiply each light in, ambient
occlusion scales the ambient term, the environment is added through phong_environment.wgsl, a subsurface
slot adds its own light.  Under a shadow map the band past the terminator lies behind the object's own lit
side as the light sees it, so it is self-shadowed, the map's texels showing along the terminator: wrapped
objects read best under a light without a shadow map.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ...reference import checks
from ...render.comparison import interleaved_medians
from ...render.context import VISIBILITY, Stage
from ...render.recipe import Options, recipe_from_techniques
from ...render.registry import Card, demo_scene
from ...render.shading import MaterialSlot, Slot, SlotFill
from ...scene.material import Brdf, _rgb

#: The wrap BRDF binds nothing: its parameters are per-pipeline override constants (wrap.wgsl).
WRAP_SLOT = Slot("brdf", "wrap", "techniques/subsurface/wrap.wgsl")

#: Green's skin tint (GPU Gems 1 ch. 16.2): a little red around the terminator, the tinted wrap's colour.
SKIN_SCATTER = (0.15, 0.0, 0.0)


def _finite(value) -> bool:
    """A finite real number (Python's or numpy's), not a bool."""
    return (isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
            and bool(np.isfinite(value)))


@dataclass(frozen=True)
class Wrap(Options, Brdf):
    """Wrap lighting: diffuse = kd · max(0, N·L + wrap)/(1 + wrap), plus scatter_color · s(d) around the terminator.

    `wrap` w: how far past the terminator the light reaches, 0 (Lambert) to 1 (to the far pole);
    `scatter_width` sw: the tint's width in the wrapped diffuse d, s = smoothstep(0, sw, d)·(1 − smoothstep(sw, 2sw, d))
    peaking at d = sw (0 < sw ≤ 1); `scatter_color`: the tint per unit radiance ((0, 0, 0): the plain light wrap,
    (0.15, 0, 0): Green's skin); `normalised`: divide by (1 + w)² instead, so the wrapped lobe's integral over
    the sphere stays π (Lambert's energy) however wide it wraps."""

    wrap: float = 0.2
    scatter_width: float = 0.3
    scatter_color: tuple = (0.0, 0.0, 0.0)
    normalised: bool = False

    slot_name = "wrap"

    def __post_init__(self):
        object.__setattr__(self, "scatter_color", _rgb(self.scatter_color, "Wrap.scatter_color"))
        super().__post_init__()
        object.__setattr__(self, "wrap", float(self.wrap))  # numpy numbers accepted, kept as Python floats
        object.__setattr__(self, "scatter_width", float(self.scatter_width))
        object.__setattr__(self, "normalised", bool(self.normalised))

    def check(self, name):
        if not (_finite(self.wrap) and 0.0 <= self.wrap <= 1.0):
            raise InputError(f"{name['wrap']} must be a number from 0 (Lambert) to 1 (light reaches the far pole), "
                             f"got {self.wrap!r}")
        if not (_finite(self.scatter_width) and 0.0 < self.scatter_width <= 1.0):
            raise InputError(f"{name['scatter_width']} must be a number above 0 and at most 1 (the tint's width in "
                             f"the wrapped diffuse, which runs from 0 to 1), got {self.scatter_width!r}")
        if not isinstance(self.normalised, (bool, np.bool_)):
            raise InputError(f"{name['normalised']} must be True (keep Lambert's energy) or False, got {self.normalised!r}")


@functools.lru_cache(maxsize=64)
def wrap_fill(wrap: Wrap) -> SlotFill:
    """The BRDF slot filled with `wrap`: its four parameters as the pipeline's override constants (one fill per
    distinct Wrap, so frames reuse their pipelines and bundles)."""
    r, g, b = wrap.scatter_color
    constants = (("WRAP_W", wrap.wrap), ("WRAP_SCATTER_WIDTH", wrap.scatter_width), ("WRAP_SCATTER_R", r),
                 ("WRAP_SCATTER_G", g), ("WRAP_SCATTER_B", b), ("WRAP_NORMALISED", int(wrap.normalised)))
    return SlotFill(WRAP_SLOT, constants)


#: A material's own Wrap (Material(brdf=cs.Wrap(...))) is drawn with the wrap slot (listed in PART's slots).
WRAP_MATERIAL_SLOT = MaterialSlot("brdf", "wrap", lambda ctx, obj, wrap: wrap_fill(wrap))


def encode_wrap(ctx):
    """Stage "wrap": every material's BRDF becomes wrap lighting (its own Wrap, else the recipe's)."""
    style = ctx.recipe.option(Wrap)

    def provider(index, obj):
        own = obj.material.brdf
        return wrap_fill(own if isinstance(own, Wrap) else style)

    ctx.note_inline_step("wrap")
    ctx.fill_slot("brdf", provider, "wrap lighting")


def wrap_stages(recipe, scene) -> list:
    if recipe.option(Wrap) is None:
        return []
    if recipe.shading != "blinn-phong":
        raise InputError(f"frame-wide wrap lighting replaces the BRDF of {recipe.shading!r} shading; drop one of the two "
                         "(a material may still choose its own: Material(brdf=cs.Wrap()))")
    return [Stage("wrap", VISIBILITY + 5, encode_wrap, direct=True, camera_only=True)]  # a slot fill, no pass


#: The cards' scene (techniques/subsurface/scenes.py), also the bench rows' and figure's.
CARD_SCENE = "translucent-opaque"

#: The check of the three cards: numpy wrap lighting (or Blinn-Phong) at embree hits (reference/checks.py).
_CARDS = (
    Card("wrap-regular", "Subsurface: regular lighting", CARD_SCENE, ("blinn-phong",),
         "Wax, marble and jade lit from behind with plain Blinn-Phong: black past the terminator, the baseline of "
         "the wrap cards.", check=checks.BLINN_PHONG),
    Card("wrap-light", "Subsurface: light wrap", CARD_SCENE, ("wrap",),
         "The same objects with wrap lighting, max(0, N·L + 0.2)/1.2: the light reaches past the terminator, "
         "softening it as light scattered through the solid would.", check=checks.WRAP),
    Card("wrap-tinted", "Subsurface: tinted wrap", CARD_SCENE, ("tinted-wrap",),
         "Wrap lighting with Green's skin tint: (0.15, 0, 0) added around the wrapped terminator, "
         "smoothstep(0, 0.3, d)·(1 − smoothstep(0.3, 0.6, d)).", check=checks.WRAP),
)

def interleaved_cost(width: int = 1024, height: int = 768, frames: int = 20, warmup: int = 3) -> dict:
    """A bench figure: -t wrap and -t tinted-wrap against Blinn-Phong on the cards' scene, frames interleaved;
    value = the tinted wrap's median GPU ms ratio (wall ms where the device has no timestamps)."""
    rows = {card.techniques[0]: card.techniques for card in _CARDS}
    med, timestamps = interleaved_medians({name: demo_scene(CARD_SCENE) for name in rows},
                                          {name: recipe_from_techniques(t) for name, t in rows.items()},
                                          width, height, frames, warmup)
    column = 2 if timestamps else 0
    base = med["blinn-phong"][column]
    ratio = {name: m[column] / base if base > 0 else float("nan") for name, m in med.items()}
    unit = "GPU" if column == 2 else "wall"
    return {"name": f"subsurface / wrap and tinted wrap vs Blinn-Phong ({CARD_SCENE}, {width}x{height}, {frames} frames "
                    f"interleaved): {unit} ratio {ratio['wrap']:.3f} and {ratio['tinted-wrap']:.3f} ({unit} "
                    f"{med['wrap'][column]:.1f}, {med['tinted-wrap'][column]:.1f} vs {base:.1f} ms)",
            "value": ratio["tinted-wrap"], "unit": "× Blinn-Phong"}


PART = {
    "options": (Wrap,),
    "stages": (wrap_stages,),
    "slots": (WRAP_SLOT, WRAP_MATERIAL_SLOT),
    "cli_names": {
        "wrap": ("wrap lighting: max(0, N·L + 0.2)/1.2, light reaching past the terminator (every material's BRDF)",
                 {"options": (Wrap(),)}),
        "tinted-wrap": ("tinted wrap lighting: wrap lighting plus Green's skin tint (0.15, 0, 0) around the terminator",
                        {"options": (Wrap(scatter_color=SKIN_SCATTER),)}),
    },
    "cards": _CARDS,
    "bench_rows": tuple((CARD_SCENE, card.techniques) for card in _CARDS),
    "bench_figures": (interleaved_cost,),
}
