"""Goldfeather's normal form: a CSG tree as a union (sum) of products.

A product is an intersection of primitives, some of them complemented:
P = A ∩ B ∩ ¬C ∩ ¬D, i.e. (A ∩ B) − C − D.  Goldfeather, Molnar, Turk &
Fuchs (1989) reach it with nine rewrite rules (X − (Y ∪ Z) → (X − Y) − Z,
X ∩ (Y ∪ Z) → (X ∩ Y) ∪ (X ∩ Z), X − (Y ∩ Z) → (X − Y) ∪ (X − Z),
X − (Y − Z) → (X − Y) ∪ (X ∩ Z), …); here the same normal form is built
bottom-up on literal sets, which is what the rules compute:

    leaf x          -> {x}
    A ∪ B           -> products(A) + products(B)
    A ∩ B           -> {p ∧ q : p ∈ A, q ∈ B}
    A − B           -> A ∧ ¬q₁ ∧ ¬q₂ ∧ …,   ¬(x ∧ ¬y) = ¬x ∨ y  (De Morgan)

Pruning (Goldfeather's "geometric pruning") keeps the term count bounded:
a product whose intersected primitives' boxes do not overlap is empty;
x ∧ ¬x is empty; a complemented primitive whose box misses the product's box
is dropped; p ∧ ¬q is just p when p already holds a literal of ¬q or when
q's box misses p's.  The same tests run again per frame on screen-space
boxes (`prune_screen`).  Past `limit` products the subtree that overflows is
named in a warning and rendered from its exact Boolean mesh (manifold3d)
as one (non-convex) primitive, so the picture stays right.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ...errors import ChiaroscuroWarning, InputError
from .tree import CsgNode, Difference, Intersection, Primitive, Union

__all__ = ["Product", "Normalized", "normalize", "CsgNormalizationWarning", "DEFAULT_LIMIT"]

#: Most products a tree may normalise to before a subtree is replaced by its Boolean mesh.
DEFAULT_LIMIT = 4096


class CsgNormalizationWarning(ChiaroscuroWarning):
    """Normalisation of a subtree had to stop; the warning names the subtree."""


@dataclass(frozen=True)
class Product:
    """Indices (into Normalized.primitives) of the intersected and the subtracted primitives."""

    intersected: tuple
    subtracted: tuple


@dataclass(frozen=True)
class Normalized:
    primitives: tuple  # Primitive, in first-use order
    products: tuple  # Product
    #: Subtrees replaced by their Boolean mesh because their normal form was too large (labels).
    replaced: tuple = ()

    @property
    def product_count(self) -> int:
        return len(self.products)


class _TooLarge(Exception):
    def __init__(self, node):
        self.node = node


class _Normalizer:
    def __init__(self, primitives, limit):
        self.index = {id(p): i for i, p in enumerate(primitives)}
        self.boxes = np.array([p.world_bounds for p in primitives]) if primitives else np.zeros((0, 2, 3))
        self.limit = limit

    # a term: (frozenset positive, frozenset negative, box)
    def box_of(self, pos):
        b = self.boxes[list(pos)]
        lo, hi = b[:, 0].max(axis=0), b[:, 1].min(axis=0)
        return None if np.any(lo > hi) else np.stack([lo, hi])

    def misses(self, i, box) -> bool:
        b = self.boxes[i]
        return bool(np.any(b[0] > box[1]) or np.any(b[1] < box[0]))

    def make(self, pos, neg):
        if pos & neg:
            return None  # x ∧ ¬x
        box = self.box_of(pos)
        if box is None:
            return None
        neg = frozenset(j for j in neg if not self.misses(j, box))
        return (pos, neg, box)

    def check(self, terms, node):
        if len(terms) > self.limit:
            raise _TooLarge(node)
        return terms

    def products(self, node):
        if isinstance(node, Primitive):
            t = self.make(frozenset([self.index[id(node)]]), frozenset())
            return [t] if t else []
        if isinstance(node, Union):
            out = []
            for c in node.children:
                out.extend(self.products(c))
            return self.check(self.dedupe(out), node)
        if isinstance(node, Intersection):
            terms = self.products(node.children[0])
            for c in node.children[1:]:
                other = self.products(c)
                terms = [t for a in terms for b in other for t in [self.make(a[0] | b[0], a[1] | b[1])] if t]
                terms = self.check(self.dedupe(terms), node)
            return terms
        if isinstance(node, Difference):
            terms = self.products(node.children[0])
            for c in node.children[1:]:
                for q in self.products(c):
                    terms = self.check(self.dedupe(self.minus(terms, q)), node)
                    if not terms:
                        return terms
            return terms
        raise InputError(f"not a CSG node: {type(node).__name__}")

    def minus(self, terms, q):
        """Each p ∧ ¬q, with ¬q = ∨ ¬x (x ∈ q⁺) ∨ ∨ y (y ∈ q⁻)."""
        q_pos, q_neg, q_box = q
        out = []
        for p in terms:
            pos, neg, box = p
            if (q_pos & neg) or (q_neg & pos) or _disjoint(box, q_box):
                out.append(p)  # p already implies ¬q
                continue
            for x in q_pos:
                # p ∧ ¬x: p's box is unchanged, so only x needs the box test (not all of p's subtracted
                # primitives again, which made long chains of subtractions quadratic).
                if x in pos:
                    continue  # x ∧ ¬x
                out.append(p if self.misses(x, box) else (pos, neg | {x}, box))
            for y in q_neg:
                t = self.make(pos | {y}, neg)
                if t:
                    out.append(t)
        return out

    @staticmethod
    def dedupe(terms):
        seen, out = set(), []
        for t in terms:
            key = (t[0], t[1])
            if key not in seen:
                seen.add(key)
                out.append(t)
        return out


def _disjoint(a, b) -> bool:
    return bool(np.any(a[0] > b[1]) or np.any(a[1] < b[0]))


def _boolean_mesh_primitive(node: CsgNode) -> Primitive:
    """The exact Boolean of a subtree as one primitive (manifold3d, boolean.exact_mesh), with the first
    primitive's material."""
    from .boolean import exact_mesh

    mesh = exact_mesh(node)
    if mesh is None:
        raise _EmptySubtree()
    material = next((p.material for p in node.primitives if p.material is not None), None)
    return Primitive(mesh, material=material, name=f"boolean of {node.label}", source=node.source)


class _EmptySubtree(Exception):
    pass


def _replace(node, target, replacement):
    """`node` with the subtree `target` swapped for `replacement` (None: the empty solid)."""
    if node is target:
        return replacement
    if isinstance(node, Primitive):
        return node
    children = [_replace(c, target, replacement) for c in node.children]
    if isinstance(node, Union):
        kept = [c for c in children if c is not None]
        return Union(*kept, name=node.name, source=node.source) if kept else None
    if isinstance(node, Intersection):
        if any(c is None for c in children):
            return None
        return Intersection(*children, name=node.name, source=node.source)
    if children[0] is None:
        return None
    kept = [children[0]] + [c for c in children[1:] if c is not None]
    return Difference(*kept, name=node.name, source=node.source)


def normalize(node: CsgNode, limit: int = DEFAULT_LIMIT) -> Normalized:
    """The sum-of-products form of `node`, pruned by world-space boxes, at most `limit` products."""
    if not isinstance(node, CsgNode):
        raise InputError(f"normalize needs a CSG node, got {type(node).__name__}")
    if not (isinstance(limit, int) and limit >= 1):
        raise InputError(f"the normalisation limit must be a whole number >= 1, got {limit!r}")
    replaced = []
    current = node
    while True:
        prims = current.primitives
        try:
            terms = _Normalizer(prims, limit).products(current)
            break
        except _TooLarge as exc:
            sub = exc.node
            warnings.warn(CsgNormalizationWarning(
                f"CSG normalisation of {sub.label} needs more than {limit} products; that subtree is drawn from "
                f"its exact Boolean mesh (manifold3d) instead — split it or raise the limit to keep it image-space"),
                stacklevel=2)
            replaced.append(sub.label)
            try:
                replacement = _boolean_mesh_primitive(sub)
            except _EmptySubtree:
                replacement = None
            if sub is current:
                if replacement is None:
                    return Normalized(prims, (), tuple(replaced))
                current = replacement
                continue
            current = _replace(current, sub, replacement)
            if current is None:
                return Normalized(prims, (), tuple(replaced))
    products = tuple(Product(tuple(sorted(t[0])), tuple(sorted(t[1]))) for t in terms)
    return Normalized(prims, products, tuple(replaced))
