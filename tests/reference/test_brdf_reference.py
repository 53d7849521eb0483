"""The Lafortune oracle (chiaroscuro.reference.brdf) against TECHNIQUES.md §10's published numbers.

The directional albedos and point values below are transcribed from TECHNIQUES.md §10 (computed there by
/work/shared/reference-checks/lafortune_check.py from the pbrt-v1 fits), not from the library: reproducing them
from LAFORTUNE_PRESETS checks both the oracle's formula and that the presets' numbers were copied right.
The oracle then agrees with the library's own numpy twin (Lafortune.evaluate) to rounding.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.reference import brdf as rb

#: TECHNIQUES §10: directional albedo at θo = 0°, 60°, 80° (3 decimals; felt is grey).
ALBEDOS = {
    "blue-paint": ((.312, .399, .725), (.338, .426, .741), (.398, .476, .771)),
    "clay": ((.408, .278, .287), (.406, .287, .298), (.452, .330, .355)),
    "felt": ((.026,) * 3, (.030,) * 3, (.038,) * 3),
    "primer": ((.135, .140, .147), (.199, .203, .212), (.399, .389, .434)),
    "brushed-metal": ((.473, .489, .524), (.847, .841, .861), (1.337, 1.380, 1.552)),
}
#: TECHNIQUES §10: f at wi = the mirror of wo at 45° in one plane through the normal / at wi = wo = the normal
#: (5 decimals).
POINT_VALUES = {
    "blue-paint": ((.11702, .14462, .24726), (.10699, .13488, .24837)),
    "clay": ((.18062, .14613, .15482), (.16218, .11316, .11445)),
    "brushed-metal": ((7.83948, 7.70247, 7.76629), (2.49045, 2.48527, 2.58153)),
}


def _preset(name):
    brdf = cs.Lafortune.preset(name)
    return brdf.diffuse, rb.lobes_of(brdf)


def _at(theta_deg, phi_deg=0.0):
    """A unit direction in (t, n, b) at polar angle θ from the normal and azimuth φ from t."""
    th, ph = math.radians(theta_deg), math.radians(phi_deg)
    return np.array([math.sin(th) * math.cos(ph), math.cos(th), math.sin(th) * math.sin(ph)])


@pytest.mark.parametrize("name", sorted(ALBEDOS))
def test_directional_albedo_reproduces_techniques(name):
    diffuse, lobes = _preset(name)
    for theta, expected in zip((0.0, 60.0, 80.0), ALBEDOS[name]):
        got = rb.directional_albedo(diffuse, lobes, _at(theta))
        print(f"\n[albedo {name} θo={theta:g}°] {np.round(got, 4)} vs {expected}")
        # Tolerance: the table's rounding to 3 decimals (±0.0005) plus 1e-6 of slack.
        assert np.all(np.abs(got - np.array(expected)) <= 0.0005 + 1e-6), (name, theta, got)


@pytest.mark.parametrize("name", sorted(POINT_VALUES))
def test_point_values_reproduce_techniques(name):
    diffuse, lobes = _preset(name)
    wo = _at(45.0)
    mirror = np.array([-wo[0], wo[1], -wo[2]])
    normal = np.array([0.0, 1.0, 0.0])
    for (wi, w), expected in zip(((mirror, wo), (normal, normal)), POINT_VALUES[name]):
        got = rb.lafortune(wi, w, diffuse, lobes)
        # Tolerance: the table's rounding to 5 decimals.
        assert np.all(np.abs(got - np.array(expected)) <= 5e-6 + 1e-9), (name, got, expected)


def test_quadrature_integrates_the_cosine_and_a_phong_lobe_exactly():
    """The quadrature itself: ∫ cos θ dω = π and ∫ cos^n(θ) cos θ dω = 2π/(n + 2) about the normal."""
    dirs, weights = rb.hemisphere_nodes()
    assert abs(np.sum(weights * dirs[:, 1]) - math.pi) < 1e-12
    n = 37.0
    assert abs(np.sum(weights * dirs[:, 1] ** (n + 1)) - 2 * math.pi / (n + 2)) < 1e-12
    # ρd alone is Lambertian: its albedo is ρd at every θo.
    lobes = [tuple(np.array(v, float) for v in ((0, 0, 0), (1, 1, 1), (0, 0, 0), (1, 1, 1), (0, 0, 0)))]
    assert np.allclose(rb.directional_albedo((0.2, 0.5, 0.9), lobes, _at(70.0), nodes=(64, 64)), (0.2, 0.5, 0.9), atol=1e-12)


def test_clamp_and_exponent_zero():
    """A negative base gives 0 (the model's clamp), also for n = 0; a positive one to the power 0 gives ρs."""
    lobes = [tuple(np.array(v, float) for v in ((1, 1, 1), (1, 1, 1), (1, 1, 1), (0, 0, 0), (0.5, 0.5, 0.5)))]
    up = np.array([0.0, 1.0, 0.0])
    assert np.allclose(rb.lafortune(up, up, (0, 0, 0), lobes), 0.5)
    assert np.allclose(rb.lafortune(up, -up, (0, 0, 0), lobes), 0.0)


@pytest.mark.parametrize("name", list(cs.LAFORTUNE_PRESETS))
def test_oracle_agrees_with_the_library_twin(name):
    brdf = cs.Lafortune.preset(name)
    rng = np.random.default_rng(7)
    wi = rng.normal(size=(4000, 3))
    wo = rng.normal(size=(4000, 3))
    wi /= np.linalg.norm(wi, axis=1, keepdims=True)
    wo /= np.linalg.norm(wo, axis=1, keepdims=True)
    wi[:, 1], wo[:, 1] = np.abs(wi[:, 1]), np.abs(wo[:, 1])
    # Near-mirror pairs too, where the high-exponent lobes peak.
    wi[:1000] = wo[:1000] * np.array([-1.0, 1.0, -1.0]) + 1e-3 * rng.normal(size=(1000, 3))
    wi[:1000] /= np.linalg.norm(wi[:1000], axis=1, keepdims=True)
    diffuse = brdf.diffuse if brdf.diffuse is not None else (0.8, 0.8, 0.8)
    ours = rb.lafortune(wi, wo, diffuse, rb.lobes_of(brdf))
    theirs = brdf.evaluate(diffuse, wi, wo)
    assert np.all(np.abs(ours - theirs) <= 1e-12 * np.maximum(np.abs(ours), 1.0)), name
    assert np.ptp(ours) > 0.05
