"""Depth precision independent of the near plane (issue #7): reversed-Z float depth, one convention.

- Frame.depth of flat surfaces about 2 m away at d/near = 1e4 and 1e5, finite and infinite far planes,
  against analytic ray-plane intersections (tests/oracles/raycast.py).  Tolerance 1e-6 relative at both
  ratios: float32 vertex transform and interpolation round-off, which do not grow with d/near.  With the
  old z = 1 − n/d depth, one ulp of depth32float near 1 (6e-8) is 6e-8·d/near of the distance: 6e-4 at
  1e4 and 6e-3 at 1e5, so the old code fails here.
- The pass-state vocabulary: depth tests by meaning only, wgpu's names refused; WGSL's depth constants
  agree with gpu/state.py's.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.errors import ChiaroscuroError
from chiaroscuro.gpu import state
from chiaroscuro.gpu.shaders import load_wgsl
from oracles import raycast as rc

W, H = 96, 72
UP = (0.0, 1.0, 0.0)


def _plane(centre, normal_deg):
    """A 600 × 600 quad through `centre`, turned about x by `normal_deg` from facing +y."""
    m = cs.math3d.translate(centre) @ cs.math3d.rotate((1, 0, 0), normal_deg)
    return m, m[:3, :3] @ np.array([0.0, 1.0, 0.0]), (m[:3, 0], m[:3, 2])


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


@pytest.mark.parametrize("far", [None, 5e3])
@pytest.mark.parametrize("ratio", [1e4, 1e5])
def test_depth_aov_far_away_with_a_tiny_near_plane(renderer, ratio, far):
    eye, target = (0.0, 0.0, 0.0), (0.0, 0.0, -1.0)
    walls = [_plane((0.0, -60.0, -2000.0), 70.0), _plane((150.0, 80.0, -1900.0), 55.0)]
    scene = cs.Scene()
    for m, _, _ in walls:
        scene.add(cs.Mesh.plane((600.0, 600.0)), transform=m)
    near = 2000.0 / ratio
    cam = cs.Camera.look_at(eye, target, UP, fov_y=20.0, near=near, far=far)
    gpu = renderer.render(scene, cam).depth.astype(np.float64)

    o, d, fwd = rc.perspective_rays(eye, target, UP, 20.0, W, H)
    hits = [rc.ray_plane(o, d, m[:3, 3], n, axes=axes, half_extents=(300.0, 300.0)) for m, n, axes in walls]
    t, ids = rc.nearest(*hits)
    ref = rc.view_depth(o, d, t, fwd, eye)
    keep = ~rc.silhouette_band(ids)
    both = keep & np.isfinite(ref)
    rel = np.abs(gpu[both] - ref[both]) / ref[both]
    print(f"\n[depth AOV, d/near = {ratio:.0e}, far = {far}] {int(both.sum())} px, depth {ref[both].min():.0f}.."
          f"{ref[both].max():.0f}: rel err max {rel.max():.2e}, median {np.median(rel):.2e}")
    assert both.sum() > 2000 and (keep & ~np.isfinite(ref)).sum() > 100
    assert np.array_equal(np.isfinite(gpu[keep]), np.isfinite(ref[keep]))
    assert rel.max() < 1e-6


def test_depth_tests_are_named_by_meaning_only():
    with pytest.raises(ChiaroscuroError, match="depth test 'less' is not one of nearer"):
        state.Depth("less")
    # Under reversed-Z "nearer" is a greater depth, and a bias away from the viewer a negative one.
    d = state.PassState(depth=state.Depth("nearer", bias=3, bias_slope_scale=1.5)).depth_stencil("depth32float")
    assert d["depth_compare"] == "greater" and d["depth_bias"] == -3 and d["depth_bias_slope_scale"] == -1.5
    assert state.depth_compare("farther-or-equal") == "less-equal"
    assert state.NEAR_DEPTH == 1.0 and state.FAR_DEPTH == 0.0 == state.CLEAR_DEPTH


def test_wgsl_depth_constants_agree_with_the_pass_states():
    source = load_wgsl("render/shaders/depth_convention.wgsl")
    consts = dict(re.findall(r"const (\w+_DEPTH): f32 = ([0-9.]+);", source))
    assert float(consts["NEAR_DEPTH"]) == state.NEAR_DEPTH and float(consts["FAR_DEPTH"]) == state.FAR_DEPTH
    # nearer_depth() is the "nearer" compare as arithmetic.
    assert "return max(a, b);" in source and state.depth_compare("nearer") == "greater"


def _ndc_z(proj, point):
    clip = proj @ np.asarray(point, np.float64)
    return clip[2] / clip[3]


@pytest.mark.parametrize("far", [None, 300.0])
def test_reversed_projection_maps_near_to_one_far_to_zero(far):
    near = 0.01
    conventional = cs.math3d.perspective(50.0, 1.5, near, far)
    proj = cs.math3d.reverse_depth(conventional)
    assert np.array_equal(proj[[0, 1, 3]], conventional[[0, 1, 3]])  # same pixels, same w
    assert _ndc_z(proj, [0.3, 0.2, -near, 1.0]) == pytest.approx(1.0, abs=1e-15)
    if far is None:
        assert (proj @ [0.3, -0.2, -1.0, 0.0])[2] == 0.0  # a direction lands exactly on the far end
    else:
        assert _ndc_z(proj, [0.0, 0.0, -far, 1.0]) == pytest.approx(0.0, abs=1e-15)
    # Stored as float32, the depth still gives the distance to ~1e-7 relative at d/near = 1e5 (the old
    # 1 - n/d form keeps 6e-8·d/near = 6e-3 there).
    distances = np.geomspace(near * 1e3, near * 1e5 if far is None else 0.9 * far, 40)
    z = np.array([_ndc_z(proj, [0.0, 0.0, -d, 1.0]) for d in distances]).astype(np.float32)
    back = cs.math3d.linearize_reversed_depth(z, near, far)
    assert np.abs(back / distances - 1).max() < (2e-7 if far is None else 2e-6)
    assert np.isinf(cs.math3d.linearize_reversed_depth(0.0, near, far))


def test_reversed_infinite_projection_with_epsilon_keeps_infinity_inside_the_range():
    eps = 2.4e-7
    proj = cs.math3d.reverse_depth(cs.math3d.perspective(50.0, 1.0, 0.5, None, epsilon=eps))
    clip = proj @ [0.2, 0.1, -1.0, 0.0]
    assert clip[2] / clip[3] == pytest.approx(eps, rel=1e-12)
    assert _ndc_z(proj, [0.0, 0.0, -5.0, 1.0]) == pytest.approx(eps + (1 - eps) * 0.1, rel=1e-12)


def test_reversed_orthographic_and_clip_sides():
    proj = cs.math3d.reverse_depth(cs.math3d.orthographic(-1, 1, -1, 1, 2.0, 12.0))
    d = np.linspace(2.0, 12.0, 11)
    z = np.array([_ndc_z(proj, [0.1, 0.2, -x, 1.0]) for x in d])
    assert np.allclose(z, (12.0 - d) / 10.0, atol=1e-15)
    assert np.allclose(cs.math3d.linearize_reversed_depth(z[:-1], 2.0, 12.0, orthographic=True), d[:-1], rtol=1e-12)
    before, beyond = cs.math3d.clip_depth_sides([[0, 0, 1.5, 1.0], [0, 0, 0.5, 1.0], [0, 0, -0.1, 1.0]])
    assert before.tolist() == [True, False, False] and beyond.tolist() == [False, False, True]


def test_every_depth_attachment_clears_to_the_one_clear_value():
    """No depth buffer is cleared to a literal: each names state.CLEAR_DEPTH (the far end under reversed-Z)."""
    from pathlib import Path

    root = Path(cs.__file__).parent
    literal = []
    for path in root.rglob("*.py"):
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for value in re.findall(r'"depth_clear_value":\s*([^,}\s]+)', line):
                if value != "CLEAR_DEPTH":
                    literal.append(f"{path.relative_to(root)}:{n}: {value}")
    assert not literal, literal
