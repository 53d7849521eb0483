"""numpy Fresnel reflectance of a smooth dielectric interface (TECHNIQUES.md §7), in float64.

    exact (unpolarised):  F = ½(r_s² + r_p²),  n1 sin θi = n2 sin θt (Snell),
        r_s = (n1 cos θi − n2 cos θt) / (n1 cos θi + n2 cos θt)
        r_p = (n2 cos θi − n1 cos θt) / (n2 cos θi + n1 cos θt)
        F = 1 where n1 sin θi > n2 (total internal reflection)
    transmittance:  T = (n2 cos θt)/(n1 cos θi) · ½(t_s² + t_p²),
        t_s = 2 n1 cos θi / (n1 cos θi + n2 cos θt),  t_p = 2 n1 cos θi / (n2 cos θi + n1 cos θt)
        (the transmitted power, written from the amplitude coefficients: F + T = 1 is physics, not a definition)
    Schlick:  F = F0 + (1 − F0)(1 − cos θi)^5,  F0 = ((n1 − n2)/(n1 + n2))²

`weights` composes them the way Material documents: w_r = (r + t)·F, w_t = t·(1 − F) per channel.
"""

from __future__ import annotations

import numpy as np


def _cosines(cos_i, n1, n2):
    """cos θi clipped to [0, 1], cos θt from Snell's law (0 under total internal reflection), the TIR mask."""
    cos_i = np.clip(np.asarray(cos_i, np.float64), 0.0, 1.0)
    n1, n2 = np.asarray(n1, np.float64), np.asarray(n2, np.float64)
    sin2_t = (n1 / n2) ** 2 * (1.0 - cos_i * cos_i)
    tir = sin2_t >= 1.0
    return cos_i, np.sqrt(np.maximum(1.0 - sin2_t, 0.0)), tir


def amplitudes(cos_i, n1, n2):
    """The reflected amplitude ratios (r_s, r_p) for light going from index n1 into n2 (arrays broadcast);
    undefined (nan-free but meaningless) under total internal reflection, where |r| = 1 with a phase."""
    cos_i, cos_t, _ = _cosines(cos_i, n1, n2)
    with np.errstate(invalid="ignore", divide="ignore"):
        r_s = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t)
        r_p = (n2 * cos_i - n1 * cos_t) / (n2 * cos_i + n1 * cos_t)
    return r_s, r_p


def dielectric(cos_i, n1, n2):
    """The exact unpolarised reflectance for light going from index n1 into n2 at cos θi; 1 under TIR."""
    r_s, r_p = amplitudes(cos_i, n1, n2)
    _, _, tir = _cosines(cos_i, n1, n2)
    return np.where(tir, 1.0, 0.5 * (np.nan_to_num(r_s) ** 2 + np.nan_to_num(r_p) ** 2))


def transmittance(cos_i, n1, n2):
    """The transmitted fraction of the power (unpolarised), from the amplitude transmission coefficients and
    the beam's change of cross-section and speed; 0 under TIR and at grazing incidence."""
    cos_i, cos_t, tir = _cosines(cos_i, n1, n2)
    with np.errstate(invalid="ignore", divide="ignore"):
        t_s = 2.0 * n1 * cos_i / (n1 * cos_i + n2 * cos_t)
        t_p = 2.0 * n1 * cos_i / (n2 * cos_i + n1 * cos_t)
        ratio = (n2 * cos_t) / (n1 * cos_i)
        t = ratio * 0.5 * (t_s * t_s + t_p * t_p)
    return np.where(tir | (cos_i <= 0.0), 0.0, np.nan_to_num(t))


def schlick(cos_i, n1, n2):
    """Schlick's approximation F0 + (1 − F0)(1 − cos θi)^5 (symmetric in n1, n2: no total internal reflection)."""
    cos_i = np.clip(np.asarray(cos_i, np.float64), 0.0, 1.0)
    f0 = ((np.asarray(n1, np.float64) - n2) / (np.asarray(n1, np.float64) + n2)) ** 2
    return f0 + (1.0 - f0) * (1.0 - cos_i) ** 5


def reflectance(model, cos_i, ior, front):
    """Material.fresnel's F per point and channel (N×3): cos_i (N) between the viewer and the normal that faces
    it, ior per channel (3), front (N): the viewer on the air side (air → ior) or inside (ior → air)."""
    cos_i = np.asarray(cos_i, np.float64)[:, None]
    ior = np.broadcast_to(np.asarray(ior, np.float64), (3,))[None, :]
    front = np.asarray(front, bool)[:, None]
    n1, n2 = np.where(front, 1.0, ior), np.where(front, ior, 1.0)
    if model == "exact":
        return dielectric(cos_i, n1, n2)
    if model == "schlick":
        return schlick(cos_i, n1, n2)
    raise ValueError(f"unknown Fresnel model {model!r}")


def weights(material, cos_i, front):
    """(w_r, w_t), N×3 each: the mirror and refraction weights of Material's environment composition."""
    count = len(np.asarray(cos_i))
    r, t = float(material.reflectivity), float(material.transmission)
    if not material.fresnel:
        return np.full((count, 3), r), np.full((count, 3), t)
    f = reflectance(material.fresnel, cos_i, material.ior, front)
    return (r + t) * f, t * (1.0 - f)
