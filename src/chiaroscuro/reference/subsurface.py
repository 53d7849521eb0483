"""numpy oracles of the subsurface techniques (techniques/subsurface; TECHNIQUES.md §6), one section per part.

Each formula is written here apart from the WGSL it checks, from the chapter (Green, GPU Gems 1 ch. 16).
"""

from __future__ import annotations

import numpy as np

from . import shading as sh

# -- wrap
# Wrap lighting (TECHNIQUES.md §6a):
#   d       = max(0, N·L + w) / (1 + w)        (normalised: / (1 + w)², so ∫_sphere d dω = π)
#   scatter = smoothstep(0, sw, d) · (1 − smoothstep(sw, 2·sw, d))
#   f·cos   = kd · d + scatter · scatter_color + ks · max(N·H, 0)^shininess [N·L > 0]


def wrap_diffuse(n_dot_l, wrap, normalised=False):
    """The wrapped diffuse cosine d at N·L = `n_dot_l` (array) for wrap w."""
    c = np.asarray(n_dot_l, np.float64)
    w = float(wrap)
    return np.maximum(0.0, c + w) / ((1.0 + w) ** 2 if normalised else 1.0 + w)


def wrap_scatter(d, scatter_width):
    """The tint's weight at wrapped diffuse `d` (array): 1 at d = sw, 0 outside (0, 2·sw)."""
    sw = float(scatter_width)
    return sh.smoothstep(0.0, sw, d) * (1.0 - sh.smoothstep(sw, 2.0 * sw, d))


def wrap_sphere_integral(wrap, normalised=False):
    """∫ over the sphere of directions of wrap_diffuse(N·L) dω, in closed form: 2π ∫_{−w}^{1} (c + w)/(1 + w) dc
    = π(1 + w) (normalised: π)."""
    w = float(wrap)
    return np.pi if normalised else np.pi * (1.0 + w)


def wrap_brdf_cos(normals, to_light, to_eye, diffuse, specular, shininess, wrap):
    """N×3 light reflected per unit radiance (f·cos θi) of the wrap BRDF `wrap` (a cs.Wrap or anything with its
    fields) at unit `normals`, unit directions `to_light` and `to_eye` (N×3), kd, ks (…×3) and shininess (…)."""
    n = np.asarray(normals, np.float64)
    l = np.asarray(to_light, np.float64)
    v = np.asarray(to_eye, np.float64)
    n_dot_l = np.einsum("...i,...i->...", n, l)
    d = wrap_diffuse(n_dot_l, wrap.wrap, wrap.normalised)
    s = wrap_scatter(d, wrap.scatter_width)
    h = l + v
    h = h / np.linalg.norm(h, axis=-1, keepdims=True)
    spec = np.maximum(np.einsum("...i,...i->...", n, h), 0.0) ** np.asarray(shininess, np.float64)
    lit = (n_dot_l > 0.0)[..., None]
    return (np.asarray(diffuse, np.float64) * d[..., None] + s[..., None] * np.asarray(wrap.scatter_color, np.float64)
            + np.where(lit, np.asarray(specular, np.float64) * spec[..., None], 0.0))


def wrap_shading(positions, normals, eye, material, lights, scene_ambient, wrap, terms=None):
    """N×3 linear colour of wrap lighting (the forward composition without shadows, environment or subsurface
    slot): emissive + ambient · scene_ambient + Σ_lights radiance · wrap_brdf_cos; `terms` as in
    reference/shading.py (material_terms: per-point diffuse, specular, shininess, emissive)."""
    p = np.asarray(positions, np.float64).reshape(-1, 3)
    n = np.asarray(normals, np.float64).reshape(-1, 3)
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    v = np.asarray(eye, np.float64) - p
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    kd, ks, shininess, emissive = sh._terms(material, len(p), terms)
    color = emissive + np.asarray(material.ambient, np.float64) * np.asarray(scene_ambient, np.float64)
    for light in lights:
        l, radiance = sh.light_sample(light, p)
        color = color + radiance * wrap_brdf_cos(n, l, v, kd, ks, shininess, wrap)
    return color
