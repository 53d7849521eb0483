"""numpy ground truth for the Lafortune lobes' hemispherical integrals (the lobe table's and the white
furnace's oracle; techniques/function_tables): shares nothing with the GPU's rule but the definition.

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
    for k in range(len(u)):
        x = reach[k] * t ** (1.0 / (n + 1.0))
        r = np.sqrt(np.maximum(1 - x * x, 0))
        wi = (x[:, None, None] * axis[k] + r[:, None, None] * (np.cos(phi)[None, :, None] * e1[k]
                                                               + np.sin(phi)[None, :, None] * e2[k]))
        base = wi @ u[k]
        lobe = np.where(base > 0, np.maximum(base, 1e-300) ** n, 0.0)
        f = lobe * np.maximum(wi[..., 1], 0.0)
        # dwi = dx dφ and dx = reach^(n+1) dt / ((n + 1) x^n): the Jacobian of t = (x / reach)^(n+1).
        jacobian = reach[k] ** (n + 1.0) / ((n + 1.0) * np.maximum(x, 1e-300) ** n)
        out[k] = np.sum(f.sum(axis=1) * jacobian * tw) * (2 * np.pi / angles)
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
