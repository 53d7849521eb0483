"""Procedural, tileable height fields for the surface-detail demos (no downloaded assets), and the
tangent-space normal map of a height field.

Every field is an H×W float32 array in [0, 1] (1 the highest), deterministic for its seed, and tiles:
it is a continuous function of the texture coordinates that repeats with period 1 in u and in v, so
the texels across an edge continue each other.  Orientation: row j of the array is row j of the image as
stored (row 0 the top), and a mesh's uv has v = 0 at the bottom of the image (OpenGL), so texel (j, i)
is centred at u = (i + 0.5)/W, v = 1 − (j + 0.5)/H.
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import InputError
from ...scene.height_map import MAX_SIZE, MIN_SIZE, check_height_field

#: Sines per tileable noise field (random integer frequencies up to NOISE_FREQUENCY, random phases).
NOISE_WAVES = 24
NOISE_FREQUENCY = 12
#: Pixel × site pairs per chunk of stones' per-pixel tables (offsets to every site).
CHUNK_PAIRS = 1 << 21


# --------------------------------------------------------------------------- parameters and sampling


def _number(value, what: str, lo: float, hi: float, *, whole: bool = False, open_lo: bool = False) -> float:
    """`value` as a float (an int when `whole`) in [lo, hi] (lo excluded when `open_lo`); else one sentence."""
    kind = (int, np.integer) if whole else (int, float, np.integer, np.floating)
    ok = isinstance(value, kind) and not isinstance(value, (bool, np.bool_)) and math.isfinite(value) \
        and (lo < value if open_lo else lo <= value) and value <= hi
    if not ok:
        number = "a whole number" if whole else "a number"
        raise InputError(f"{what} must be {number} from {lo:g} to {hi:g}{' (excluded)' if open_lo else ''}, got {value!r}")
    return int(value) if whole else float(value)


def _check_size(size) -> int:
    return int(_number(size, "a height field's size", MIN_SIZE, MAX_SIZE, whole=True))


def texel_uv(size: int) -> tuple[np.ndarray, np.ndarray]:
    """size×size u and v of the texel centres (module docstring: v grows up the image, towards row 0)."""
    centres = (np.arange(size) + 0.5) / size
    return np.meshgrid(centres, 1.0 - centres, indexing="xy")


def _broadcasting(h):
    """h(u, v) taking numbers or arrays of any broadcastable shapes (float64 arrays of the common shape)."""
    def field(u, v):
        return h(*np.broadcast_arrays(np.asarray(u, np.float64), np.asarray(v, np.float64)))

    return field


def _sample(size, field) -> np.ndarray:
    """field(u, v) at the texel centres of a size×size tile, as the float32 [0, 1] array every generator returns."""
    u, v = texel_uv(_check_size(size))
    return np.clip(field(u, v), 0.0, 1.0).astype(np.float32)


def _seed(seed) -> np.random.Generator:
    return np.random.default_rng(_number(seed, "a height field's seed", 0, 2 ** 63 - 1, whole=True))


def tileable_noise(rng: np.random.Generator, waves: int = NOISE_WAVES, frequency: int = NOISE_FREQUENCY):
    """A smooth noise function n(u, v) in [−1, 1] with period 1 in u and v: random sines with integer
    frequencies (so each repeats across the tile) and amplitudes falling as 1/frequency."""
    k = rng.integers(-frequency, frequency + 1, size=(waves, 2))
    k[(k == 0).all(axis=1), 0] = 1  # no constant term
    amplitude = 1.0 / np.hypot(k[:, 0], k[:, 1])
    amplitude /= amplitude.sum()
    phase = rng.random(waves) * 2.0 * np.pi

    def noise(u, v):
        argument = 2.0 * np.pi * (u[..., None] * k[:, 0] + v[..., None] * k[:, 1]) + phase
        return (amplitude * np.sin(argument)).sum(-1)

    return noise


def rounded(t):
    """A quarter-circle edge profile: 0 at t = 0 rising with infinite slope to 1 at t >= 1 (a rounded edge)."""
    t = np.clip(t, 0.0, 1.0)
    return np.sqrt(1.0 - (1.0 - t) ** 2)


def _wrapped(d):
    """Offsets along a period-1 axis folded into [−½, ½]: the nearest copy across the tile's edges."""
    return d - np.round(d)


# --------------------------------------------------------------------------- the fields


def bricks_function(rows=8, columns=4, mortar=0.06, bevel=0.04, seed=0):
    """The continuous field `bricks` samples (see there), as h(u, v)."""
    rows = _number(rows, "the number of brick rows", 2, 1024, whole=True)
    if rows % 2:
        raise InputError(f"the number of brick rows must be even (a running bond repeats every two rows), got {rows}")
    columns = _number(columns, "the number of bricks per row", 1, 1024, whole=True)
    mortar = _number(mortar, "the mortar width (a fraction of a brick's height)", 0.0, 0.5)
    bevel = _number(bevel, "the brick bevel (a fraction of a brick's height)", 0.0, 0.5 - mortar / 2)
    rng = _seed(seed)
    face = 1.0 - 0.2 * rng.random((rows, columns))  # each brick's own height
    roughness = tileable_noise(rng)
    aspect = rows / columns  # a brick's width in brick heights

    def h(u, v):
        y = (1.0 - v) * rows  # brick rows counted down the image
        row = np.floor(y).astype(np.int64)
        x = u * columns + 0.5 * (row % 2)  # running bond: every other row shifted by half a brick
        column = np.floor(x).astype(np.int64)
        fy, fx = y - row, x - column
        # Distance to the nearest joint's centre line, in brick heights.
        joint = np.minimum(np.minimum(fy, 1.0 - fy), np.minimum(fx, 1.0 - fx) * aspect)
        edge = (joint - mortar / 2) / bevel if bevel > 0 else (joint > mortar / 2).astype(float)
        brick = face[row % rows, column % columns] + 0.04 * roughness(u, v)
        bed = 0.12 + 0.05 * roughness(v, u)  # the mortar, set back
        return bed + (brick - bed) * rounded(edge)

    return _broadcasting(h)


def bricks(size=256, rows=8, columns=4, mortar=0.06, bevel=0.04, seed=0) -> np.ndarray:
    """A brick wall in running bond: `rows` courses (even, so the bond repeats) of `columns` bricks each,
    each brick's face at its own height (seeded jitter) with a slight roughness, joints of mortar `mortar`
    wide set back below the faces, the bricks' edges rounded over `bevel` (both fractions of a brick's height)."""
    return _sample(size, bricks_function(rows, columns, mortar, bevel, seed))


def _relaxed_sites(rng: np.random.Generator, cells: int, iterations: int = 3, grid: int = 64) -> np.ndarray:
    """cells×2 points of the unit torus spread evenly: random, then Lloyd-relaxed on a grid (wrapping)."""
    sites = rng.random((cells, 2))
    g = (np.arange(grid) + 0.5) / grid
    points = np.stack(np.meshgrid(g, g, indexing="xy"), -1).reshape(-1, 2)
    for _ in range(iterations):
        offsets = _wrapped(points[:, None, :] - sites[None])  # P×C×2, each to the nearest copy of each site
        nearest = np.argmin((offsets ** 2).sum(-1), axis=1)
        moved = offsets[np.arange(len(points)), nearest]
        for c in range(cells):
            mine = nearest == c
            if mine.any():
                sites[c] = (sites[c] + moved[mine].mean(axis=0)) % 1.0
    return sites


def stones_function(cells=24, seed=0):
    """The continuous field `stones` samples (see there), as h(u, v)."""
    cells = _number(cells, "the number of stones", 2, 4096, whole=True)
    rng = _seed(seed)
    sites = _relaxed_sites(rng, cells)
    top = 0.75 + 0.25 * rng.random(cells)  # each stone's own height
    roughness = tileable_noise(rng)
    spacing = 1.0 / math.sqrt(cells)
    gap, round_over, softness = 0.05 * spacing, 0.4 * spacing, 0.06 * spacing

    def border_distance(points):
        """(nearest site, a rounded distance to its cell's border) per point: a soft minimum (scale
        `softness`) of the distances to the bisectors with every other site, so the stones' outlines
        are rounded polygons and their domes have no ridges along the cells' medial axes."""
        offsets = _wrapped(points[:, None, :] - sites[None])  # P×C×2, to each site's nearest copy
        nearest = np.argmin((offsets ** 2).sum(-1), axis=1)
        own = offsets[np.arange(len(points)), nearest]  # point − the nearest site
        # Every site's copies around the nearest one's, so bisectors across the tile's edge count too.
        shifts = np.stack(np.meshgrid([-1, 0, 1], [-1, 0, 1]), -1).reshape(-1, 2)
        other = (offsets[:, None, :, :] + shifts[None, :, None, :]).reshape(len(points), -1, 2)  # point − a copy
        separation = np.linalg.norm(other - own[:, None, :], axis=-1)  # |that copy − the nearest site|
        to_bisector = ((other ** 2).sum(-1) - (own ** 2).sum(-1)[:, None]) / np.maximum(2.0 * separation, 1e-12)
        to_bisector[separation < 1e-12] = np.inf  # the nearest site itself
        closest = to_bisector.min(axis=1)
        spread = np.exp(-(to_bisector - closest[:, None]) / softness).sum(axis=1)
        return nearest, closest - softness * np.log(spread)

    def h(u, v):
        points = np.stack([u.ravel(), v.ravel()], -1)
        nearest, border = np.empty(len(points), np.int64), np.empty(len(points))
        chunk = max(1, CHUNK_PAIRS // (9 * cells))
        for s in range(0, len(points), chunk):
            nearest[s:s + chunk], border[s:s + chunk] = border_distance(points[s:s + chunk])
        nearest, border = nearest.reshape(u.shape), border.reshape(u.shape)
        stone = top[nearest] + 0.06 * roughness(u, v)
        sand = 0.05 + 0.04 * roughness(v, u)
        return sand + (stone - sand) * rounded((border - gap) / round_over)

    return _broadcasting(h)


def stones(size=256, cells=24, seed=0) -> np.ndarray:
    """Cobblestones: a Voronoi pattern of `cells` evenly spread stones (distances wrap around the tile),
    each a rounded dome at its own height rising from the sand between them."""
    return _sample(size, stones_function(cells, seed))


def rivets_function(grid=6, radius=0.18, seed=0):
    """The continuous field `rivets` samples (see there), as h(u, v)."""
    grid = _number(grid, "the rivet grid", 1, 256, whole=True)
    radius = _number(radius, "the rivet radius (a fraction of the grid spacing)", 0.0, 0.4, open_lo=True)
    rng = _seed(seed)
    heads = 0.9 + 0.1 * rng.random((grid, grid))  # each rivet head's own height
    roughness = tileable_noise(rng)
    plate, groove, groove_width = 0.35, 0.05, 0.05  # levels; the seams' half-width in grid spacings
    seams = 2 if grid % 2 == 0 else 1  # seams between rivets: at the tile's edge, and its middle if grid is even
    # A spherical cap of base radius r and height c (grid spacings): sphere radius (r² + c²)/(2c).
    c = 0.6 * radius
    sphere = (radius ** 2 + c ** 2) / (2 * c)

    def h(u, v):
        gu, gv = u * grid, (1.0 - v) * grid
        iu, iv = np.floor(gu).astype(np.int64), np.floor(gv).astype(np.int64)
        r = np.hypot(gu - iu - 0.5, gv - iv - 0.5)  # to the nearest rivet's centre
        cap = (np.sqrt(np.maximum(sphere ** 2 - r ** 2, 0.0)) - (sphere - c)) / c
        seam = np.minimum(np.abs(_wrapped(u * seams)), np.abs(_wrapped(v * seams))) * grid / seams
        sheet = plate + 0.02 * roughness(u, v) - (plate - groove) * np.clip(1.0 - seam / groove_width, 0.0, 1.0)
        head = heads[iv % grid, iu % grid]
        return np.where(r < radius, sheet + (head - sheet) * np.clip(cap, 0.0, 1.0), sheet)

    return _broadcasting(h)


def rivets(size=256, grid=6, radius=0.18, seed=0) -> np.ndarray:
    """A riveted metal plate: grid×grid rivets, spherical caps of base radius `radius` (a fraction of the
    grid spacing) on a slightly uneven plate crossed by panel seams between the rivets (grooves along the
    tile's edges, and its middle lines when `grid` is even)."""
    return _sample(size, rivets_function(grid, radius, seed))


#: (ku, kv, amplitude) per wave: 0.5 ± 0.5 at most.
DEFAULT_WAVES = ((2, 1, 0.25), (0, 3, 0.15), (5, -2, 0.1))


def sines_function(waves=DEFAULT_WAVES):
    """The continuous field `sines` samples (see there), as h(u, v)."""
    try:
        table = [tuple(w) for w in waves]
    except TypeError:
        table = None
    if not table or any(len(w) not in (3, 4) for w in table):
        raise InputError(f"sines' waves must be (ku, kv, amplitude) or (ku, kv, amplitude, phase) tuples, got {waves!r}")
    for w in table:
        for value in w[:2]:
            _number(value, "a wave's frequency (whole periods per tile, so it tiles)", -4096, 4096, whole=True)
        for value in w[2:]:
            _number(value, "a wave's amplitude and phase", -1e6, 1e6)
    ku, kv = (np.array([w[n] for w in table], np.float64) for n in (0, 1))
    amplitude = np.array([w[2] for w in table], np.float64)
    phase = np.array([w[3] if len(w) == 4 else 0.0 for w in table], np.float64)
    if np.abs(amplitude).sum() > 0.5:
        raise InputError(f"sines' amplitudes add up to {np.abs(amplitude).sum():g}, more than 0.5: the field would leave [0, 1]")

    def h(u, v):
        return 0.5 + (amplitude * np.sin(2.0 * np.pi * (u[..., None] * ku + v[..., None] * kv) + phase)).sum(-1)

    return _broadcasting(h)


def sines(size=256, waves=DEFAULT_WAVES) -> np.ndarray:
    """h(u, v) = 0.5 + Σ a·sin(2π(ku·u + kv·v) + φ) at the texel centres, for each wave (ku, kv, a) or
    (ku, kv, a, φ): whole frequencies (so it tiles), Σ|a| <= 0.5 (so it stays in [0, 1]).  The same
    formula as reference/surface.analytic_sines with offset 0.5 and each wave written (a, ku, kv, φ) there."""
    return _sample(size, sines_function(waves))


# --------------------------------------------------------------------------- normal maps


def normal_map_from_height(height, depth_over_texel: float) -> np.ndarray:
    """H×W×3 float in [0, 1]: the tangent-space normal map (n = 2·rgb − 1, +Y up / OpenGL convention, +x = +u,
    +y = +v where v grows UP the image, i.e. towards row 0) of the height field whose height 1 is
    `depth_over_texel` texels above 0; central differences, wrapping.

    With z(x, y) = h·depth_over_texel in texels, n = normalize(−∂z/∂x, −∂z/∂y, 1), where ∂z/∂x is
    (z[j, i+1] − z[j, i−1]) / 2 and ∂z/∂y is (z[j−1, i] − z[j+1, i]) / 2 (row j − 1 is one texel up)."""
    z = check_height_field(height).astype(np.float64) * _number(
        depth_over_texel, "a normal map's depth_over_texel (texels of height 1)", 0.0, 1e6, open_lo=True)
    dz_dx = (np.roll(z, -1, axis=1) - np.roll(z, 1, axis=1)) / 2.0
    dz_dy = (np.roll(z, 1, axis=0) - np.roll(z, -1, axis=0)) / 2.0
    n = np.stack([-dz_dx, -dz_dy, np.ones_like(z)], -1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return ((n + 1.0) / 2.0).astype(np.float32)
