"""Texture-space diffusion (the lecture's "texture-space approaches" and "light map" slides; Green, GPU Gems
1 ch. 16.4; d'Eon & Luebke, GPU Gems 3 ch. 14): the subsurface slot "texture-space-diffusion".

Stage "diffusion" (VISIBILITY + 8: after the shadow maps and their in-pass lookups, before shading), per object
whose material has its own TextureSpaceDiffusion, or every object with a non-overlapping uv layout and no
subsurface of its own where the recipe holds one (`-t diffusion`):

1. light map (diffusion_light_map.wgsl): the mesh drawn with its uvs as positions, NDC = 2·uv − 1, each texel
   E = Σ_i vis_i · radiance_i · max(N·L_i, 0) at the texel's world point (the object's surface slot applies:
   normal maps bend N), plus the stretch map, world units per texel along u and v (|∂p/∂x|, |∂p/∂y|): that one
   depends on the mesh, its transform and the choice only, so it (its gutter and its coarser levels) is drawn when
   one of them changes and kept while only the light does (the pass then writes the irradiance alone).
   vis_i: the shadow maps' in-pass lookups (light-space positions: valid in uv space).  The screen-space
   visibility masks (shadow volumes, planar shadows, the lookup pass) index camera pixels, which the uv-space
   pass cannot read: lights shadowed that way are left out of the light map (screen_space_lights), and the
   shading pass gives them the BRDF's own diffuse with their shadows, undiffused.
2. gutter (diffusion_blur.wgsl `fs_dilate`): each texel outside every chart within `gutter` texels of one takes
   its nearest chart texel's value (the nearest texel is found once per mesh and size, by scipy's distance
   transform of the uv coverage), so bilinear reads at chart borders and the blurs do not pull in black: the map
   copied, then one pass drawn over the gutter texels only.
3. blurs (`fs_blur_u`, `fs_blur_v`): the profile R(r) = Σ_k w_k G(v_k, r) (G a 2-D Gaussian of variance v per
   axis) as separable blurs, along u then v, each pass along v accumulating w_k · G_k into its level's sum
   (blended into one target where the device blends float32, SUM_PASS; else added to the sum so far in the
   shader).  On full resolution the chain is d'Eon's incremental one: pass k blurs the previous Gaussian by
   variance v_k − v_{k−1} (Gaussians compose by adding variances); its first two Gaussians, where both are narrow
   enough for taps one texel apart in every texel (direct_pair: d'Eon's first two on the head), are blurred
   directly from the map as a pair (`fs_blur_u_pair`, `fs_blur_v_pair`): one pass along u reads each tap once for
   both and writes both (two targets), one along v writes their weighted sum and the second (the chain's next
   source): two passes instead of four, the taps the first's pass along u read shared (lavapipe pays per tap
   read and about as much again per pass).  The blur's standard deviation in texels is
   sqrt(Δv) · scale / (world units per texel): from the stretch map (stretch=True) or one figure for the whole mesh
   (√(world area / uv area) / size).  2·TAPS + 1 taps, one texel apart up to σ = TAPS/3 texels
   (exactly a discrete correlation where every tap is covered), spaced ⌈3σ/TAPS⌉ texels beyond (d'Eon's sparse
   taps); only the charts and their gutter are blurred, normalised over the covered taps (no dark chart rims),
   and only they are drawn (map_regions: rectangles of whole texels; the head's are 55 % of its map), every map
   0 beyond them.
   A narrow Gaussian stops at the first tap weighing under 2⁻²⁵ of the centre (below float32's resolution of
   the weights' total), as a weight of 0 in a loop of constant length: each pass reads the taps its widest σ
   (at the stretch map's narrowest texel) can weigh (taps_read; lavapipe paid for a per-tap exit test on every
   lane): d'Eon's first at 1024² reads 3 taps on the head, the others 9.  The pass along u leaves the world units
   per texel along v in its output's alpha (its coverage), so the pass along v reads no stretch map.
   Wide Gaussians on coarser levels (d'Eon & Luebke discuss computing them at reduced resolution; blur_plan): one
   whose σ is ≥ COARSE_FROM (3) full-resolution texels is blurred on the map downsampled 2× or 4× (the coarsest
   level where it stays ≥ 1.5 texels wide: a quarter or a sixteenth of the texels per pass).  The map is
   downsampled level by level first (`fs_downsample`); a level's first Gaussian is blurred directly from the map
   there by its whole variance, the chain going on incrementally from it on that level; levels are blurred
   coarsest first and each level's last pass along v adds the coarser level's sum, upsampled (no pass of its
   own; `fs_add_coarser` only for a level without Gaussians).  Both resamplings are a tent (linear interpolation
   and its transpose), which spreads any delta by ¾ of a finer texel² per axis about its own position (a 2×2 box
   moves a delta on an even texel by ½ texel): a level's first blur takes both off its variance, in its texels²,
   so the mean and variance of each Gaussian are the configured ones; it goes down only as far as its whole
   variance in the widest texel exceeds what the resampling adds.  Both normalise over covered texels (no dark
   rims).  On the head at 1024²: d'Eon's σ 0.19–1.81 mean texels at full resolution (the first two as a pair),
   3.4 and 6.6 on level 1 (6.6 is too narrow in the widest texels, 2.79× the mean, for level 2's resampling).
   A level's last Gaussian writes its sum alone (no later pass reads its blurred map).
4. shading (diffusion.wgsl): subsurface_params zeroes the albedo the BRDF sees for the light map's lights, subsurface_light adds
   albedo · the diffused irradiance read at s.uv; the specular stays the BRDF's, shadowed as usual.

The gutter and blur passes are fragment passes (lavapipe writes render targets a tile at a time and storage
textures a texel at a time: half the cost of compute passes).  Every map is rgba32float read with textureLoad
(exact texels: the oracles read them back as float32; rgba16float maps, half the bytes, measured 1.13× slower
on lavapipe: a frame's process CPU time, frames interleaved).  The maps a pass reads at many texels (the blur
sources, the coarser sums, the shading pass's diffused map) are bound as read-only storage textures: lavapipe loads
their texels at half the cost of a sampled texture's (9 taps over a 1024² map: 7.1 vs 15.0 ms a pass); the others
(the stretch map, the sum so far: one texel each) stay sampled.  The light
map depends on the lights and the geometry, not on the camera: it is redrawn only when the scene changes
(Scene.version, as the shadow maps are) or the recipe changes its inputs (shadows on or off), unless
cache=False (a moving light's cost, the bench's fair figure).
"""

from __future__ import annotations

import weakref
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ...gpu.flags import BU, SS, TU
from ...gpu.layout import register_generated
from ...gpu.pipelines import VertexLayout, bind_group_layout, render_pipeline
from ...gpu.state import FULLSCREEN, Blend, Cull, PassState
from ...render.context import VISIBILITY, Stage
from ...reference import checks
from ...render.recipe import Options, is_real
from ...render.registry import Card
from ...render.renderer import light_kind_constants, material_constants
from ...render.shading import DEFAULT_FILLS, SLOT_KINDS, MaterialSlot, Slot, SlotFill, slot_spec
from ...render.varyings import KINDS, fragment_entries, suffix, vertex_entries
from ...scene.material import Subsurface
from ..shadows import shadow_map

#: d'Eon & Luebke's skin profile (GPU Gems 3 ch. 14, table 14-1): six Gaussians, variance in mm² and RGB weight
#: (each channel's weights sum to 1: the profile conserves energy).
SKIN_PROFILE = ((0.0064, (0.233, 0.455, 0.649)), (0.0484, (0.100, 0.336, 0.344)), (0.187, (0.118, 0.198, 0.0)),
                (0.567, (0.113, 0.007, 0.007)), (1.99, (0.358, 0.004, 0.0)), (7.41, (0.078, 0.0, 0.0)))
PROFILES = {"skin": SKIN_PROFILE}
MAX_GAUSSIANS = 8
#: The widest blur, in world units (√variance × scale): beyond it the float32 blur chain overflows to NaN.
MAX_WIDTH = 1e6
#: Taps each side of a blur pass (override TAPS of diffusion_blur.wgsl): 9 in all.
TAPS = 4
#: A tap weighing less than this (the centre weighs 1) is left out, with all beyond it (diffusion_blur.wgsl).
NEGLIGIBLE = 2.0 ** -25
#: taps_read's margin on the widest σ in texels: the stretch map's texels are float32 derivatives of float32
#: positions, within about 1e-4 of the triangles' figures in float64 near the origin (_texel_range also takes off
#: the positions' quantisation, which grows with their distance from it).
TEXEL_MARGIN = 1.01
#: The light map's texel format: float32, exact for the oracles; written as a render target and storage.
MAP_FORMAT = "rgba32float"
#: A Gaussian at least this wide (σ of the whole Gaussian, in full-resolution texels) is blurred on a coarser level
#: (the map downsampled 2× or 4×: a quarter or a sixteenth of the texels per pass) ...
COARSE_FROM = 3.0
#: ... the coarsest (at most MAX_LEVEL) where it stays at least this wide in that level's texels.
COARSE_SIGMA = 1.5
MAX_LEVEL = 2
#: The overlap check's raster (texels per side of the unit uv square).
OVERLAP_RASTER = 512
#: Overlapping uvs: more than this fraction of the charts' texels covered twice (a shared edge covers none).
OVERLAP_FRACTION = 1e-3


def _whole(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _profile(value):
    """The profile as ((variance, (r, g, b)), ...) sorted by variance, or None when malformed."""
    if isinstance(value, str):
        return PROFILES.get(value)
    try:
        rows = [(float(v), tuple(float(c) for c in w)) for v, w in value]
    except (TypeError, ValueError):
        return None
    ok = (1 <= len(rows) <= MAX_GAUSSIANS and all(np.isfinite(v) and v > 0 and len(w) == 3 and all(np.isfinite(w))
                                                  and min(w) >= 0 for v, w in rows)
          and sum(sum(w) for _, w in rows) > 0)
    return tuple(sorted(rows)) if ok else None


@dataclass(frozen=True)
class TextureSpaceDiffusion(Options, Subsurface):
    """Irradiance in the object's uv layout, blurred by a sum of Gaussians, read back by uv (module docstring).

    `size`: the light map's texels per side (16–8192, at most the device's largest texture).  `profile`: "skin"
    (d'Eon's six Gaussians, variances in mm²) or a list of up to 8 (variance, (r, g, b) weight) pairs in profile
    units².  `scale`: world units per profile unit (0.01: a mm profile on a model whose unit is 10 cm... or a head
    about 2 units tall).  `stretch`: scale each texel's blur by the uv layout's local distortion (else one figure
    for the mesh).  `gutter`: texels the charts are dilated by (0–64).  `cache`: keep the light map while the
    scene does not change (False: redraw it every frame)."""

    size: int = 1024
    profile: object = "skin"
    scale: float = 0.01
    stretch: bool = True
    gutter: int = 4
    cache: bool = True

    slot_name = "texture-space-diffusion"

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "size", int(self.size))
        object.__setattr__(self, "gutter", int(self.gutter))
        object.__setattr__(self, "profile", _profile(self.profile))  # hashable, sorted: the cache keys use it
        object.__setattr__(self, "scale", float(self.scale))

    def check(self, name):
        if not (_whole(self.size) and 16 <= self.size <= 8192):
            raise InputError(f"{name['size']} must be a whole number of texels from 16 to 8192, got {self.size!r}")
        if _profile(self.profile) is None:
            raise InputError(f"{name['profile']} must be 'skin' or a list of 1 to {MAX_GAUSSIANS} (variance > 0, "
                             f"(r, g, b) weights ≥ 0) pairs, not all weights 0, got {self.profile!r}")
        if not (is_real(self.scale) and np.isfinite(self.scale) and self.scale > 0):
            raise InputError(f"{name['scale']} must be a positive number (world units per profile unit), got {self.scale!r}")
        widest = float(np.sqrt(max(v for v, _ in _profile(self.profile)))) * float(self.scale)
        if not widest <= MAX_WIDTH:
            raise InputError(f"{name['profile']}'s widest Gaussian × {name['scale']} is {widest:.3g} world units; it must be "
                             f"at most {MAX_WIDTH:g} (the blur runs in float32): choose a smaller scale or variance")
        if not isinstance(self.stretch, (bool, np.bool_)):
            raise InputError(f"{name['stretch']} must be True or False (stretch correction), got {self.stretch!r}")
        if not (_whole(self.gutter) and 0 <= self.gutter <= 64):
            raise InputError(f"{name['gutter']} must be a whole number of texels from 0 to 64, got {self.gutter!r}")
        if not isinstance(self.cache, (bool, np.bool_)):
            raise InputError(f"{name['cache']} must be True or False, got {self.cache!r}")

    def check_mesh(self, mesh, name: str):
        problem = uv_layout_problem(mesh)
        if problem is not None:
            raise InputError(f"object {name!r} {problem}, so texture-space diffusion cannot hold its light in one light "
                             "map: give its mesh a non-overlapping uv layout inside [0, 1]², or choose another subsurface "
                             "(cs.Absorption) or none")

    def passes(self) -> tuple:
        """((standard deviation in world units, rgb weight), ...): the incremental blurs of the profile."""
        out, previous = [], 0.0
        for variance, weight in self.profile:
            out.append((float(np.sqrt(variance - previous)) * self.scale, weight))
            previous = variance
        return tuple(out)


# -- the uv layout ------------------------------------------------------------------------------------------------
def uv_coverage(uvs: np.ndarray, triangles: np.ndarray, n: int = OVERLAP_RASTER, edges: bool = False) -> np.ndarray:
    """n×n counts of the triangles whose uv image contains each texel centre ((i + ½)/n, row 0 at v = 0): 0
    outside the charts, 1 inside, 2+ where charts overlap.  A centre on an edge counts for none (strictly inside),
    or, `edges`, for every triangle it touches (no holes along shared edges)."""
    t = np.asarray(uvs, np.float64)[np.asarray(triangles, np.int64)] * n - 0.5  # texel-centre coordinates
    lo = np.clip(np.ceil(t.min(axis=1)), 0, n - 1).astype(np.int64)
    hi = np.clip(np.floor(t.max(axis=1)), 0, n - 1).astype(np.int64)
    spans = np.maximum(hi - lo + 1, 0)
    spans[(t.max(axis=1) < 0).any(axis=1) | (t.min(axis=1) > n - 1).any(axis=1)] = 0
    counts = spans[:, 0] * spans[:, 1]
    tri = np.repeat(np.arange(len(t)), counts)
    local = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    x = lo[tri, 0] + local % np.maximum(spans[tri, 0], 1)
    y = lo[tri, 1] + local // np.maximum(spans[tri, 0], 1)
    a, b, c = t[tri, 0], t[tri, 1], t[tri, 2]

    def edge(p, q):  # twice the signed area of (p, q, texel centre)
        return (q[:, 0] - p[:, 0]) * (y - p[:, 1]) - (q[:, 1] - p[:, 1]) * (x - p[:, 0])

    area = ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    sign = np.sign(area)
    eps = (-1e-9 if edges else 1e-9) * np.abs(area)
    inside = (sign != 0) & (edge(b, c) * sign > eps) & (edge(c, a) * sign > eps) & (edge(a, b) * sign > eps)
    cover = np.zeros((n, n), np.int64)
    np.add.at(cover, (y[inside], x[inside]), 1)
    return cover


def uv_layout_problem(mesh) -> str | None:
    """Why `mesh`'s uvs cannot hold one light map (a clause: "has no texture coordinates", ...), or None."""
    if not mesh.has_uvs:
        return "has no texture coordinates"
    r = mesh.render
    uvs = r.uvs.astype(np.float64)
    if uvs.min() < -1e-6 or uvs.max() > 1 + 1e-6:
        return f"has uvs outside the unit square (from {uvs.min():.3g} to {uvs.max():.3g})"
    cover = uv_coverage(uvs, r.indices)
    covered = int((cover > 0).sum())
    twice = int((cover > 1).sum())
    if covered == 0:
        return "has uvs of no area"
    if twice > OVERLAP_FRACTION * covered:
        return f"has overlapping uvs ({100.0 * twice / covered:.1f} % of its charts' texels are covered twice)"
    return None


_LAYOUT_PROBLEMS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def accepts(mesh) -> bool:
    """Whether a frame-wide TextureSpaceDiffusion takes this mesh (uvs that hold a light map; cached per mesh)."""
    if mesh not in _LAYOUT_PROBLEMS:
        _LAYOUT_PROBLEMS[mesh] = uv_layout_problem(mesh)
    return _LAYOUT_PROBLEMS[mesh] is None


_GUTTERS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()  # Mesh -> {(size, gutter): index texels}


def gutter_sources(mesh, size: int, gutter: int) -> np.ndarray:
    """size×size uint32 (texture rows: row 0 at v = 1): for each texel outside every chart whose nearest chart
    texel (Euclidean, scipy's distance transform of the uv coverage) lies within `gutter` texels, that texel's
    index row·size + column; every other texel its own index (cached per mesh, size and gutter)."""
    from scipy.ndimage import distance_transform_edt

    cached = _GUTTERS.setdefault(mesh, {})
    key = (size, gutter)
    if key not in cached:
        r = mesh.render
        # Centres on edges count (the rasteriser covers those on shared edges once); a source on a chart's outer
        # edge the rasteriser left empty gives nothing (the dilation then keeps the texel empty).
        covered = uv_coverage(r.uvs, r.indices, size, edges=True)[::-1] > 0
        own = np.arange(size * size, dtype=np.uint32).reshape(size, size)
        if gutter == 0 or not covered.any():
            cached[key] = own
        else:
            distance, (rows, cols) = distance_transform_edt(~covered, return_indices=True)
            cached[key] = np.where(distance <= gutter, rows * size + cols, own).astype(np.uint32)
    return cached[key]


def texel_rectangles(mask: np.ndarray) -> np.ndarray:
    """Rectangles (column0, row0, column1, row1, ends exclusive) whose union is the True texels of `mask`: each
    row's runs, a run of rows with the same runs merged into one rectangle."""
    padded = np.zeros((mask.shape[0], mask.shape[1] + 2), np.int8)
    padded[:, 1:-1] = mask
    out, open_rows = [], {}  # (column0, column1) -> first row, for the runs of the rows so far
    for row in range(mask.shape[0] + 1):
        edges = np.flatnonzero(np.diff(padded[row])) if row < mask.shape[0] else np.empty(0, np.int64)
        runs = set(zip(edges[0::2].tolist(), edges[1::2].tolist()))
        for run in set(open_rows) - runs:
            out.append((run[0], open_rows.pop(run), run[1], row))
        for run in runs - set(open_rows):
            open_rows[run] = row
    return np.array(sorted(out, key=lambda r: (r[1], r[0])), np.int64).reshape(-1, 4)


def rectangle_triangles(rects: np.ndarray, size: int) -> np.ndarray:
    """Two triangles per texel rectangle as float32 NDC (x, y) vertices (6 per rectangle) of a size² map, row 0
    at NDC y = +1: a draw that covers exactly those texels' centres."""
    x0, y0, x1, y1 = (rects.T.astype(np.float64) / size) * 2.0
    x0, x1, y0, y1 = x0 - 1.0, x1 - 1.0, 1.0 - y0, 1.0 - y1
    corners = np.stack([np.stack(c, -1) for c in ((x0, y0), (x1, y0), (x0, y1), (x0, y1), (x1, y0), (x1, y1))], 1)
    return corners.reshape(-1, 2).astype(np.float32)


_REGIONS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()  # Mesh -> {(size, gutter): _regions}


def map_regions(mesh, size: int, gutter: int) -> tuple:
    """(gutter texels, blurred texels) of a size² light map as texel rectangles (texel_rectangles): the texels the
    gutter pass fills, and those the blurs can find covered (the charts as the rasteriser may cover them, their
    gutter, one texel more for centres within rounding of an edge); outside them every map stays 0.  Cached per
    mesh, size and gutter."""
    return _regions(mesh, size, gutter)[:2]


def _regions(mesh, size: int, gutter: int) -> tuple:
    """map_regions' rectangles and the blurred texels' mask (size×size bool, texture rows)."""
    from scipy.ndimage import binary_dilation

    cached = _REGIONS.setdefault(mesh, {})
    if (size, gutter) not in cached:
        sources = gutter_sources(mesh, size, gutter)
        gutter_texels = sources != np.arange(size * size, dtype=np.uint32).reshape(size, size)
        r = mesh.render
        covered = uv_coverage(r.uvs, r.indices, size, edges=True)[::-1] > 0
        blurred = binary_dilation(covered | gutter_texels, np.ones((3, 3), bool))
        cached[(size, gutter)] = (texel_rectangles(gutter_texels), texel_rectangles(blurred), blurred)
    return cached[(size, gutter)]


_TEXEL_SIZES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()  # Mesh -> √(world area / uv area)


def texel_world_size(mesh, size: int) -> float:
    """World units per light-map texel, one figure for the whole mesh (stretch=False): √(world area / uv area) / size
    (object space: the object's transform scales it, diffusion.py `_uniform_stretch`; the ratio cached per mesh:
    a numpy pass over its triangles, which cost a moving light's frame 10–40 ms of Python)."""
    if mesh not in _TEXEL_SIZES:
        _TEXEL_SIZES[mesh] = _world_per_uv(mesh)
    return _TEXEL_SIZES[mesh] / size


def _world_per_uv(mesh) -> float:
    r = mesh.render
    p = r.positions.astype(np.float64)[r.indices.astype(np.int64)]
    t = r.uvs.astype(np.float64)[r.indices.astype(np.int64)]
    world = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum()
    d1, d2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    uv = 0.5 * np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]).sum()
    return float(np.sqrt(world / max(uv, 1e-30)))


# -- GPU state ----------------------------------------------------------------------------------------------------
#: The light-map pass: every triangle lands in the uv square however its uvs wind (mirrored charts), so no culling;
#: no depth (charts do not overlap: check_mesh) and the map is overwritten, not blended.
UV_SPACE = PassState(depth=None, cull=Cull.NONE)
LIGHT_MAP_SHADER = "techniques/subsurface/diffusion_light_map.wgsl"
BLUR_SHADER = "techniques/subsurface/diffusion_blur.wgsl"
register_generated("techniques/subsurface/diffusion_entries.wgsl",
                   "// Generated by techniques/subsurface/diffusion.py (render/varyings.py's entries): edit those.\n\n"
                   + vertex_entries("vs_light_map", "uv_space_vertex(v)") + "\n\n"
                   + fragment_entries("fs_light_map", "light_map_texel", "LightMapTexel") + "\n\n"
                   + fragment_entries("fs_light_map_irradiance", "light_map_irradiance", "@location(0) vec4<f32>") + "\n")

_TEX = (SS.FRAGMENT, "unfilterable-texture", None)
#: A map read at many texels per fragment: a read-only storage texture (diffusion_blur.wgsl: half the cost per texel
#: read on lavapipe).
_MAP = (SS.FRAGMENT, "read-only-storage-texture", MAP_FORMAT)
#: The dilation: irradiance and stretch in, each texel's source (r32uint); both dilated out as its render targets.
DILATE_LAYOUT = ((1,) + _MAP, (2,) + _TEX, (6, SS.FRAGMENT, "uint-texture", None))
#: A blur pass: its parameters, source, stretch map, the sum so far, the coarser level's sum (a level's last pass
#: along v adds it), a pair's second map along u; the blurred map (and the new sum) its targets.
BLUR_LAYOUT = ((0, SS.FRAGMENT, "uniform", False), (1,) + _MAP, (2,) + _TEX, (3,) + _TEX, (4,) + _MAP, (5,) + _MAP)
#: The downsampling to a coarser level: the chain's map and its stretch in; both, downsampled, its targets.
DOWNSAMPLE_LAYOUT = ((1,) + _MAP, (2,) + _TEX)
#: A level's sum gaining the coarser level's: a map of this level (its coverage), its sum so far (the in-shader
#: sum) and the coarser sum in.
ADD_COARSER_LAYOUT = ((1,) + _MAP, (3,) + _TEX, (4,) + _MAP)
#: ACCUMULATE of diffusion_blur.wgsl: the pass along v adding to the sum by blending, or in the shader, starting
#: the sum (the first Gaussian) / adding the sum so far to it / its term (weight · blurred + the coarser sum)
#: computed in the shader and blended onto the sum.
BLENDED_SUM, FIRST_SUM, ADD_SUM, BLENDED_TERM = 0, 1, 2, 3
#: The gutter and blur passes: rectangles of whole texels, each texel written once (no depth, no blend).
MAP_PASS = FULLSCREEN
#: A pass along v where float32 blends, from a level's second term on (the first is written, FIRST_SUM, so no
#: target is cleared): target 0, the sum, gains the blend constant (the Gaussian's rgb weight) ·
#: blurred and keeps blurred's coverage; the sum is read by no shader, so it needs no second texture to ping-pong.
SUM_PASS = PassState(depth=None, cull=Cull.NONE, blend=Blend("constant", "one", "add", "one", "zero", "add"))
#: A level's last pass along v where float32 blends and it adds the coarser sum too (BLENDED_TERM): the shader's
#: term added to the sum as it is (no weight to scale it by: the coarser sum has none), blurred's coverage kept.
TERM_PASS = PassState(depth=None, cull=Cull.NONE, blend=Blend("one", "one", "add", "one", "zero", "add"))

DIFFUSION_SLOT = Slot("subsurface", "texture-space-diffusion", "techniques/subsurface/diffusion.wgsl",
                      layout=((48,) + _MAP,))


#: blur_plan: a Gaussian may go down to a level where, in the widest texel, the resampling adds up to this
#: fraction more than its own variance (the issue's moment tolerance, 2 %).
LEVEL_TOLERANCE = 0.02


def tent_variance(level: int) -> float:
    """Full-resolution texels² per axis that the tent resampling (diffusion_blur.wgsl) adds going down to `level` or
    up from it: ¾ of a texel² of each finer level passed, Σ_{l<level} ¾·4^l."""
    return (4.0 ** level - 1.0) / 4.0


def blur_plan(passes, per_texel: float, coarse: bool = True, widest: float | None = None) -> tuple:
    """((level, σ world units, rgb weight, texels² taken off), ...): where each Gaussian of `passes` (incremental
    σ, rgb weight) is blurred, and by how much.  Level 0 (full resolution) below COARSE_FROM texels (`per_texel`:
    world units per full-resolution texel), else the coarsest level (≤ MAX_LEVEL, never finer than the Gaussian
    before) where the whole Gaussian is ≥ COARSE_SIGMA texels wide.  On level 0 the chain is incremental (σ: the
    increment).  The first Gaussian on a coarser level is blurred directly from the irradiance downsampled to that
    level (σ: the whole Gaussian's), by less, in that level's texels², than its whole variance: the downsampling
    and the upsampling of its level's sum each add tent_variance(level); the Gaussians after it on the same level
    go on incrementally from it.  A Gaussian goes only as far down as its whole variance, in the widest texel's
    units (`widest`: the stretch map's largest world units per texel, else `per_texel`), is at least that less
    LEVEL_TOLERANCE (where a texel's own variance is smaller, the shader clamps it to the resampling's: that
    texel's Gaussian is then wider than configured by the difference), else it stays one level finer."""
    out, level, total = [], 0, 0.0
    unit = per_texel if widest is None else max(widest, per_texel)
    for sigma, weight in passes:
        total += sigma * sigma
        whole = float(np.sqrt(total))
        wide = whole / per_texel
        new, taken_off, blur = level, 0.0, float(sigma)
        if coarse and wide >= COARSE_FROM:
            new = max([level] + [lv for lv in range(MAX_LEVEL + 1) if wide / 2 ** lv >= COARSE_SIGMA])
        while new != level:
            taken_off = 2.0 * tent_variance(new) / 4.0 ** new
            if (whole / (unit * 2 ** new)) ** 2 * (1.0 + LEVEL_TOLERANCE) >= taken_off:
                blur = whole  # from the irradiance on the new level: the whole Gaussian
                break
            new, taken_off = new - 1, 0.0
        out.append((new, blur, weight, taken_off))
        level = new
    return tuple(out)


def taps_read(sigma: float, narrowest: float) -> int:
    """Taps each side a full-resolution blur pass of σ world units must read (TAPS_READ of diffusion_blur.wgsl) where
    no texel is narrower than `narrowest` world units: all TAPS where σ may reach TAPS/3 texels (the taps are then
    spaced and every one can weigh), else those weighing at least NEGLIGIBLE / 2 at the widest σ (the weights
    r^(k²), r = exp(−1/(2σ²)), grow with σ; the half covers the shader's float32 recurrence)."""
    widest_sigma = sigma / narrowest * TEXEL_MARGIN if narrowest > 0 else float("inf")
    if not widest_sigma < TAPS / 3.0:
        return TAPS
    r = np.exp(-0.5 / max(widest_sigma, 1e-4) ** 2)
    return sum(1 for k in range(1, TAPS + 1) if r ** (k * k) >= NEGLIGIBLE / 2)


def direct_pair(plan, narrowest: float) -> bool:
    """Whether encode_blurs blurs the first two Gaussians of `plan` (blur_plan) as a pair, directly from the
    source, both along u from the same taps (fs_blur_u_pair: one pass along u and one along v for both, instead of
    two each): both on level 0 and, by their whole σ in the narrowest texel (`narrowest` world units), narrow enough
    for taps one texel apart everywhere (σ < TAPS/3 texels, the margin of taps_read)."""
    if len(plan) < 2 or plan[0][0] != 0 or plan[1][0] != 0 or not narrowest > 0:
        return False
    whole = float(np.hypot(plan[0][1], plan[1][1]))
    return whole / narrowest * TEXEL_MARGIN < TAPS / 3.0


def level_size(size: int, level: int) -> int:
    """Texels per side of `level` of a size² map (each texel covers 2^level × 2^level finer ones, the last part-covered)."""
    return -(-size // 2 ** level)


def coarser_mask(mask: np.ndarray) -> np.ndarray:
    """The texels of the next coarser level whose downsampling tent (4×4 texels of `mask`'s level) touches a True
    texel of `mask`: those that can be covered there."""
    from scipy.ndimage import binary_dilation

    n, m = mask.shape[0], level_size(mask.shape[0], 1)
    grown = np.zeros((2 * m, 2 * m), bool)
    grown[:n, :n] = binary_dilation(mask, np.ones((3, 3), bool))
    return grown.reshape(m, 2, m, 2).any(axis=(1, 3))


class LevelRegions:
    """map_region of the texels the blurs draw on each level, made when first asked: level 0 `mask` (map_regions'
    blurred texels), each coarser level coarser_mask of the one above."""

    def __init__(self, gpu, mask: np.ndarray):
        self.gpu, self.masks, self.regions = gpu, {0: mask}, {}

    def mask(self, level: int) -> np.ndarray:
        if level not in self.masks:
            self.masks[level] = coarser_mask(self.mask(level - 1))
        return self.masks[level]

    def __call__(self, level: int):
        if level not in self.regions:
            mask = self.mask(level)
            self.regions[level] = map_region(self.gpu, texel_rectangles(mask), mask.shape[0])
        return self.regions[level]


def _map_texture(gpu, size: int, label: str):
    usage = TU.TEXTURE_BINDING | TU.STORAGE_BINDING | TU.RENDER_ATTACHMENT | TU.COPY_SRC | TU.COPY_DST
    return gpu.device.create_texture(label=label, size=(size, size, 1), format=MAP_FORMAT, usage=usage)


def _map_with(gpu, texels: np.ndarray, label: str):
    """A view of a map texture (_map_texture: bound as the blur passes bind maps) holding n×n×4 float32 `texels`."""
    n = texels.shape[0]
    texture = _map_texture(gpu, n, label)
    gpu.queue.write_texture({"texture": texture}, np.ascontiguousarray(texels, np.float32).tobytes(),
                            {"bytes_per_row": n * 16, "rows_per_image": n}, (n, n, 1))
    return texture.create_view()


def blur_params(gpu, sigma: float, per_texel, weight, taken_off: float = 0.0, pair=(0.0, (0.0, 0.0, 0.0))) -> dict:
    """The BlurPass uniform (diffusion_blur.wgsl): σ in world units; world units per texel along u and v where no
    stretch map is read; texels² taken off the variance (blur_plan); the Gaussian's rgb weight in the profile; a
    pair's second Gaussian (whole σ in world units, rgb weight)."""
    record = np.array([sigma, per_texel[0], per_texel[1], taken_off, *weight, 0, pair[0], 0, 0, 0, *pair[1], 0],
                      np.float32)
    return gpu.uniform(record.tobytes(), "diffusion blur pass")


#: The vertices of a map region: NDC (x, y), rectangle_triangles.
REGION_VERTEX = VertexLayout(8, ((0, "float32x2", 0),))


def map_region(gpu, rects: np.ndarray, size: int):
    """(vertex buffer, vertex count) drawing the texel rectangles `rects` of a size² map (None: no texels)."""
    if len(rects) == 0:
        return None
    vertices = rectangle_triangles(rects, size)
    return gpu.buffer(vertices, BU.VERTEX, label="diffusion map region"), len(vertices)


def _draw(gpu, encoder, pass_name, ctx, entry, constants, layout, group, targets, region, state=MAP_PASS,
          blend_constant=None):
    """Record one pass over `region` (map_region) of the map: fragment `entry` of BLUR_SHADER writing `targets`
    (no pass where the region has no texels)."""
    if region is None:
        return
    pipeline = render_pipeline(gpu, BLUR_SHADER, state, (MAP_FORMAT,) * len(targets), None, (layout,),
                               vertex_layouts=(REGION_VERTEX,), vertex_entry="vs_region", fragment_entry=entry,
                               constants=constants)
    # "load": the texels outside the region keep their 0 (or, the gutter pass, the light map's copy).
    attachments = [{"view": view, "load_op": "load", "store_op": "store"} for view in targets]
    rp = (ctx.begin_render_pass(pass_name, depth=False, color_attachments=attachments) if ctx is not None
          else encoder.begin_render_pass(color_attachments=attachments))
    rp.set_pipeline(pipeline)
    rp.set_bind_group(0, group)
    if blend_constant is not None:
        rp.set_blend_constant(blend_constant)
    rp.set_vertex_buffer(0, region[0])
    rp.draw(region[1])
    rp.end()


def _sum_state(mode: int, blend_constant: tuple) -> tuple:
    """(pass state, blend constant) of a pass writing a term of a sum in ACCUMULATE `mode`: blended (SUM_PASS, the
    term's weight; TERM_PASS, weighed in the shader) or written (MAP_PASS)."""
    if mode == BLENDED_SUM:
        return SUM_PASS, blend_constant
    return (TERM_PASS if mode == BLENDED_TERM else MAP_PASS), None


def _group(gpu, layout, resources):
    return gpu.device.create_bind_group(layout=bind_group_layout(gpu, layout),
                                        entries=[{"binding": b, "resource": r} for b, r in resources])


#: The fragment entries of a blur pass along u and along v, and of a pair's (blurs_as_copies: the bench's floor).
_BLUR_ENTRIES = ("fs_blur_u", "fs_blur_v", "fs_blur_u_pair", "fs_blur_v_pair")


@contextmanager
def blurs_as_copies():
    """Within it, every blur pass copies its source texel (fs_copy_u, fs_copy_v: the same texels, targets, states,
    resamplings and sums, nothing read around a texel): the floor of the blur chain's cost (diffusion_cost(floor=True))."""
    global _BLUR_ENTRIES
    kept, _BLUR_ENTRIES = _BLUR_ENTRIES, ("fs_copy_u", "fs_copy_v", "fs_copy_u_pair", "fs_copy_v_pair")
    try:
        yield
    finally:
        _BLUR_ENTRIES = kept


def encode_blurs(gpu, encoder, source_view, stretch_view, passes, per_texel, stretch: bool, textures, regions, ctx=None,
                 coarse: bool = True, new_stretch: bool = True, texel_range: tuple | None = None):
    """Record the profile's blurs of `source_view` (rgba32float) on the levels blur_plan gives them (`coarse` False:
    every one at full resolution): the source (and its stretch map) downsampled to each coarser level first; then,
    coarsest level first, each level's Gaussians along u then v (incremental on the level, its first one from the
    level's source), their sum of weight · blurred accumulated, the last pass along v adding the coarser level's
    sum upsampled (a level without Gaussians: that sum alone, fs_add_coarser).  `textures`: BlurTextures of the
    map's size; `regions`: LevelRegions (every covered texel of the source at level 0).  `new_stretch` False: the
    coarser levels' stretch maps in `textures` are kept from a call with the same stretch map and passes
    (stretch=False: never read, never drawn); `texel_range`: the stretch map's smallest and largest world units
    per texel (stretch=True: the levels and the taps read follow them).  Returns the texture of the
    full-resolution sum.  Public for the oracles (a given map blurred exactly as the light map is)."""
    if stretch:  # an unknown range: every tap read, the plan by the mean texel
        narrowest, widest = texel_range if texel_range is not None else (0.0, None)
    else:
        narrowest, widest = min(per_texel), None
    plan = blur_plan(passes, float(np.mean(per_texel)), coarse, widest)
    blended = blended_sum(gpu)
    views = {}

    def view(level, i):
        if level not in views:
            views[level] = [t.create_view() for t in textures.level(level)]
        return views[level][i]

    gaussians = {}  # level -> Gaussians (or coarser sums) added to its sum so far
    sum_index = {}  # level -> index in textures.level(level) of its sum so far

    def add_to_sum(lv):
        """(target index, index read as the sum so far, ACCUMULATE mode) for one more term of lv's sum: the first
        written (no clear: the texels outside the regions stay 0), the others blended or added in the shader."""
        count = gaussians.get(lv, 0)
        gaussians[lv] = count + 1
        if blended:
            sum_index[lv] = 3
            return 3, 3, FIRST_SUM if count == 0 else BLENDED_SUM
        previous = sum_index.get(lv, 4)
        sum_index[lv] = 7 - previous  # 3 and 4 in turn
        return sum_index[lv], previous, FIRST_SUM if count == 0 else ADD_SUM

    deepest = max(level for level, *_ in plan)
    sources = {0: (source_view, stretch_view)}  # level -> (the source on it, its stretch map)
    for level in range(1, deepest + 1):  # the source downsampled level by level, into slot 0 and the stretch slot
        group = _group(gpu, DOWNSAMPLE_LAYOUT, ((1, sources[level - 1][0]), (2, sources[level - 1][1])))
        both = stretch and new_stretch
        _draw(gpu, encoder, f"diffusion downsample {level}", ctx, "fs_downsample" if both else "fs_downsample_map",
              (), DOWNSAMPLE_LAYOUT, group, (view(level, 0), view(level, -1))[:2 if both else 1], regions(level))
        sources[level] = (view(level, 0), view(level, -1))
    along_u, along_v, along_u_pair, along_v_pair = _BLUR_ENTRIES
    for level in range(deepest, -1, -1):
        coarser_sum = view(level + 1, sum_index[level + 1]) if level < deepest else None
        mine = [(k, p) for k, p in enumerate(plan) if p[0] == level]
        if not mine:  # no Gaussian here: the coarser sum, upsampled, is this level's
            total, sum_in, _ = add_to_sum(level)
            group = _group(gpu, ADD_COARSER_LAYOUT, ((1, sources[level][0]), (3, coarser_sum), (4, coarser_sum)))
            _draw(gpu, encoder, f"diffusion add level {level + 1}", ctx, "fs_add_coarser", (("ACCUMULATE", FIRST_SUM),),
                  ADD_COARSER_LAYOUT, group, (view(level, total),), regions(level))
            continue
        (current, current_stretch), slot = sources[level], 0
        scaled = tuple(float(t) * 2 ** level for t in per_texel)
        if level == 0 and direct_pair(plan, narrowest):  # the first two Gaussians in two passes (direct_pair)
            (_, first, w1, _), (_, second, w2, _) = plan[0], plan[1]
            whole = float(np.hypot(first, second))
            last = len(mine) == 2
            fold = last and coarser_sum is not None
            total, _, _ = add_to_sum(0)  # the level's sum begun (FIRST_SUM: written)
            gaussians[0] += 1  # two terms
            params = blur_params(gpu, first, scaled, w1, pair=(whole, w2))
            along_u_first, along_u_second, target = view(0, 2), view(0, 0), view(0, 1)
            groups = [_group(gpu, BLUR_LAYOUT, ((0, params), (1, src), (2, current_stretch), (3, current_stretch),
                                                (4, coarser_sum if fold else current_stretch), (5, second_src)))
                      for src, second_src in ((current, current_stretch), (along_u_first, along_u_second))]
            reads = taps_read(first, narrowest), taps_read(whole, narrowest)
            constants = (("TAPS", TAPS), ("NEGLIGIBLE", NEGLIGIBLE), ("STRETCH", bool(stretch)))
            _draw(gpu, encoder, "diffusion blur 0+1 u", ctx, along_u_pair, constants + (("TAPS_READ", max(reads)),),
                  BLUR_LAYOUT, groups[0], (along_u_first, along_u_second), regions(0))
            _draw(gpu, encoder, "diffusion blur 0+1 v", ctx, along_v_pair,
                  constants + (("TAPS_READ", reads[0]), ("TAPS_READ_SECOND", reads[1]), ("ADD_COARSER", fold)),
                  BLUR_LAYOUT, groups[1], (view(0, total),) if last else (view(0, total), target), regions(0))
            current, slot, mine = target, 1, mine[2:]
        for j, (k, (_, sigma, weight, taken_off)) in enumerate(mine):
            last = j == len(mine) - 1
            fold = last and coarser_sum is not None  # this pass adds the coarser sum
            slot = 1 if slot == 0 else 0  # level 0's slot 0 is free, a coarser level's holds its source (read first)
            target, between = view(level, slot), view(level, 2)
            total, sum_in, mode = add_to_sum(level)
            if fold and mode == BLENDED_SUM:
                mode = BLENDED_TERM
            params = blur_params(gpu, sigma, scaled, weight, taken_off)
            sum_view = current_stretch if blended else view(level, sum_in)  # blended: bound, never read
            extra = coarser_sum if fold else current_stretch  # bound, read only where ADD_COARSER
            group = {src: _group(gpu, BLUR_LAYOUT, ((0, params), (1, src), (2, current_stretch), (3, sum_view),
                                                    (4, extra), (5, current_stretch))) for src in (current, between)}
            read = taps_read(sigma, narrowest) if level == 0 else TAPS  # coarser levels: FIT_KERNEL widens the kernel
            constants = (("TAPS", TAPS), ("TAPS_READ", read), ("NEGLIGIBLE", NEGLIGIBLE), ("STRETCH", bool(stretch)),
                         ("FIT_KERNEL", level > 0), ("TAKES_OFF", taken_off > 0))
            name = f"diffusion blur {k}" + (f" (level {level})" if level else "")
            _draw(gpu, encoder, f"{name} u", ctx, along_u, constants, BLUR_LAYOUT, group[current], (between,),
                  regions(level))
            # The last Gaussian of a level writes the sum alone: no later pass reads its blurred map.
            targets = (view(level, total),) if last else (view(level, total), target)
            _draw(gpu, encoder, f"{name} v", ctx, along_v,
                  constants + (("ACCUMULATE", mode), ("ADD_COARSER", fold)), BLUR_LAYOUT, group[between], targets,
                  regions(level), *_sum_state(mode, tuple(weight) + (0.0,)))
            current = target
    return textures.level(0)[sum_index[0]]


def blended_sum(gpu) -> bool:
    """Whether the passes along v add to the sum by blending (the device blends float32 targets)."""
    return "float32-blendable" in gpu.features


class BlurTextures:
    """encode_blurs' size² MAP_FORMAT textures per level (level_size texels per side), made when a level is first
    used: two blurred maps, one between the axes, the sum (one target where it is blended, else two: the sum so far
    read, the new one written), and on coarser levels the stretch map downsampled (the last)."""

    def __init__(self, gpu, size: int):
        self.gpu, self.size, self.levels = gpu, size, {}

    def level(self, level: int) -> list:
        if level not in self.levels:
            count = (4 if blended_sum(self.gpu) else 5) + (1 if level else 0)
            n = level_size(self.size, level)
            self.levels[level] = [_map_texture(self.gpu, n, f"diffusion blur (level {level})") for _ in range(count)]
        return self.levels[level]

    def all(self) -> list:
        return [t for level in self.levels.values() for t in level]


def blur_texels(gpu, texels: np.ndarray, passes, per_texel=(1.0, 1.0), stretch: np.ndarray | None = None,
                coarse: bool = True) -> np.ndarray:
    """The profile's blurs (`passes`: (σ world units, rgb weight), ...) of an n×n×3 or ×4 float32 image on the GPU,
    read back as float32 n×n×4: exactly the light map's blur chain, on a given map (the oracles; `stretch`: an
    n×n×2 map of world units per texel, else `per_texel` everywhere; `coarse` False: every Gaussian at full
    resolution)."""
    n = texels.shape[0]
    rgba = np.ones((n, n, 4), np.float32)
    rgba[..., :texels.shape[2]] = texels[..., :4]
    source = _map_with(gpu, rgba, "diffusion blur input")
    stretch_view = source
    if stretch is not None:
        s = np.zeros((n, n, 4), np.float32)
        s[..., :2] = stretch
        stretch_view = _map_with(gpu, s, "diffusion stretch input")
    encoder = gpu.device.create_command_encoder(label="diffusion blur")
    total = encode_blurs(gpu, encoder, source, stretch_view, passes, per_texel, stretch is not None,
                         BlurTextures(gpu, n), LevelRegions(gpu, np.ones((n, n), bool)), coarse=coarse,
                         texel_range=None if stretch is None else (float(np.min(stretch)), float(np.max(stretch))))
    gpu.queue.submit([encoder.finish()])
    from ...gpu.readback import Readback

    return Readback(gpu).texture(total)


def encode_dilation(gpu, encoder, light, stretch, out_light, out_stretch, sources, region, ctx=None,
                    with_stretch: bool = True):
    """Record the gutter pass: (light, stretch) copied to (out_light, out_stretch), then each gutter texel (`region`,
    map_region) given the value of its nearest chart texel (`sources`: gutter_sources as an r32uint view): a copy
    is a memcpy on lavapipe, a pass over the whole map cost as much as the light map.  `with_stretch` False: the
    light alone (out_stretch kept)."""
    pairs = ((light, out_light), (stretch, out_stretch))[:2 if with_stretch else 1]
    for a, b in pairs:
        encoder.copy_texture_to_texture({"texture": a}, {"texture": b}, a.size)
    group = _group(gpu, DILATE_LAYOUT, ((1, light.create_view()), (2, stretch.create_view()), (6, sources)))
    _draw(gpu, encoder, "diffusion gutter", ctx, "fs_dilate" if with_stretch else "fs_dilate_light", (), DILATE_LAYOUT,
          group, tuple(b.create_view() for _, b in pairs), region)


class ObjectLightMap:
    """One object's light-map textures at one size: irradiance and stretch (render targets, then the dilation's
    ping-pong), the blurs' textures (blur_textures); `diffused`: the view the shading reads; `rendered`: what it holds."""

    def __init__(self, gpu, size: int):
        self.size = size
        self.light, self.stretch = _map_texture(gpu, size, "diffusion light map"), _map_texture(gpu, size, "diffusion stretch")
        self.drawn_mesh = None  # a weak reference to the mesh whose charts `light` holds (draw_light_map)
        self.gutter_light, self.gutter_stretch = _map_texture(gpu, size, "diffusion gutter"), _map_texture(gpu, size, "diffusion gutter")
        self.blurs = BlurTextures(gpu, size)
        self.rendered = None
        #: The lights the map holds (bit i: light i), as DIFFUSED_LIGHTS of the shading pass.
        self.lights = 0
        self.diffused_texture = self.diffused = None
        self.dilated = None  # (irradiance, stretch) after the gutter pass, the blurs' input
        self.gutter_key = self.gutter_view = None
        #: What the stretch map (its gutter and coarser levels) was drawn for (draw_light_map), None: not drawn.
        self.stretch_key = None
        self.texel_range = None  # the stretch map's smallest and largest world units per texel (with stretch_key)
        #: map_region of the gutter texels (None: no gutter texels) and LevelRegions of the blurred ones.
        self.gutter_region = self.blur_regions = None

    def chain(self) -> list:
        """The textures the gutter and blur passes write: 0 outside their regions."""
        return [self.gutter_light, self.gutter_stretch, *self.blurs.all()]


_STATE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()  # SceneGpu -> {id(object): ObjectLightMap}


def _forget(maps: dict, key: int, lm) -> None:
    if maps.get(key) is lm:
        del maps[key]


def _maps_of(scene_gpu) -> dict:
    maps = _STATE.get(scene_gpu)
    if maps is None:
        maps = _STATE[scene_gpu] = {}
    return maps


def _light_map_fills(ctx, index, obj) -> tuple:
    """The fills of the light-map pass: the object's surface slot (normal maps) and the frame's visibility
    (in-pass shadow-map lookups), the defaults elsewhere."""
    from ...render.shading import object_fills

    frame = object_fills(ctx, index, obj)
    keep = ("surface", "visibility")
    return tuple(f if kind in keep else DEFAULT_FILLS[kind] for kind, f in zip(SLOT_KINDS, frame))


def _uniform_stretch(obj, size) -> tuple:
    """World units per texel along u and v for stretch=False: the mesh's figure × the object's mean scale (of
    the affine part over w, as forward_vertex divides by it)."""
    m4 = np.asarray(obj.transform, np.float64)
    m = m4[:3, :3] / m4[3, 3] if np.all(m4[3, :3] == 0.0) and m4[3, 3] != 0.0 else m4[:3, :3]
    scale = abs(np.linalg.det(m)) ** (1.0 / 3.0)
    w = texel_world_size(obj.mesh, size) * scale
    return (w, w)


def _texel_range(obj, size) -> tuple:
    """(smallest, largest) world units per texel along u or v over the mesh's triangles: the stretch map's range
    ((0, 0) for a mesh of no uv area).  World points as forward_vertex places them (world.xyz / world.w: a
    homogeneous transform moves nothing).  The smallest less what float32 can take off it: the stretch map is the
    float32 dpdx of float32 world positions, quantised to their ulp (2⁻⁹ texel-lengths at 3·10⁴ units), so the
    figure is lowered by two ulps of the largest world coordinate (0 when that leaves nothing: every tap is read)."""
    r = obj.mesh.render
    m = np.asarray(obj.transform, np.float64)
    h = np.c_[r.positions.astype(np.float64), np.ones(len(r.positions))] @ m.T
    world = h[:, :3] / h[:, 3:]
    p = world[r.indices.astype(np.int64)]
    t = r.uvs.astype(np.float64)[r.indices.astype(np.int64)]
    dp = np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]], -1)  # T×3×2
    dt = np.stack([t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]], -1)  # T×2×2
    ok = np.abs(np.linalg.det(dt)) > 1e-20
    if not ok.any():
        return (0.0, 0.0)
    j = dp[ok] @ np.linalg.inv(dt[ok])  # ∂p/∂(u, v)
    lengths = np.linalg.norm(j, axis=1) / size
    quantum = 2.0 * float(np.spacing(np.float32(np.abs(world).max())))
    return (max(float(lengths.min()) - quantum, 0.0), float(lengths.max()))


def _gutter_view(ctx, lm, mesh, choice):
    """The gutter sources of this light map on the GPU and its regions (uploaded once per mesh, size and gutter;
    a light map that held another mesh's is cleared: its texels outside the new regions must be 0)."""
    gpu = ctx.gpu
    key = (id(mesh), choice.size, choice.gutter)
    if lm.gutter_key != key:
        if lm.gutter_key is not None:
            clear = {"load_op": "clear", "store_op": "store", "clear_value": (0.0, 0.0, 0.0, 0.0)}
            for texture in lm.chain():
                ctx.begin_render_pass("diffusion clear", depth=False, color_attachments=[
                    {"view": texture.create_view(), **clear}]).end()
        texels = gutter_sources(mesh, choice.size, choice.gutter)
        lm.gutter_view = gpu.texture(texels[..., None], "r32uint", "diffusion gutter sources")
        gutter, _, blurred = _regions(mesh, choice.size, choice.gutter)
        lm.gutter_region, lm.blur_regions = map_region(gpu, gutter, choice.size), LevelRegions(gpu, blurred)
        lm.gutter_key = key
    return lm.gutter_view


def screen_space_lights(ctx, visibility_fill) -> int:
    """The lights (bit i: light i) whose shadow this frame is a screen-space visibility mask the shading pass
    reads (shadow volumes, planar shadows, a shadow map's full-screen lookup): every shadowed light but those
    the visibility slot looks up itself (its MAPPED_LIGHTS: world-space lookups, valid in uv space)."""
    mapped = dict(visibility_fill.constants).get("MAPPED_LIGHTS", 0)
    return ctx.shadowed_lights & ~int(mapped)


def draw_light_map(ctx, index: int, obj, choice: TextureSpaceDiffusion) -> ObjectLightMap:
    """Object `index`'s diffused light map for this frame: drawn, dilated and blurred when out of date."""
    gpu = ctx.gpu
    if choice.size > gpu.max_texture_size:
        raise InputError(f"TextureSpaceDiffusion.size {choice.size} exceeds this device's largest texture "
                         f"({gpu.max_texture_size} texels per side); choose a smaller size")
    maps = _maps_of(ctx.scene_gpu)
    lm = maps.get(id(obj))
    if lm is None or lm.size != choice.size or lm.owner() is not obj:
        lm = maps[id(obj)] = ObjectLightMap(gpu, choice.size)
        lm.owner = weakref.ref(obj)
        # An object removed from its scene and dropped frees its light map's textures (8–9 size² rgba32float and the
        # coarser levels' 5–6 of a quarter and a sixteenth of that).
        weakref.finalize(obj, _forget, maps, id(obj), lm)
    fills = _light_map_fills(ctx, index, obj)
    lights = ((1 << len(ctx.scene.lights)) - 1) & ~screen_space_lights(ctx, fills[SLOT_KINDS.index("visibility")])
    # The shadow maps' generation: a map redrawn for new settings (its bias) keeps its texture, so the fills
    # alone would not tell.
    # A surface slot that follows the viewer (parallax, a distance map) draws another map from another camera.
    viewer = (ctx.camera.view.tobytes(), ctx.camera.orthographic) if any(f.slot.reads_view for f in fills) else None
    key = (ctx.scene.version, ctx.scene.structure_version, choice, lights, tuple(f.cache_key for f in fills),
           shadow_map.generation(ctx), _BLUR_ENTRIES, viewer)  # _BLUR_ENTRIES: a floor frame's copies are not a kept map
    if choice.cache and lm.rendered == key:
        return lm
    scene, sg = ctx.scene, ctx.scene_gpu
    shader, constants, group, spec_key, *_ = slot_spec(gpu, fills, sg.slot_specs)
    kinds = tuple(k for k in KINDS if any(f.slot.kind == k and f.slot.per_vertex for f in fills))
    # The stretch map (and its gutter and coarser levels) depends on the mesh, its transform and the choice only:
    # drawn when one of them changes, else kept (a moving light redraws the irradiance alone); never where the
    # blurs do not read it (stretch=False).
    stretch_key = (id(obj.mesh), obj.transform.tobytes(), choice)
    new_stretch = choice.stretch and lm.stretch_key != stretch_key
    if new_stretch:  # the stretch map's range, for blur_plan and taps_read (a numpy pass over the triangles: once per stretch map)
        lm.texel_range = _texel_range(obj, choice.size)
    fragment = "fs_light_map" if new_stretch else "fs_light_map_irradiance"
    entries = (f"vs_light_map{suffix(kinds)}", f"{fragment}{suffix(kinds)}")
    targets = (lm.light, lm.stretch)[:2 if new_stretch else 1]
    frame_constants = (("LIGHT_COUNT", len(scene.lights)), ("SHADOWED_LIGHTS", 0), ("LIGHT_MAP_LIGHTS", lights)) \
        + light_kind_constants(scene)
    bundle = sg.bundle(("diffusion light map", index, spec_key), shader + (LIGHT_MAP_SHADER,), lambda o: UV_SPACE,
                       (MAP_FORMAT,) * len(targets), None, entries[1], objects=(index,), constants=frame_constants,
                       extra_groups=ctx.unshadowed_groups(), object_constants=material_constants,
                       object_shading=lambda i: (shader + (LIGHT_MAP_SHADER,), constants, group, entries))
    clear = {"load_op": "clear", "store_op": "store", "clear_value": (0.0, 0.0, 0.0, 0.0)}
    # The irradiance is loaded, not cleared, where the map last held this mesh's charts: the pass covers the same
    # texels again (the coverage depends on the uvs alone) and those outside them are still 0 (a clear is a memset
    # of the whole map: 15 % of the pass on lavapipe). Not under a surface slot that may discard (Slot.writes_depth:
    # a distance map's traced ray that leaves the hull, which depends on the view): it covers fewer texels then.
    again = (lm.drawn_mesh is not None and lm.drawn_mesh() is obj.mesh
             and not any(f.slot.writes_depth for f in fills))
    ops = [{"load_op": "load", "store_op": "store"} if again else clear, clear][:len(targets)]
    rp = ctx.begin_render_pass(f"diffusion light map {index}", depth=False, color_attachments=[
        {"view": t.create_view(), **op} for t, op in zip(targets, ops)])
    rp.execute_bundles([bundle])
    rp.end()
    lm.drawn_mesh = weakref.ref(obj.mesh)
    sources = _gutter_view(ctx, lm, obj.mesh, choice)
    encode_dilation(gpu, ctx.encoder, lm.light, lm.stretch, lm.gutter_light, lm.gutter_stretch, sources,
                    lm.gutter_region, ctx, with_stretch=new_stretch)
    light, stretch = lm.dilated = lm.gutter_light, lm.gutter_stretch
    total = encode_blurs(gpu, ctx.encoder, light.create_view(), stretch.create_view(), choice.passes(),
                         _uniform_stretch(obj, choice.size), choice.stretch, lm.blurs, lm.blur_regions, ctx,
                         new_stretch=new_stretch, texel_range=lm.texel_range)
    lm.stretch_key = stretch_key if choice.stretch else None
    if lm.diffused_texture is not total:
        lm.diffused_texture = total
        lm.diffused = lm.diffused_texture.create_view()
    lm.rendered, lm.lights = key, lights
    return lm


def diffusion_fill(lm: ObjectLightMap) -> SlotFill:
    return SlotFill(DIFFUSION_SLOT, (("DIFFUSED_LIGHTS", lm.lights),), ((48, lm.diffused),), key=lm.diffused)


def _material_bind(ctx, obj, choice):
    """A material's own TextureSpaceDiffusion: the light map stage "diffusion" drew this frame (none outside a
    frame, or for a part a technique draws for the object: then it is shaded opaque)."""
    lm = _maps_of(ctx.scene_gpu).get(id(obj))
    if lm is None or lm.diffused is None or lm.owner() is not obj:
        return None
    return diffusion_fill(lm)


DIFFUSION_MATERIAL_SLOT = MaterialSlot("subsurface", "texture-space-diffusion", _material_bind)


def diffused_objects(recipe, scene) -> dict:
    """{object index: its TextureSpaceDiffusion} this frame: the materials' own, and the recipe's for the objects
    with uvs that hold a light map and no subsurface of their own."""
    style = recipe.option(TextureSpaceDiffusion)
    out = {}
    for i, obj in enumerate(scene.objects):
        own = obj.material.subsurface
        if isinstance(own, TextureSpaceDiffusion):
            out[i] = own
        elif style is not None and own is None and accepts(obj.mesh):
            out[i] = style
    return out


def encode_diffusion(ctx):
    """Stage "diffusion": the light maps of this frame's diffused objects, and (frame-wide) the subsurface slot."""
    chosen = {i: c for i, c in diffused_objects(ctx.recipe, ctx.scene).items() if i not in ctx.skip_objects}
    fills = {}
    for i, choice in chosen.items():
        lm = draw_light_map(ctx, i, ctx.scene.objects[i], choice)
        fills[i] = diffusion_fill(lm)
        ctx.extra_aovs[f"diffusion_light_map{i}"] = lambda gpu=ctx.gpu, t=lm.diffused_texture, c=ctx: c.read_texture(t)
        ctx.extra_aovs[f"diffusion_irradiance{i}"] = lambda gpu=ctx.gpu, t=lm.dilated[0], c=ctx: c.read_texture(t)
    ctx.note_inline_step("diffusion")
    if ctx.recipe.option(TextureSpaceDiffusion) is not None:
        ctx.fill_slot("subsurface", lambda index, obj: fills.get(index), "texture-space diffusion")


def diffusion_stages(recipe, scene) -> list:
    if recipe.shading == "unlit":
        return []
    style = recipe.option(TextureSpaceDiffusion)
    if style is None and not any(isinstance(o.material.subsurface, TextureSpaceDiffusion) for o in scene.objects):
        return []
    if style is not None and scene.objects and not diffused_objects(recipe, scene):
        # A frame-wide choice nothing takes would change nothing silently: say why the first object refuses it.
        first = scene.objects[0]
        why = "has a subsurface of its own" if first.material.subsurface is not None else uv_layout_problem(first.mesh)
        raise InputError(f"no object of this scene can take texture-space diffusion (-t diffusion): object {first.name!r} "
                         f"{why}; give a mesh a non-overlapping uv layout inside [0, 1]²")
    return [Stage("diffusion", VISIBILITY + 8, encode_diffusion, direct=True)]


# -- gallery, bench, debug view ----------------------------------------------------------------------------------
def _light_map_view(frame) -> np.ndarray:
    """The first diffused light map of the frame (texture rows: v = 1 at the top), x/(1 + x) per channel,
    the texels outside every chart and its gutter dark blue, as a square centred in the frame (black around)."""
    name = next((n for n in frame._extra_aovs if n.startswith("diffusion_light_map")), None)
    if name is None:
        raise InputError("this frame has no texture-space diffusion light map: render a scene with "
                         "TextureSpaceDiffusion (a material's own, or -t diffusion)")
    diffused = frame.aov(name)
    covered = frame.aov(name.replace("light_map", "irradiance"))[..., 3] > 0.5
    rgb = np.where(covered[..., None], diffused[..., :3] / (1.0 + diffused[..., :3]), np.array([0.05, 0.05, 0.2]))
    # Fitted into the frame as a centred square, nearest texel (the views are the frame's size).
    h, w = frame.height, frame.width
    side = min(h, w)
    index = (np.arange(side) * rgb.shape[0]) // side
    out = np.zeros((h, w, 3))
    out[(h - side) // 2:(h - side) // 2 + side, (w - side) // 2:(w - side) // 2 + side] = rgb[index][:, index]
    return out


def diffusion_cost(cache: bool, width: int = 1024, height: int = 768, frames: int = 8, warmup: int = 2,
                   floor: bool = False) -> dict:
    """A bench figure: the head with texture-space diffusion at a 1024² light map (frame-wide, d'Eon's profile) vs
    the same head in plain Blinn-Phong, frames interleaved; the light map redrawn every frame (cache=False: what a
    moving light costs) or kept (a still scene); `floor`: every blur pass a copy (blurs_as_copies: what the frame
    costs on this device with the same passes and no blur).  Value: the median wall-time ratio (readback included)."""
    from contextlib import nullcontext

    from ...render.comparison import interleaved_medians
    from ...render.recipe import Recipe
    from ...render.registry import demo_scene

    recipes = {"plain": Recipe(), "diffusion": Recipe(TextureSpaceDiffusion(cache=cache))}
    with blurs_as_copies() if floor else nullcontext():
        med, timestamps = interleaved_medians({name: demo_scene("head-opaque") for name in recipes}, recipes,
                                              width=width, height=height, frames=frames, warmup=warmup)
    (pw, pc, pg), (dw, dc, dg) = med["plain"], med["diffusion"]
    ratio = dw / pw if pw > 0 else float("nan")
    kept = "kept (still scene)" if cache else "redrawn every frame (moving light)"
    return {"name": f"subsurface / texture-space diffusion, 1024² light map {kept}"
                    + (", every blur pass a copy (the floor of its passes)" if floor else "") + " "
                    f"vs plain Blinn-Phong on head-opaque: wall ratio {ratio:.2f} (issue target ≤ 3; {width}x{height}, {frames} frames "
                    f"interleaved; wall {dw:.1f} vs {pw:.1f} ms, CPU {dc:.1f} vs {pc:.1f} ms"
                    + (f", GPU timestamps {dg:.1f} vs {pg:.1f} ms)" if timestamps else ")"),
            "value": ratio, "unit": "× plain"}


CARDS = (
    Card("diffusion", "Subsurface: texture-space diffusion", "head", ("blinn-phong",),
         "The head's skin material with its own TextureSpaceDiffusion (d'Eon's six-Gaussian skin profile, 1024² light "
         "map, stretch-corrected) and tinted wrap: irradiance drawn into the uv layout, gutter-dilated, blurred by "
         "separable Gaussians (the wide ones at 2× reduced resolution), read back by uv; the specular stays sharp.", check=checks.DIFFUSION),
    Card("diffusion-frame-wide", "Subsurface: texture-space diffusion (frame-wide)", "head-opaque", ("diffusion",),
         "-t diffusion on the plain head: every mesh with a non-overlapping uv layout gets the default "
         "TextureSpaceDiffusion; the skin's diffuse light softens, red bleeding furthest.", check=checks.DIFFUSION),
    Card("diffusion-light-map", "Subsurface: the diffused light map", "head", ("blinn-phong",),
         "The head's diffused light map in its uv layout (v = 1 at the top), x/(1 + x); outside the charts and their "
         "gutter dark blue.", view="diffusion-light-map", check=checks.DIFFUSION),
)

PART = {
    "options": (TextureSpaceDiffusion,),
    "stages": (diffusion_stages,),
    "slots": (DIFFUSION_SLOT, DIFFUSION_MATERIAL_SLOT),
    "cli_names": {"diffusion": ("texture-space diffusion (d'Eon's skin profile, 1024² light map) for every mesh with "
                                "a non-overlapping uv layout and no subsurface of its own", {"options": (TextureSpaceDiffusion(),)})},
    "cards": CARDS,
    "bench_rows": (("head-opaque", ("blinn-phong",)), ("head", ("blinn-phong",)), ("head-opaque", ("diffusion",))),
    "bench_figures": (lambda: diffusion_cost(cache=False), lambda: diffusion_cost(cache=True),
                      lambda: diffusion_cost(cache=False, floor=True)),
    "debug_views": {"diffusion-light-map": _light_map_view},
}
