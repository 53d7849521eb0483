"""Accumulation-buffer effects (TECHNIQUES.md §14) against their analytic oracles: exact AA coverage from the
jitter tables, no centroid drift, depth of field (focus plane unchanged, blur second moment from accFrustum),
stratified motion blur of a moving edge; bad input; composition with shadow maps."""

import numpy as np
import pytest

import chiaroscuro.techniques  # noqa: F401  (registers the multipass hook)
from chiaroscuro import math3d
from chiaroscuro.errors import InputError
from chiaroscuro.render.recipe import Recipe
from chiaroscuro.render.renderer import Renderer
from chiaroscuro.scene.camera import Camera
from chiaroscuro.scene.demos import demo_scene
from chiaroscuro.scene.lights import DirectionalLight
from chiaroscuro.scene.material import Material
from chiaroscuro.scene.mesh import Mesh
from chiaroscuro.scene.scene import Scene
from chiaroscuro.techniques.multipass.accumulate import shutter_times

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
    jitter = math3d.JITTER[n] if n in math3d.JITTER else math3d.halton_jitter(n)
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


def centroid(img):
    w = img.sum(-1).astype(np.float64)
    y, x = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    return np.array([(w * x).sum(), (w * y).sum()]) / w.sum()


def test_no_drift(renderer):
    # A smooth (band-limited) Gaussian texture on an unlit quad well inside the view: bilinear sampling makes the
    # shifted renders shift-equivariant, so the only possible drift is the tables' mean.  (Hard silhouettes carry a
    # ±0.2 px phase-dependent sampling error of their own, unrelated to the accumulation.)
    t = (np.arange(64) + 0.5) / 64 - 0.5
    g = np.exp(-(t[None, :] ** 2 + t[:, None] ** 2) / (2 * 0.12 ** 2))
    texels = np.zeros((64, 64, 4), np.uint8)
    texels[..., :3] = np.round(255 * g)[..., None]
    texels[..., 3] = 255
    corners = [(8.3, 9.1), (55.7, 9.1), (55.7, 56.5), (8.3, 56.5)]
    v = np.array([to_world(p) for p in corners])
    uv = np.array([(0, 0), (1, 0), (1, 1), (0, 1)], float)
    scene = Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    scene.add(Mesh.from_arrays(v, np.array([[0, 2, 1], [0, 3, 2]]), uvs=uv), material=Material(diffuse=(1, 1, 1), texture=texels, two_sided=True))
    base = centroid(renderer.render(scene, ortho_camera(), UNLIT).color[..., :3])
    for n in (4, 8, 15, 24, 66):
        c = centroid(renderer.render(scene, ortho_camera(), UNLIT.with_(samples=n)).color[..., :3])
        print(f"n={n}: centroid drift ({c[0] - base[0]:+.5f}, {c[1] - base[1]:+.5f}) px")
        assert np.all(np.abs(c - base) < 0.01)


def dot_scene(depth, half):
    """An unlit square of half-width `half` (world) facing a camera at the origin, at view depth `depth`."""
    scene = Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    cx, cy = 0.07 * depth, -0.04 * depth
    v = [(cx - half, cy - half, -depth), (cx + half, cy - half, -depth), (cx + half, cy + half, -depth), (cx - half, cy + half, -depth)]
    scene.add(Mesh.from_arrays(np.array(v), np.array([[0, 1, 2], [0, 2, 3]])), material=WHITE, name="dot")
    return scene


def moments(img):
    w = img.astype(np.float64)
    y, x = np.mgrid[0:img.shape[0], 0:img.shape[1]] + 0.5
    m = w.sum()
    cx, cy = (w * x).sum() / m, (w * y).sum() / m
    return ((w * (x - cx) ** 2).sum() + (w * (y - cy) ** 2).sum()) / m


def test_depth_of_field():
    r = Renderer(96, 96)
    cam = Camera.look_at((0, 0, 0), (0, 0, -1), fov_y=40.0, near=0.5, far=50.0)
    focus, aperture = 6.0, 0.4
    dof = UNLIT.with_(aperture=aperture, focus_distance=focus)
    sharp = dot_scene(focus, 0.0613 * focus / 6)
    pin = r.render(sharp, cam, UNLIT).color[..., 0]
    blurred = r.render(sharp, cam, dof).color[..., 0]
    err = float(np.abs(pin - blurred).max())
    print(f"dot at the focus distance: max |DOF − pinhole| = {err:.2e} ({int((pin > 0).sum())} px lit)")
    assert pin.sum() >= 4 and err < 1e-6
    p = Camera.projection(cam, 96, 96)
    lens = aperture * math3d.poisson_disk(8)
    for d in (3.0, 12.0):
        scene = dot_scene(d, 0.035 * d / 3)
        pin = r.render(scene, cam, UNLIT).color[..., 0]
        blurred = r.render(scene, cam, dof).color[..., 0]
        k = abs(1 / focus - 1 / d)
        predicted = np.mean((p[0, 0] * lens[:, 0] * k * 96 / 2) ** 2 + (p[1, 1] * lens[:, 1] * k * 96 / 2) ** 2)
        measured = moments(blurred) - moments(pin)
        print(f"dot at d={d}: CoC diameter {96 * p[0, 0] * 2 * aperture * k:.2f} px, added second moment "
              f"{measured:.3f} px² vs formula {predicted:.3f} ({measured / predicted - 1:+.2%})")
        assert abs(measured / predicted - 1) < 0.07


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
          f"mean |colour change| {np.abs(aa.color - col).mean():.4f}, passes {aa.passes.count('accumulate')} accumulate")
    assert (vis < 0.5).sum() > 50 and diff == 0.0
    assert aa.passes.count("accumulate") == 4 and 0 < np.abs(aa.color - col).mean() < 0.05
