"""numpy Blinn-Phong: the formula chiaroscuro documents (Material docstring, render/shaders/lighting.wgsl).

    color = emissive + ambient · scene_ambient
          + Σ_lights radiance · att(d) · cone · (kd · max(N·L, 0) + ks · max(N·H, 0)^shininess · [N·L > 0])

    radiance = light.color · light.intensity
    att(d)   = 1 / (c + l·d + q·d²)                (point and spot; 1 for directional)
    cone     = smoothstep(cos outer, cos inner, (−L)·spot_dir)   (spot only)
    L        = unit vector from the point to the light (−direction for directional)
    H        = normalize(L + V), V = unit vector from the point to the eye
    kd       = diffuse · texture (linear), ambient is NOT multiplied by the texture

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


def blinn_phong(positions, normals, eye, material, lights, scene_ambient, texture_rgb=None):
    """N×3 linear colour at world ``positions`` with unit ``normals`` seen from ``eye``.

    ``material`` needs diffuse, ambient, specular, shininess, emissive;
    ``texture_rgb`` (N×3 linear) multiplies the diffuse colour when given.
    """
    p = np.asarray(positions, np.float64).reshape(-1, 3)
    n = _unit(np.asarray(normals, np.float64).reshape(-1, 3))
    v = _unit(np.asarray(eye, np.float64) - p)
    kd = np.broadcast_to(np.asarray(material.diffuse, np.float64), p.shape)
    if texture_rgb is not None:
        kd = kd * np.asarray(texture_rgb, np.float64).reshape(-1, 3)
    ks = np.asarray(material.specular, np.float64)
    color = np.asarray(material.emissive, np.float64) + np.asarray(material.ambient, np.float64) * np.asarray(scene_ambient, np.float64)
    color = np.broadcast_to(color, p.shape).copy()
    for light in lights:
        l, radiance = light_sample(light, p)
        n_dot_l = np.einsum("ij,ij->i", n, l)
        lit = n_dot_l > 0.0
        h = _unit(l + v)
        spec = np.maximum(np.einsum("ij,ij->i", n, h), 0.0) ** float(material.shininess)
        term = kd * np.maximum(n_dot_l, 0.0)[:, None] + ks[None, :] * spec[:, None]
        color += np.where(lit[:, None], radiance * term, 0.0)
    return color


def toon(positions, normals, eye, material, lights, scene_ambient, bands, highlight=0.5):
    """(N×3 linear toon colour, N bool "near a threshold") — the documented toon formula:

        color = emissive + ambient · scene_ambient
              + Σ_lights radiance · att · cone · (kd · q(N·L) + ks · [(N·H)^shininess > highlight]) · [N·L > 0]
        q(t)  = min(floor(max(t, 0) · B), B − 1) / (B − 1)

    "Near a threshold": N·L within 0.01 of a band boundary, or (N·H)^s within 0.05 of the highlight's,
    where a normal off by 1e-3 could flip the band."""
    p = np.asarray(positions, np.float64).reshape(-1, 3)
    n = _unit(np.asarray(normals, np.float64).reshape(-1, 3))
    v = _unit(np.asarray(eye, np.float64) - p)
    color = np.asarray(material.emissive, np.float64) + np.asarray(material.ambient, np.float64) * np.asarray(scene_ambient, np.float64)
    color = np.broadcast_to(color, p.shape).copy()
    near = np.zeros(len(p), bool)
    for light in lights:
        l, radiance = light_sample(light, p)
        n_dot_l = np.einsum("ij,ij->i", n, l)
        spec = np.maximum(np.einsum("ij,ij->i", n, _unit(l + v)), 0.0) ** float(material.shininess)
        x = np.maximum(n_dot_l, 0.0) * bands
        q = np.minimum(np.floor(x), bands - 1) / (bands - 1)
        term = np.asarray(material.diffuse, np.float64) * q[:, None] + np.asarray(material.specular, np.float64) * (spec > highlight)[:, None]
        color += np.where((n_dot_l > 0.0)[:, None], radiance * term, 0.0)
        near |= np.abs(x - np.round(x)) < 0.01 * bands
        near |= (np.abs(spec - highlight) < 0.05) & bool(np.any(np.asarray(material.specular) > 0))
    return color, near


# --------------------------------------------------------------------------- sRGB and texture sampling


def srgb_to_linear(c):
    c = np.asarray(c, np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c):
    c = np.clip(np.asarray(c, np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def sample_bilinear_repeat(texels_srgb8, uv, v_up=True):
    """Bilinear, repeat-wrapped lookup of an H×W×4 uint8 sRGB texture at N×2 uv.

    ``v_up=True``: mesh uvs follow the OpenGL/OBJ convention, v = 0 at the BOTTOM row of the
    image (so a Mesh.plane shows its texture upright seen from above, −z up the screen);
    ``v_up=False``: v = 0 is row 0.  Texels are decoded to linear before filtering, as an
    ``*-srgb`` texture format does.  Returns N×3 linear RGB.
    """
    tex = srgb_to_linear(np.asarray(texels_srgb8)[..., :3] / 255.0)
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
