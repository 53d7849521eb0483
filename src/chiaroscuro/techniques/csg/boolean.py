"""The exact Boolean mesh of a CSG tree (manifold3d), for the few places that need the solid itself.

Image-space CSG never computes it for the camera: the camera view is drawn from the primitives
(Goldfeather, SCS).  Three things do need the solid as triangles:

- normalisation's fallback (`normalize`): a subtree whose normal form is too large is drawn from
  its Boolean mesh as one primitive;
- shadows: a CSG object casts (and, for shadow volumes, receives) the shadow of its exact solid,
  not of its stand-in box — every shadow technique and the occlusion-interval bake draw or ray cast
  `render.scene_gpu.caster_mesh(obj)`, which is this mesh for a CSG object;
- contours: Recipe(contours=True) draws a CSG object's silhouette from this mesh's edges
  (techniques/npr/contours.py).

The trade-off: shadow casting of a CSG object costs one Boolean per edit of its tree (milliseconds
for the demo models; seconds for trees of thousands of primitives), computed lazily the first time a
shadow technique or the bake asks for it and cached on the tree node.  Trees are immutable, so an
edit is a new node and the cache cannot go stale; the mesh is in the tree's own coordinates, so the
object's transform (applied at draw time like any object's) never invalidates it.  Frames without
shadows or contours never compute it.
"""

from __future__ import annotations

import numpy as np

from ...errors import InputError
from ...scene.mesh import Mesh
from .tree import CsgNode, Intersection, Primitive, Union

__all__ = ["manifold_of", "exact_mesh"]


def manifold_of(node: CsgNode):
    """The manifold3d Manifold of a tree: union +, intersection ^, difference − (primitives as placed).

    Every failure of manifold3d (3.x: an error status; 4.x: ManifoldError) is an InputError naming the
    primitive, or the tree when a Boolean itself fails.
    """
    import manifold3d as m3d

    return _checked(m3d, lambda: _combined(m3d, node),
                    lambda status: f"manifold3d cannot compute the Boolean of {node.label} ({status}), so its exact "
                                   f"mesh (for shadows) cannot be computed; simplify the tree or drop the shadows of "
                                   f"its light")


def _combined(m3d, node: CsgNode):
    """The tree's Manifold, primitives checked one by one (to name the bad one); Booleans left lazy."""
    if isinstance(node, Primitive):
        v = node.mesh.vertices @ node.transform[:3, :3].T + node.transform[:3, 3]
        with np.errstate(over="ignore"):  # beyond float32's range: reported by manifold3d as NonFiniteVertex
            v = np.ascontiguousarray(v, np.float32)
        faces = np.ascontiguousarray(node.mesh.faces, np.uint32)
        return _checked(m3d, lambda: m3d.Manifold(m3d.Mesh(vert_properties=v, tri_verts=faces)),
                        lambda status: f"manifold3d cannot use {node.label} as a solid ({status}), so its exact "
                                       f"Boolean mesh (for shadows) cannot be computed; keep the model's coordinates "
                                       f"within float32 range and its vertices distinct in float32, or drop the "
                                       f"shadows of its light")
    parts = [_combined(m3d, c) for c in node.children]
    acc = parts[0]
    for p in parts[1:]:
        acc = acc + p if isinstance(node, Union) else (acc ^ p if isinstance(node, Intersection) else acc - p)
    return acc


def _checked(m3d, make, sentence):
    """make()'s Manifold, or InputError(sentence(name of the error)) when manifold3d could not make it.

    manifold3d 3.x returns a Manifold whose status() names the error (unchecked, it would count as
    empty: no shadow at all); 4.x raises ManifoldError with that status as `code`.
    """
    raised = (m3d.ManifoldError,) if hasattr(m3d, "ManifoldError") else ()
    try:
        solid = make()
        status = solid.status()
    except raised as error:
        status = error.code
    if status != m3d.Error.NoError:
        raise InputError(sentence(status.name))
    return solid


def exact_mesh(node: CsgNode) -> Mesh | None:
    """The tree's Boolean solid as a closed Mesh in the tree's coordinates (None when it is empty);
    computed once per node and kept on it."""
    cached = node.__dict__.get("_exact_mesh")
    if cached is None:
        out = manifold_of(node).to_mesh()
        mesh = None
        if len(out.tri_verts):
            mesh = Mesh(np.asarray(out.vert_properties)[:, :3], np.asarray(out.tri_verts), crease_angle=30.0,
                        name=f"boolean of {node.label}")
        cached = node.__dict__["_exact_mesh"] = (mesh,)
    return cached[0]
