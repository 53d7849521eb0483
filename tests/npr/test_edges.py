"""Sobel edges (Recipe(npr_edges=True); TECHNIQUES.md §11) vs scipy and analytic gradients.

Oracles: scipy.ndimage.correlate with the same kernels and mode='nearest' on the GPU's own input
(Frame.aov("npr_input"): world normal, linear view depth) read back, within 1e-5 relative to the
magnitude of the kernel's terms (float32 sums; |Δ| printed); a depth ramp of slope a gives |G| = 8a
at every line width, a step of height h gives 4h on the two adjacent columns and 0 elsewhere.
Line width: the edge pixels at width w are scipy's binary dilation of those at width 1 by the disk of
radius w − 1, read from the darkened colour (colour 0 where the plain render is not).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

import chiaroscuro as cs
from chiaroscuro.gpu import get_gpu
from chiaroscuro import demo_scene
from chiaroscuro.techniques.npr.edges import sobel

KX = np.array([[-1.0, 0.0, 1.0], [-2.0, 0.0, 2.0], [-1.0, 0.0, 1.0]])
KY = KX.T
W, H = 96, 72


def _correlate(img, k):
    return ndimage.correlate(img.astype(np.float64), k, mode="nearest")


def _scale(img):
    """Per pixel Σ|K|·|I| over the 3×3 neighbourhood: the magnitude float32 rounding scales with."""
    return ndimage.correlate(np.abs(img.astype(np.float64)), np.abs(KX) + np.abs(KY), mode="nearest")


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def test_sobel_pass_matches_scipy_on_its_own_input(renderer):
    scene = demo_scene("npr")
    recipe = cs.Recipe(npr_edges=True, color_format="rgba32float")
    frame = renderer.render(scene, scene.camera, recipe)
    inp, edges = frame.aov("npr_input"), frame.aov("edges")
    assert "sobel" in frame.passes and "npr input" in frame.passes
    depth = inp[..., 3]
    # The input's depth is the camera's linear view depth where something was drawn.
    drawn = np.isfinite(frame.depth)
    assert np.abs(depth[drawn] - frame.depth[drawn]).max() < 1e-4 * frame.depth[drawn].max()
    gx, gy = _correlate(depth, KX), _correlate(depth, KY)
    rel = 1e-5 * np.maximum(_scale(depth), 1.0)
    ex, ey = np.abs(edges[..., 0] - gx), np.abs(edges[..., 1] - gy)
    gn = np.sqrt(sum(_correlate(inp[..., c], KX) ** 2 + _correlate(inp[..., c], KY) ** 2 for c in range(3)))
    en = np.abs(edges[..., 2] - gn)
    print(f"\n[sobel vs scipy] depth Gx |Δ| max={ex.max():.2e}, Gy max={ey.max():.2e} (|G| up to {np.hypot(gx, gy).max():.1f}); "
          f"normals |G| |Δ| max={en.max():.2e}; max |Δ|/tolerance {max((ex / rel).max(), (ey / rel).max()):.2f}")
    assert np.abs(gx).max() > 1.0 and gn.max() > 1.0  # the scene has edges
    assert np.all(ex <= rel) and np.all(ey <= rel)
    assert np.all(en <= 1e-5 * np.maximum(gn, 1.0))
    # The thresholded edge and the darkening, away from the threshold itself.
    strength = np.maximum(np.hypot(gx, gy) / depth, gn)
    edge = strength > recipe.edge_threshold
    clear = np.abs(strength - recipe.edge_threshold) > 1e-3
    assert np.array_equal(edges[..., 3][clear] > 0.5, edge[clear])
    plain = renderer.render(scene, scene.camera, cs.Recipe(color_format="rgba32float")).color[..., :3]
    darkened = frame.color[..., :3]
    expect = plain * (1.0 - edges[..., 3])[..., None]
    print(f"  edge pixels {int(edge.sum())} of {W * H}; colour vs plain × (1 − edge) |Δ| max={np.abs(darkened - expect).max():.2e}")
    assert 0.01 * W * H < edge.sum() < 0.5 * W * H
    assert np.abs(darkened - expect).max() <= 1e-6


@pytest.mark.parametrize("width", [1, 3])
def test_depth_ramp_and_step_analytic(width):
    gpu = get_gpu()
    h, w = 20, 32
    x = np.arange(w, dtype=np.float32)
    img = np.zeros((h, w, 4), np.float32)
    a = 0.375
    img[..., 3] = 5.0 + a * x[None, :]
    out = sobel(gpu, img, width=width)
    g = np.hypot(out[..., 0], out[..., 1])[:, 1:-1]
    print(f"\n[ramp width={width}] |G| {g.min():.6f}..{g.max():.6f}, expected {8 * a} (the width never scales it)")
    assert np.allclose(g, 8 * a, atol=1e-5)
    assert np.abs(out[..., 1]).max() <= 1e-5
    # A step of height h0 between columns c−1 and c: 4h on both, 0 elsewhere (width 1: the kernel's own pixels).
    if width == 1:
        c, h0 = 13, 2.5
        img[..., 3] = np.where(x[None, :] >= c, 3.0 + h0, 3.0)
        img[..., 0] = np.where(x[None, :] >= c, 1.0, 0.0)  # the normals' x too
        out = sobel(gpu, img)
        g = np.hypot(out[..., 0], out[..., 1])
        expect = np.zeros(w)
        expect[[c - 1, c]] = 4 * h0
        print(f"[step] columns {c - 1},{c}: {g[:, c - 1].mean():.6f}, {g[:, c].mean():.6f} (expected {4 * h0}); elsewhere max "
              f"{np.delete(g, [c - 1, c], axis=1).max():.2e}")
        assert np.allclose(g, expect[None, :], atol=1e-5)
        assert np.allclose(out[..., 2], expect[None, :] / h0, atol=1e-5)
        assert np.array_equal(out[..., 3] > 0.5, np.broadcast_to(expect[None, :] > 0, (h, w)))


def _disk(radius):
    dy, dx = np.mgrid[-radius:radius + 1, -radius:radius + 1]
    return dx * dx + dy * dy <= radius * radius


def _edge_pixels(renderer, scene, camera, width, plain):
    """The pixels the edges blackened: the pass multiplies the colour by 0 there and by 1 elsewhere."""
    frame = renderer.render(scene, camera, cs.Recipe(npr_edges=True, edge_width=width, color_format="rgba32float"))
    return frame, (frame.color[..., :3].max(axis=-1) == 0.0) & (plain.max(axis=-1) > 0.0)


def test_edge_width_dilates_the_width_1_edges(renderer):
    scene = demo_scene("npr")
    plain = renderer.render(scene, scene.camera, cs.Recipe(color_format="rgba32float")).color[..., :3]
    assert plain.max(axis=-1).min() > 0.0  # nothing is black before the edges: darkening is visible everywhere
    _, thin = _edge_pixels(renderer, scene, scene.camera, 1, plain)
    assert 0.01 * W * H < thin.sum() < 0.5 * W * H
    for width in (2, 3, 4, 8):
        frame, wide = _edge_pixels(renderer, scene, scene.camera, width, plain)
        expect = ndimage.binary_dilation(thin, structure=_disk(width - 1))
        print(f"\n[edge width {width}] {int(wide.sum())} edge px, dilation of width 1: {int(expect.sum())}, "
              f"differing {int((wide != expect).sum())}")
        assert np.array_equal(wide, expect)
        assert np.array_equal(frame.aov("edges")[..., 3] > 0.5, expect)


def test_edge_width_keeps_a_small_sphere_interior_clear(renderer):
    # The case: at width 1 only a ring at the outline is an edge; a wider line must not fill the disc.
    scene = cs.Scene(background=(1.0, 1.0, 1.0), ambient=(0.3, 0.3, 0.3))
    scene.add(cs.Mesh.icosphere(4, 1.0), material=cs.Material(diffuse=(0.8, 0.8, 0.8)))
    scene.add_light(cs.DirectionalLight(direction=(-0.5, -1.0, -0.4), color=(1, 1, 1), intensity=1.0))
    cam = cs.Camera.look_at((0.0, 0.0, 3.2), (0.0, 0.0, 0.0), fov_y=45.0, near=0.1, far=50.0)
    plain = renderer.render(scene, cam, cs.Recipe(color_format="rgba32float")).color[..., :3]
    for width in (1, 2, 3, 4):
        frame, edge = _edge_pixels(renderer, scene, cam, width, plain)
        sphere = frame.aov("object_id") == 0
        inside = ndimage.binary_erosion(sphere, iterations=width + 2)
        print(f"\n[small sphere, width {width}] {int(sphere.sum())} sphere px, {int((edge & sphere).sum())} flagged; "
              f"{int(inside.sum())} px more than {width + 2} px inside the outline, {int((edge & inside).sum())} flagged")
        assert inside.sum() > 0.5 * sphere.sum()
        assert not np.any(edge & inside)


def test_sobel_matches_scipy_on_random_image():
    rng = np.random.default_rng(7)
    img = rng.uniform(-1.0, 1.0, (17, 23, 4)).astype(np.float32)
    out = sobel(get_gpu(), img)
    gx, gy = _correlate(img[..., 3], KX), _correlate(img[..., 3], KY)
    err = max(np.abs(out[..., 0] - gx).max(), np.abs(out[..., 1] - gy).max())
    print(f"\n[random] |Δ| max={err:.2e}")
    assert err <= 1e-5


def test_edge_bad_inputs():
    gpu = get_gpu()
    with pytest.raises(cs.InputError, match="H×W×4"):
        sobel(gpu, np.zeros((4, 4, 3), np.float32))
    with pytest.raises(cs.InputError, match="finite"):
        sobel(gpu, np.full((4, 4, 4), np.nan, np.float32))
    with pytest.raises(cs.InputError, match="width"):
        sobel(gpu, np.zeros((4, 4, 4), np.float32), width=0)
    with pytest.raises(cs.InputError, match="edge_threshold"):
        cs.Recipe(npr_edges=True, edge_threshold=-1.0)
    with pytest.raises(cs.InputError, match="edge_width"):
        cs.Recipe(edge_width=0)
    with pytest.raises(cs.InputError, match="npr_edges"):
        cs.Recipe(npr_edges="yes")
