"""numpy ground truth for the Lafortune lobes' hemispherical integrals (the lobe table's and the white
furnace's oracle; techniques/brdf/lobe_table.py): shares nothing with the GPU's rule but the definition.

    W(wo) = ∫_{wi.n > 0} max(0, (C ⊙ wo)·wi)^n (wi.n) dwi                      (one channel of one lobe)
    directional albedo a(wo) = ρd + Σ_j ρs,j · W_j(wo)                          (the white furnace, L ≡ 1)

A 2-D product rule over the sphere about the lobe's axis û = normalize(C ⊙ wo): Gauss–Legendre in
t = x^(n+1), x = û·wi (which packs the nodes where a narrow lobe is), the trapezoid rule in the angle φ
about û; the integrand — the BRDF lobe times the clamped cosine — is evaluated as written at each wi.
The default 64 × 256 nodes agree with 400 × 1600 to 2e-4 relative (the published fits' lobes, W > 1e-3 of
its largest), ~3 ms per direction.
Directions are local (t, n, b), as in scene/lafortune.py.
"""

from __future__ import annotations

import numpy as np


def _rule(nodes: int, angles: int):
    t, w = np.polynomial.legendre.leggauss(nodes)
    return 0.5 * (t + 1), 0.5 * w, (np.arange(angles) + 0.5) * (2 * np.pi / angles)


def lobe_integral(c, n: float, wo, nodes: int = 64, angles: int = 256) -> np.ndarray:
    """W for one channel: c = (Ct, Cn, Cb), exponent n, wo ...×3 unit local directions -> ...."""
    wo = np.asarray(wo, np.float64)
    shape = wo.shape[:-1]
    u = (np.asarray(c, np.float64) * wo).reshape(-1, 3)
    length = np.linalg.norm(u, axis=-1)
    axis = u / np.maximum(length, 1e-300)[:, None]
    normal = np.array([0.0, 1.0, 0.0])
    # Two unit vectors ⟂ the axis.
    helper = np.where(np.abs(axis[:, 1:2]) < 0.9, normal, np.array([1.0, 0.0, 0.0]))
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1, axis=-1, keepdims=True)
    e2 = np.cross(axis, e1)
    t, tw, phi = _rule(nodes, angles)
    # Where the lobe's axis is below the horizon only x ≤ √(1 − (û.n)²) reaches above it: the rule covers that.
    reach = np.where(axis[:, 1] < 0, np.sqrt(np.maximum(1 - axis[:, 1] ** 2, 0)), 1.0)
    out = np.zeros(len(u))
    chunk = max(1, 2 ** 20 // (nodes * angles))
    for a in range(0, len(u), chunk):
        k = slice(a, a + chunk)
        x = reach[k, None] * t[None, :] ** (1.0 / (n + 1.0))  # K×nodes
        r = np.sqrt(np.maximum(1 - x * x, 0))
        ring = np.cos(phi)[None, None, :, None] * e1[k, None, None] + np.sin(phi)[None, None, :, None] * e2[k, None, None]
        wi = x[..., None, None] * axis[k, None, None] + r[..., None, None] * ring  # K×nodes×angles×3
        base = np.einsum("knaj,kj->kna", wi, u[k])
        lobe = np.where(base > 0, np.maximum(base, 1e-300) ** n, 0.0)
        f = lobe * np.maximum(wi[..., 1], 0.0)
        # dwi = dx dφ and dx = reach^(n+1) dt / ((n + 1) x^n): the Jacobian of t = (x / reach)^(n+1).
        jacobian = reach[k, None] ** (n + 1.0) / ((n + 1.0) * np.maximum(x, 1e-300) ** n)
        out[k] = np.sum(f.sum(axis=2) * jacobian * tw[None, :], axis=1) * (2 * np.pi / angles)
    return np.where(length > 0, out, 0.0).reshape(shape)


def directional_albedo(brdf, wo, diffuse=None, **rule) -> np.ndarray:
    """a(wo) per channel (...×3) of a scene.lafortune.Lafortune at local directions wo (...×3); `diffuse`:
    ρd (default the BRDF's own, else 0)."""
    wo = np.asarray(wo, np.float64)
    rho_d = diffuse if diffuse is not None else (brdf.diffuse if brdf.diffuse is not None else (0.0, 0.0, 0.0))
    out = np.broadcast_to(np.asarray(rho_d, np.float64), wo.shape).copy()
    for lobe in brdf.lobes:
        rows = lobe.coefficients()
        for ch in range(3):
            out[..., ch] += lobe.albedo[ch] * lobe_integral(rows[ch], float(lobe.n[ch]), wo, **rule)
    return out


#: Pixels per sphere the furnace check integrates (the quadrature costs ~3 ms per direction and channel).
FURNACE_PIXELS = 24
#: The furnace check's colour tolerance in 8-bit sRGB steps (1 % of a mid-grey albedo is ~0.6 steps).
FURNACE_TOL_8BIT = 2


def _furnace(frame, scene):
    """The white-furnace card's measure: objects whose Lafortune lobes are weighted by the lobe table (and
    isotropic: wo is then known from wo.n alone) show L · a(wo), L the constant environment's radiance, at
    embree hits with the interpolated normal; the analytic ones are measured and reported, not counted."""
    from . import raycast as rc
    from . import shading as sh
    from .checks import Measure, _interpolate, _pct, _render_items

    faces = scene.environment.faces
    radiance = faces.reshape(-1, 3)[0].astype(np.float64)
    origins, dirs, _ = rc.camera_rays(frame.camera, frame.width, frame.height)
    hit = rc.cast_meshes(_render_items(scene), origins, dirs, require_embree=True)
    ids = hit["object"]
    normals = _interpolate(scene, hit, "normals")
    keep = ~rc.silhouette_band(ids, 1) & (ids >= 0)
    gpu8 = frame.image_array()[..., :3].astype(np.int64)
    rng = np.random.default_rng(0)
    errors = {"table": [], "analytic": []}
    for k, o in enumerate(scene.objects):
        brdf = o.material.brdf
        rows, cols = np.nonzero(keep & (ids == k))
        if not len(rows) or brdf.needs_tangent_frame or not hasattr(brdf, "environment_weights"):
            continue
        pick = rng.choice(len(rows), size=min(FURNACE_PIXELS, len(rows)), replace=False)
        rows, cols = rows[pick], cols[pick]
        cos = np.clip(-np.einsum("ij,ij->i", normals[rows, cols], dirs[rows, cols]), 0.0, 1.0)
        wo = np.stack([np.sqrt(1 - cos ** 2), cos, np.zeros_like(cos)], -1)
        ref8 = np.round(sh.linear_to_srgb(radiance * directional_albedo(brdf, wo, o.material.diffuse)) * 255.0).astype(np.int64)
        errors[brdf.environment_weights].append(np.abs(gpu8[rows, cols] - ref8).max(-1))
    table = np.concatenate(errors["table"] or [np.zeros(0, np.int64)])
    analytic = np.concatenate(errors["analytic"] or [np.zeros(0, np.int64)])
    good = table <= FURNACE_TOL_8BIT
    p = _pct(good, np.ones_like(good))
    worst = f"; the analytic weights' spheres: up to {int(analytic.max())}/255" if len(analytic) else ""
    return Measure(f"{p:.2f} %", f"8-bit colour of the lobe-table spheres within {FURNACE_TOL_8BIT}/255 of numpy directional "
                   f"albedo (hemisphere quadrature) at embree hits on {p:.2f} % of {len(table)} sampled pixels (mean "
                   f"{float(table.mean()) if len(table) else 0:.2f}/255; 1-px silhouette band left out){worst}",
                   len(table) > 0 and p >= 99.0)


def furnace_check():
    """The Check of the white-furnace card (techniques/brdf, the lobe table)."""
    from .checks import Check

    return Check("numpy quadrature of each lobe's hemispherical integral (the white furnace)", _furnace)
