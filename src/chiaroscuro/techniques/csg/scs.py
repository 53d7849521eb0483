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
"""

from __future__ import annotations

import numpy as np

from ...gpu.state import ColorMask, Cull, Depth, PassState, Stencil, StencilFace
from .sequences import subtraction_sequence
from .stage import BIAS_AWAY, BIAS_NONE, BIAS_TOWARD, CLEAR_STENCIL, RESET_EQUAL, RESET_NOT_EQUAL, SET_DEPTH

__all__ = ["plan_product", "scratch_jobs", "encode_product", "classes", "sweeps_bound"]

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

#: Stencil references 1..254 per step; 0 is "unmarked".
_MAX_REF = 254
#: Intersected solids counted per chunk (the count must stay below the clamp at 255).
_COUNT_CHUNK = 254


def _overlap(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _boxes_overlap(a, b) -> bool:
    return bool(np.all(a[0] <= b[1]) and np.all(b[0] <= a[1]))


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


def _longest_path(edges, depth) -> int:
    """Most solids on a chain S₁ → S₂ → … along edges of the overlap graph whose lenses can be met at
    non-decreasing depth (`depth[(a, b)]` = the lens's (min, max) view depth).  Exact search up to
    14 solids, else the number of solids."""
    if not edges:
        return 1
    nbr: dict = {}
    for a, b in edges:
        nbr.setdefault(a, []).append(b)
        nbr.setdefault(b, []).append(a)
    k = len(nbr)
    if k > 14:
        return k
    best = 2

    def walk(node, seen, length, t):
        nonlocal best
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

    for m in nbr:
        walk(m, {m}, 1, -np.inf)
        if best == k:
            break
    return best


def _lens_points(s1, s2):
    """Points whose convex hull holds the lens where two balls (x, y, z, r) meet, or None when they do not.

    The lens is the intersection circle's disc thickened by the two caps: an octagon circumscribing the
    circle, moved along the axis by each cap's height (16 points)."""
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
    ring = (h / np.cos(np.pi / 8)) * (np.cos(ang)[:, None] * e1 + np.sin(ang)[:, None] * e2)
    centre = c1 + a * u
    toward2, toward1 = max(r1 - a, 0.0), max(r2 - (d - a), 0.0)  # cap heights on either side of the plane
    return np.concatenate([centre + ring + toward2 * u, centre + ring - toward1 * u])


def _footprint(points, view_projection, width, height, pts, pad):
    """Cells inside the grown convex hull of the projected points (all cells if a point is behind the eye)."""
    w = points @ view_projection[:3, :3].T + view_projection[:3, 3]
    wh = points @ view_projection[3, :3] + view_projection[3, 3]
    if np.any(wh <= 1e-9):
        return np.ones(len(pts), bool)
    sx = (w[:, 0] / wh + 1) * 0.5 * width
    sy = (1 - w[:, 1] / wh) * 0.5 * height
    normals, offsets = _hull_halfplanes(np.stack([sx, sy], axis=1))
    return np.all(pts @ normals.T <= offsets + pad, axis=1)


_CUBE = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)


def sweeps_bound(subtracted, tables, view_projection, rect, width, height, cells: int = 64) -> int:
    """How many sweeps over the classes SCS needs at most: the longest chain of subtracted solids that one
    pixel can need in order.  A chain S₁ → S₂ → … pushes the surface from the back of Sᵢ into Sᵢ₊₁, so
    the ray of that pixel passes through Sᵢ ∩ Sᵢ₊₁.  Each pair that can meet (boxes and bounding spheres
    overlap) is an edge active only on the footprint of a prism holding the two bounding spheres' lens; the
    bound is the longest simple path over the edges active at a cell whose lenses can be met in order of
    depth (each push moves the surface deeper), for cells × cells cells of the product's box (footprints
    are convex hulls of projected points, grown by half a cell and a pixel)."""
    if len(subtracted) <= 1:
        return len(subtracted)
    x0, y0, x1, y1 = rect
    gx = x0 + (np.arange(cells) + 0.5) * (x1 - x0) / cells
    gy = y0 + (np.arange(cells) + 0.5) * (y1 - y0) / cells
    px, py = np.meshgrid(gx, gy)
    pts = np.stack([px.ravel(), py.ravel()], axis=1)
    pad = 0.5 * float(np.hypot((x1 - x0) / cells, (y1 - y0) / cells)) + 1.0
    boxes, spheres = tables.world_boxes, tables.spheres
    cache = tables.footprints
    if len(cache) > 20000:
        cache.clear()
    view_key = (view_projection.tobytes(), tuple(rect), width, height, cells)
    edges, masks, depth = [], [], {}
    forward = view_projection[3, :3]  # w = view depth (perspective); orthographic views: w = 1, no ordering
    ordered = np.any(np.abs(forward) > 1e-12)
    for i, a in enumerate(subtracted):
        for b in subtracted[i + 1:]:
            if not _boxes_overlap(boxes[a], boxes[b]):
                continue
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
        return 1
    best = 2
    # Distinct sets of active edges over the cells (bits packed so np.unique sorts short rows).
    packed = np.ascontiguousarray(np.packbits(np.array(masks).T, axis=1))
    _, first = np.unique(packed.view(np.dtype((np.void, packed.shape[1]))).ravel(), return_index=True)
    cover = np.array(masks)
    for cell in first:
        active = [edges[e] for e in np.flatnonzero(cover[:, cell])]
        if len(active) + 1 > best:
            best = max(best, _longest_path(active, depth))
    return best


def plan_product(product, tables, rects, camera, width, height):
    if product.subtracted:
        groups = classes(product.subtracted, rects)
        sweeps = sweeps_bound(product.subtracted, tables, camera.view_projection(width, height), product.rect,
                              width, height)
        sequence = subtraction_sequence(len(groups), sweeps)
    else:
        groups, sweeps, sequence = [], 0, []
    product.detail.update(classes=groups, sweeps=sweeps, sequence=[groups[i] for i in sequence])


def sample_sequence(gpu, tables, frame_group, depth_view, product, width, height):
    """Depth-complexity sampling, once per view: run the product's passes with an occlusion query around
    each step's pushes, and cut the sequence after the last step that moved the surface anywhere.

    Bit-exact for this view: the shortened sequence is a prefix of the full one and every pixel already
    holds its final depth when the prefix ends.  (OpenCSG's occlusion-query mode asks the same question
    synchronously in every frame; here it is asked once and the answer kept with the plan.)"""
    from .stage import PassWriter, _depth_attachment

    import wgpu

    steps = len(product.detail["sequence"])
    if steps <= len(product.detail["classes"]):
        return
    queries = gpu.device.create_query_set(type="occlusion", count=steps)
    encoder = gpu.device.create_command_encoder(label="csg sequence sampling")
    rp = encoder.begin_render_pass(color_attachments=[], depth_stencil_attachment=_depth_attachment(depth_view, True),
                                   occlusion_query_set=queries)
    encode_product(PassWriter(gpu, rp, tables, frame_group, width, height), product, queries=True)
    rp.end()
    results = gpu.device.create_buffer(size=8 * steps, usage=wgpu.BufferUsage.QUERY_RESOLVE | wgpu.BufferUsage.COPY_SRC)
    encoder.resolve_query_set(queries, 0, steps, results, 0)
    gpu.queue.submit([encoder.finish()])
    pushed = np.frombuffer(gpu.queue.read_buffer(results), np.uint64)
    moved = np.flatnonzero(pushed)
    keep = int(moved[-1]) + 1 if len(moved) else 0
    product.detail["sampled_steps"] = keep
    product.detail["sequence"] = product.detail["sequence"][:keep]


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

def encode_product(writer, product, queries: bool = False):
    """Record one product's SCS passes into the writer's pass (depth cleared to 1, stencil to 0)."""
    writer.scissor(product.rect)
    ints = product.intersected
    # 1. intersection
    if len(ints) == 1:
        writer.use(NEAREST_FRONT)
        writer.draw(ints[0], BIAS_NONE)
    else:
        writer.screen(SET_DEPTH, depth="near")
        writer.use(FURTHEST_FRONT)
        for i in ints:
            writer.draw(i, BIAS_NONE)
        for start in range(0, len(ints), _COUNT_CHUNK):
            chunk = ints[start:start + _COUNT_CHUNK]
            writer.use(COUNT_BACKS)
            for i in chunk:
                writer.draw(i, BIAS_NONE)
            writer.ref(len(chunk))
            writer.screen(RESET_NOT_EQUAL, depth="far")
    # 2. subtraction along the sequence
    ref = 0
    for index, step in enumerate(product.detail["sequence"]):
        ref = _next_reference(writer, ref)
        writer.use(MARK_FRONT)
        for s in step:
            writer.draw(s, BIAS_TOWARD)
        writer.use(PUSH_BACK)
        if queries:
            writer.rp.begin_occlusion_query(index)  # samples pushed to a back face in this step
        for s in step:
            writer.draw(s, BIAS_AWAY)
        if queries:
            writer.rp.end_occlusion_query()
    # 3. clipping
    if product.subtracted:
        ref = _next_reference(writer, ref)
        writer.use(MARK_CLIP)
        for i in ints:
            writer.draw(i, BIAS_NONE)
        writer.screen(RESET_EQUAL, depth="far")
    # The last reset (RESET_NOT_EQUAL / RESET_EQUAL) zeroed the stencil inside the scissor box and nothing
    # outside it was touched: the buffer leaves with a clear stencil, as the stage promises.
