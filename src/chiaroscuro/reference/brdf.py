"""numpy Lafortune BRDF (Lafortune, Foo, Torrance & Greenberg 1997), written from TECHNIQUES.md §10's formula:

    f(wi, wo) = ρd/π + Σ_j ρs,j · max(0, Ct,j·wi.t·wo.t + Cn,j·wi.n·wo.n + Cb,j·wi.b·wo.b)^n_j      (per channel)

both directions unit, pointing away from the surface, given in the tangent frame as (t, n, b) (the second
component is along the normal).  This is the tests' oracle: it shares no code with scene/lafortune.py's
Lafortune.evaluate or the GPU slot; from a chiaroscuro Lafortune it reads only the plain numbers
(`lobes_of`).  Also here: frames and world→frame conversion, and the directional albedo
a(wo) = ∫_{wi.n > 0} f(wi, wo) wi.n dwi by Gauss–Legendre quadrature in cos θ × the midpoint rule in φ.
"""

from __future__ import annotations

import math

import numpy as np

#: The quadrature the albedos of TECHNIQUES §10 were computed with (cos θ nodes × φ nodes).
ALBEDO_NODES = (800, 1600)


def lobes_of(brdf) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """The lobes of a chiaroscuro Lafortune (or any object with .lobes of ct, cn, cb, n, albedo) as plain
    float64 (Ct, Cn, Cb, n, ρs), each of shape (3,) per channel."""
    out = []
    for lobe in brdf.lobes:
        out.append(tuple(np.broadcast_to(np.array(getattr(lobe, k), np.float64), (3,)).copy()
                         for k in ("ct", "cn", "cb", "n", "albedo")))
    return out


def lafortune(wi, wo, diffuse, lobes) -> np.ndarray:
    """f(wi, wo) per channel: wi, wo ...×3 in the frame (t, n, b), broadcast against each other; diffuse ρd (3,);
    lobes as `lobes_of` gives them -> ...×3."""
    wi = np.asarray(wi, np.float64)
    wo = np.asarray(wo, np.float64)
    shape = np.broadcast_shapes(wi.shape, wo.shape)
    value = np.zeros(shape)
    for c in range(3):
        total = np.full(shape[:-1], float(diffuse[c]) / math.pi)
        for ct, cn, cb, n, albedo in lobes:
            base = ct[c] * wi[..., 0] * wo[..., 0] + cn[c] * wi[..., 1] * wo[..., 1] + cb[c] * wi[..., 2] * wo[..., 2]
            positive = base > 0.0
            # exp(n·log base) on the positive bases only; 0 elsewhere (the model's clamp), also for n = 0.
            power = np.zeros_like(base)
            power[positive] = np.exp(n[c] * np.log(base[positive]))
            total = total + albedo[c] * power
        value[..., c] = total
    return value


def frame(normal, tangent=None):
    """(t, n, b) unit rows: n the normal; t the tangent made orthogonal to it (or any, if none); b = n × t."""
    n = np.asarray(normal, np.float64)
    n = n / np.linalg.norm(n)
    if tangent is None:
        tangent = (1.0, 0.0, 0.0) if abs(n[0]) < 0.9 else (0.0, 1.0, 0.0)
    t = np.asarray(tangent, np.float64)
    t = t - n * np.dot(n, t)
    t = t / np.linalg.norm(t)
    return np.stack([t, n, np.cross(n, t)])


def to_frame(tnb, w) -> np.ndarray:
    """World directions w (...×3) in the frame `tnb` (3×3 rows t, n, b, or ...×3×3 per point) as (t, n, b)."""
    return np.einsum("...ij,...j->...i", np.asarray(tnb, np.float64), np.asarray(w, np.float64))


def hemisphere_nodes(nodes=ALBEDO_NODES):
    """(directions N×3 in (t, n, b) with n > 0, weights N): Gauss–Legendre in cos θ on (0, 1) × midpoint φ."""
    count_theta, count_phi = nodes
    x, w = np.polynomial.legendre.leggauss(count_theta)
    cos_theta, w_theta = 0.5 * (x + 1.0), 0.5 * w
    phi = (np.arange(count_phi) + 0.5) * (2.0 * math.pi / count_phi)
    ct, ph = np.meshgrid(cos_theta, phi, indexing="ij")
    st = np.sqrt(1.0 - ct * ct)
    dirs = np.stack([st * np.cos(ph), ct, st * np.sin(ph)], -1).reshape(-1, 3)
    weights = np.repeat(w_theta * (2.0 * math.pi / count_phi), count_phi)
    return dirs, weights


def directional_albedo(diffuse, lobes, wo, nodes=ALBEDO_NODES, chunk=1 << 18) -> np.ndarray:
    """a(wo) = ∫ f(wi, wo) cos θi dwi over the upper hemisphere (3,), wo in (t, n, b)."""
    dirs, weights = hemisphere_nodes(nodes)
    wo = np.asarray(wo, np.float64)
    total = np.zeros(3)
    for start in range(0, len(dirs), chunk):
        d, w = dirs[start:start + chunk], weights[start:start + chunk]
        total += np.sum(lafortune(d, wo, diffuse, lobes) * (d[:, 1] * w)[:, None], axis=0)
    return total
