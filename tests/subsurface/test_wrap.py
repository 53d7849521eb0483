"""Wrap lighting, the BRDF slot "wrap" (techniques/subsurface/wrap.py; TECHNIQUES.md §6a), against numpy.

The reference (reference/subsurface.py's wrap section) is checked on its own first: w = 0 is Lambert, the
wrapped cosine is 0 at N·L = −w and 1 at N·L = 1 and monotone between, its sphere integral is π(1 + w) (π when
normalised) by quadrature, the scatter tint peaks at d = sw and vanishes outside (0, 2·sw).

The GPU is then read at analytic hit points: an icosphere seen by an orthographic camera, each pixel-centre
ray's hit on the triangle embree picks (float64) with Mesh.icosphere's documented radial vertex normals
interpolated barycentrically, as a rasteriser does — never the GPU's AOVs.  The scene has no ambient, emission
or environment, so a float32 colour target holds radiance · brdf_cos exactly: compared within 1e-5.
Measured errors print with ``pytest -s``.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.reference import raycast as rc
from chiaroscuro.reference import shading as sh
from chiaroscuro.reference import subsurface as ss

N = 96
FLOAT = cs.Recipe(color_format="rgba32float")
TOL = 1e-5
#: One step of the half-float colour target (10 stored mantissa bits) relative to the value.
HALF_REL = 2.0 ** -10
VIEW = np.array([0.0, 0.0, 1.0])  # towards the orthographic camera
#: The light 60° off the view axis: the visible hemisphere sees N·L from −sin 60° to 1, past every w ≤ 0.8.
TO_LIGHT = np.array([math.sin(math.radians(60.0)), 0.0, math.cos(math.radians(60.0))])


def _unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


# --------------------------------------------------------------------------- the numpy reference


def test_zero_wrap_is_lambert():
    c = np.linspace(-1.0, 1.0, 2001)
    np.testing.assert_array_equal(ss.wrap_diffuse(c, 0.0), np.maximum(c, 0.0))
    np.testing.assert_array_equal(ss.wrap_diffuse(c, 0.0, normalised=True), np.maximum(c, 0.0))


@pytest.mark.parametrize("w", [0.1, 0.2, 0.5, 1.0])
@pytest.mark.parametrize("normalised", [False, True])
def test_wrapped_cosine_ends_and_monotone(w, normalised):
    top = 1.0 / (1.0 + w) if normalised else 1.0
    assert ss.wrap_diffuse(-w, w, normalised) == 0.0
    assert ss.wrap_diffuse(1.0, w, normalised) == pytest.approx(top, abs=1e-15)
    c = np.linspace(-1.0, 1.0, 4001)
    d = ss.wrap_diffuse(c, w, normalised)
    assert np.all(np.diff(d) >= 0.0)
    assert np.all(d[c <= -w] == 0.0) and np.all(d[c > -w] > 0.0)


def _sphere_quadrature(f, steps=2000):
    """∫ f(cos θ) dω over the unit sphere about the light by the midpoint rule in θ and φ (f's argument is N·L)."""
    theta = (np.arange(steps) + 0.5) * math.pi / steps
    phi = (np.arange(2 * steps) + 0.5) * math.pi / steps
    t, p = np.meshgrid(theta, phi, indexing="ij")
    n = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1)
    values = f(n @ np.array([0.0, 0.0, 1.0]))
    return float(np.sum(values * np.sin(t)) * (math.pi / steps) ** 2)


@pytest.mark.parametrize("w", [0.0, 0.2, 0.5, 1.0])
def test_reference_sphere_integral(w):
    plain = _sphere_quadrature(lambda c: ss.wrap_diffuse(c, w))
    kept = _sphere_quadrature(lambda c: ss.wrap_diffuse(c, w, normalised=True))
    assert plain == pytest.approx(math.pi * (1.0 + w), rel=2e-6)
    assert kept == pytest.approx(math.pi, rel=2e-6)
    assert ss.wrap_sphere_integral(w) == pytest.approx(plain, rel=2e-6)
    assert ss.wrap_sphere_integral(w, normalised=True) == pytest.approx(kept, rel=2e-6)


@pytest.mark.parametrize("sw", [0.05, 0.3, 0.5])
def test_scatter_peaks_at_the_width_and_vanishes_outside(sw):
    d = np.linspace(0.0, 1.0, 10001)
    s = ss.wrap_scatter(d, sw)
    assert ss.wrap_scatter(sw, sw) == 1.0
    assert d[np.argmax(s)] == pytest.approx(sw, abs=1e-4)
    assert np.all(s <= 1.0) and np.all(s >= 0.0)
    assert np.all(s[(d <= 0.0) | (d >= 2 * sw)] == 0.0)
    assert np.all(s[(d > 1e-6) & (d < 2 * sw - 1e-6)] > 0.0)


# --------------------------------------------------------------------------- the GPU at analytic hit points


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(N, N)


SPHERE = cs.Mesh.icosphere(4, 1.0)


def _sphere_hits():
    """(H×W×3 hit points on the mesh's triangles, H×W×3 radial normals interpolated there, hit mask off the
    silhouette band) of the orthographic pixel-centre rays."""
    o, d, _ = rc.orthographic_rays(3.0 * VIEW, (0, 0, 0), (0, 1, 0), 2.4, N, N)
    vertices = np.asarray(SPHERE.vertices, np.float64)
    radial = _unit(vertices)  # Mesh.icosphere's documented radial normals
    both = rc.interpolate_at_hits(vertices, SPHERE.faces, np.eye(4), o.reshape(-1, 3), d.reshape(-1, 3),
                                  np.concatenate([vertices, radial], axis=1)).reshape(N, N, 6)
    hit = np.all(np.isfinite(both), axis=-1)
    both = np.where(hit[..., None], both, 1.0)
    return both[..., :3], _unit(both[..., 3:]), hit & ~rc.silhouette_band(hit, 1)


def _sphere_normals():
    _, normal, mask = _sphere_hits()
    return normal, mask


def _render_sphere(renderer, material, recipe=FLOAT, light=None, ambient=(0.0, 0.0, 0.0)):
    scene = cs.Scene(background=(0, 0, 0), ambient=ambient)
    scene.add_light(light or cs.DirectionalLight(direction=tuple(-TO_LIGHT), intensity=1.0))
    scene.add(SPHERE, material=material)
    cam = cs.Camera.look_at(tuple(3.0 * VIEW), (0, 0, 0), (0, 1, 0), near=0.1, far=10.0, orthographic=True,
                            ortho_height=2.4)
    return renderer.render(scene, cam, recipe)


WRAPS = {
    "lambert": cs.Wrap(wrap=0.0),
    "light-wrap": cs.Wrap(wrap=0.2),
    "wide": cs.Wrap(wrap=0.7, scatter_width=0.2),
    "tinted": cs.Wrap(wrap=0.2, scatter_width=0.3, scatter_color=(0.15, 0.0, 0.0)),
    "tinted-normalised": cs.Wrap(wrap=0.5, scatter_width=0.25, scatter_color=(0.3, 0.1, 0.05), normalised=True),
}


@pytest.mark.parametrize("name", list(WRAPS))
def test_gpu_wrap_term_matches_numpy_at_analytic_normals(renderer, name):
    wrap = WRAPS[name]
    kd, ks, shininess = np.array([0.8, 0.6, 0.5]), np.array([0.3, 0.3, 0.3]), 20.0
    material = cs.Material(brdf=wrap, diffuse=tuple(kd), specular=tuple(ks), shininess=shininess, ambient=(0, 0, 0))
    gpu = _render_sphere(renderer, material).color[..., :3].astype(np.float64)
    normal, mask = _sphere_normals()
    oracle = ss.wrap_brdf_cos(normal, TO_LIGHT, VIEW, kd, ks, shininess, wrap)
    err = np.abs(gpu - oracle)[mask]
    c = normal[mask] @ TO_LIGHT
    print(f"\n[{name}] {int(mask.sum())} px, N·L {c.min():.3f}..{c.max():.3f}: max |Δ| {err.max():.2e}")
    assert mask.sum() > 0.6 * math.pi / 4 * N * N  # the sphere fills most of the frame
    # The view holds the wrapped band past the terminator (lit there only by the wrap), and the lit side.
    if wrap.wrap > 0:
        assert np.sum((c < 0) & (c > -wrap.wrap)) > 100
    if any(wrap.scatter_color):  # and the tint matters: without it the GPU would be off by more than 0.02
        untinted = ss.wrap_brdf_cos(normal, TO_LIGHT, VIEW, kd, ks, shininess, cs.Wrap(wrap.wrap, wrap.scatter_width, normalised=wrap.normalised))
        assert np.max(np.abs(gpu - untinted)[mask]) > 0.02
    assert np.all(err <= TOL), f"{name}: worst |Δ| {err.max():.2e}"


def test_gpu_wrap_zero_is_lambert(renderer):
    """w = 0, no tint: the wrap slot draws exactly Blinn-Phong (the same material, the default BRDF)."""
    terms = dict(diffuse=(0.7, 0.5, 0.4), specular=(0.2, 0.2, 0.2), shininess=30.0, ambient=(0, 0, 0))
    wrapped = _render_sphere(renderer, cs.Material(brdf=cs.Wrap(wrap=0.0), **terms)).color[..., :3]
    plain = _render_sphere(renderer, cs.Material(**terms)).color[..., :3]
    _, mask = _sphere_normals()
    assert np.max(np.abs(wrapped - plain)[mask]) <= TOL


@pytest.mark.parametrize("w, normalised", [(0.3, False), (0.3, True), (0.6, False)])
def test_gpu_sphere_integral(renderer, w, normalised):
    """∫_sphere d(N·L) dω from the GPU's values: d depends on N·L = c only, so the integral is 2π ∫ d(c) dc, summed
    by the trapezoid rule over the pixels' (c, GPU value) pairs sorted by c (white kd, no specular)."""
    material = cs.Material(brdf=cs.Wrap(wrap=w, normalised=normalised), diffuse=(1, 1, 1), specular=(0, 0, 0),
                           ambient=(0, 0, 0))
    gpu = _render_sphere(renderer, material).color[..., 0].astype(np.float64)
    normal, mask = _sphere_normals()
    c = normal[mask] @ TO_LIGHT
    value = gpu[mask]
    order = np.argsort(c)
    c, value = c[order], value[order]
    assert c[0] < -w and c[-1] > 0.999  # the samples span the wrapped lobe; below −w it is 0
    assert np.all(value[c < -w - 1e-4] <= TOL)
    integral = 2.0 * math.pi * (np.trapezoid(value, c) + value[-1] * (1.0 - c[-1]))
    expected = math.pi if normalised else math.pi * (1.0 + w)
    print(f"\n[w={w} normalised={normalised}] GPU sphere integral {integral:.6f}, expected {expected:.6f}")
    assert integral == pytest.approx(expected, rel=1e-4)


def test_rendered_colour_within_half_float(renderer):
    """The default rgba16float target, a point light and ambient light: Frame.color against numpy wrap shading
    (emissive + ambient + Σ radiance · brdf_cos) at the analytic hits, within the half-float step."""
    wrap = cs.Wrap(wrap=0.4, scatter_width=0.3, scatter_color=(0.15, 0.0, 0.0))
    material = cs.Material(brdf=wrap, diffuse=(0.9, 0.7, 0.6), specular=(0.2, 0.2, 0.2), shininess=25.0,
                           ambient=(0.5, 0.5, 0.5), emissive=(0.01, 0.0, 0.02))
    light = cs.PointLight(position=(2.5, 0.8, 1.2), intensity=6.0, color=(1.0, 0.9, 0.8), attenuation=(0.5, 0.2, 0.3))
    frame = _render_sphere(renderer, material, cs.Recipe(), light, ambient=(0.05, 0.05, 0.06))
    points, normal, mask = _sphere_hits()
    eye = points + VIEW  # orthographic: every eye direction is the view axis
    oracle = ss.wrap_shading(points[mask], normal[mask], eye[mask], material, [light], (0.05, 0.05, 0.06), wrap)
    gpu = frame.color[..., :3].astype(np.float64)[mask]
    err = np.abs(gpu - oracle)
    print(f"\n[half float] max rel {np.max(err / np.maximum(oracle, 2.0 ** -14)):.2e} (one half-float step: {HALF_REL:.2e})")
    assert np.all(err <= HALF_REL * oracle + 2.0 ** -14)
