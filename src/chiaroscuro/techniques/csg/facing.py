"""Back-face culling on the CPU, once per still view: per primitive, the triangles a culled draw can keep.

On lavapipe every triangle a draw submits costs vertex shading, clipping and setup before the rasteriser
culls it by its facing, and nearly every CSG draw culls one side (SCS's marks and pushes, Goldfeather's
candidates, the shading pass).  For a view drawn again (a plan's second use, stage.plan_frame) the
triangles that face each way are known on the CPU, so each primitive gets two index ranges in one buffer:

- "not back": the triangles that may face the eye (a draw culling back faces keeps only these),
- "not front": the triangles that may face away (a draw culling front faces),

each in the mesh's own triangle order, so a draw rasterises the same triangles in the same order as before
and every fragment, depth and stencil op is the same: pixels are bit-identical.  A triangle is dropped only
when its facing is certain: near edge-on triangles, degenerate ones and those with a vertex on or behind the
eye plane stay in both ranges, and the GPU still culls them as before.  Draws that cull nothing (Goldfeather's
classification, the depth-complexity view) keep the mesh's own index buffer.
"""

from __future__ import annotations

import numpy as np

from ...gpu.flags import BU
from ...gpu.state import FAR_DEPTH, Cull

#: A triangle's facing counts as certain when |det| of its clip-space (x, y, w) rows exceeds this fraction of
#: |r0|·|r1 − r0|·|r2 − r0| (about the sine of the angle between the eye ray and its plane, times the sine of
#: a corner angle): far above float32's rounding of the GPU's own screen-space area (~1e-6 relative).
CERTAIN = 1e-4
#: A vertex with clip w at most this (on or behind the eye plane) makes the facing uncertain (clipping).
MIN_W = 1e-6
#: Pixels every altitude of a triangle must exceed for its facing to be certain: the rasteriser decides the facing
#: from vertices snapped to its sub-pixel grid, an absolute error (a sliver 0.004 px thin with a corner sine of 1e-3
#: flipped on lavapipe's 1/256 px grid).  1/8 px covers Vulkan's coarsest allowed grid (4 bits: a vertex moves up
#: to 1/32 px per axis, an altitude up to 2·√2/32 ≈ 0.09 px).
MIN_ALTITUDE = 1.0 / 8.0


def facing_masks(positions, indices, model, view_projection, size):
    """(front, back) per triangle: certainly facing the eye / certainly facing away in this view.

    Front-facing (counter-clockwise in NDC, WebGPU's front_face "ccw") is det[[x0,y0,w0],[x1,y1,w1],[x2,y2,w2]]
    > 0 of the clip-space vertices when every w > 0: that determinant is w0·w1·w2 times twice the triangle's
    signed area in NDC, for any projection (perspective, orthographic, jittered).  The depth bias of the CSG
    passes (csg_clip.wgsl) moves clip z only, so it never changes a facing.  `size`: the target's (width,
    height) in pixels, for the altitudes that snapping to the sub-pixel grid can flip (MIN_ALTITUDE)."""
    m = np.asarray(view_projection, np.float64) @ np.asarray(model, np.float64)
    p = np.asarray(positions, np.float64)
    xyw = (p @ m[[0, 1, 3], :3].T + m[[0, 1, 3], 3]).T  # (x, y, w) rows of clip space, per vertex
    tri = np.asarray(indices, np.int64).reshape(-1, 3).T
    (x0, y0, w0), (x1, y1, w1), (x2, y2, w2) = (xyw[:, tri[k]] for k in range(3))
    ax, ay, aw, bx, by, bw = x1 - x0, y1 - y0, w1 - w0, x2 - x0, y2 - y0, w2 - w0  # edges from vertex 0
    cx, cy, cw = ay * bw - aw * by, aw * bx - ax * bw, ax * by - ay * bx
    det = x0 * cx + y0 * cy + w0 * cw
    scale = np.sqrt((x0 * x0 + y0 * y0 + w0 * w0) * (ax * ax + ay * ay + aw * aw) * (bx * bx + by * by + bw * bw))
    ahead = (w0 > MIN_W) & (w1 > MIN_W) & (w2 > MIN_W)
    # Pixel positions (where some w ≤ MIN_W the facing is uncertain anyway), each altitude = 2·area / its side.
    half = np.array([0.5 * size[0], 0.5 * size[1]])[:, None]
    safe = [np.where(ahead, w, 1.0) for w in (w0, w1, w2)]
    px = [np.stack([x, y]) / w * half for x, y, w in zip((x0, x1, x2), (y0, y1, y2), safe)]
    e1, e2, e3 = px[1] - px[0], px[2] - px[0], px[2] - px[1]
    area2 = np.abs(e1[0] * e2[1] - e1[1] * e2[0])
    longest = np.sqrt(np.max([np.sum(e * e, axis=0) for e in (e1, e2, e3)], axis=0))
    thick = area2 > MIN_ALTITUDE * longest
    certain = (np.abs(det) > CERTAIN * scale) & ahead & thick
    return certain & (det > 0), certain & (det < 0)


#: Relative margin around a triangle's depth range when it is tested against the depth it is shaded on
#: (`may_pass_equal`): above csg_clip.wgsl's DEPTH_BIAS (2e-5) and tie-break (stage.TIE_RELATIVE), which move a
#: draw's depth by a relative 2.1e-5 at most, and float32's rounding of the rasterised depth.
EQUAL_MARGIN = 5e-5
#: `may_pass_equal` tests a triangle's box by the depth range of each EQUAL_TILE × EQUAL_TILE tile it meets; a box
#: spanning more than EQUAL_SPAN tiles either way is kept untested.
EQUAL_TILE = 4
EQUAL_SPAN = 16


def window_vertices(positions, indices, model, view_projection, size):
    """(ahead, x, y, z), T and T×3 arrays: per triangle whether every vertex lies in front of the eye plane (clip
    w > MIN_W), and its vertices' pixel x, y (row 0 at the top) and window z (those with w ≤ MIN_W divided by 1:
    meaningless, `ahead` False)."""
    m = np.asarray(view_projection, np.float64) @ np.asarray(model, np.float64)
    clip = np.asarray(positions, np.float64) @ m[:, :3].T + m[:, 3]
    tri = np.asarray(indices, np.int64).reshape(-1, 3)
    w = clip[tri, 3]
    safe = np.where(w > MIN_W, w, 1.0)
    x = (clip[tri, 0] / safe + 1.0) * 0.5 * size[0]
    y = (1.0 - clip[tri, 1] / safe) * 0.5 * size[1]
    return (w > MIN_W).all(axis=1), x, y, clip[tri, 2] / safe


def screen_boxes(positions, indices, model, view_projection, size):
    """(lo, hi): per triangle, its pixel box's corners (x, y), one pixel wider each side; a triangle with a vertex
    on or behind the eye plane gets the whole plane (-inf, inf)."""
    ahead, x, y, _ = window_vertices(positions, indices, model, view_projection, size)
    lo = np.stack([x.min(axis=1), y.min(axis=1)], axis=1) - 1.0
    hi = np.stack([x.max(axis=1), y.max(axis=1)], axis=1) + 1.0
    lo[~ahead], hi[~ahead] = -np.inf, np.inf
    return lo, hi


def meets_boxes(boxes, rects):
    """K×T: whether each triangle's screen box (screen_boxes' (lo, hi), T of them) meets each of K pixel boxes
    (x0, y0, x1, y1)."""
    lo, hi = boxes
    r = np.asarray(rects, np.float64).reshape(-1, 4)[:, :, None]
    return (hi[:, 0] >= r[:, 0]) & (lo[:, 0] <= r[:, 2]) & (hi[:, 1] >= r[:, 1]) & (lo[:, 1] <= r[:, 3])


def meets_box(boxes, box):
    """Per triangle, whether its screen box (screen_boxes' (lo, hi)) meets the pixel box (x0, y0, x1, y1)."""
    return meets_boxes(boxes, [box])[0]


def depth_tiles(depth):
    """(min, max) of the depth over each EQUAL_TILE × EQUAL_TILE tile (edge tiles over the pixels they hold),
    leaving out pixels at the far plane's depth (nothing drawn there; `may_pass_equal` keeps any triangle
    that reaches that depth): a tile of only such pixels has the empty range (inf, −inf)."""
    t = EQUAL_TILE
    h, w = depth.shape
    padded = np.pad(np.asarray(depth, np.float32), ((0, -h % t), (0, -w % t)), mode="edge")
    tiles = padded.reshape(padded.shape[0] // t, t, padded.shape[1] // t, t)
    far = tiles == FAR_DEPTH
    return np.where(far, np.inf, tiles).min(axis=(1, 3)), np.where(far, -np.inf, tiles).max(axis=(1, 3))


def depth_quantum(depth_format: str) -> float:
    """The absolute margin `may_pass_equal` adds for a depth format: a 24-bit unorm buffer holds (and the shading
    pass compares) depth rounded to steps of 1/(2²⁴ − 1), more than EQUAL_MARGIN of a far face's small z under
    reversed Z; two steps cover the read-back depth's rounding and the rasterised depth's.  float32: none."""
    return 0.0 if depth_format.startswith("depth32") else 2.0 / (2 ** 24 - 1)


def may_pass_equal(positions, indices, model, view_projection, size, tiles, quantum: float = 0.0):
    """Per triangle: whether it may pass a depth test `equal` at some pixel of the depth it will be shaded on,
    given as `tiles` (depth_tiles: its range per tile) — False only when no tile its screen box meets (the box one
    pixel wider each side) has a depth range meeting the triangle's vertices' depth range (± EQUAL_MARGIN,
    relative, ± `quantum`, the depth format's: depth_quantum): rasterised depth is an affine interpolation of the
    vertices' window z, so the triangle passes nowhere.  Triangles with a vertex on or behind the eye plane, and boxes over EQUAL_SPAN tiles wide, are kept."""
    ahead, x, y, z = window_vertices(positions, indices, model, view_projection, size)
    width, height = size
    zmin, zmax = z.min(axis=1), z.max(axis=1)
    lo = zmin - EQUAL_MARGIN * np.abs(zmin) - quantum - 1e-30
    hi = zmax + EQUAL_MARGIN * np.abs(zmax) + quantum + 1e-30
    x0 = np.clip(np.floor(np.where(ahead, x.min(axis=1), 0)) - 1, 0, width).astype(np.int64)
    x1 = np.clip(np.ceil(np.where(ahead, x.max(axis=1), 0)) + 1, 0, width).astype(np.int64)  # exclusive
    y0 = np.clip(np.floor(np.where(ahead, y.min(axis=1), 0)) - 1, 0, height).astype(np.int64)
    y1 = np.clip(np.ceil(np.where(ahead, y.max(axis=1), 0)) + 1, 0, height).astype(np.int64)
    empty = (x0 >= x1) | (y0 >= y1)  # no pixel of the target
    tmin, tmax = tiles
    t = EQUAL_TILE
    tx0, ty0 = x0 // t, y0 // t
    tw, th = np.maximum(x1 - 1, x0) // t - tx0 + 1, np.maximum(y1 - 1, y0) // t - ty0 + 1
    big = (tw > EQUAL_SPAN) | (th > EQUAL_SPAN)
    hit = np.zeros(len(ahead), bool)
    ids = np.flatnonzero(ahead & ~empty & ~big)
    if ids.size:  # every (triangle, tile of its box) pair at once
        counts = tw[ids] * th[ids]
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        k = np.arange(int(counts.sum())) - np.repeat(starts, counts)
        span = np.repeat(tw[ids], counts)
        ty, tx = np.repeat(ty0[ids], counts) + k // span, np.repeat(tx0[ids], counts) + k % span
        meets = (tmin[ty, tx] <= np.repeat(hi[ids], counts)) & (tmax[ty, tx] >= np.repeat(lo[ids], counts))
        hit[ids] = np.logical_or.reduceat(meets, starts)
    reaches_far = (lo <= FAR_DEPTH) & (hi >= FAR_DEPTH)
    return ~ahead | (~empty & (big | reaches_far)) | hit


class _Masks(dict):
    """Per record, facing_masks in this view, computed when first asked for."""

    def __init__(self, tables, view_projection, size):
        super().__init__()
        self.tables, self.view_projection, self.size = tables, view_projection, size

    def __missing__(self, r):
        arrays = self.tables.prims[r].mesh.render
        self[r] = facing_masks(arrays.positions, arrays.indices, self.tables.models[r], self.view_projection, self.size)
        return self[r]

    def side(self, r, cull: Cull):
        """Per triangle, whether it may face the side a draw culling `cull` keeps (not certainly back / front)."""
        return ~self[r][1] if cull is Cull.BACK else ~self[r][0]

    def screen(self, r):
        arrays = self.tables.prims[r].mesh.render
        return screen_boxes(arrays.positions, arrays.indices, self.tables.models[r], self.view_projection, self.size)


class _Chunks:
    """Index ranges gathered into one index buffer."""

    def __init__(self):
        self.parts, self.first = [], 0

    def add(self, data) -> tuple:
        """(first index, count) of `data` in the buffer."""
        first = self.first
        self.parts.append(data)
        self.first += data.size
        return first, data.size

    def add_per_box(self, tris, screen, side, boxes) -> list:
        """Per box, (first, count) of the triangles among `side` (mesh order) whose screen box meets it."""
        box, tri = np.nonzero(meets_boxes(screen, boxes) & side)  # box after box, mesh order within each
        counts = 3 * np.bincount(box, minlength=len(boxes))
        first, _ = self.add(tris[tri].ravel())
        starts = first + np.concatenate([[0], np.cumsum(counts)[:-1]])
        return list(zip(starts.tolist(), counts.tolist()))

    def buffer(self, gpu):
        data = np.concatenate(self.parts) if self.parts else np.zeros(0, np.uint32)
        if not data.size:  # no range, or only empty ones: a buffer can't be empty
            data = np.zeros(3, np.uint32)
        return int(data.size), gpu.device.create_buffer_with_data(data=np.ascontiguousarray(data, np.uint32).tobytes(),
                                                                   usage=BU.INDEX)


def _triangles(tables, r):
    return np.asarray(tables.prims[r].mesh.render.indices, np.uint32).reshape(-1, 3)


class FacingIndices:
    """One index buffer holding, per record, its "not back" and "not front" triangles (see the module), and
    per merged draw (a tuple of records of one mesh, stage.PassWriter.draw_many) the triangles that can face
    the kept side for any of its records: the GPU culls the rest per instance, as it did per draw."""

    def __init__(self, gpu, tables, view_projection, size, records, merged=(), shaded=(), boxed=()):
        """`shaded`: ((record, cull), keep) per shading draw whose triangles were tested against the depth it
        is shaded on (may_pass_equal): its range, key ("shade", record), holds only its side's triangles kept.
        `boxed`: (record, box) per draw scissored to a pixel box (x0, y0, x1, y1): its ranges, key ("box", record,
        box), leave out the triangles whose screen box (one pixel wider) misses it — the scissor drops every
        fragment of those, so the draw writes the same pixels."""
        chunks, self.ranges, masks = _Chunks(), {}, _Masks(tables, view_projection, size)
        for key in sorted(set(records)) + sorted(set(merged)):
            group = key if isinstance(key, tuple) else (key,)
            tris = _triangles(tables, group[0])
            front = np.logical_and.reduce([masks[r][0] for r in group])  # certainly front for every record
            back = np.logical_and.reduce([masks[r][1] for r in group])
            self.ranges[key] = {Cull.BACK: chunks.add(tris[~back].ravel()), Cull.FRONT: chunks.add(tris[~front].ravel())}
        for (r, cull), keep in shaded:
            self.ranges.setdefault(("shade", r), {})[cull] = chunks.add(_triangles(tables, r)[masks.side(r, cull) & keep].ravel())
        boxes_of: dict = {}
        for r, box in sorted(boxed):
            boxes_of.setdefault(r, []).append(box)
        for r, boxes in boxes_of.items():
            tris, screen = _triangles(tables, r), masks.screen(r)
            for cull in (Cull.BACK, Cull.FRONT):
                for box, span in zip(boxes, chunks.add_per_box(tris, screen, masks.side(r, cull), boxes)):
                    self.ranges.setdefault(("box", r, box), {})[cull] = span
        self.index_count, self.buffer = chunks.buffer(gpu)

    def range(self, key, cull: Cull):
        """(first index, count) of the triangles a draw of `key` (a record, or a merged draw's tuple of records)
        culling `cull` keeps, or None: the mesh's own."""
        per = self.ranges.get(key)
        return None if per is None else per.get(cull)


class InsideIndices:
    """Per shaded record, the triangles whose world box meets the intersection box of a product it is shaded in
    (the meeting of that product's intersected solids' world boxes, grown by `margin`), in mesh order, in one
    index buffer: a view's shading draws before any depth was read back (stage._shading_draws, a moving camera's
    every frame).  The product's surface lies inside every intersected solid, so a triangle outside that box
    shades none of it; `margin` covers the depth bias, which moves a subtracted solid's pushed face along its
    pixel's ray (csg_clip.wgsl).  Only for SCS products seen from outside (not `general`): a record also shaded
    in another product keeps its whole mesh."""

    def __init__(self, gpu, tables, products, margin: float):
        chunks, self.ranges = _Chunks(), {}
        boxes: dict = {}  # record -> its products' intersection boxes; None: keep the whole mesh
        for p in products:
            lo = tables.world_boxes[p.intersected, 0].max(axis=0) - margin
            hi = tables.world_boxes[p.intersected, 1].min(axis=0) + margin
            for r in list(p.intersected) + list(p.subtracted):
                if p.algorithm != "scs" or p.general or boxes.get(r, []) is None:
                    boxes[r] = None
                else:
                    boxes.setdefault(r, []).append((lo, hi))
        for r, around in boxes.items():
            if around is None:
                continue
            tris = _triangles(tables, r)
            m = tables.models[r]
            corners = (np.asarray(tables.prims[r].mesh.render.positions) @ m[:3, :3].T + m[:3, 3])[tris]  # (triangles, 3, 3)
            t_lo, t_hi = corners.min(axis=1), corners.max(axis=1)
            keep = np.zeros(len(tris), bool)
            for lo, hi in around:
                keep |= np.all((t_lo <= hi) & (lo <= t_hi), axis=1)
            if not keep.all():
                self.ranges[r] = chunks.add(tris[keep].ravel())
        _, self.buffer = chunks.buffer(gpu)

    def range(self, key):
        """(first index, count) of the triangles record `key`'s shading draw keeps, or None: the mesh's own."""
        return self.ranges.get(key)


class IndexSource:
    """Binds, in one render pass, the index buffer each draw reads: the plan's facing ranges for a draw that
    culls a side (when the plan has them), else the `inside` ranges (InsideIndices) where given, else the mesh's
    own; a buffer already bound is not bound again."""

    def __init__(self, rp, facing: FacingIndices | None, inside: InsideIndices | None = None):
        self.rp, self.facing, self.inside, self.bound = rp, facing, inside, None

    def bind(self, key, mesh, cull: Cull):
        """(first index, index count) of the draw of `key` (a record or a merged tuple; `mesh` its GpuMesh)
        under `cull`."""
        r = self.facing.range(key, cull) if self.facing is not None and cull is not Cull.NONE else None
        inside = self.inside.range(key) if r is None and self.inside is not None else None
        if r is not None:
            buffer, first, count = self.facing.buffer, *r
        elif inside is not None:
            buffer, first, count = self.inside.buffer, *inside
        else:
            buffer, first, count = mesh.index_buffer, 0, mesh.index_count
        if buffer is not self.bound:
            self.rp.set_index_buffer(buffer, "uint32")
            self.bound = buffer
        return first, count


class TileIndices:
    """The triangles each per-tile draw of a view's box sampling needs (scs.sample_boxes draws a push or a shading
    draw once per tile, scissored to it, with an occlusion query each): per (record, cull) and tile, in one index
    buffer, the triangles that may face the drawn side and whose screen box (one pixel wider) meets the tile, in
    mesh order.  The scissor drops every fragment of the others, and the GPU culls those certainly facing the
    culled side, so each tile's draw writes and counts the same samples as the whole mesh's; on lavapipe the
    dropped triangles' vertex work and setup were most of the sampling's cost (each is submitted once per tile)."""

    def __init__(self, gpu, tables, view_projection, size, draws):
        """`draws`: {(record, cull): [tile, ...]} (Cull.BACK or Cull.FRONT: the draw's pass state's)."""
        chunks, masks = _Chunks(), _Masks(tables, view_projection, size)
        self.ranges = {(r, cull): chunks.add_per_box(_triangles(tables, r), masks.screen(r), masks.side(r, cull), tiles)
                       for (r, cull), tiles in draws.items()}
        _, self.buffer = chunks.buffer(gpu)
