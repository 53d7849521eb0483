"""The Lafortune lobe table: a cube array tabulating each lobe's environment weight, the exact hemispherical
integral W(wo) = ∫_{wi.n > 0} max(0, (C ⊙ wo)·wi)^n (wi.n) dwi per channel (lobe_table.wgsl), which
techniques/brdf/lafortune.wgsl reads for `Lafortune(..., environment_weights="table")` instead of the
analytic whole-sphere weight (exact only while the lobe stays above the horizon).

Built on the GPU, once per device and set of lobe values: W = |C ⊙ wo|^n · H(û.n), and the costly profile H
(a quadrature) is tabulated first at PROFILE_SIZE heights per lobe and channel, then each texel is one
power times an interpolated H (lobe_table.wgsl) — 0.3 s for three lobes on lavapipe (the bench's figure),
against 12 s for the quadrature per texel.

Size: 192² texels per face.  W varies as |C ⊙ wo|^n, steeply for the narrow measured lobes (clay's third
lobe falls by 10^7 from grazing to normal incidence), so linear interpolation between texels is the error
that matters.  Read on lavapipe at 1500 random directions above the horizon, against numpy quadrature
(reference/lobe_integral.py), where W ≥ 10 % of its largest value: 128² per face is off by up to 0.9 %
(felt's retro-reflective lobe), 192² by 0.29 %, 256² by 0.18 % (within a texel of a face's edge, where the
seamless filter's footprint spans two faces, the error is first-order: 0.3 % at 192²).  The directional
albedo ρd + Σ ρs·W of the fits errs by less (ρd dominates): ≤ 0.72 % already at 64² (numpy study).  192² is
1.7 MiB per lobe (rgba16float), 5 MiB for three: the smallest size with a 3× margin under 1 % for the
published fits.  The t rule's 256 midpoints and the profile's 4096 heights are within 0.3 % of the oracle
at the texel centres wherever W ≥ 1e-3 of its largest (tests/function_tables).
"""

from __future__ import annotations

import numpy as np

from ...errors import InputError
from ...gpu.flags import BU, SS
from ...render.cube_tables import LARGEST, compute_cube_table
from . import lafortune

TABLE_SIZE = 192
SAMPLES = 256
PROFILE_SIZE = 4096
SHADER = "techniques/brdf/lobe_table.wgsl"
UNIFORM_ENTRY = (1, SS.COMPUTE, "uniform", False)
PROFILE_ENTRY = (2, SS.COMPUTE, "storage", False)


def weight_bound(lobe) -> np.ndarray:
    """An upper bound of W per channel: |C ⊙ wo| ≤ max |C|, ∫ max(0, û·wi)^n dwi over a hemisphere = 2π/(n + 1)."""
    c = np.abs(lobe.coefficients()).max(axis=1)
    with np.errstate(over="ignore"):
        return c ** lobe.n * 2 * np.pi / (lobe.n + 1)


def check_tabulable(brdf) -> None:
    """Refuse lobes whose weight may exceed what a table texel holds."""
    for j, lobe in enumerate(brdf.lobes):
        bound = float(np.max(weight_bound(lobe)))
        if not bound <= LARGEST:
            raise InputError(f"Lafortune lobe {j} of {brdf.name!r} may weigh up to {bound:.3g} in the environment, more "
                             f"than the lobe table holds ({LARGEST:g}): lower its max |C|^n, or use "
                             "environment_weights='analytic'")


def tabulable(brdf) -> bool:
    """Whether a table can hold the BRDF's lobes: uniform across the surface, their weights within a texel's range."""
    return (all(lobe.parameter_texture is None for lobe in brdf.lobes)
            and all(float(np.max(weight_bound(lobe))) <= LARGEST for lobe in brdf.lobes))


def lobe_table(gpu, brdf, size: int = TABLE_SIZE, cached: bool = True):
    """The lobe table of a Lafortune BRDF (a cube-array view, cube j = lobe j), or None when it weights its
    environment analytically ("analytic", or "auto" where a table cannot hold its lobes); `cached` False
    builds it anew (the bench's timing)."""
    if brdf.environment_weights == "analytic" or (brdf.environment_weights == "auto" and not tabulable(brdf)):
        return None
    check_tabulable(brdf)
    record = lafortune.lobe_record(brdf)
    cubes = len(brdf.lobes)

    def resources():
        # H per lobe, channel and height: written by the first pass, read by the second (lobe_table.wgsl); made
        # only when the table is built, not on the cache's hits.
        profiles = gpu.buffer(size=4 * 3 * cubes * PROFILE_SIZE, usage=BU.STORAGE, label="lafortune lobe profiles")
        return ((UNIFORM_ENTRY, lafortune.lobe_uniform(gpu, brdf)),
                (PROFILE_ENTRY, {"buffer": profiles, "offset": 0, "size": profiles.size}))

    return compute_cube_table(gpu, SHADER, "build_lobe_table", size, cubes, resources, key=record.tobytes(),
                              constants=(("LOBE_TABLE_SAMPLES", SAMPLES), ("LOBE_PROFILE_SIZE", PROFILE_SIZE)),
                              label="lafortune lobe table", cached=cached,
                              before=(("build_lobe_profiles", (-(-PROFILE_SIZE // 64), 3, cubes)),))


lafortune.OPTIONAL_PARTS["table"] = lobe_table
