"""Image-space CSG (TECHNIQUES.md §13): CSG trees drawn without computing the
Boolean mesh — Goldfeather's normal form, the Goldfeather and SCS
algorithms, OpenSCAD models.

    import chiaroscuro as cs
    part = cs.csg.box(2) - cs.csg.sphere(1.3)
    scene.add(part, material=cs.Material(diffuse=(0.9, 0.7, 0.2)))
    frame = cs.Renderer(512, 512).render(scene, camera, cs.Recipe(csg="scs"))

`Recipe(csg=...)` (or `Recipe(csg=Csg(algorithm=...))`): "goldfeather" (any closed primitives), "scs" (convex
primitives only) or "auto" (per product, the bounded plan with fewer draws;
Goldfeather where a primitive is not convex).  An SCS plan that hits a
planning cap warns with CsgPlanWarning and takes a longer, still exact sequence.

Shadows: with any `Recipe(shadows=...)` a CSG object casts the shadow of its
exact solid and receives shadows (planar and interval shadows fall on flat /
baked receivers only, so not on CSG objects).  That solid is the tree's
Boolean mesh (manifold3d, boolean.py), computed once per edit of the tree the
first time a shadow needs it; the camera view never computes it.
"""

from .tree import (  # noqa: F401
    CsgNode, Difference, Intersection, Primitive, Union, box, cylinder, difference, intersection, polyhedron, solid,
    sphere, union,
)
from .normalize import CsgNormalizationWarning, Normalized, Product, normalize  # noqa: F401
from . import sequences  # noqa: F401
from . import stage
from .scs import CsgPlanWarning  # noqa: F401
from .openscad import load_openscad, parse_csg  # noqa: F401
from . import scenes
from .options import OPTIONS, Csg  # noqa: F401
from ...render.registry import Technique

#: This folder's record (render/registry.py).
TECHNIQUE = Technique("csg", options=OPTIONS, stages=(stage.csg_stages,), cli_names=scenes.CLI_NAMES, cards=scenes.CARDS,
                      bench_rows=scenes.BENCH_ROWS, demos=scenes.DEMOS, debug_views=scenes.DEBUG_VIEWS)

__all__ = [
    "CsgNode", "Primitive", "Union", "Intersection", "Difference", "box", "sphere", "cylinder", "polyhedron", "solid",
    "union", "intersection", "difference", "normalize", "Normalized", "Product", "CsgNormalizationWarning",
    "CsgPlanWarning", "load_openscad", "parse_csg", "sequences", "Csg",
]
