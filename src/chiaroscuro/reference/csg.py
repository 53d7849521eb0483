"""CSG oracle: the exact Boolean mesh (manifold3d) of the same tree, ray cast with embree.

Nothing here uses chiaroscuro's normalisation, sequences or GPU code: the
tree is walked directly (its primitives' meshes and transforms are plain
data), rays come from (eye, target, up, fov) by hand (oracles/raycast.py),
and silhouette bands come from ray casting every primitive on its own.

    ref = exact_depth(node, eye, target, fov, width, height, world=Z_UP)
    report = compare(frame.depth, ref)    # dict with the agreement figures
"""

from __future__ import annotations

import numpy as np
import manifold3d as m3d
import trimesh

from . import raycast as rc

UP = (0.0, 1.0, 0.0)


def _leaf_vertices(prim, world):
    m = world @ prim.transform
    return prim.mesh.vertices @ m[:3, :3].T + m[:3, 3]


def manifold_of(node, world=np.eye(4)):
    """The Boolean of a chiaroscuro CSG tree by manifold3d (union +, difference −, intersection ^)."""
    kind = type(node).__name__
    if kind == "Primitive":
        v = _leaf_vertices(node, world)
        return m3d.Manifold(m3d.Mesh(vert_properties=np.ascontiguousarray(v, np.float32),
                                     tri_verts=np.ascontiguousarray(node.mesh.faces, np.uint32)))
    parts = [manifold_of(c, world) for c in node.children]
    acc = parts[0]
    for p in parts[1:]:
        acc = acc + p if kind == "Union" else (acc ^ p if kind == "Intersection" else acc - p)
    return acc


def boolean_mesh(node, world=np.eye(4)) -> trimesh.Trimesh | None:
    out = manifold_of(node, world).to_mesh()
    if len(out.tri_verts) == 0:
        return None
    return trimesh.Trimesh(np.asarray(out.vert_properties, np.float64)[:, :3], np.asarray(out.tri_verts), process=False)


def _leaves(node):
    if type(node).__name__ == "Primitive":
        yield node
    else:
        for c in node.children:
            yield from _leaves(c)


def cast_depth(mesh, eye, target, fov, width, height, near=0.0):
    """View-axis depth of the first hit beyond `near` (inf on a miss) and the hit mask."""
    o, d, fwd = rc.perspective_rays(eye, target, UP, fov, width, height)
    if mesh is None:
        return np.full((height, width), np.inf)
    if near > 0:
        # Start the rays on the near plane, as the rasteriser clips there.
        t0 = near / (d @ fwd)
        o = o + t0[..., None] * d
        hit = rc.cast_meshes([(mesh, np.eye(4))], o, d)
        t = hit["t"] + t0
        o = o - t0[..., None] * d
    else:
        t = rc.cast_meshes([(mesh, np.eye(4))], o, d)["t"]
    return rc.view_depth(o, d, t, fwd, eye)


def primitive_band(node, eye, target, fov, width, height, world=np.eye(4), near=0.0):
    """Pixels within one pixel of any primitive's own silhouette."""
    band = np.zeros((height, width), bool)
    seen = set()
    for p in _leaves(node):
        if id(p) in seen:
            continue
        seen.add(id(p))
        m = trimesh.Trimesh(_leaf_vertices(p, world), p.mesh.faces, process=False)
        cov = np.isfinite(cast_depth(m, eye, target, fov, width, height, near))
        band |= rc.silhouette_band(cov, 1)
    return band


def exact_depth(node, eye, target, fov, width, height, world=np.eye(4), near=0.0):
    """(depth of the exact Boolean mesh, the one-pixel silhouette band of every primitive and of the result)."""
    mesh = boolean_mesh(node, world)
    depth = cast_depth(mesh, eye, target, fov, width, height, near)
    band = primitive_band(node, eye, target, fov, width, height, world, near) | rc.silhouette_band(np.isfinite(depth), 1)
    return depth, band


def compare(gpu_depth, ref_depth, band, rel_tol=1e-4):
    """Agreement outside the band: coverage equal and, where both cover, relative depth error < rel_tol."""
    keep = ~band
    cov_g, cov_r = np.isfinite(gpu_depth), np.isfinite(ref_depth)
    both = cov_g & cov_r
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = np.where(both, np.abs(gpu_depth - ref_depth) / np.where(both, ref_depth, 1.0), 0.0)
    good = (cov_g == cov_r) & (rel < rel_tol)
    n = int(keep.sum())
    return {
        "pixels": n,
        "agree": float(good[keep].sum() / max(n, 1)),
        "coverage_equal": float((cov_g == cov_r)[keep].sum() / max(n, 1)),
        "max_rel": float(rel[keep & both].max()) if (keep & both).any() else 0.0,
        "p999_rel": float(np.quantile(rel[keep & both], 0.999)) if (keep & both).any() else 0.0,
        "covered": int((keep & cov_r).sum()),
    }
