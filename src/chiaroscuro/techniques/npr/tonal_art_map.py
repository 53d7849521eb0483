"""Tonal art maps (Praun, Hoppe, Webb & Finkelstein, "Real-time hatching", SIGGRAPH 2001; TECHNIQUES.md §17):
the procedural bake behind pen-and-ink hatching (hatching.py), numpy only.

A map is TONES stroke textures (lightest to darkest) × LEVELS mip levels (`size`, size/2, ... down to
COARSEST texels), each texel the ink coverage in [0, 1] of a square tile that repeats.  Two properties make it
a tonal art map rather than six pictures:

- nested: the strokes of a tone are drawn first into the next darker one, which adds its own, so a lighter
  tone's ink is inside every darker tone's (blending two neighbouring tones never makes strokes flicker in
  and out, only fade);
- mip-consistent: a stroke is drawn into each level at that level's own resolution with the same width in
  texels (not a filtered copy of the finest level, which would turn strokes into grey), and every level is
  filled until its own mean darkness reaches the tone's target.  Strokes are placed coarsest level first and
  added to every finer level too, as the paper does: a finer level holds the coarser level's strokes (each
  thinner relative to the tile) plus its own, so its strokes stay as wide in pixels as the coarse level's.

Tones 1–3 are hatching in one direction; tones 4–6 cross it, alternating the two directions (the paper's
figure 1).  The bake is deterministic in its parameters (a seeded generator) and cached in the process.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

#: Number of tones of a map (the paper's six, packed in two RGB textures of three: hatching.py).
TONES = 6
#: The target mean darkness of tone k = 1..6: evenly between paper (0) and solid ink (1), both implicit.
TARGETS = tuple((k + 1) / (TONES + 1) for k in range(TONES))
#: The coarsest level's size in texels: coarser levels hold too few texels for one stroke to change the
#: tone by less than a few per cent, so the chain stops here (the sampler clamps to it).
COARSEST = 16
#: Tones from this one (0-based) on cross the first direction (crosshatching).
FIRST_CROSSING_TONE = 3


@dataclass(frozen=True)
class TonalArtMap:
    """levels[l]: TONES × n × n uint8 ink coverage (255 = ink) of level l (n = size / 2^l); darkness[k]: tone
    k's mean ink coverage, averaged over the levels (what the shader blends by); level_darkness: L × TONES."""

    levels: tuple
    darkness: tuple
    level_darkness: np.ndarray

    @property
    def size(self) -> int:
        return int(self.levels[0].shape[1])


def _segment_coverage(px, py, ax, ay, bx, by, half_width):
    """Ink coverage of the pixels centred at (px, py) by a segment a–b of half-width `half_width`: 1 inside,
    falling linearly to 0 over one pixel at the edge (a box filter of the stroke's edge)."""
    dx, dy = bx - ax, by - ay
    t = np.clip(((px - ax) * dx + (py - ay) * dy) / np.maximum(dx * dx + dy * dy, 1e-12), 0.0, 1.0)
    distance = np.hypot(px - (ax + t * dx), py - (ay + t * dy))
    return np.clip(half_width + 0.5 - distance, 0.0, 1.0)


def draw_strokes(ink: np.ndarray, strokes: np.ndarray, width: float) -> None:
    """Draw strokes (K × 4: x0, y0, x1, y1 in tile units [0, 1), the tile repeating) into one level's n × n ink
    coverage, `width` texels wide at this level's resolution; ink only grows (np.maximum: opaque ink)."""
    n = ink.shape[0]
    if len(strokes) == 0:
        return
    ends = strokes * n
    length = np.hypot(ends[:, 2] - ends[:, 0], ends[:, 3] - ends[:, 1])
    samples = int(np.ceil(2 * length.max())) + 2  # points along each stroke, half a texel apart
    s = np.linspace(0.0, 1.0, samples)
    along_x = ends[:, 0, None] + s * (ends[:, 2] - ends[:, 0])[:, None]
    along_y = ends[:, 1, None] + s * (ends[:, 3] - ends[:, 1])[:, None]
    reach = int(np.ceil(width / 2 + 0.5))
    offsets = np.arange(-reach, reach + 1)
    ox, oy = np.meshgrid(offsets, offsets, indexing="xy")
    # The texels around every sample point: K × samples × neighbourhood, then their exact coverage.
    tx = np.floor(along_x)[..., None] + ox.ravel()
    ty = np.floor(along_y)[..., None] + oy.ravel()
    a = [ends[:, i, None, None] for i in range(4)]
    coverage = _segment_coverage(tx + 0.5, ty + 0.5, *a, width / 2)
    keep = coverage > 0
    np.maximum.at(ink, (ty[keep].astype(np.int64) % n, tx[keep].astype(np.int64) % n), coverage[keep])


class _Strokes:
    """Where strokes go: centres from the R2 low-discrepancy sequence (Roberts 2018) from a random start, so
    each batch spreads evenly over the tile instead of clumping; directions ± a few degrees and lengths in
    [length/2, length] of the tile drawn at random: a hand's irregular hatching."""

    PLASTIC = 1.32471795724474602596  # the plastic number: R2's steps are its inverse powers
    STEP = np.array([1.0 / PLASTIC, 1.0 / PLASTIC ** 2])

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)
        self.start = self.rng.random(2)
        self.drawn = 0

    def batch(self, count: int, direction: float, length: float) -> np.ndarray:
        index = np.arange(self.drawn, self.drawn + count)[:, None]
        self.drawn += count
        centre = (self.start + index * self.STEP) % 1.0
        angle = direction + self.rng.normal(0.0, np.radians(3.0), count)
        half = 0.5 * length * self.rng.uniform(0.5, 1.0, count)
        d = np.stack([np.cos(angle), np.sin(angle)], axis=1) * half[:, None]
        return np.concatenate([centre - d, centre + d], axis=1)


def _fill_level(strokes, inks, level, target, direction, length, width):
    """Add strokes to level `level` and every finer one (inks[:level + 1]) until level `level`'s mean darkness
    reaches `target`: in batches sized from the remaining deficit, then one stroke at a time, so the level
    overshoots its target by at most about one stroke's coverage."""
    n = inks[level].shape[0]
    per_stroke = 0.75 * length * n * width / (n * n)  # a stroke's expected coverage on blank paper
    mean = inks[level].mean()
    while mean < target:
        count = max(1, int(0.5 * (target - mean) / (per_stroke * max(1.0 - mean, 0.05))))
        batch = strokes.batch(count, direction, length)
        for finer in range(level + 1):
            draw_strokes(inks[finer], batch, width)
        mean = inks[level].mean()


@functools.lru_cache(maxsize=8)
def tonal_art_map(size: int = 256, stroke_width: float = 1.0, stroke_length: float = 0.3, seed: int = 1) -> TonalArtMap:
    """The nested, mip-consistent tonal art map of TONES tones, `size` texels at level 0 (a power of two ≥
    COARSEST), strokes `stroke_width` texels wide at every level and up to `stroke_length` tiles long."""
    levels = int(np.log2(size // COARSEST)) + 1
    inks = [np.zeros((size >> l, size >> l), np.float64) for l in range(levels)]
    strokes = _Strokes(seed)
    maps = np.zeros((levels, TONES) + (0, 0)).tolist()
    for tone, target in enumerate(TARGETS):
        for level in reversed(range(levels)):  # coarsest first: its strokes go into every finer level
            direction = 0.0 if tone < FIRST_CROSSING_TONE or (tone - FIRST_CROSSING_TONE) % 2 else np.pi / 2
            _fill_level(strokes, inks, level, target, direction, stroke_length, stroke_width)
        for level in range(levels):
            maps[level][tone] = np.round(inks[level] * 255.0).astype(np.uint8)
    stacks = tuple(np.stack(m) for m in maps)
    for stack in stacks:
        stack.flags.writeable = False
    level_darkness = np.array([[float(t.mean()) / 255.0 for t in stack] for stack in stacks])
    level_darkness.flags.writeable = False
    return TonalArtMap(stacks, tuple(float(d) for d in level_darkness.mean(axis=0)), level_darkness)
