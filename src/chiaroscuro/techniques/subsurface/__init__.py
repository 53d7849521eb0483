"""Subsurface scattering (the lecture's subsurface slides; Green, GPU Gems 1 ch. 16; d'Eon & Luebke, GPU Gems
3 ch. 14; TECHNIQUES.md §6): light that enters a translucent solid and leaves it elsewhere.

- Wrap lighting, the BRDF slot "wrap" (wrap.py): Diff = max(0, (N·L + w)/(1 + w)) and the tinted transition
  around the terminator.  `cs.Wrap(...)`: a material's own BRDF, or a frame-wide style (`-t wrap`,
  `-t tinted-wrap`).
- Depth-map absorption, the subsurface slot "absorption" (absorption.py): the solid's thickness towards each
  light from a light-space depth map (the shadow-map pass), Scatter = C_light · exp(−σ · thickness).
  `cs.Absorption(...)`: a material's own, or frame-wide (`-t absorption`).
- Texture-space diffusion, the subsurface slot "texture-space-diffusion" (diffusion.py): irradiance rendered
  into the object's uv layout, blurred by a sum of Gaussians, read back by uv.
  `cs.TextureSpaceDiffusion(...)`: a material's own, or frame-wide (`-t diffusion`).

Each part is its own module holding its PART (the pieces of this folder's record it brings); TECHNIQUE is
their union (render/registry.py).
"""

from ...render.registry import Technique
from . import absorption, diffusion, scenes, wrap
from .absorption import Absorption  # noqa: F401
from .diffusion import TextureSpaceDiffusion  # noqa: F401
from .wrap import Wrap  # noqa: F401

PARTS = (wrap.PART, absorption.PART, diffusion.PART, scenes.PART)
_LISTS = ("options", "stages", "slots", "cards", "bench_rows", "bench_figures", "demos")
_MAPS = ("cli_names", "debug_views")


def _union(parts) -> dict:
    merged = {k: () for k in _LISTS} | {k: {} for k in _MAPS}
    for part in parts:
        for k, v in part.items():
            if k in _MAPS:
                clash = set(merged[k]) & set(v)
                if clash:
                    raise ValueError(f"subsurface parts both define the {k} {sorted(clash)}")
                merged[k] = {**merged[k], **v}
            else:
                merged[k] = merged[k] + tuple(v)
    return merged


TECHNIQUE = Technique("subsurface", **_union(PARTS))
