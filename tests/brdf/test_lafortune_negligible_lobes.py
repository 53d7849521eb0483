"""Issue 11: the shader leaves out a lobe whose value ρs·max(0, x)^n is at most NEGLIGIBLE (2^-28 sr^-1) in every
channel, and evaluates it wherever one channel is above.  Pinned on the GPU against the fit's own values (numpy,
float64, at the analytic hit points of test_lafortune): a black-diffuse plane whose one lobe is scaled so that one
chosen pixel's largest channel is just above the cut (1.02·ε: every channel drawn) or just below it (0.98·ε: the
pixel is exactly 0), in the lobes' first frame (the uniform) and their second (pipeline constants)."""

from __future__ import annotations

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.reference import brdf as rb

from .test_lafortune import (E, MIRROR, NEGLIGIBLE, REL, _compare, _direction_bound, _gpu_bound, _oracle,
                             fresh_constant_lobes, render_plane, renderer)  # noqa: F401 (fixtures)

#: How far from the cut a pixel must lie to be judged: the GPU's fp32 base moves a value near it by ~1e-4.
MARGIN = 0.01
#: (Ct, Cn, Cb, n) of the lobe and its ρs's channel ratios: one grey lobe (one pow, ρs per channel), one whose n
#: differs per channel (the per-channel path).
LOBES = {"grey": ((-1.0, 1.0, -1.0, 20.0), (1.0, 0.5, 0.25)),
         "per channel": ((-1.0, 1.0, -1.0, (20.0, 30.0, 40.0)), (1.0, 1.0, 1.0))}


def _lobe_at_unit_albedo(shape, wi, wo):
    """The lobe's max(0, x)^n per channel (ρs = 1), float64."""
    ct, cn, cb, n = shape
    return rb.lafortune(wi, wo, np.zeros(3), rb.lobes_of(cs.Lafortune(lobes=(cs.LafortuneLobe(ct, cn, cb, n),))))


@pytest.mark.parametrize("kind", list(LOBES))
@pytest.mark.parametrize("side", [1.0 + 2 * MARGIN, 1.0 - 2 * MARGIN])
def test_a_lobe_is_drawn_just_above_the_cut_and_left_out_just_below(renderer, fresh_constant_lobes, kind, side):
    shape, ratios = LOBES[kind]
    to_light, eye = MIRROR
    probe = cs.Lafortune(lobes=(cs.LafortuneLobe(*shape),), diffuse=(0.0, 0.0, 0.0))
    _, wi, wo, mask = render_plane(renderer, probe, to_light, eye, (0.0, 0.0, 0.0))
    unit = _lobe_at_unit_albedo(shape, wi, wo)
    # The chosen pixel: the compared pixel whose lobe is at the median of the lit ones (well inside the plane).
    lit = np.flatnonzero(mask.ravel() & (unit[..., 0].ravel() > 0))
    pixel = np.unravel_index(lit[np.argsort(unit[..., 0].ravel()[lit])[lit.size // 2]], mask.shape)
    albedo = side * NEGLIGIBLE / np.max(unit[pixel] * ratios) * np.asarray(ratios)
    brdf = cs.Lafortune(lobes=(cs.LafortuneLobe(*shape, albedo=tuple(albedo)),), diffuse=(0.0, 0.0, 0.0))
    value = unit * albedo  # the lobe's f per channel
    cos_i = np.maximum(wi[..., 1:2], 0.0)
    oracle = E * value * cos_i
    fp32 = np.maximum(REL * oracle, E * _direction_bound(brdf, wi, wo) * cos_i)
    largest = value.max(axis=-1)
    drawn = mask & (largest >= (1 + MARGIN) * NEGLIGIBLE)
    left_out = mask & (largest <= (1 - MARGIN) * NEGLIGIBLE)
    assert drawn.sum() > 20 and left_out.sum() > 20
    for frame in (1, 2):  # the uniform's pipeline, then the lobes' constants
        gpu = render_plane(renderer, brdf, to_light, eye, (0.0, 0.0, 0.0))[0]
        where = f"{kind}, {side:g}·ε, frame {frame}"
        if side > 1:
            assert np.all(np.abs(gpu[pixel] - oracle[pixel]) <= fp32[pixel]), f"{where}: {gpu[pixel]} vs {oracle[pixel]}"
            assert np.all(gpu[pixel] > 0) and value[pixel].min() < NEGLIGIBLE  # the channels below ε drawn with it
        else:
            assert np.all(gpu[pixel] == 0.0), f"{where}: {gpu[pixel]}, the lobe {value[pixel]} is below ε"
        assert np.all(np.abs(gpu - oracle)[drawn] <= fp32[drawn]), where
        assert np.all(gpu[left_out] == 0.0), where
        # Whatever is left out is at most ε per lobe (every pixel: also those near the cut).
        assert np.all((np.abs(gpu - oracle) <= fp32 + E * NEGLIGIBLE * cos_i)[mask]), where
    chosen = fresh_constant_lobes.cache("lafortune_constant_lobes").get("chosen", {})
    assert len(chosen) == 1  # the second frame drew with the lobes' constants


def test_the_thresholds_are_the_largest_float32_bases_of_negligible_lobes():
    """Per preset lobe and channel, ρs·t^n ≤ ε at the float32 threshold t and > ε at the next float32 up (float64
    powers of the published fits); a constant lobe (n = 0) is never left out, one negligible at its largest base
    (ρs·max|C|^n ≤ ε) always, one of negligible ρs but |C| > 1 only below its threshold."""
    from chiaroscuro.techniques.brdf import lafortune as slot

    assert slot.NEGLIGIBLE_LOBE == NEGLIGIBLE
    for name in cs.LAFORTUNE_PRESETS:
        for lobe in cs.Lafortune.preset(name).lobes:
            t = slot.lobe_thresholds(lobe)
            above = np.nextafter(t, np.float32(np.inf))
            for c in range(3):
                rho, n = float(lobe.albedo[c]), float(lobe.n[c])
                assert rho * float(t[c]) ** n <= NEGLIGIBLE < rho * float(above[c]) ** n, (name, c)
    assert np.all(slot.lobe_thresholds(cs.LafortuneLobe(n=0.0, albedo=(0.5, 0.5, 0.5))) == 0.0)
    never = slot.lobe_thresholds(cs.LafortuneLobe(n=10.0, albedo=(NEGLIGIBLE / 2, 0.5, 0.0)))
    assert never[0] == never[2] == np.finfo(np.float32).max and 0 < never[1] < 1
    wide = slot.lobe_thresholds(cs.LafortuneLobe(-2.0, 2.0, -2.0, 20.0, (NEGLIGIBLE / 2,) * 3))
    assert np.all((1.0 < wide) & (wide < 2.0))  # (2^-29 / 2^-28)^(-1/20) = 2^(1/20): drawn where x > 1.035


def test_constant_and_negligible_albedo_lobes_draw_right(renderer, fresh_constant_lobes):
    """A lobe of n = 0 (ρs wherever its base is positive: threshold 0) and one whose ρs is negligible or 0 in every
    channel (its thresholds no finite base exceeds) beside a Phong lobe, on a black diffuse: against numpy in the
    uniform's frame and the constants' frame."""
    brdf = cs.Lafortune(lobes=(cs.LafortuneLobe(-1.0, 1.0, -1.0, 20.0, (0.5, 0.5, 0.5)),
                               cs.LafortuneLobe(-1.0, 1.0, -1.0, 0.0, (0.02, 0.03, 0.04)),
                               cs.LafortuneLobe(0.3, 1.0, 0.3, 2.0, (NEGLIGIBLE / 2, 0.0, NEGLIGIBLE / 4))),
                        diffuse=(0.0, 0.0, 0.0))
    to_light, eye = MIRROR
    for frame in (1, 2):
        gpu, wi, wo, mask = render_plane(renderer, brdf, to_light, eye, (0.0, 0.0, 0.0))
        _compare(f"n = 0 and negligible lobes, frame {frame}", gpu, _oracle(brdf, wi, wo), mask, _gpu_bound(brdf, wi, wo))
        constant_lobe = _oracle(cs.Lafortune(lobes=(brdf.lobes[1],), diffuse=(0.0, 0.0, 0.0)), wi, wo)
        assert np.all(gpu[mask] >= 0.99 * constant_lobe[mask]) and np.any(constant_lobe[mask] > 0)
    assert len(fresh_constant_lobes.cache("lafortune_constant_lobes").get("chosen", {})) == 1


def test_a_lobe_of_negligible_albedo_but_coefficients_above_one_is_still_drawn(renderer, fresh_constant_lobes):
    """Review: ρs ≤ ε does not make a lobe negligible where |C| > 1 (the published fits fold ρs into C): here
    ρs·max|C|^n ≈ 2e-3 sr^-1, 5e5 ε, so it must be drawn; against numpy in both frames."""
    rho = NEGLIGIBLE / 2
    brdf = cs.Lafortune(lobes=(cs.LafortuneLobe(-2.0, 2.0, -2.0, 20.0, (rho, rho, rho)),), diffuse=(0.0, 0.0, 0.0))
    to_light, eye = MIRROR
    for frame in (1, 2):
        gpu, wi, wo, mask = render_plane(renderer, brdf, to_light, eye, (0.0, 0.0, 0.0))
        oracle = _oracle(brdf, wi, wo)
        assert oracle[mask].max() > 1e5 * NEGLIGIBLE
        _compare(f"negligible ρs, |C| = 2, frame {frame}", gpu, oracle, mask, _gpu_bound(brdf, wi, wo))
