"""Accumulation-buffer effects (TECHNIQUES.md §14) against their analytic oracles: exact AA coverage from the
jitter tables, no centroid drift, depth of field (focus plane unchanged, blur covariance = the thin lens's circle
of confusion), stratified motion blur of a moving edge and its mid-shutter centroid; zero-mean sample patterns;
bad input; composition with shadow maps."""

import numpy as np
import pytest

import chiaroscuro.techniques  # noqa: F401  (registers the multipass hook)
from chiaroscuro import math3d
from chiaroscuro.errors import InputError
from chiaroscuro.render.recipe import Recipe
from chiaroscuro.render.renderer import Renderer
from chiaroscuro.scene.camera import Camera
from chiaroscuro import demo_scene
from chiaroscuro.scene.lights import DirectionalLight
from chiaroscuro.scene.material import Material
from chiaroscuro.scene.mesh import Mesh
from chiaroscuro.scene.scene import Scene
from chiaroscuro.techniques.multipass.accumulate import pixel_jitter, sample_cameras, sample_offsets, shutter_times

W = H = 64
WHITE = Material(diffuse=(1.0, 1.0, 1.0), two_sided=True)
UNLIT = Recipe(shading="unlit", color_format="rgba32float")


@pytest.fixture(scope="module")
def renderer():
    return Renderer(W, H)


def ortho_camera():
    """World X = px/32 − 1, Y = 1 − py/32 for framebuffer pixel coordinates (px, py) at 64×64."""
    return Camera.look_at((0, 0, 5), (0, 0, 0), orthographic=True, ortho_height=2.0, near=0.5, far=10.0)


def to_world(p):
    return (p[0] / (W / 2) - 1.0, 1.0 - p[1] / (H / 2), 0.0)


def flat_scene(vertices_px, faces):
    scene = Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    v = np.array([to_world(p) for p in vertices_px])
    scene.add(Mesh.from_arrays(v, np.array(faces)), material=WHITE, name="flat")
    return scene


# Edge A->B in pixel coordinates; the triangle (A, B, C) covers the side C is on.
A, B, C = np.array([10.3, -50.0]), np.array([40.77, 120.0]), np.array([-200.0, 30.0])


def side(p):
    return (B[0] - A[0]) * (p[..., 1] - A[1]) - (B[1] - A[1]) * (p[..., 0] - A[0])


@pytest.mark.parametrize("n", [4, 8, 15, 5])
def test_aa_coverage_is_exact(renderer, n):
    scene = flat_scene([A, B, C], [[0, 1, 2]])
    color = renderer.render(scene, ortho_camera(), UNLIT.with_(samples=n)).color[..., 0].astype(np.float64)
    jitter = pixel_jitter(n)
    py, px = np.mgrid[0:H, 0:W] + 0.5
    # Jitter (jx, jy) moves the image +jx px right and +jy up: pixel centre p sees the point (px − jx, py + jy).
    points = np.stack([px[..., None] - jitter[:, 0], py[..., None] + jitter[:, 1]], -1)
    s = side(points)
    expected = np.sum(np.sign(s) == np.sign(side(C)), axis=-1) / n
    dist = np.abs(s) / np.hypot(*(B - A))
    # Excluded: pixels with a sample within 1/64 px of the edge — the rasteriser snaps vertices to its sub-pixel
    # grid (lavapipe: 1/256 px), so such samples may fall on either side.
    keep = np.all(dist > 1 / 64, axis=-1)
    err = np.abs(color - expected)[keep]
    partial = np.count_nonzero((expected > 0) & (expected < 1))
    print(f"n={n}: max |accumulated − count/N| = {err.max():.2e} over {keep.sum()} px ({partial} partially covered, "
          f"{(~keep).sum()} excluded)")
    assert partial >= 30
    assert err.max() < 1e-6


def srgb_encoded(linear):
    """8-bit sRGB texels whose decoded (linear) values are `linear` in [0, 1]."""
    srgb = np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)
    return np.round(255 * srgb).astype(np.uint8)


def blob_scene(corners):
    """An unlit quad with the given 4 world corners (counter-clockwise as seen) carrying a Gaussian (σ = 0.12 of
    its width) in linear light.  Smooth and band-limited, so bilinear sampling makes its render shift-equivariant
    to well below 0.001 px — unlike a hard silhouette, which carries a ±0.2 px phase-dependent sampling error."""
    t = (np.arange(64) + 0.5) / 64 - 0.5
    g = np.exp(-(t[None, :] ** 2 + t[:, None] ** 2) / (2 * 0.12 ** 2))
    texels = np.full((64, 64, 4), 255, np.uint8)
    texels[..., :3] = srgb_encoded(g)[..., None]
    uv = np.array([(0, 0), (1, 0), (1, 1), (0, 1)], float)
    scene = Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    scene.add(Mesh.from_arrays(np.asarray(corners, float), np.array([[0, 2, 1], [0, 3, 2]]), uvs=uv),
              material=Material(diffuse=(1, 1, 1), texture=texels, two_sided=True), name="blob")
    return scene


def ortho_blob_scene():
    return blob_scene([to_world(p) for p in [(8.3, 9.1), (55.7, 9.1), (55.7, 56.5), (8.3, 56.5)]])


def spread(img):
    """Centroid (x, y) and 2×2 covariance (px²) of an image's summed channels, pixel centres at +0.5."""
    w = img.sum(-1).astype(np.float64) if img.ndim == 3 else img.astype(np.float64)
    y, x = np.mgrid[0:w.shape[0], 0:w.shape[1]] + 0.5
    m = w.sum()
    c = np.array([(w * x).sum(), (w * y).sum()]) / m
    dx, dy = x - c[0], y - c[1]
    cov = np.array([[(w * dx * dx).sum(), (w * dx * dy).sum()], [(w * dx * dy).sum(), (w * dy * dy).sum()]]) / m
    return c, cov


def centroid(img):
    return spread(img)[0]


# Red Book tables (4, 8, 15, 24, 66) and centred Halton (16, 17, 100: an uncentred Halton prefix drifts 0.03 px at 16).
@pytest.mark.parametrize("n", [4, 8, 15, 24, 66, 16, 17, 100])
def test_no_drift(renderer, n):
    scene = ortho_blob_scene()
    base = centroid(renderer.render(scene, ortho_camera(), UNLIT).color[..., :3])
    c = centroid(renderer.render(scene, ortho_camera(), UNLIT.with_(samples=n)).color[..., :3])
    print(f"n={n}: centroid drift ({c[0] - base[0]:+.5f}, {c[1] - base[1]:+.5f}) px")
    assert np.all(np.abs(c - base) < 0.002)


@pytest.mark.parametrize("n", [8, 16, 17, 100])
def test_motion_blur_centroid_is_the_mid_shutter_position(renderer, n):
    # The shutter is open from the frame time 0 to `shutter` (stratified times, symmetric about shutter/2): the
    # blurred blob's centroid is the still blob's at mid-shutter, moved by velocity·shutter/2.
    velocity, shutter = np.array([29.3, -11.9]), 0.4  # pixels per second (+y down), seconds
    scene = ortho_blob_scene()
    scene.objects[0].velocity = (velocity[0] / (W / 2), -velocity[1] / (H / 2), 0.0)  # world units per second
    blurred = centroid(renderer.render(scene, ortho_camera(), UNLIT.with_(shutter=shutter, samples=n)).color[..., :3])
    still = ortho_blob_scene()
    still.objects[0].transform = math3d.translate(np.array(scene.objects[0].velocity) * shutter / 2)
    mid = centroid(renderer.render(still, ortho_camera(), UNLIT).color[..., :3])
    print(f"n={n}: blurred centroid − mid-shutter centroid ({blurred[0] - mid[0]:+.5f}, {blurred[1] - mid[1]:+.5f}) px")
    assert np.all(np.abs(blurred - mid) < 0.002)


def dot_scene(depth, half):
    """An unlit square of half-width `half` (world) facing a camera at the origin, at view depth `depth`."""
    scene = Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    cx, cy = 0.07 * depth, -0.04 * depth
    v = [(cx - half, cy - half, -depth), (cx + half, cy - half, -depth), (cx + half, cy + half, -depth), (cx - half, cy + half, -depth)]
    scene.add(Mesh.from_arrays(np.array(v), np.array([[0, 1, 2], [0, 2, 3]])), material=WHITE, name="dot")
    return scene


def test_depth_of_field_keeps_the_focus_plane_sharp():
    r = Renderer(96, 96)
    cam = Camera.look_at((0, 0, 0), (0, 0, -1), fov_y=40.0, near=0.5, far=50.0)
    focus = 6.0
    sharp = dot_scene(focus, 0.0613 * focus / 6)
    pin = r.render(sharp, cam, UNLIT).color[..., 0]
    blurred = r.render(sharp, cam, UNLIT.with_(aperture=0.4, focus_distance=focus)).color[..., 0]
    err = float(np.abs(pin - blurred).max())
    print(f"dot at the focus distance: max |DOF − pinhole| = {err:.2e} ({int((pin > 0).sum())} px lit)")
    assert pin.sum() >= 4 and err < 1e-6


DOF_W, DOF_H, DOF_FOV, DOF_FOCUS, DOF_APERTURE = 112, 80, 40.0, 6.0, 0.4


def thin_lens_coc_px(depth):
    """Thin-lens circle of confusion, in pixels, of a point at view depth `depth`: rays from the point through the
    rim of a lens of radius a cross the focus plane (distance f) on a circle of diameter 2a·|d − f|/d (similar
    triangles), and the focus plane's H pixels span 2·f·tan(fov_y/2)."""
    in_focus_plane = 2 * DOF_APERTURE * abs(depth - DOF_FOCUS) / depth
    return in_focus_plane * DOF_H / (2 * DOF_FOCUS * np.tan(np.radians(DOF_FOV) / 2))


@pytest.fixture(scope="module")
def dof_renderer():
    return Renderer(DOF_W, DOF_H)


@pytest.mark.parametrize("n", [8, 16, 64])
def test_depth_of_field_blur_is_the_thin_lens_circle_of_confusion(dof_renderer, n):
    # A Gaussian blob on a plane facing the camera at depth d: each lens position moves its image rigidly, so the
    # accumulated image is the pinhole blob convolved with the sub-frame offsets, and its covariance grows by
    # theirs.  The thin lens spreads a point uniformly over a disk of diameter D (thin_lens_coc_px), whose
    # covariance is (D/2)²/4 in x and in y and 0 across; samples > 1 also antialias, with DOF a pixel filter that
    # is a disk of diameter 1 px: + (1/2)²/4 = 1/16 px² in x and y.
    cam = Camera.look_at((0, 0, 0), (0, 0, -1), fov_y=DOF_FOV, near=0.5, far=50.0)
    recipe = UNLIT.with_(aperture=DOF_APERTURE, focus_distance=DOF_FOCUS, samples=1 if n == 8 else n)
    for depth in (2.5, 3.5, 12.0):
        half = 0.146 * depth / 2.0  # 32 px wide whatever the depth
        cx, cy = 0.04 * depth, -0.03 * depth
        scene = blob_scene([(cx - half, cy - half, -depth), (cx + half, cy - half, -depth),
                            (cx + half, cy + half, -depth), (cx - half, cy + half, -depth)])
        _, pin = spread(dof_renderer.render(scene, cam, UNLIT).color[..., :3])
        _, blurred = spread(dof_renderer.render(scene, cam, recipe).color[..., :3])
        coc = thin_lens_coc_px(depth)
        expected = (coc / 2) ** 2 / 4 + (1 / 16 if recipe.samples > 1 else 0.0)
        added = blurred - pin
        rel = np.array([added[0, 0], added[1, 1]]) / expected - 1
        print(f"n={n} d={depth}: thin-lens CoC {coc:.2f} px, added variance x {added[0, 0]:.3f} y {added[1, 1]:.3f} "
              f"xy {added[0, 1]:+.3f} px² vs {expected:.3f} ({rel[0]:+.2%}, {rel[1]:+.2%})")
        # The blob's own render is shift-equivariant to about 0.2 % of these variances (8-bit texels, bilinear
        # sampling; measured: at most +0.19 %), so 1 %; the old Poisson-disk pattern was 9–13 % short at n = 16.
        assert np.all(np.abs(rel) < 0.01)
        assert abs(added[0, 1]) < 0.01 * expected


def test_motion_blur_of_a_moving_edge(renderer):
    x0, velocity, shutter = 22.37, 37.3, 0.5  # edge at pixel x0 at t=0, pixels per second of motion
    scene = flat_scene([(-100, -100), (x0, -100), (x0, 200), (-100, 200)], [[0, 1, 2], [0, 2, 3]])
    scene.objects[0].velocity = (velocity / (W / 2), 0.0, 0.0)  # world units per second
    color = renderer.render(scene, ortho_camera(), UNLIT.with_(shutter=shutter)).color[..., 0]
    n = 8
    t = shutter_times(n, shutter)
    x = np.arange(W) + 0.5
    edges = x0 + velocity * t
    expected = np.sum(edges[None, :] > x[:, None], axis=1) / n
    keep = np.min(np.abs(x[:, None] - edges[None, :]), axis=1) > 1 / 64  # centres within 1/64 px of an edge position (sub-pixel snapping)
    err = np.abs(color - expected[None, :])[:, keep]
    print(f"moving edge {x0} -> {x0 + velocity * shutter:.2f} px: ramp over {np.count_nonzero((expected > 0) & (expected < 1))} "
          f"columns, max error {err.max():.2e} ({(~keep).sum()} columns excluded)")
    assert err.max() < 1e-5
    # The frame's depth is the centre sample at time 0: the edge's own position.
    depth = renderer.render(scene, ortho_camera(), UNLIT.with_(shutter=shutter)).depth[H // 2]
    assert np.all(np.isfinite(depth[x < x0 - 1])) and np.all(depth[x > x0 + 1] == depth[-1]) and depth[-1] != depth[0]


def test_every_sample_pattern_has_zero_mean():
    # A pattern's mean is a shift of the whole accumulated image, so every N the recipe allows is checked.
    for n in range(1, 1025):
        jitter = pixel_jitter(n)
        assert jitter.shape == (n, 2) and np.all(np.abs(jitter) < 0.5), n
        assert np.all(np.abs(jitter.mean(axis=0)) < 4e-7), n  # Red Book tables are printed to 6 decimals
        t = shutter_times(n, 0.3)
        # The shutter is open over [0, 0.3] from the frame time: strata centres, mirror-symmetric about 0.15.
        assert np.all((t > 0) & (t < 0.3)) and np.allclose(t + t[::-1], 0.3, rtol=0, atol=1e-15), n
        assert abs(t.mean() - 0.15) < 1e-15, n
    for samples in (1, 2, 8, 16, 17, 100, 1024):
        jitter, lens = sample_offsets(Recipe(samples=samples, aperture=0.3))
        assert np.all(np.abs(jitter.mean(axis=0)) < 1e-15) and np.all(np.abs(lens.mean(axis=0)) < 1e-15)
        # Pixel jitter and lens offsets are uncorrelated (symmetric part of their cross-covariance 0), so the
        # circle of confusion's variance and the pixel filter's add.
        cross = jitter.T @ lens / len(lens)
        assert np.allclose(cross + cross.T, 0.0, atol=1e-15), samples
        assert np.all(np.linalg.norm(jitter, axis=1) < 0.5)


def test_sub_frame_cameras_average_to_the_pinhole_camera():
    # The cameras themselves, not the tables: mean eye offset 0 and mean image shift = the camera's own jitter.
    camera = Camera.look_at((1, 2, 3), (0, 0, 0), fov_y=50.0, near=0.5, far=40.0).with_jitter(0.1, -0.2)
    for recipe in (Recipe(samples=16), Recipe(samples=17, aperture=0.3, focus_distance=4.0), Recipe(shutter=0.2)):
        cams = sample_cameras(camera, recipe, 80, 60)
        eyes = np.array([np.linalg.inv(c.view)[:3, 3] for c in cams])
        shifts = np.array([c.jitter for c in cams])
        assert np.allclose(eyes.mean(axis=0), np.linalg.inv(camera.view)[:3, 3], rtol=0, atol=1e-12), recipe
        assert np.allclose(shifts.mean(axis=0), camera.jitter, rtol=0, atol=1e-12), recipe


def test_bad_input():
    with pytest.raises(InputError, match="samples must be a whole number"):
        Recipe(samples=0)
    with pytest.raises(InputError, match="aperture must be a finite number >= 0"):
        Recipe(aperture=-0.1)
    with pytest.raises(InputError, match="shutter must be a finite number >= 0"):
        Recipe(shutter=-1.0)
    with pytest.raises(InputError, match="focus_distance must be a finite number > 0"):
        Recipe(focus_distance=0.0)
    scene = dot_scene(3.0, 0.1)
    with pytest.raises(InputError, match="velocity must be 3 finite numbers"):
        scene.objects[0].velocity = (float("nan"), 0.0, 0.0)
    with pytest.raises(InputError, match="depth of field needs a perspective camera"):
        Renderer(32, 32).render(scene, ortho_camera(), Recipe(aperture=0.1))


def test_composes_with_shadow_maps():
    r = Renderer(96, 72)
    scene = demo_scene("multipass")
    plain = r.render(scene, scene.camera, Recipe(shadows="map", color_format="rgba32float"))
    vis, col = plain.aov("visibility", light=0), plain.color
    aa = r.render(scene, scene.camera, Recipe(shadows="map", color_format="rgba32float", samples=4))
    diff = float(np.abs(aa.aov("visibility", light=0) - vis).max())
    print(f"samples=4 + shadow map: visibility AOV max diff {diff:.1e}, shadowed px {int((vis < 0.5).sum())}, "
          f"mean |colour change| {np.abs(aa.color - col).mean():.4f}, passes {aa.passes}")
    assert (vis < 0.5).sum() > 50 and diff == 0.0
    assert aa.passes.count("scene") == 4 and aa.passes[-1] == "resolve" and 0 < np.abs(aa.color - col).mean() < 0.05
