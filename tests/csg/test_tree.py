"""CSG trees and Goldfeather's normal form: operators, convexity, pruning, the bounded term count, bad input."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.errors import InputError


T = cs.math3d.translate


def _products(node):
    nf = cs.csg.normalize(node)
    names = [p.name for p in nf.primitives]
    return {(frozenset(names[i] for i in p.intersected), frozenset(names[i] for i in p.subtracted)) for p in nf.products}


def _named(name, p):
    p.name = name
    return p


def _point_in(node, x) -> bool:
    """Membership by the tree itself (convex primitives: inside every face plane) — the oracle for the normal form."""
    kind = type(node).__name__
    if kind == "Primitive":
        inv = np.linalg.inv(node.transform)
        q = inv[:3, :3] @ x + inv[:3, 3]
        m = node.mesh
        return bool(np.all(np.einsum("ij,ij->i", m.face_normals, q - m.vertices[m.faces[:, 0]]) <= 0))
    vals = [_point_in(c, x) for c in node.children]
    if kind == "Union":
        return any(vals)
    if kind == "Intersection":
        return all(vals)
    return vals[0] and not any(vals[1:])


def _point_in_products(nf, x) -> bool:
    inside = [_point_in(p, x) for p in nf.primitives]
    return any(all(inside[i] for i in p.intersected) and not any(inside[j] for j in p.subtracted) for p in nf.products)


def test_operators_build_n_ary_nodes():
    a, b, c = cs.csg.box(1), cs.csg.sphere(0.6), cs.csg.cylinder(2, 0.3)
    u = a | b | c
    assert type(u).__name__ == "Union" and len(u.children) == 3
    d = a - b - c
    assert type(d).__name__ == "Difference" and d.children == (a, b, c)
    assert len((a & b & c).children) == 3
    assert (a | b).primitives == (a, b) and (a - a).primitives == (a,)
    moved = d.transformed(T((1, 2, 3)))
    assert np.allclose(moved.primitives[0].transform[:3, 3], (1, 2, 3)) and np.allclose(a.transform, np.eye(4))


def test_goldfeather_rules_on_point_samples():
    """The normal form contains exactly the points of the tree (random points, several rule shapes)."""
    rng = np.random.default_rng(7)
    a = _named("a", cs.csg.box(1.2))
    b = _named("b", cs.csg.sphere(0.8, 16).transformed(T((0.4, 0, 0))))
    c = _named("c", cs.csg.cylinder(2, 0.4, segments=12).transformed(T((0, 0.3, 0))))
    d = _named("d", cs.csg.box(0.7).transformed(T((-0.3, 0.2, 0.3))))
    trees = [a - (b | c), a & (b | c), a - (b & c), a - (b - c), (a - b) & c, (a | b) - c, (a | b) & (c - d),
             (a - b) - (c - d), ((a & b) | (c - d)) - (a & d)]
    pts = rng.uniform(-1.1, 1.1, (1500, 3))
    for tree in trees:
        nf = cs.csg.normalize(tree)
        wrong = sum(_point_in(tree, x) != _point_in_products(nf, x) for x in pts)
        assert wrong == 0, (tree, wrong)


def test_normal_forms_match_goldfeathers_rules():
    a, b, c = (_named(n, cs.csg.box(1.0)) for n in "abc")
    assert _products(a - (b | c)) == {(frozenset("a"), frozenset("bc"))}  # X − (Y ∪ Z) → (X − Y) − Z
    assert _products(a & (b | c)) == {(frozenset("ab"), frozenset()), (frozenset("ac"), frozenset())}
    assert _products(a - (b & c)) == {(frozenset("a"), frozenset("b")), (frozenset("a"), frozenset("c"))}
    assert _products(a - (b - c)) == {(frozenset("a"), frozenset("b")), (frozenset("ac"), frozenset())}
    assert _products(a - a) == set()  # x ∧ ¬x


def test_pruning_by_boxes():
    a = _named("a", cs.csg.box(1.0))
    far = _named("far", cs.csg.sphere(0.3).transformed(T((5, 0, 0))))
    near = _named("near", cs.csg.sphere(0.3).transformed(T((0.5, 0, 0))))
    assert _products(a - far - near) == {(frozenset("a"), frozenset(["near"]))}  # a subtracted solid elsewhere is dropped
    assert _products(a & far) == set()  # disjoint boxes: an empty product
    assert _products((a & far) | near) == {(frozenset(["near"]), frozenset())}


def test_normalisation_is_bounded_with_a_warning_naming_the_subtree():
    """A − ∪(Bᵢ ∩ Cᵢ) doubles its products with every term: past the limit the subtree becomes its Boolean mesh."""
    a = cs.csg.box(2.0)
    terms = [cs.csg.box(1.9).transformed(T((0.01 * i, 0, 0))) & cs.csg.box(1.9).transformed(T((0, 0.01 * i, 0)))
             for i in range(9)]
    stress = cs.csg.Difference(a, *terms, name="stress test")
    with pytest.warns(cs.csg.CsgNormalizationWarning, match=r"difference 'stress test'.*more than 64 products.*manifold3d"):
        nf = cs.csg.normalize(stress, limit=64)
    assert len(nf.products) <= 64 and nf.replaced == ("difference 'stress test'",)
    pts = np.random.default_rng(3).uniform(-1.05, 1.05, (600, 3))
    full = cs.csg.normalize(stress, limit=4096)  # 2^9 = 512 products fit here
    assert len(full.products) == 512
    # The replacement is the exact Boolean: the same points inside (manifold's mesh, tested by winding).
    import trimesh

    mesh = nf.primitives[0].mesh
    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    inside = tm.contains(pts)
    assert np.mean(inside == np.array([_point_in_products(full, x) for x in pts])) > 0.995


def test_convexity_is_computed():
    assert cs.csg.sphere(1.0).convex and cs.csg.sphere(1.0).convexity == 1
    torus = cs.csg.solid(cs.Mesh.torus(0.7, 0.28, 48, 24))
    assert not torus.convex and torus.convexity == 2
    # A declared value only raises it (OpenSCAD's `convexity` set too low does not lose layers).
    poly = cs.csg.polyhedron([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], convexity=3)
    assert poly.convex and poly.convexity == 3
    two_boxes = cs.csg.solid(cs.Mesh(np.concatenate([cs.Mesh.box().vertices, cs.Mesh.box().vertices + (2, 0, 0)]),
                                     np.concatenate([cs.Mesh.box().faces, cs.Mesh.box().faces + 8])))
    assert not two_boxes.convex and two_boxes.convexity == 2


def test_polyhedron_either_winding():
    pts = [[10, 0, 0], [0, 10, 0], [-10, 0, 0], [0, -10, 0], [0, 0, 10]]
    faces = [[0, 1, 2, 3], [4, 1, 0], [4, 2, 1], [4, 3, 2], [4, 0, 3]]  # OpenSCAD's example011 (clockwise)
    p = cs.csg.polyhedron(pts, faces)
    q = cs.csg.polyhedron(pts, [f[::-1] for f in faces])
    assert p.mesh.volume > 0 and q.mesh.volume > 0 and np.isclose(p.mesh.volume, 2000 / 3)


def test_scene_add_and_bounds():
    scene = cs.Scene()
    node = cs.csg.box(2.0) - cs.csg.sphere(1.2)
    obj = scene.add(node, material=cs.Material(diffuse=(1, 0, 0)), transform=T((1, 0, 0)))
    assert obj.csg is node and scene.triangle_count == node.triangle_count
    assert np.allclose(scene.bounds(), [[0, -1, -1], [2, 1, 1]])
    with pytest.raises(InputError, match="csg must be a CSG node"):
        obj.csg = cs.Mesh.box()


def test_bad_input():
    with pytest.raises(InputError, match="not a closed solid.*open"):
        cs.csg.solid(cs.Mesh.plane((1, 1)))
    with pytest.raises(InputError, match="needs at least one solid.*empty product"):
        cs.csg.union()
    with pytest.raises(InputError, match="needs at least one solid"):
        cs.csg.Intersection()
    with pytest.raises(InputError, match="operator '-' needs two solids"):
        cs.csg.box(1) - 3
    with pytest.raises(InputError, match="singular"):
        cs.csg.box(1).transformed(np.diag([1, 0, 1, 1]))
    with pytest.raises(InputError, match="radius must be a positive"):
        cs.csg.sphere(-1)
    with pytest.raises(InputError, match="radii"):
        cs.csg.cylinder(1, 0, 0)
    with pytest.raises(InputError, match="refers to points outside"):
        cs.csg.polyhedron([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 1, 9]])
