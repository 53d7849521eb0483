"""numpy Blinn-Phong: the formula chiaroscuro documents (Material docstring, render/shaders/lighting.wgsl).

    color = emissive + ambient · scene_ambient
          + Σ_lights radiance · att(d) · cone · (kd · max(N·L, 0) + ks · max(N·H, 0)^shininess · [N·L > 0])

    radiance = light.color · light.intensity
    att(d)   = 1 / (c + l·d + q·d²)                (point and spot; 1 for directional)
    cone     = smoothstep(cos outer, cos inner, (−L)·spot_dir)   (spot only)
    L        = unit vector from the point to the light (−direction for directional)
    H        = normalize(L + V), V = unit vector from the point to the eye
    kd       = diffuse · texture (linear), ambient is NOT multiplied by the texture

Per-term textures (Material.specular_texture, shininess_texture, emissive_texture) make ks, shininess and
emissive vary over the surface: `material_terms` gives their per-point values, which blinn_phong and toon
take as `terms`.

Inputs are plain arrays (N×3 positions and unit normals); lights and the
material are read only for their documented fields.
"""

from __future__ import annotations

import math

import numpy as np


def smoothstep(edge0, edge1, x):
    t = np.clip((x - edge0) / (edge1 - edge0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def light_sample(light, positions):
    """(L: N×3 unit vectors towards the light, radiance: N×3 incl. attenuation and cone)."""
    kind = type(light).__name__
    radiance = np.asarray(light.color, np.float64) * float(light.intensity)
    if kind == "DirectionalLight":
        direction = np.asarray(light.direction, np.float64)
        to_light = np.broadcast_to(-direction / np.linalg.norm(direction), positions.shape)
        return to_light, np.broadcast_to(radiance, positions.shape)
    delta = np.asarray(light.position, np.float64) - positions
    dist = np.linalg.norm(delta, axis=-1)
    to_light = delta / dist[:, None]
    c, lin, q = (float(a) for a in light.attenuation)
    att = 1.0 / (c + lin * dist + q * dist * dist)
    if kind == "SpotLight":
        axis = np.asarray(light.direction, np.float64)
        axis = axis / np.linalg.norm(axis)
        cos_angle = -to_light @ axis
        att = att * smoothstep(math.cos(math.radians(light.outer_angle)), math.cos(math.radians(light.inner_angle)), cos_angle)
    elif kind != "PointLight":
        raise TypeError(f"unknown light type {kind}")
    return to_light, radiance[None, :] * att[:, None]


def _terms(material, count, terms):
    """(kd, ks, shininess, emissive) per point: `terms`' per-point values (material_terms), else the material's."""
    terms = terms or {}

    def per_point(name, shape):
        return np.broadcast_to(np.asarray(terms.get(name, getattr(material, name)), np.float64), shape)

    return per_point("diffuse", (count, 3)), per_point("specular", (count, 3)), per_point("shininess", (count,)), \
        per_point("emissive", (count, 3))


def material_terms(material, uv) -> dict:
    """The terms the material's per-term textures change, at N×2 mesh uvs: each term × its texture, bilinear
    (sRGB-decoded for diffuse, specular and emissive; linear red for the shininess). {} without textures."""
    terms = {}
    for name, field, srgb in (("diffuse", "texture", True), ("specular", "specular_texture", True),
                              ("emissive", "emissive_texture", True), ("shininess", "shininess_texture", False)):
        texels = getattr(material, field, None)
        if texels is not None:
            value = sample_bilinear_repeat(texels, uv, srgb=srgb)
            terms[name] = np.asarray(getattr(material, name), np.float64) * (value if srgb else value[:, 0])
    return terms


def blinn_phong(positions, normals, eye, material, lights, scene_ambient, texture_rgb=None, terms=None):
    """N×3 linear colour at world ``positions`` with unit ``normals`` seen from ``eye``.

    ``material`` needs diffuse, ambient, specular, shininess, emissive;
    ``texture_rgb`` (N×3 linear) multiplies the diffuse colour when given;
    ``terms`` (material_terms) replaces diffuse, specular, shininess, emissive point by point.
    """
    p = np.asarray(positions, np.float64).reshape(-1, 3)
    n = _unit(np.asarray(normals, np.float64).reshape(-1, 3))
    v = _unit(np.asarray(eye, np.float64) - p)
    kd, ks, shininess, emissive = _terms(material, len(p), terms)
    if texture_rgb is not None:
        kd = kd * np.asarray(texture_rgb, np.float64).reshape(-1, 3)
    color = emissive + np.asarray(material.ambient, np.float64) * np.asarray(scene_ambient, np.float64)
    for light in lights:
        l, radiance = light_sample(light, p)
        n_dot_l = np.einsum("ij,ij->i", n, l)
        lit = n_dot_l > 0.0
        h = _unit(l + v)
        spec = np.maximum(np.einsum("ij,ij->i", n, h), 0.0) ** shininess
        term = kd * np.maximum(n_dot_l, 0.0)[:, None] + ks * spec[:, None]
        color += np.where(lit[:, None], radiance * term, 0.0)
    return color


def toon(positions, normals, eye, material, lights, scene_ambient, bands, highlight=0.5, ramp=None, terms=None):
    """(N×3 linear toon colour, N bool "near a threshold") — the documented toon formula:

        color = emissive + ambient · scene_ambient
              + Σ_lights radiance · att · cone · (kd · q(N·L) + ks · [(N·H)^shininess > highlight]) · [N·L > 0]
        q(t)  = min(floor(max(t, 0) · B), B − 1) / (B − 1)

    or, with a ``ramp`` of K texels (K×3), q(t) = ramp[min(floor(max(t, 0) · K), K − 1)] (nearest lookup);
    ``terms`` (material_terms): per-point diffuse, specular, shininess, emissive.
    "Near a threshold": N·L within 0.01 of a band boundary, or (N·H)^s within 0.05 of the highlight's,
    where a normal off by 1e-3 could flip the band."""
    p = np.asarray(positions, np.float64).reshape(-1, 3)
    n = _unit(np.asarray(normals, np.float64).reshape(-1, 3))
    v = _unit(np.asarray(eye, np.float64) - p)
    kd, ks, shininess, emissive = _terms(material, len(p), terms)
    color = emissive + np.asarray(material.ambient, np.float64) * np.asarray(scene_ambient, np.float64)
    if ramp is None:
        ramp = np.arange(bands, dtype=np.float64) / (bands - 1)
    ramp = np.asarray(ramp, np.float64)
    ramp = np.repeat(ramp[:, None], 3, 1) if ramp.ndim == 1 else ramp
    texels = len(ramp)
    near = np.zeros(len(p), bool)
    for light in lights:
        l, radiance = light_sample(light, p)
        n_dot_l = np.einsum("ij,ij->i", n, l)
        spec = np.maximum(np.einsum("ij,ij->i", n, _unit(l + v)), 0.0) ** shininess
        x = np.maximum(n_dot_l, 0.0) * texels
        q = ramp[np.minimum(np.floor(x), texels - 1).astype(np.int64)]
        term = kd * q + ks * (spec > highlight)[:, None]
        color += np.where((n_dot_l > 0.0)[:, None], radiance * term, 0.0)
        near |= np.abs(x - np.round(x)) < 0.01 * texels
        near |= (np.abs(spec - highlight) < 0.05) & np.any(ks > 0, axis=1)
    return color, near


# --------------------------------------------------------------------------- sRGB and texture sampling


def srgb_to_linear(c):
    c = np.asarray(c, np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c):
    c = np.clip(np.asarray(c, np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def sample_bilinear_repeat(texels_srgb8, uv, v_up=True, srgb=True):
    """Bilinear, repeat-wrapped lookup of an H×W×4 uint8 sRGB texture at N×2 uv.

    ``v_up=True``: mesh uvs follow the OpenGL/OBJ convention, v = 0 at the BOTTOM row of the
    image (so a Mesh.plane shows its texture upright seen from above, −z up the screen);
    ``v_up=False``: v = 0 is row 0.  Texels are decoded to linear before filtering, as an
    ``*-srgb`` texture format does (``srgb=False``: read as linear values, texel / 255).  Returns N×3 RGB.
    """
    tex = np.asarray(texels_srgb8)[..., :3] / 255.0
    return bilinear_repeat(srgb_to_linear(tex) if srgb else tex, uv, v_up)


def bilinear_repeat(tex, uv, v_up=True):
    """Bilinear, repeat-wrapped lookup of an H×W×C float array at N×2 uv (sample_bilinear_repeat's rules)."""
    tex = np.asarray(tex, np.float64)
    h, w = tex.shape[:2]
    x = uv[:, 0] * w - 0.5
    v = 1.0 - uv[:, 1] if v_up else uv[:, 1]
    y = v * h - 0.5
    x0 = np.floor(x)
    y0 = np.floor(y)
    fx = (x - x0)[:, None]
    fy = (y - y0)[:, None]
    x0 = x0.astype(np.int64)
    y0 = y0.astype(np.int64)
    xa, xb = x0 % w, (x0 + 1) % w
    ya, yb = y0 % h, (y0 + 1) % h
    top = tex[ya, xa] * (1 - fx) + tex[ya, xb] * fx
    bottom = tex[yb, xa] * (1 - fx) + tex[yb, xb] * fx
    return top * (1 - fy) + bottom * fy
