"""SCS — the Sequenced Convex Subtraction algorithm (Stewart, Leach & John
1998, 2002, 2003; OpenCSG's renderSCS.cpp), for products of convex primitives.

One render pass per product, on one depth-stencil buffer (TECHNIQUES.md §13):

1. Intersect (linear in n, the 2002 paper).  One intersected solid: its
   front faces, depth `nearer`.  Several: depth set to the near plane in
   the product's box, the *furthest* front face kept (`farther`, write), the
   back faces behind it counted in the stencil (`increment-clamp`), and depth
   reset to far where the count is not n — in chunks of 254 solids, so any
   number of intersected solids fits the 8-bit stencil.
2. Subtract along a sequence of the subtracted solids that embeds every
   order in which they can meet along a ray.  Each step marks the solids'
   front faces in front of the surface (`nearer`, stencil `replace` ref) and
   pushes the surface to their back faces where marked (`farther`, write,
   stencil `equal` ref).  Every step has its own reference; at 255 the
   stencil is zeroed and references restart at 1 (OpenCSG does the same).
3. Clip: where an intersected solid's back face lies in front of the
   surface, the surface was pushed out of the product: reset to far.

The sequence is shorter than the general n² − 2n + 4 when the geometry
allows (the 2003 paper's overlap-graph idea): subtracted solids whose
screen boxes do not overlap are drawn in the same step (one "class"), and
the number of sweeps over the classes is bounded by the longest chain of
solids a ray can meet one after another — which needs the solids to overlap
in space, so it is at most the size of a connected group of overlapping
world boxes and at most the number of screen boxes over one point.

Planning is bounded (issue #7: the Menger sponge, example024, spent minutes
in an exhaustive chain search): that coarse bound is polynomial and always
taken first; the finer lens search runs only up to LENS_PAIRS overlapping
pairs and SEARCH_VISITS search nodes, and past either cap the plan keeps a
coarser bound (still a correct, only longer sequence) and says so with a
CsgPlanWarning.  csg="auto" compares the draws of the bounded SCS plan with
Goldfeather's (stage._cheaper_plan).
"""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np

from ...errors import ChiaroscuroWarning
from ...gpu.state import ColorMask, Cull, Depth, PassState, Stencil, StencilFace
from .sequences import subtraction_sequence
from .stage import (BIAS_AWAY, BIAS_NONE, BIAS_TOWARD, CLEAR_STENCIL, RESET_EQUAL, RESET_NOT_EQUAL, SET_DEPTH, SHADE_BACK,
                    SHADE_FRONT)

__all__ = ["plan_product", "scratch_jobs", "encode_product", "classes", "sweeps_bound", "coarse_bound", "draws",
           "draws_at_least", "sample_sequence", "member_pushes", "CsgPlanWarning"]

# -- the SCS pass states (one place, as bgfx's s_renderStates) ----------------------------
#: One intersected solid: its nearest front face is the product's surface.
NEAREST_FRONT = PassState(depth=Depth("nearer", write=True), cull=Cull.BACK, color_mask=ColorMask.NONE)
#: Several intersected solids: keep the furthest front face (depth starts at the near plane).
FURTHEST_FRONT = PassState(depth=Depth("farther", write=True), cull=Cull.BACK, color_mask=ColorMask.NONE)
#: Count the intersected back faces behind that surface; n of them means "inside all".
COUNT_BACKS = PassState(depth=Depth("farther", write=False), cull=Cull.FRONT, color_mask=ColorMask.NONE,
                        stencil=Stencil.both(StencilFace("always", "keep", "keep", "increment-clamp")))
#: A step's front faces in front of the surface mark the pixel with this step's reference.
MARK_FRONT = PassState(depth=Depth("nearer", write=False), cull=Cull.BACK, color_mask=ColorMask.NONE,
                       stencil=Stencil.both(StencilFace("always", "keep", "keep", "replace")))
#: Where marked, the step's back faces behind the surface become the surface; the mark is consumed.
PUSH_BACK = PassState(depth=Depth("farther", write=True), cull=Cull.FRONT, color_mask=ColorMask.NONE,
                      stencil=Stencil.both(StencilFace("equal", "zero", "zero", "zero")))
#: Clipping: intersected back faces in front of the surface mark it as pushed outside the product.
MARK_CLIP = PassState(depth=Depth("nearer", write=False), cull=Cull.FRONT, color_mask=ColorMask.NONE,
                      stencil=Stencil.both(StencilFace("always", "keep", "keep", "replace")))

#: Sampling: the samples a shading draw of an intersected / subtracted solid will shade (stage.SHADE_FRONT /
#: SHADE_BACK's `equal` test on the product's depth), counted by an occlusion query, nothing written.
SHADED_FRONT = replace(SHADE_FRONT, color_mask=ColorMask.NONE)
SHADED_BACK = replace(SHADE_BACK, color_mask=ColorMask.NONE)

#: Stencil references 1..254 per step; 0 is "unmarked".
_MAX_REF = 254
#: Occlusion queries one query set may hold (WebGPU's limit).
_MAX_QUERIES = 4096
#: Intersected solids counted per chunk (the count must stay below the clamp at 255).
_COUNT_CHUNK = 254
#: Tiles per side of a solid's screen box whose pushes a still view counts apart (sample_boxes; fewer when the
#: draws' tiles would pass _MAX_QUERIES: the grid of 27 gets 7 or 8).  16 rather than 4: the boxes are tighter, and a
#: still frame at 512² costs 0.90× on the grid (CSG passes 12.1 -> 10.6 ms GPU), 0.94× (logo), 0.94× (spheres);
#: the queries are drawn once per view, tile by tile with only each tile's triangles (facing.TileIndices): second
#: frames grid 240–355 ms, logo and spheres about 160 (4 × 4 with whole meshes: 194–352, 82, 90).
BOX_TILES = 16
#: Still views scissor each solid's mark and push to the box it moves depth in, and each shading draw to the box
#: it shades (sample_boxes); on lavapipe a triangle outside the scissor is dropped before it is rasterised.
#: False: the bench's A/B baseline.
PUSH_BOXES = True


def _overlap(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def classes(subtracted, rects):
    """Greedy colouring: subtracted solids whose screen boxes do not overlap share a class (one step)."""
    out: list[list] = []
    for s in subtracted:
        for c in out:
            if all(not _overlap(rects[s], rects[t]) for t in c):
                c.append(s)
                break
        else:
            out.append([s])
    return out


def _hull_halfplanes(points2d):
    """Outward half-planes (n, c), n·p <= c, of the 2-D convex hull of the points."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        eq = ConvexHull(points2d).equations  # a x + b y + c <= 0 with (a, b) a unit vector
        return eq[:, :2], -eq[:, 2]
    except (QhullError, ValueError):
        lo, hi = points2d.min(axis=0), points2d.max(axis=0)
        return np.array([[1, 0], [-1, 0], [0, 1], [0, -1]], float), np.array([hi[0], -lo[0], hi[1], -lo[1]])


def _largest_group(edges) -> int:
    """Solids in the largest connected group of an edge list: a chain never leaves its group, so this bounds
    its length (polynomial, unlike the chain search).  Union-find (a view's planning calls this per cell)."""
    if not len(edges):
        return 1
    parent: dict = {}

    def root(a):
        while parent.setdefault(a, a) != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a, b in edges:
        ra, rb = root(int(a)), root(int(b))
        if ra != rb:
            parent[ra] = rb
    sizes: dict = {}
    for a in parent:
        r = root(a)
        sizes[r] = sizes.get(r, 0) + 1
    return max(sizes.values())


class _Budget:
    """Nodes the exact chain search may still visit in one plan (the search is exponential in the worst case)."""

    def __init__(self, visits: int):
        self.left = visits
        self.spent = False


def _longest_path(edges, depth, budget: _Budget) -> int | None:
    """Most solids on a chain S₁ → S₂ → … along edges of the overlap graph whose lenses can be met at
    non-decreasing depth (`depth[(a, b)]` = the lens's (min, max) view depth), by exhaustive search; None when
    the search would visit more nodes than the budget has left (the caller then takes a coarser bound)."""
    if not edges:
        return 1
    nbr: dict = {}
    for a, b in edges:
        nbr.setdefault(a, []).append(b)
        nbr.setdefault(b, []).append(a)
    k = len(nbr)
    best = 2

    class _Spent(Exception):
        pass

    def walk(node, seen, length, t):
        nonlocal best
        budget.left -= 1
        if budget.left < 0:
            raise _Spent
        best = max(best, length)
        if best == k:
            return
        for o in nbr[node]:
            if o in seen:
                continue
            lo, hi = depth[(node, o) if (node, o) in depth else (o, node)]
            t2 = max(t, lo)
            if t2 <= hi:
                seen.add(o)
                walk(o, seen, length + 1, t2)
                seen.discard(o)

    try:
        for m in nbr:
            walk(m, {m}, 1, -np.inf)
            if best == k:
                break
    except _Spent:
        budget.spent = True
        return None
    return best


def _lens_points(s1, s2):
    """Points whose convex hull holds the lens where two balls (x, y, z, r) meet, or None when they do not.

    The lens is the intersection circle's disc thickened by the two caps: an octagon circumscribing the
    circle (or, when a ball's centre lies beyond the circle's plane, that ball's great circle, the lens's widest
    section then), moved along the axis by each cap's height (16 points)."""
    c1, r1, c2, r2 = s1[:3], float(s1[3]), s2[:3], float(s2[3])
    d = float(np.linalg.norm(c2 - c1))
    if d > r1 + r2:
        return None
    if d <= abs(r1 - r2) or d < 1e-12:
        c, r = (c1, r1) if r1 <= r2 else (c2, r2)  # one ball inside the other: the smaller ball
        return c + r * _CUBE
    u = (c2 - c1) / d
    a = (d * d + r1 * r1 - r2 * r2) / (2 * d)  # from c1 to the plane of the circle
    h = np.sqrt(max(r1 * r1 - a * a, 0.0))
    e1 = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    ang = np.arange(8) * (np.pi / 4)
    # The lens's widest cross-section: the circle's, unless a ball's centre lies beyond the circle's plane
    # (a < 0 or a > d), where that ball's great circle is inside the lens.
    wide = r1 if a < 0 else (r2 if a > d else h)
    ring = (wide / np.cos(np.pi / 8)) * (np.cos(ang)[:, None] * e1 + np.sin(ang)[:, None] * e2)
    centre = c1 + a * u
    toward2, toward1 = max(r1 - a, 0.0), max(r2 - (d - a), 0.0)  # cap heights on either side of the plane
    return np.concatenate([centre + ring + toward2 * u, centre + ring - toward1 * u])


def _project(points, view_projection, width, height):
    """(x, y, w): the world points' pixel coordinates and clip w (w <= 0: behind the eye, x and y meaningless)."""
    clip = points @ view_projection[:, :3].T + view_projection[:, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        return (clip[:, 0] / clip[:, 3] + 1) * 0.5 * width, (1 - clip[:, 1] / clip[:, 3]) * 0.5 * height, clip[:, 3]


def _footprint(points, view_projection, width, height, pts, pad):
    """Cells inside the grown convex hull of the projected points (all cells if a point is behind the eye)."""
    sx, sy, wh = _project(points, view_projection, width, height)
    if np.any(wh <= 1e-9):
        return np.ones(len(pts), bool)
    normals, offsets = _hull_halfplanes(np.stack([sx, sy], axis=1))
    return np.all(pts @ normals.T <= offsets + pad, axis=1)


_CUBE = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)


def _overlapping_pairs(subtracted, world_boxes) -> list:
    """(a, b) records of the subtracted solids whose world boxes overlap, a before b in `subtracted`."""
    sub = np.asarray(subtracted)
    b = world_boxes[sub]
    touch = np.all((b[:, None, 0] <= b[None, :, 1]) & (b[None, :, 0] <= b[:, None, 1]), axis=2)
    return [(int(sub[i]), int(sub[j])) for i, j in zip(*np.nonzero(np.triu(touch, 1)))]


def coarse_bound(subtracted, world_boxes, rects, rect, pairs=None) -> int:
    """A cheap, correct bound on the longest chain (polynomial: n² box tests and one pass over the pixels).
    The chain's solids overlap one after another in space, so they lie in one connected group of overlapping
    world boxes; and one ray passes through all of them, so at most as many as there are screen boxes over
    one pixel.  The smaller of the two."""
    n = len(subtracted)
    if n <= 1:
        return n
    pairs = _overlapping_pairs(subtracted, world_boxes) if pairs is None else pairs
    group = _largest_group(pairs)
    return max(1, min(group, _most_boxes_over_one_pixel(subtracted, rects, rect)))


def _most_boxes_over_one_pixel(subtracted, rects, rect) -> int:
    """The most screen boxes (half-open pixel boxes, clipped to the product's box) over one pixel.  The most lie
    over a pixel whose x is some box's left edge and whose y is some box's top: each such pixel is counted (K²
    pixels × K boxes at once), or for many boxes a 2-D difference array over the product's box and its prefix
    sums (the same count)."""
    x0, y0, x1, y1 = rect
    r = np.asarray(rects)[list(subtracted)]
    rx0, rx1 = np.clip(r[:, 0], x0, x1), np.clip(r[:, 2], x0, x1)
    ry0, ry1 = np.clip(r[:, 1], y0, y1), np.clip(r[:, 3], y0, y1)
    keep = (rx0 < rx1) & (ry0 < ry1)
    if not keep.any():
        return 0
    rx0, rx1, ry0, ry1 = rx0[keep], rx1[keep], ry0[keep], ry1[keep]
    if len(rx0) <= 96:
        px, py = rx0[None, :, None], ry0[:, None, None]  # candidate pixels (y, x) then boxes
        inside = (rx0 <= px) & (px < rx1) & (ry0 <= py) & (py < ry1)
        return int(inside.sum(axis=2).max())
    grid = np.zeros((y1 - y0 + 1, x1 - x0 + 1), np.int64)
    for (u0, v0, u1, v1) in zip(rx0 - x0, ry0 - y0, rx1 - x0, ry1 - y0):
        grid[v0, u0] += 1
        grid[v0, u1] -= 1
        grid[v1, u0] -= 1
        grid[v1, u1] += 1
    return int(grid.cumsum(axis=0).cumsum(axis=1).max())


class CsgPlanWarning(ChiaroscuroWarning):
    """SCS planning hit one of its caps and took a coarser (still correct, longer) subtraction sequence."""


#: Overlapping pairs of subtracted solids whose lens footprints one plan may compute (two small convex hulls
#: each, about a millisecond); past it the plan takes the coarse bound.
LENS_PAIRS = 600
#: Largest connected group of active edges searched exhaustively for its longest chain; a larger one's bound
#: is its size (as before issue #7).
EXACT_SEARCH_SOLIDS = 14
#: Nodes the exact chain search may visit in one plan; past it the remaining cells take their largest group.
SEARCH_VISITS = 50_000


#: sweeps_bound's shortcut (the switch is for A/B runs and tests): when `coarse` subtracted solids share a
#: point on screen, the lens search can only confirm the coarse bound.  The CSG logo's three cylinders all hold
#: its centre: its lens search cost 2.6 ms of a moving view's 4.6 ms of Python, for the coarse bound every time.
SHARED_POINT = True


def _solids_through_one_visible_point(subtracted, tables, view_projection, rect, width, height) -> int:
    """The most subtracted solids whose bounding ball and world box both hold one candidate point (each such
    solid's ball centre) that projects, in front of the eye, inside the product's screen box.

    Why sweeps_bound may then stop at the coarse bound when this count reaches it: every two of those solids
    overlap at the point P, so P lies in each pair's lens (the hull of `_lens_points` holds it) and in their
    boxes' intersection; P's projection is then inside each pair's footprint, and the cell whose centre is
    nearest it is within the half-cell pad, so at that cell all their pair edges are active.  Each lens's depth
    span holds P's depth (depth is affine and P is in the hull), so the chain through them in any order meets
    the lenses at P's depth: the search's longest path there is their count, and no bound exceeds `coarse`."""
    sub = np.asarray(subtracted)
    balls, boxes = tables.spheres[sub], tables.world_boxes[sub]
    points = balls[:, :3]
    x0, y0, x1, y1 = rect
    sx, sy, w = _project(points, view_projection, width, height)
    seen = (w > 1e-9) & (sx >= x0) & (sx <= x1) & (sy >= y0) & (sy <= y1)
    if not seen.any():
        return 0
    points = points[seen]
    in_ball = ((points[:, None, :] - balls[None, :, :3]) ** 2).sum(axis=2) <= balls[None, :, 3] ** 2
    in_box = np.all((boxes[None, :, 0] <= points[:, None]) & (points[:, None] <= boxes[None, :, 1]), axis=2)
    return int((in_ball & in_box).sum(axis=1).max())


def sweeps_bound(subtracted, tables, view_projection, rect, width, height, rects, cells: int = 64):
    """(sweeps, fallback): how many sweeps over the classes SCS needs at most — the longest chain of
    subtracted solids that one pixel can need in order — and None, or the sentence saying which cap made the
    plan take a coarser bound.

    A chain S₁ → S₂ → … pushes the surface from the back of Sᵢ into Sᵢ₊₁, so the ray of that pixel passes
    through Sᵢ ∩ Sᵢ₊₁.  Each pair that can meet (boxes and bounding spheres overlap) is an edge active only on
    the footprint of a prism holding the two bounding spheres' lens; the bound is the longest simple path
    over the edges active at a cell whose lenses can be met in order of depth (each push moves the surface
    deeper), for cells × cells cells of the product's box (footprints are convex hulls of projected points,
    grown by half a cell and a pixel).  Every step is bounded: `coarse_bound` first; past LENS_PAIRS
    overlapping pairs the coarse bound is the answer; a cell whose largest connected group of active edges
    has more than EXACT_SEARCH_SOLIDS solids, or whose search would pass SEARCH_VISITS, takes that group's
    size (each a correct bound, only longer; only the caps warn)."""
    if len(subtracted) <= 1:
        return len(subtracted), None
    pairs = _overlapping_pairs(subtracted, tables.world_boxes)
    coarse = coarse_bound(subtracted, tables.world_boxes, rects, rect, pairs)
    if coarse <= 2:
        return coarse, None
    x0, y0, x1, y1 = rect
    gx = x0 + (np.arange(cells) + 0.5) * (x1 - x0) / cells
    gy = y0 + (np.arange(cells) + 0.5) * (y1 - y0) / cells
    px, py = np.meshgrid(gx, gy)
    pts = np.stack([px.ravel(), py.ravel()], axis=1)
    pad = 0.5 * float(np.hypot((x1 - x0) / cells, (y1 - y0) / cells)) + 1.0
    boxes, spheres = tables.world_boxes, tables.spheres
    if len(pairs) > LENS_PAIRS:
        return coarse, (f"SCS planning: {len(pairs)} overlapping pairs among {len(subtracted)} subtracted solids "
                        f"(more than LENS_PAIRS = {LENS_PAIRS}); took the coarse bound of {coarse} sweeps")
    if SHARED_POINT and _solids_through_one_visible_point(subtracted, tables, view_projection, rect, width, height) >= coarse:
        return coarse, None  # the lens search would find a chain of `coarse` there: see the function
    cache = tables.footprints
    if len(cache) > 20000:
        cache.clear()
    view_key = (view_projection.tobytes(), tuple(rect), width, height, cells)
    edges, masks, depth = [], [], {}
    forward = view_projection[3, :3]  # w = view depth (perspective); orthographic views: w = 1, no ordering
    ordered = np.any(np.abs(forward) > 1e-12)
    for a, b in pairs:
        key = (view_key, tables.prims[a].uid, tables.prims[b].uid, tables.models[a].tobytes(), tables.models[b].tobytes())
        hit = cache.get(key)
        if hit is None:
            lens = _lens_points(spheres[a], spheres[b])
            if lens is None:
                hit = (None, None)
            else:
                box = np.stack([np.maximum(boxes[a][0], boxes[b][0]), np.minimum(boxes[a][1], boxes[b][1])])
                m = _footprint(lens, view_projection, width, height, pts, pad)
                m &= _footprint(box[0] + (box[1] - box[0]) * (_CUBE + 1) / 2, view_projection, width, height, pts, pad)
                w = lens @ forward + view_projection[3, 3]
                hit = (m, (float(w.min()), float(w.max())) if ordered else (-np.inf, np.inf))
            cache[key] = hit
        m, span = hit
        if m is not None and m.any():
            edges.append((a, b))
            masks.append(m)
            depth[(a, b)] = span
    if not edges:
        return 1, None
    best = 2
    budget = _Budget(SEARCH_VISITS)
    # Distinct sets of active edges over the cells (bits packed so np.unique sorts short rows).
    packed = np.ascontiguousarray(np.packbits(np.array(masks).T, axis=1))
    _, first = np.unique(packed.view(np.dtype((np.void, packed.shape[1]))).ravel(), return_index=True)
    cover = np.array(masks)
    for cell in first:
        active = [edges[e] for e in np.flatnonzero(cover[:, cell])]
        if len(active) + 1 <= best:
            continue
        group = min(coarse, _largest_group(active))
        if group <= best:
            continue
        if group > EXACT_SEARCH_SOLIDS:
            found = group  # an exhaustive search over this many is hopeless: the group's size is the bound
        elif budget.left > 0:
            found = _longest_path(active, depth, budget)
        else:
            found, budget.spent = None, True
        best = max(best, group if found is None else found)
        if best >= coarse:
            break
    best = min(best, coarse)  # a cell's longest path may pass solids whose boxes share no one pixel: both bound it
    if budget.spent:
        return best, (f"SCS planning: the chain search over {len(subtracted)} subtracted solids passed "
                      f"SEARCH_VISITS = {SEARCH_VISITS} nodes; took the size of the largest overlapping group "
                      f"where it stopped ({best} sweeps)")
    return best, None


def plan_product(product, tables, rects, camera, width, height, warn: bool = True, bound: str | None = "lens"):
    """Classes, sweeps and the subtraction sequence of one SCS product.  `bound`: "lens" (sweeps_bound: bounded,
    the tightest), "coarse" (coarse_bound: cheap, longer), or None: classes only, the sequence left to the view's
    first frame (discover_sequence; detail["sequence"] None)."""
    sweeps, sequence, fallback = 0, [], None
    groups = classes(product.subtracted, rects) if product.subtracted else []
    if product.subtracted and bound is not None:
        if bound == "coarse":
            sweeps = coarse_bound(product.subtracted, tables.world_boxes, rects, product.rect)
        else:
            sweeps, fallback = sweeps_bound(product.subtracted, tables, camera.view_projection(width, height),
                                            product.rect, width, height, rects)
        sequence = [groups[i] for i in subtraction_sequence(len(groups), sweeps)]
        if fallback and warn:
            warnings.warn(CsgPlanWarning(fallback), stacklevel=2)
    elif product.subtracted:
        sweeps = sequence = None
    product.detail.update(classes=groups, sweeps=sweeps, sequence=sequence, fallback=fallback, bound=bound,
                          solid_rects={r: tuple(int(v) for v in rects[r]) for r in product.intersected + product.subtracted})


def _intersect_and_clip_draws(product, counted_first: bool = False) -> int:
    """Draws and screen quads of the intersection and the clipping (counted_first: _encode_intersection's `clip`)."""
    n = len(product.intersected)
    count = n + (n + _COUNT_CHUNK - 1) // _COUNT_CHUNK  # _count_inside: the back faces, a reset quad per chunk
    if n == 1:
        return 1 + (2 if product.subtracted else 0)
    if not product.subtracted:
        return 1 + n + count
    return 1 + n + count + (n + 1 if counted_first else 0)


def draws(product) -> int:
    """Primitive draws and screen quads of the product's SCS passes (encode_product), the cost `auto` compares."""
    steps = product.detail["sequence"]
    counted_first = not COUNT_LAST
    # Stencil references: one a step, and one for a clip by marks (encode_clip); past _MAX_REF a clearing quad each.
    refs = len(steps) + (1 if product.subtracted and (len(product.intersected) == 1 or counted_first) else 0)
    return (_intersect_and_clip_draws(product, counted_first) + sum(2 * len(step) for step in steps)
            + max(0, refs - 1) // _MAX_REF)


def draws_at_least(product) -> int:
    """The fewest draws any SCS plan of the product can take (one sweep over the classes), before planning."""
    return _intersect_and_clip_draws(product, not COUNT_LAST) + 2 * len(product.subtracted)


def _counted(gpu, tables, frame_group, depth_view, width, height, count, encode):
    """Samples counted by `count` occlusion queries: encode(writer) records a product's passes (depth cleared,
    stencil zeroed) with query i around what it counts; one submit, then the resolved counts are read."""
    from .stage import PassWriter, _depth_attachment

    from ...gpu.flags import BU

    queries = gpu.device.create_query_set(type="occlusion", count=max(1, count))
    encoder = gpu.device.create_command_encoder(label="csg sampling")
    rp = encoder.begin_render_pass(color_attachments=[], depth_stencil_attachment=_depth_attachment(depth_view, True),
                                   occlusion_query_set=queries)
    encode(PassWriter(gpu, rp, tables, frame_group, width, height))
    rp.end()
    if not count:
        gpu.queue.submit([encoder.finish()])
        return np.zeros(0, np.uint64)
    results = gpu.device.create_buffer(size=8 * count, usage=BU.QUERY_RESOLVE | BU.COPY_SRC)
    encoder.resolve_query_set(queries, 0, count, results, 0)
    gpu.queue.submit([encoder.finish()])
    return np.frombuffer(gpu.queue.read_buffer(results), np.uint64).copy()


def member_pushes(gpu, tables, frame_group, depth_view, product, width, height, shaded=()):
    """(pushed, per, seen): the product's passes run once with an occlusion query around every `per`
    consecutive push draws of the sequence (its steps' members in order); pushed[i] = samples those draws
    moved to a back face (`per` > 1 only past _MAX_QUERIES draws).  Then each of the `shaded` draws (record,
    side, bias: stage.shade_draws) is drawn with the shading pass's `equal` test on the product's final depth:
    seen[k] = samples draw k would shade (None when there are more than half _MAX_QUERIES of them: one query
    set holds the push queries and these together, at most _MAX_QUERIES)."""
    draws = sum(len(step) for step in product.detail["sequence"])
    # One query set holds the push queries and the shading queries together: at most _MAX_QUERIES in all.
    shaded = list(shaded) if len(shaded) <= _MAX_QUERIES // 2 else []
    budget = _MAX_QUERIES - len(shaded)
    per = -(-draws // budget) if draws else 1  # draws per query
    count = -(-draws // per)

    def encode(writer):
        encode_product(writer, product, queries_per=per)
        for k, (record, side, bias) in enumerate(shaded):
            writer.use(SHADED_FRONT if side == "front" else SHADED_BACK)
            writer.rp.begin_occlusion_query(count + k)
            writer.draw(record, bias)
            writer.rp.end_occlusion_query()

    counts = _counted(gpu, tables, frame_group, depth_view, width, height, count + len(shaded), encode)
    return counts[:count], per, (counts[count:] if shaded else None)


def _tiles(rect, n: int) -> list:
    """The n × n tiles of a pixel rectangle (x0, y0, x1, y1), empty ones left out: a partition of its pixels."""
    x0, y0, x1, y1 = rect
    xs = np.linspace(x0, x1, n + 1).round().astype(int)
    ys = np.linspace(y0, y1, n + 1).round().astype(int)
    return [(int(xs[i]), int(ys[j]), int(xs[i + 1]), int(ys[j + 1]))
            for j in range(n) for i in range(n) if xs[i] < xs[i + 1] and ys[j] < ys[j + 1]]


def _solid_tiles(product, record, n: int) -> list:
    """The tiles a solid is drawn in while its box is sought: n × n over its screen box within the product's
    (its fragments lie in its screen box, and every draw is scissored to the product's)."""
    a, b = product.detail["solid_rects"][record], product.rect
    return _tiles((max(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), min(a[3], b[3])), n)


def _draw_per_tile(writer, record, bias, tiles, query: int, tiled=None) -> int:
    """Draw the record once per tile (scissored), occlusion queries query, query + 1, …; the next query.  With
    `tiled` (facing.TileIndices holding this draw's tiles) each tile's draw submits only its own triangles."""
    ranges = tiled.ranges.get((record, writer.cull)) if tiled is not None else None
    for k, tile in enumerate(tiles):
        writer.scissor(tile)
        writer.rp.begin_occlusion_query(query)
        if ranges is None:
            writer.draw(record, bias)
        else:
            writer.draw_range(record, bias, tiled.buffer, *ranges[k])
        writer.rp.end_occlusion_query()
        query += 1
    return query


def _box_of(tiles, counts):
    """The bounding box of the tiles whose query counted samples, or None."""
    hit = [t for t, c in zip(tiles, counts) if c]
    return (min(t[0] for t in hit), min(t[1] for t in hit), max(t[2] for t in hit), max(t[3] for t in hit)) if hit else None


def sample_boxes(gpu, tables, frame_group, depth_view, product, width, height, shaded=(), view_projection=None):
    """(push boxes, shade boxes): per push draw of the product's sequence (its steps' members in order) the
    pixel box (x0, y0, x1, y1) its push moves depth in, or None where it moves none; per draw of `shaded`
    (record, side, bias: stage.shade_draws) the box where it passes the shading pass's `equal` test on the
    product's depth.  (None, {}) when the queries would not fit one query set.  Each push is drawn once per
    tile of its box (BOX_TILES × BOX_TILES, fewer when there are many draws) with an occlusion query per tile
    — the tiles partition its pixels, so the passes write what one draw writes — and then each shading draw
    per tile the same way; a box is the bounding box of the tiles that counted samples.

    Scissoring a solid's mark and its push to its push box leaves depth and stencil as the whole draws do:
    outside it the push moves no depth, and every mark there would be consumed by the push's back faces (a
    closed convex solid's back faces cover the pixels its front faces do: sample_sequence), so the stencil
    stays zero there either way.  A shading draw scissored to its box shades the same pixels.  With the view's
    `view_projection` each tile's draw submits only the triangles that can reach the tile (facing.TileIndices)."""
    sequence, shaded = product.detail["sequence"], list(shaded)
    draws = sum(len(step) for step in sequence) + len(shaded)
    n = min(BOX_TILES, int(np.sqrt(_MAX_QUERIES / max(1, draws))))
    if not draws or n < 2:
        return None, {}
    tiles = [_solid_tiles(product, record, n) for step in sequence for record in step]
    shade_tiles = [_solid_tiles(product, record, n) for record, _, _ in shaded]
    pushes = sum(map(len, tiles))
    tiled = None
    if view_projection is not None:
        from .facing import TileIndices

        per_draw = {(record, PUSH_BACK.cull): own for record, own in zip((r for step in sequence for r in step), tiles)}
        per_draw.update({(record, (SHADED_FRONT if side == "front" else SHADED_BACK).cull): own
                         for (record, side, _), own in zip(shaded, shade_tiles)})
        tiled = TileIndices(gpu, tables, view_projection, (width, height), per_draw)

    def encode(writer):
        encode_product(writer, product, push_tiles=tiles, tiled=tiled)
        query = pushes
        for (record, side, bias), own in zip(shaded, shade_tiles):
            writer.use(SHADED_FRONT if side == "front" else SHADED_BACK)
            query = _draw_per_tile(writer, record, bias, own, query, tiled)

    counts = _counted(gpu, tables, frame_group, depth_view, width, height, pushes + sum(map(len, shade_tiles)), encode)
    boxes, first = [], 0
    for own in tiles + shade_tiles:
        boxes.append(_box_of(own, counts[first:first + len(own)]))
        first += len(own)
    return boxes[:len(tiles)], dict(zip(shaded, boxes[len(tiles):]))


def sample_sequence(gpu, tables, frame_group, depth_view, product, width, height, shaded=(), view_projection=None):
    """Depth-complexity sampling, once per view: run the product's passes with an occlusion query around
    each solid's pushes in each step, and keep only the solids whose pushes moved the surface somewhere (a
    step left with none is dropped).  Returns the set of the `shaded` draws (stage.shade_draws of the
    product) that shade at least one sample of the product's depth, or None when they were not counted.

    Bit-exact for this view: a solid's pushes are the only depth writes of its step, its marks are consumed
    by them (a closed convex solid's back faces cover the pixels its front faces do: the stencil is zero
    after every step), and the solids of one step have disjoint screen boxes; so a solid that pushed no
    sample leaves depth and stencil as it found them, and everything after it sees the same buffers without
    it.  (The grid of 27 at 512²: 85 planned steps of 174 solids; the prefix up to the last step that moved
    anything kept 47 steps of 96 solids, this keeps 33 steps of 54.)  Past _MAX_QUERIES draws one query spans
    several (from the first one's push to the last one's, marks between them included), and such a span is
    dropped only when none of it wrote.  (OpenCSG's occlusion-query mode asks a like question synchronously
    in every frame, cycling over its batches until a whole cycle moved nothing; here it is asked once and the
    answer kept with the plan.)  A shading draw that passes `equal` nowhere on the product's depth shades
    nothing: the caller drops it (the same vertex math as the shading pass, csg_clip.wgsl)."""
    sequence = product.detail["sequence"]
    shaded = list(shaded)
    if not sequence and not shaded:
        return None
    pushed, per, seen = member_pushes(gpu, tables, frame_group, depth_view, product, width, height, shaded)
    keep, first = [], 0
    for step in sequence:
        kept = [s for j, s in enumerate(step) if pushed[(first + j) // per]]
        first += len(step)
        if kept:
            keep.append(kept)
    product.detail["sampled_steps"] = len(keep)
    product.detail["sequence"] = keep
    kept = None if seen is None else [d for d, n in zip(shaded, seen) if n]
    if PUSH_BOXES:
        push, shade = sample_boxes(gpu, tables, frame_group, depth_view, product, width, height, kept or (),
                                   view_projection)
        # A counted draw that shades nothing has no pixels (None); draws that were not counted are left out.
        product.detail["push_boxes"] = push
        product.detail["shade_boxes"] = {**{d: None for d in shaded if d not in kept}, **shade} if shade else {}
    return None if kept is None else set(kept)


def scratch_jobs(product):
    return [lambda writer: encode_product(writer, product)]



def _next_reference(writer, ref: int) -> int:
    """The next step's stencil reference; past _MAX_REF the stencil is cleared and references restart at 1
    (OpenCSG does the same), so any number of steps fits in 8 bits."""
    ref += 1
    if ref > _MAX_REF:
        writer.screen(CLEAR_STENCIL)
        ref = 1
    writer.ref(ref)
    return ref

def _encode_intersection(writer, product, clip: bool = True):
    """Step 1: the product's intersected solids (depth cleared, stencil zero, scissored to its box): the furthest
    front face, then (several solids) only the samples inside them all kept (_count_inside).

    With `clip` False and solids to subtract, that count waits for the end (encode_clip(counted=False)), once
    instead of twice: a sample inside every intersected solid has its surface behind each one's front face, and
    pushes only move it deeper, so it is inside them all at the end exactly when it is then in front of each one's
    back face — and a sample outside any of them at the start stays outside.  The same depth, a draw per
    intersected solid and a quad fewer (the CSG logo's 2300-triangle sphere once), but for one tie: a pushed face
    at the very depth of an intersected back face (a sliver of no thickness) was kept by the marks' strict test
    and is now left empty by the count's, as the exact Boolean leaves it.  Passes whose occlusion queries
    count the samples a push moves (sampling, discovery) clip first, so samples outside the product move nothing
    and the sequence they keep is as short."""
    ints = product.intersected
    if len(ints) == 1:
        writer.use(NEAREST_FRONT)
        writer.draw(ints[0], BIAS_NONE)
        return
    writer.screen(SET_DEPTH, depth="near")
    writer.use(FURTHEST_FRONT)
    for i in ints:
        writer.draw(i, BIAS_NONE)
    if clip or not product.subtracted:
        _count_inside(writer, ints)


def _count_inside(writer, ints):
    """Count the intersected back faces behind the surface (in chunks the 8-bit stencil holds): where fewer than
    the chunk's solids, reset to far; the stencil zero again after each."""
    for start in range(0, len(ints), _COUNT_CHUNK):
        chunk = ints[start:start + _COUNT_CHUNK]
        writer.use(COUNT_BACKS)
        for i in chunk:
            writer.draw(i, BIAS_NONE)
        writer.ref(len(chunk))
        writer.screen(RESET_NOT_EQUAL, depth="far")


def encode_clip(writer, product, ref: int = 0, counted: bool = True):
    """Step 3: where an intersected back face lies in front of the surface it was pushed out of the product:
    reset to far (stencil zero again after it, within the scissor box).  `counted` False: step 1 left its count
    of several intersected solids to now (_encode_intersection's `clip`), which is then this step."""
    if product.subtracted:
        if not counted and len(product.intersected) > 1:
            _count_inside(writer, product.intersected)
            return
        ref = _next_reference(writer, ref)
        writer.use(MARK_CLIP)
        for i in product.intersected:
            writer.draw(i, BIAS_NONE)
        writer.screen(RESET_EQUAL, depth="far")


def encode_product(writer, product, queries_per: int = 0, push_tiles=None, tiled=None):
    """Record one product's SCS passes into the writer's pass (depth cleared to 1, stencil to 0); with
    `queries_per`, occlusion query i spans push draws i·queries_per … (i + 1)·queries_per − 1 of the sequence
    (its steps' members in order); with `push_tiles` (per push draw, its tiles: sample_boxes) each push is drawn
    once per tile with a query of its own.  Otherwise a sampled product's marks and pushes are scissored to
    their push boxes (product.detail["push_boxes"])."""
    writer.scissor(product.rect)
    # 1. intersection (clipped at the end unless queries count the pushes' samples: _encode_intersection)
    counted = bool(queries_per or push_tiles is not None) or not COUNT_LAST
    _encode_intersection(writer, product, clip=counted)
    # 2. subtraction along the sequence
    ref = 0
    pushes = sum(len(step) for step in product.detail["sequence"]) if queries_per else 0
    boxes = product.detail.get("push_boxes") if not (queries_per or push_tiles) else None
    index = query = 0  # push draws and queries so far
    for step in product.detail["sequence"]:
        ref = _next_reference(writer, ref)
        own_boxes = boxes[index:index + len(step)] if boxes is not None else None
        writer.use(MARK_FRONT)
        writer.draw_many(step, BIAS_TOWARD, own_boxes)
        writer.use(PUSH_BACK)
        if push_tiles is not None:  # each push once per tile, a query each
            for s, tiles in zip(step, push_tiles[index:index + len(step)]):
                query = _draw_per_tile(writer, s, BIAS_AWAY, tiles, query, tiled)
        elif queries_per:  # one draw per solid, a query per `queries_per` of them
            for j, s in enumerate(step):
                if (index + j) % queries_per == 0:
                    writer.rp.begin_occlusion_query((index + j) // queries_per)  # samples pushed to a back face from here
                writer.draw(s, BIAS_AWAY)
                if (index + j) % queries_per == queries_per - 1 or index + j == pushes - 1:
                    writer.rp.end_occlusion_query()
        else:
            writer.draw_many(step, BIAS_AWAY, own_boxes)
        index += len(step)
        writer.scissor(product.rect)  # the product's box again: stencil clears and the next marks
    # 3. clipping
    encode_clip(writer, product, ref, counted)
    # The last reset (RESET_NOT_EQUAL / RESET_EQUAL) zeroed the stencil inside the scissor box and nothing
    # outside it was touched: the buffer leaves with a clear stencil, as the stage promises.


# -- a view's first frame: the sequence found on the GPU ---------------------------------------------------------

#: encode_product counts the samples inside every intersected solid once, at the end, where no occlusion query
#: counts the pushes (_encode_intersection's `clip`).  False for A/B runs: the count after the intersection too.
COUNT_LAST = True

#: A plan of one SCS product leaves its subtraction sequence to its first frame, which finds it on the GPU
#: (discover_sequence) instead of planning one long enough for the worst pixel (sweeps_bound's lens search, which
#: can cost more CPU than the frame's GPU work: 61 ms a view for the grid of 27).  False: the planned bound.
DISCOVER = True


#: Overlapping pairs of subtracted solids from which a plan's only SCS product finds its sequence on the GPU
#: rather than planning it: below it the lens search is cheap and its bound tight (the CSG logo's 3 pairs: a
#: planned frame 10.3 ms against 11.3 found, at 256²); the grid of 27 has 108 (moving views 90.6 -> 42.4 ms).
DISCOVER_PAIRS = 16


#: Round 0 of discover_sequence draws the steps the last view kept (SceneTables.discovered_steps).
WARM_START = True
#: Rounds discover_sequence may run (None: the n + 2 that suffice; tests set fewer to check the fallback).
ROUND_CAP = None
#: A warm-started discovery draws round 1 in round 0's submission, before round 0's queries are read
#: (discover_sequence).  The moving grid of 27: one wait and one round's encode fewer a view.
SPECULATE = True


def worth_discovering(product, tables, rects) -> bool:
    """Whether this product should find its sequence on the GPU (up to MERGE_LAYERS products a plan: stage.plan_frame): DISCOVER, at most as many
    subtracted solids as a query set holds, at least DISCOVER_PAIRS overlapping pairs, and a connected group of
    more than 2 (at 2 or fewer the planned bound needs no search)."""
    subs = product.subtracted
    if not DISCOVER or not subs or len(subs) > _MAX_QUERIES:
        return False
    pairs = _overlapping_pairs(subs, tables.world_boxes)
    return len(pairs) >= DISCOVER_PAIRS and _largest_group(pairs) > 2


def discover_sequence(gpu, tables, frame_group, depth_view, product, width, height, timestamps=None, defer=None):
    """Find the product's subtraction sequence on the GPU, leaving the product's depth before clipping in
    `depth_view` (then encode_clip): the intersection, then rounds of steps (a step: one class's marks, then its
    pushes with an occlusion query per solid), one submission a round (rounds 0 and 1 in one when warm-started:
    SPECULATE), until no solid can still move the surface.

    Exact, whatever the view: each push moves the surface from inside a subtracted solid to its back face, and
    only deeper; so the surface stops at the first point of the ray past the intersection's front that no
    subtracted solid holds (it cannot jump past that point: a solid holding the surface and reaching past the
    point would hold the point).  A solid holds the surface nowhere once it was pushed after every push that
    moved samples in its screen box: its own push left none of its pixels inside it, and a push changes depth
    only in its own solid's screen box.  So round 0 pushes every class, and each later round the solids pushed
    before a later push that moved samples in a box overlapping theirs, class by class, latest class first (so
    rounds bounce back and forth like the planned sequences); none left means done.  The solids that moved,
    step by step, become the plan's sequence (detail["sequence"]), so the view's later frames redraw it without
    queries, sample it (sample_sequence) and replay it.  OpenCSG's occlusion-query mode asks a like question
    between its batches.  `timestamps(name)`: the timestamp_writes of each pass, or None.  `defer`: None to
    wait for the first submission's queries here, or a list this appends that wait to (with the rounds after it
    and keeping the sequence), for the caller to run before it submits what reads the depth: the frame's other
    passes are then encoded while the GPU runs the rounds."""
    from .stage import PassWriter, _depth_attachment

    from ...gpu.flags import BU

    groups = [list(c) for c in product.detail["classes"]]
    solids = [s for c in groups for s in c]
    index = {s: k for k, s in enumerate(solids)}
    boxes = np.array([product.detail["solid_rects"][s] for s in solids], np.int64).reshape(-1, 4)
    overlap = ((boxes[:, None, 0] < boxes[None, :, 2]) & (boxes[None, :, 0] < boxes[:, None, 2])
               & (boxes[:, None, 1] < boxes[None, :, 3]) & (boxes[None, :, 1] < boxes[:, None, 3]))

    checked = np.full(len(solids), -1)  # the step at which each solid was last pushed
    moved_at = np.full(len(solids), -1)  # the step of each solid's last push that moved samples
    class_of = {s: c for c, group in enumerate(groups) for s in group}
    # Round 0: the steps the last view that found this product's sequence kept (a camera moving a little needs
    # about the same), else every class; a solid that round 0 does not push is pushed in the next.
    warm = []
    for step in tables.discovered_steps.get(tuple(product.intersected + product.subtracted), ()) if WARM_START else ():
        by_class: dict = {}  # a step's solids split by this view's classes (disjoint screen boxes in this view)
        for s in step:
            if s in class_of:
                by_class.setdefault(class_of[s], []).append(s)
        warm += list(by_class.values())
    if sum(map(len, warm)) > _MAX_QUERIES:
        warm = []
    todo = warm or [list(c) for c in groups]
    order = [class_of[step[0]] for step in todo]  # class indices of `todo`'s steps
    class_checked = np.full(len(groups), -1)
    # Round 1 drawn with round 0, before its queries are read (SPECULATE, from the last view's steps only): every
    # class, the latest round 0 checked first, as the rule below would pick it were every solid due again — a
    # moving camera's round 1 is that check nearly whole (the grid of 27: 26 of 27 solids) and moves nothing.
    # Pushing a solid the rule would skip changes no pixel (a push only moves the surface out of its own solid),
    # and the rounds after go on from what both moved, so the frame stays exact; it saves a wait and an encode.
    rounds_drawn = [(todo, order)]
    if warm and SPECULATE and sum(map(len, todo)) + len(solids) <= _MAX_QUERIES:
        last = {c: k for k, c in enumerate(order)}  # each class's last step in round 0
        spec_order = sorted(range(len(groups)), key=lambda c: -last.get(c, -1))
        rounds_drawn.append(([list(groups[c]) for c in spec_order], spec_order))
    # A query per push: a later round pushes each solid at most once, the first submission (round 0 from the last
    # view's steps, and round 1 with it) maybe more.
    count = max(1, len(solids), sum(sum(map(len, steps)) for steps, _ in rounds_drawn))
    queries = gpu.device.create_query_set(type="occlusion", count=count)
    results = gpu.device.create_buffer(size=8 * count, usage=BU.QUERY_RESOLVE | BU.COPY_SRC)
    sequence, clock, rounds = [], 0, 0
    # Every round after round 0 but the last moves some unfinished pixel's surface deeper, to one of at most n + 1
    # depths (the front, or a subtracted solid's back face; round 0 from the last view's steps may move none):
    # n + 2 rounds.  Past that (a driver whose depth test we misread), the planned
    # sequence that embeds every order is drawn once more from where the rounds left the surface: pushes only
    # ever move it towards the answer, so the frame is still exact.
    cap = len(solids) + 2 if ROUND_CAP is None else ROUND_CAP
    drawn = [_intersect_and_clip_draws(product, True)]  # primitive draws and screen quads, as scs.draws counts them

    def submit(batches, queried: bool):
        """One pass over each round of steps in `batches` in turn (the intersection first in round 0), submitted
        as one; with `queried`, a function that waits for which pushes moved (one array per round)."""
        encoder = gpu.device.create_command_encoder(label="csg scs rounds")
        rp = encoder.begin_render_pass(color_attachments=[], occlusion_query_set=queries if queried else None,
                                       depth_stencil_attachment=_depth_attachment(depth_view, rounds == 0, rounds == 0),
                                       timestamp_writes=timestamps("csg scs rounds") if timestamps else None)
        writer = PassWriter(gpu, rp, tables, frame_group, width, height)
        writer.scissor(product.rect)
        if rounds == 0:
            _encode_intersection(writer, product)
        ref, query, sizes = 0, 0, []
        for steps in batches:
            drawn[0] += 2 * sum(map(len, steps))
            sizes.append(sum(map(len, steps)))
            for step in steps:
                ref = _next_reference(writer, ref)  # every step's marks are consumed by its pushes: zero between passes
                writer.use(MARK_FRONT)
                for s in step:
                    writer.draw(s, BIAS_TOWARD)
                writer.use(PUSH_BACK)
                for s in step:
                    if queried:
                        rp.begin_occlusion_query(query)
                    writer.draw(s, BIAS_AWAY)
                    if queried:
                        rp.end_occlusion_query()
                        query += 1
        rp.end()
        if queried:
            encoder.resolve_query_set(queries, 0, query, results, 0)
        gpu.queue.submit([encoder.finish()])
        if not queried:
            return None

        def read():
            moved = np.frombuffer(gpu.queue.read_buffer(results, 0, 8 * query), np.uint64) > 0
            return np.split(moved, np.cumsum(sizes)[:-1])
        return read

    def take(todo, order, moved):
        """A round's queries: which solids moved, when; then the solids due again, class by class."""
        nonlocal clock, rounds
        first = 0
        for c, step in zip(order, todo):
            pushed = [s for s, m in zip(step, moved[first:first + len(step)]) if m]
            first += len(step)
            for s in step:
                checked[index[s]] = clock
                if s in pushed:
                    moved_at[index[s]] = clock
            class_checked[c] = clock
            if pushed:
                sequence.append(pushed)
            clock += 1
        rounds += 1
        # A solid pushed before a later move in a box overlapping its own may hold the surface again; one never
        # pushed yet (round 0 from the last view's steps) may hold it anywhere.
        again = (overlap & (moved_at[None, :] > checked[:, None])).any(axis=1) | (checked < 0)
        pending = [(c, [s for s in groups[c] if again[index[s]]]) for c in range(len(groups))]
        pending = sorted(((c, step) for c, step in pending if step), key=lambda cs_: -class_checked[cs_[0]])
        return [step for _, step in pending], [c for c, _ in pending]

    reading = submit([t for t, _ in rounds_drawn], True)

    def finish():
        """Wait for the first submission's queries, run the rounds still due, and keep the sequence found."""
        todo, order = [], []
        for (steps, classes_), moved in zip(rounds_drawn, reading()):
            todo, order = take(steps, classes_, moved)
        while todo and rounds < cap:
            moved = submit([todo], True)()[0]
            todo, order = take(todo, order, moved)
        if todo:  # the cap: see above
            warnings.warn(CsgPlanWarning(f"SCS: the sequence was still moving after {cap} rounds on the GPU; drew the "
                                         f"sequence that embeds every order of the {len(groups)} classes"), stacklevel=2)
            full = [groups[i] for i in subtraction_sequence(len(groups))]
            submit([full], False)
            sequence.extend(full)
        product.detail["sequence"] = sequence
        product.detail["sweeps"] = rounds
        tables.discovered_draws[tuple(product.intersected + product.subtracted)] = drawn[0]
        tables.discovered_steps[tuple(product.intersected + product.subtracted)] = sequence

    if defer is None:
        finish()
    else:
        defer.append(finish)
