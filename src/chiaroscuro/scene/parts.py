"""The rows of the forward fragment's per-object tables (the environment's EnvObject records, the baked
ambient occlusion's records): ObjectData.ids.y names a draw's row.  Plain scene data, so the bakes (below the
render layer) and the slots read the same list."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class ShadedPart:
    """One row of the slots' per-object tables (the environment's EnvObject records, the baked ambient
    occlusion's first records), the row ObjectData.ids.y names: a scene object (row = its index), or after
    all of them each primitive a CSG object's shading pass draws (techniques/csg), in its record order."""

    index: int  # the scene object (a CSG primitive's: its CSG object)
    name: str
    material: object
    mesh: object  # the mesh drawn (its render vertices are the ones baked)
    transform: np.ndarray  # model -> world
    #: False for a CSG object's own row: its stand-in mesh is never drawn (its primitives are).
    drawn: bool = True
    #: Both sides may face the camera (a subtracted primitive shows its inside, so every CSG primitive).
    two_sided: bool = False


def shaded_parts(scene) -> list:
    """Every row of the slots' per-object tables: the scene's objects, then the CSG primitives."""
    parts = [ShadedPart(i, o.name, o.material, o.mesh, o.transform, getattr(o, "csg", None) is None)
             for i, o in enumerate(scene.objects)]
    for i, o in enumerate(scene.objects):
        node = getattr(o, "csg", None)  # duck-typed: the scene does not import the techniques
        if node is not None:
            parts += [ShadedPart(i, f"{o.name} primitive {k}", material or o.material, mesh, o.transform @ transform,
                                 True, True) for k, (mesh, transform, material) in enumerate(node.shaded_parts())]
    return parts
