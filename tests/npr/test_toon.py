"""Toon shading (Recipe(shading="toon")) vs the numpy band formula at the oracle's analytic geometry.

Oracle: each pixel's ray hits the analytic plane / ellipsoid (tests/oracles/raycast.py), so positions
and normals do not come from the GPU (as for Blinn-Phong in test_render_oracles.py); colour =
emissive + ambient + radiance·(kd·q(N·L) + ks·[(N·H)^s > 0.5]), q(t) = min(floor(t·B), B−1)/(B−1).
Exclusions: the 1-px silhouette band, N·V ≤ 0.3 (tessellation: |ΔN| < 7e-4 there, see
test_render_oracles.py), and pixels near a threshold — |t·B − round(t·B)| < 0.01·B (N·L within 0.01 of a
band boundary) or |(N·H)^s − 0.5| < 0.05 — where a |ΔN| of 1e-3 could flip the band.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import chiaroscuro as cs
from oracles import plane_ellipsoid as pe
from oracles import raycast as rc

W, H = 128, 96
FOV = 50.0
EYE, TARGET, UP = (0.0, 2.2, 4.2), (0.0, 0.6, 0.0), (0.0, 1.0, 0.0)
SPHERE = np.array([[1.1, 0, 0, 0.2], [0, 0.8, 0, 1.0], [0, 0, 0.9, 0], [0, 0, 0, 1.0]])
PLANE = 4.0
LIGHT_DIR = np.array([-0.4, -1.0, -0.6])
MAT_SPHERE = cs.Material(diffuse=(0.8, 0.35, 0.2), specular=(0.6, 0.6, 0.6), shininess=32.0, emissive=(0.02, 0.0, 0.03))
MAT_PLANE = cs.Material(diffuse=(0.6, 0.65, 0.7), ambient=(0.3, 0.3, 0.3), specular=(0.0, 0.0, 0.0), shininess=16.0)
AMBIENT = (0.08, 0.07, 0.06)
TOL = 2.0 / 255.0


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def _scene():
    sun = cs.DirectionalLight(direction=tuple(LIGHT_DIR), color=(1.0, 0.95, 0.9), intensity=0.9)
    return pe.scene(MAT_PLANE, MAT_SPHERE, SPHERE, (sun,), AMBIENT, PLANE)


@pytest.mark.parametrize("bands", [3, 5])
def test_toon_matches_quantised_formula(renderer, bands):
    scene = _scene()
    cam = cs.Camera.look_at(EYE, TARGET, UP, fov_y=FOV, near=0.1, far=50.0)
    frame = renderer.render(scene, cam, cs.Recipe(shading="toon", toon_bands=bands, color_format="rgba32float"))
    gpu = frame.color[..., :3].astype(np.float64)
    assert list(frame.passes) == ["scene"]

    d, p, n, ids, _ = pe.hits(EYE, TARGET, UP, FOV, W, H, SPHERE, PLANE)
    l = -LIGHT_DIR / np.linalg.norm(LIGHT_DIR)
    radiance = 0.9 * np.array([1.0, 0.95, 0.9])
    v = np.asarray(EYE) - p
    v /= np.linalg.norm(v, axis=-1, keepdims=True) + 1e-30
    hv = (l + v) / np.linalg.norm(l + v, axis=-1, keepdims=True)
    n_dot_l = np.einsum("...i,i->...", n, l)
    oracle = np.zeros((H, W, 3))
    near_threshold = np.zeros((H, W), bool)
    for k, mat in ((0, MAT_PLANE), (1, MAT_SPHERE)):
        sel = ids == k
        spec = np.maximum(np.einsum("...i,...i", n, hv), 0.0)[sel] ** mat.shininess
        tl = np.maximum(n_dot_l[sel], 0.0)
        q = np.minimum(np.floor(tl * bands), bands - 1) / (bands - 1)  # the formula, written out independently
        lit = n_dot_l[sel] > 0
        term = np.asarray(mat.diffuse) * q[:, None] + np.asarray(mat.specular) * (spec > 0.5)[:, None]
        oracle[sel] = np.asarray(mat.emissive) + np.asarray(mat.ambient) * AMBIENT + np.where(lit[:, None], radiance * term, 0.0)
        x = tl * bands
        near_threshold[sel] = (np.abs(x - np.round(x)) < 0.01 * bands) | ((np.abs(spec - 0.5) < 0.05) & np.any(np.asarray(mat.specular) > 0))
    mask = pe.compared(d, n, ids) & ~near_threshold
    diff = np.abs(gpu - oracle)[mask]
    sphere_levels = np.unique(np.round(oracle[mask & (ids == 1)], 4), axis=0)
    print(f"\n[toon B={bands}] compared {int(mask.sum())} px (excluded {int((near_threshold & (ids >= 0)).sum())} near thresholds); "
          f"|Δ| max={diff.max():.2e} (= {diff.max() * 255:.2f}/255) mean={diff.mean():.2e}; sphere colours: {len(sphere_levels)}")
    assert mask.sum() > 0.3 * W * H
    assert len(sphere_levels) >= min(bands, 3)  # really banded, several bands visible
    assert diff.max() <= TOL


def test_toon_keeps_shadows(renderer):
    scene = _scene()
    cam = cs.Camera.look_at(EYE, TARGET, UP, fov_y=FOV, near=0.1, far=50.0)
    for shadows in ("volumes", "map"):
        lit = renderer.render(scene, cam, cs.Recipe(shading="toon", color_format="rgba32float")).color[..., :3]
        shadowed_frame = renderer.render(scene, cam, cs.Recipe(shading="toon", shadows=shadows, color_format="rgba32float"))
        shadowed = shadowed_frame.color[..., :3]
        vis = shadowed_frame.aov("visibility", light=0)
        dark = vis < 0.5
        ambient_only = np.asarray(MAT_PLANE.ambient) * AMBIENT
        print(f"\n[toon + {shadows}] {int(dark.sum())} shadowed px; passes {shadowed_frame.passes}")
        assert dark.sum() > 100
        # On the plane (one light): colour = ambient + visibility × (the unshadowed toon colour − ambient).
        ids = frame_ids(renderer, scene, cam)
        plane = (ids == 0) & ~rc.silhouette_band(ids, width=1)
        assert (dark & plane).sum() > 50
        expect = ambient_only + vis[..., None] * (lit - ambient_only)
        err = np.abs(shadowed - expect)[plane].max()
        print(f"  plane: |colour − (ambient + vis·toon)| max = {err:.2e}")
        assert err < TOL
        assert np.all(shadowed <= lit + 1e-6)


def frame_ids(renderer, scene, cam):
    return renderer.render(scene, cam, cs.Recipe()).aov("object_id")


def test_toon_bad_inputs():
    with pytest.raises(cs.InputError, match="toon_bands"):
        cs.Recipe(shading="toon", toon_bands=1)
    with pytest.raises(cs.InputError, match="toon_bands"):
        cs.Recipe(toon_bands=2.5)
    with pytest.raises(cs.InputError, match="shading model"):
        cs.Recipe(shading="cartoon")
