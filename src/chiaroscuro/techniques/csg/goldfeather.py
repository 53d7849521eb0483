"""Goldfeather's algorithm (Goldfeather, Molnar, Turk & Fuchs 1989; OpenCSG's
renderGoldfeather.cpp) for products of any closed primitives, convex or not.

A point X on the surface of primitive Pᵢ is on the surface of the product
P = ∩ intersected − ∪ subtracted exactly when X is inside every other
intersected primitive and outside every subtracted one.  Per *candidate*
(the faces of Pᵢ that can bound the product: front faces of an intersected
solid, back faces of a subtracted one), one render pass on a scratch depth
layer:

1. draw the candidate faces (depth `nearer`; a non-convex solid is peeled into
   `convexity` layers: layer l keeps, per pixel, the l-th fragment in drawing
   order — stencil `equal` l, `increment-clamp` on pass and fail — so the
   layers together hold every front face, whatever their depth order);
2. classify: draw every primitive of the product, both faces, depth test
   `farther` (faces behind X), no depth write, stencil `increment-wrap` on
   back faces and `decrement-wrap` on front faces (reversed for subtracted
   solids).  Goldfeather's parity bit is this count modulo 2; counting with
   the sign instead (the winding number, 1 inside a closed solid, 0 outside)
   lets one 8-bit stencil classify 255 primitives at once: the count equals
   the number of intersected primitives exactly when X is inside all of them
   and outside all subtracted ones.  More primitives: chunks of 255, each
   followed by its reset.  Counting faces *behind* X keeps the parity right
   when the camera is inside a primitive (faces in front are near-clipped);
3. reset depth to far where the count is wrong (stencil `not-equal`, depth
   `always`, viewport depth collapsed to the far plane's).

The layers are then merged by the z-test (stage.encode_depth).  Subtracted
candidates whose screen boxes do not overlap share one pass (OpenCSG's
batches).  When a primitive's box crosses the near plane (the camera may be
inside it) the product uses the *general* form: both faces of every
primitive are candidates and the candidate's own solid is left out of its
classification, so the surface seen from inside a solid is found too.
"""

from __future__ import annotations

from ...gpu.state import ColorMask, Cull, Depth, PassState, Stencil, StencilFace
from .stage import BIAS_AWAY, BIAS_NONE, BIAS_TOWARD, CLEAR_STENCIL, RESET_NOT_EQUAL

__all__ = ["plan_product", "scratch_jobs", "encode_candidate"]

# -- the Goldfeather pass states (one place) ------------------------------------------
#: Candidate faces of a convex primitive: the nearest one per pixel.
CANDIDATE_FRONT = PassState(depth=Depth("nearer", write=True), cull=Cull.BACK, color_mask=ColorMask.NONE)
CANDIDATE_BACK = PassState(depth=Depth("nearer", write=True), cull=Cull.FRONT, color_mask=ColorMask.NONE)
#: Layer l of a non-convex primitive: the l-th fragment in drawing order (stencil counts fragments).
_LAYER = Stencil.both(StencilFace("equal", "increment-clamp", "keep", "increment-clamp"))
LAYER_FRONT = PassState(depth=Depth("always", write=True), cull=Cull.BACK, color_mask=ColorMask.NONE, stencil=_LAYER)
LAYER_BACK = PassState(depth=Depth("always", write=True), cull=Cull.FRONT, color_mask=ColorMask.NONE, stencil=_LAYER)
#: Classification of an intersected primitive: +1 per back face behind X, −1 per front face behind X.
COUNT_INTERSECTED = PassState(
    depth=Depth("farther", write=False), cull=Cull.NONE, color_mask=ColorMask.NONE,
    stencil=Stencil(front=StencilFace("always", "keep", "keep", "decrement-wrap"),
                    back=StencilFace("always", "keep", "keep", "increment-wrap")))
#: Classification of a subtracted primitive: the opposite signs.
COUNT_SUBTRACTED = PassState(
    depth=Depth("farther", write=False), cull=Cull.NONE, color_mask=ColorMask.NONE,
    stencil=Stencil(front=StencilFace("always", "keep", "keep", "increment-wrap"),
                    back=StencilFace("always", "keep", "keep", "decrement-wrap")))

#: The same counts taken in front of X, for primitives cut by a finite far plane (their far faces are
#: clipped; they do not reach the near plane, so the eye is outside them and the count in front is right).
COUNT_INTERSECTED_IN_FRONT = PassState(
    depth=Depth("nearer", write=False), cull=Cull.NONE, color_mask=ColorMask.NONE,
    stencil=Stencil(front=StencilFace("always", "keep", "keep", "increment-wrap"),
                    back=StencilFace("always", "keep", "keep", "decrement-wrap")))
COUNT_SUBTRACTED_IN_FRONT = PassState(
    depth=Depth("nearer", write=False), cull=Cull.NONE, color_mask=ColorMask.NONE,
    stencil=Stencil(front=StencilFace("always", "keep", "keep", "decrement-wrap"),
                    back=StencilFace("always", "keep", "keep", "increment-wrap")))

#: Primitives classified per stencil chunk: the signed count stays in −255..255 without aliasing.
_CHUNK = 255


def _overlap(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _intersect(a, b):
    r = (max(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), min(a[3], b[3]))
    return r if r[0] < r[2] and r[1] < r[3] else None


def _union(rects):
    return (min(r[0] for r in rects), min(r[1] for r in rects), max(r[2] for r in rects), max(r[3] for r in rects))


class Candidate:
    """Members drawn together (disjoint screen boxes), one face side, one layer."""

    def __init__(self, members, side, layer, rect, classify, convex):
        self.members = members  # [(record, intersected?)]
        self.side = side  # "front" | "back"
        self.layer = layer
        self.rect = rect
        self.classify = classify  # [(record, intersected?)] drawn in the classification
        self.convex = convex  # every member convex: nearest face, no peeling


def plan_product(product, tables, rects):
    ints, subs = product.intersected, product.subtracted
    rect = product.rect
    rect_of = {r: tuple(int(v) for v in rects[r]) for r in ints + subs}
    groups = [[(i, True)] for i in ints]
    batches: list[list] = []
    for s in subs:
        for b in batches:
            if all(not _overlap(rect_of[s], rect_of[t]) for t, _ in b):
                b.append((s, False))
                break
        else:
            batches.append([(s, False)])
    groups += batches
    candidates = []
    everything = [(i, True) for i in ints] + [(s, False) for s in subs]
    for members in groups:
        crect = _intersect(_union([rect_of[r] for r, _ in members]), rect)
        if crect is None:
            continue
        own = {r for r, _ in members}
        classify = [(r, k) for r, k in everything
                    if (k or _overlap(rect_of[r], crect)) and not (product.general and r in own)]
        # Faces that can bound the product: intersected front / subtracted back; both in the general form.
        sides = ["front", "back"] if product.general else [None]
        for side in sides:
            layers = max(int(tables.convexity[r]) for r, _ in members)
            convex = all(bool(tables.convex[r]) for r, _ in members)
            for layer in range(layers):
                candidates.append(Candidate(members, side, layer, crect, classify, convex))
    product.detail["candidates"] = candidates


def scratch_jobs(product):
    return [(lambda writer, c=c: encode_candidate(writer, product, c)) for c in product.detail["candidates"]]


def _face(intersected: bool, side):
    """(face drawn, bias) of a candidate member: the product-bounding face unless `side` says otherwise."""
    if side is None:
        return ("front", BIAS_NONE) if intersected else ("back", BIAS_AWAY)
    if side == "front":
        return "front", (BIAS_NONE if intersected else BIAS_TOWARD)
    return "back", (BIAS_NONE if intersected else BIAS_AWAY)


def encode_candidate(writer, product, c: Candidate):
    writer.scissor(c.rect)
    # 1. candidate faces (one layer)
    if c.convex:
        for record, intersected in c.members:
            face, bias = _face(intersected, c.side)
            writer.use(CANDIDATE_FRONT if face == "front" else CANDIDATE_BACK)
            writer.draw(record, bias)
    else:
        writer.ref(c.layer)
        for record, intersected in c.members:
            face, bias = _face(intersected, c.side)
            writer.use(LAYER_FRONT if face == "front" else LAYER_BACK)
            writer.draw(record, bias)
        writer.screen(CLEAR_STENCIL)
    # 2. classification (signed crossing counts behind X), 3. reset where wrong, per chunk of 255
    for start in range(0, max(1, len(c.classify)), _CHUNK):
        chunk = c.classify[start:start + _CHUNK]
        target = sum(1 for _, k in chunk if k)
        far = product.detail.get("far", ())
        for record, intersected in chunk:
            if record in far:
                writer.use(COUNT_INTERSECTED_IN_FRONT if intersected else COUNT_SUBTRACTED_IN_FRONT)
            else:
                writer.use(COUNT_INTERSECTED if intersected else COUNT_SUBTRACTED)
            # Shifted towards the eye (both counts): the same winding either way, coplanar faces resolved alike.
            writer.draw(record, BIAS_TOWARD)
        writer.ref(target % 256)
        writer.screen(RESET_NOT_EQUAL, depth="far")
