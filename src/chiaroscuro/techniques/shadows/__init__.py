"""Shadows (TECHNIQUES.md §1–4): planar projected (stencil), shadow maps,
stencil shadow volumes (z-pass / z-fail), occlusion interval maps.

Each light may use its own technique (`Recipe(shadows=...)`); every technique
writes that light's layer of the frame's visibility masks, which the forward
shading pass multiplies into the light's contribution.
"""

from . import intervals  # noqa: E402,F401
from . import planar, shadow_map, scenes  # noqa: E402,F401
from . import volume  # noqa: E402,F401
