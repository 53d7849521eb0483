"""The surface-detail oracles (chiaroscuro.reference.surface) against what they must reproduce.

Flat and ramp height fields have analytic ray-plane answers (reference/raycast.ray_plane, with the plane's
uv layout written here by hand); curved ones are checked against the tangent-space dense search
(exact_height_field_hit) fed rays mapped into tangent space by this file's own arithmetic; depth values
against the plain renderer's depth buffer of a flat plane.  Measured errors print with ``pytest -s``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.errors import InputError
from chiaroscuro.reference import raycast as rc
from chiaroscuro.reference import surface as su

SIZE = (2.0, 1.5)  # sx (along +x = +u), sz (along −z = +v)
W, H = 48, 40      # pixels of the oracle images
CAMERA = cs.Camera.look_at((0.4, 1.6, 1.3), (0.05, 0.0, -0.1), fov_y=55.0, near=0.2, far=20.0)


def _placed():
    """A rotated, non-uniformly scaled, moved plane (rotation about (1, 2, 0.5) by 25°, scale (1.3, 1, 0.8))."""
    a = np.array([1.0, 2.0, 0.5]) / np.linalg.norm([1.0, 2.0, 0.5])
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    th = math.radians(25.0)
    m = np.eye(4)
    m[:3, :3] = (np.eye(3) + math.sin(th) * k + (1 - math.cos(th)) * k @ k) @ np.diag([1.3, 1.0, 0.8])
    m[:3, 3] = (0.1, -0.2, 0.15)
    return m


def _uv_of_model(p):
    """Mesh.plane's layout: u = x/sx + ½ along +x, v = ½ − z/sz along −z."""
    return np.stack([p[..., 0] / SIZE[0] + 0.5, 0.5 - p[..., 2] / SIZE[1]], -1)


def _to_model(m, p):
    inv = np.linalg.inv(m)
    return p @ inv[:3, :3].T + inv[:3, 3]


def _analytic_plane(o, d, m, model_point, model_normal):
    """t and world point of rays on the plane through model_point with model_normal, placed by m (unbounded)."""
    point = m[:3, :3] @ model_point + m[:3, 3]
    normal = np.linalg.inv(m[:3, :3]).T @ model_normal
    normal /= np.linalg.norm(normal)
    t = rc.ray_plane(o, d, point, normal)
    return t, o + np.where(np.isfinite(t), t, 0.0)[..., None] * d, normal


def _inside(uv, margin=0.0):
    return np.all((uv >= margin) & (uv <= 1.0 - margin), -1)


# --------------------------------------------------------------------------- flat fields


@pytest.mark.parametrize("mode, value, transform", [
    ("carve", 1.0, np.eye(4)), ("raise", 0.0, np.eye(4)), ("carve", 1.0, _placed()), ("raise", 0.0, _placed()),
])
def test_flat_field_hits_are_the_base_plane(mode, value, transform):
    depth = 0.15
    hits = su.height_field_hits(CAMERA, W, H, SIZE, np.full((8, 12), value), depth, mode, transform)
    o, d, forward = rc.camera_rays(CAMERA, W, H)
    t, p, normal = _analytic_plane(o, d, transform, np.zeros(3), np.array([0.0, 1.0, 0.0]))
    uv = _uv_of_model(_to_model(transform, p))
    expected = np.isfinite(t) & _inside(uv)
    band = rc.silhouette_band(expected, 1)  # a pixel centre on the plane's border may fall either way
    assert expected[~band].sum() > 0.3 * W * H
    assert np.array_equal(hits["hit"][~band], expected[~band])
    both = hits["hit"] & expected
    distance = rc.view_depth(o, d, t, forward, CAMERA.eye)
    err_uv = np.abs(hits["uv"][both] - uv[both]).max()
    err_p = np.abs(hits["position"][both] - p[both]).max()
    err_d = np.abs(hits["distance"][both] - distance[both]).max()
    print(f"\n[flat {mode}] {int(both.sum())} hits: max |Δuv| {err_uv:.1e}, |Δp| {err_p:.1e}, |Δdistance| {err_d:.1e}")
    assert err_uv < 1e-9 and err_p < 1e-9 and err_d < 1e-9
    assert np.allclose(hits["height"][both], value) and np.allclose(hits["normal"][both], normal, atol=1e-12)
    assert np.all(np.isnan(hits["uv"][~hits["hit"]])) and np.all(np.isinf(hits["distance"][~hits["hit"]]))
    if mode == "carve":  # the hull top is the base plane itself: entry = hit
        assert np.allclose(hits["entry_uv"][both], uv[both], atol=1e-9)
    else:  # raising: the hull top is the plane y = depth
        t_top, p_top, _ = _analytic_plane(o, d, transform, np.array([0.0, depth, 0.0]), np.array([0.0, 1.0, 0.0]))
        top_uv = _uv_of_model(_to_model(transform, p_top))
        on_top = np.isfinite(t_top) & _inside(top_uv, 1e-6) & np.isfinite(hits["entry_uv"][..., 0])
        assert on_top.sum() > 0.3 * W * H
        assert np.allclose(hits["entry_uv"][on_top], top_uv[on_top], atol=1e-9)


# --------------------------------------------------------------------------- linear ramps


@pytest.mark.parametrize("axis", ["u", "v"])
@pytest.mark.parametrize("mode", ["carve", "raise"])
def test_linear_ramp_hits_the_inclined_plane(axis, mode):
    """h = u (or v) at texel centres, rows counted from the top of the image: between the first and last texel
    centres the bilinear surface is the plane y = depth·(u − 1) (carve) or depth·u (raise)."""
    rows, cols, depth = 10, 16, 0.3
    j, i = np.mgrid[0:rows, 0:cols]
    field = (i + 0.5) / cols if axis == "u" else 1.0 - (j + 0.5) / rows
    hits = su.height_field_hits(CAMERA, W, H, SIZE, field, depth, mode)
    o, d, forward = rc.camera_rays(CAMERA, W, H)
    base = -depth if mode == "carve" else 0.0
    # y = base + depth·u = base + depth·(x/sx + ½); or with v = ½ − z/sz
    if axis == "u":
        point, normal = np.array([0.0, base + depth / 2, 0.0]), np.array([-depth / SIZE[0], 1.0, 0.0])
    else:
        point, normal = np.array([0.0, base + depth / 2, 0.0]), np.array([0.0, 1.0, depth / SIZE[1]])
    t, p, n = _analytic_plane(o, d, np.eye(4), point, normal)
    uv = _uv_of_model(p)
    k = 0 if axis == "u" else 1
    ramp = np.array([0.5 / cols, 0.5 / rows])[k]  # the ramp's part between the first and last texel centres
    interior = np.isfinite(t) & _inside(uv, 1e-3) & (uv[..., k] > ramp + 1e-3) & (uv[..., k] < 1 - ramp - 1e-3)
    if mode == "carve":  # hull: the ray must come down through the base plane inside its extent
        t_top, p_top, _ = _analytic_plane(o, d, np.eye(4), np.zeros(3), np.array([0.0, 1.0, 0.0]))
        interior &= _inside(_uv_of_model(p_top), 1e-3)
    assert interior.sum() > 0.2 * W * H
    assert hits["hit"][interior].all()
    err = np.abs(hits["uv"][interior] - uv[interior]).max() * max(rows, cols)
    print(f"\n[ramp {axis} {mode}] {int(interior.sum())} pixels: max |Δuv| {err:.1e} texel")
    assert err < 1e-6
    assert np.allclose(hits["position"][interior], p[interior], atol=1e-9)
    assert np.allclose(hits["height"][interior], uv[interior][:, k], atol=1e-9)
    assert np.allclose(hits["normal"][interior], n, atol=1e-9)


# --------------------------------------------------------------------------- curved fields vs the exact search

RAYS = 1000
SINES = [(0.22, 2, 1, 0.3), (0.12, -1, 3, 1.1), (0.08, 4, -2, 2.0)]


def _sines_field(rows=32, cols=32):
    h, _ = su.analytic_sines(SINES)
    uv = su.texel_centres((rows, cols))
    return h(uv[..., 0], uv[..., 1])


def _random_rays(rng, n, depth):
    """Rays from above the plane at up to 60° off its normal, aimed at random points of the plane's top."""
    target = np.stack([rng.uniform(-0.5, 0.5, n) * SIZE[0], np.zeros(n), rng.uniform(-0.5, 0.5, n) * SIZE[1]], -1)
    theta, phi = np.radians(rng.uniform(0.0, 60.0, n)), rng.uniform(0.0, 2 * np.pi, n)
    towards = np.stack([np.sin(theta) * np.cos(phi), -np.cos(theta), np.sin(theta) * np.sin(phi)], -1)
    origins = target - towards * rng.uniform(0.5, 2.0, n)[:, None]
    return origins, towards


def _tangent(p, depth, mode, direction=False):
    """This file's own map of model xyz into tangent uvz (surface z = h): u, v of Mesh.plane, z = y/depth (+1)."""
    lift = 0.0 if direction else (1.0 if mode == "carve" else 0.0)
    shift = 0.0 if direction else 0.5
    return np.stack([p[..., 0] / SIZE[0] + shift, shift - p[..., 2] / SIZE[1], p[..., 1] / depth + lift], -1)


@pytest.mark.parametrize("mode, refine, resolution, tolerance", [
    ("carve", True, None, 1e-6), ("raise", True, None, 1e-6),  # refined: exact on the bilinear surface
    ("carve", False, 16, 1e-3),                               # the triangle grid alone, 16 vertices/texel
])
def test_embree_hits_agree_with_exact_search(mode, refine, resolution, tolerance):
    rows = cols = 32
    depth = 0.25
    field = _sines_field(rows, cols)
    origins, dirs = _random_rays(np.random.default_rng(7), RAYS, depth)
    hits = su.cast_height_field(origins, dirs, field, SIZE, depth, mode, refine=refine, resolution=resolution)
    exact_t = su.exact_height_field_hit(_tangent(origins, depth, mode), _tangent(dirs, depth, mode, True),
                                        su.height_function(field), samples=2048)
    exact_uv = _tangent(origins + exact_t[:, None] * dirs, depth, mode)[:, :2]
    inside = np.isfinite(exact_t) & _inside(exact_uv)
    clear = ~(np.isfinite(exact_t) & _inside(exact_uv, -1e-4) & ~_inside(exact_uv, 1e-4))  # not on the border
    assert inside.sum() > 0.8 * RAYS
    assert np.array_equal(hits["hit"][clear], inside[clear])
    both = hits["hit"] & inside
    err = np.abs(hits["uv"][both] - exact_uv[both]).max(-1) * cols
    print(f"\n[exact {mode} refine={refine}] {int(both.sum())} rays: |Δuv| max {err.max():.1e}, "
          f"p99 {np.quantile(err, 0.99):.1e} texel; refined {int(hits['refined'].sum())}")
    assert err.max() < tolerance
    assert hits["refined"][both].all() == refine
    # The hit lies on the surface: z = h at its foot point.
    z = _tangent(_to_model(np.eye(4), hits["position"][both]), depth, mode)[:, 2]
    assert np.abs(z - hits["height"][both]).max() < (1e-9 if refine else 1e-4)


def test_carved_hull_counts_side_entries_as_misses():
    """A ray entering the carved volume through its open side reaches the surface, but the GPU never draws a
    fragment for it (there is no base plane there): a miss with the hull, a hit without."""
    depth = 0.3
    field = np.full((4, 4), 0.5)  # surface at y = −0.15
    origin = np.array([[-SIZE[0], -0.05, 0.0]])  # beside the plane, below its top
    direction = np.array([[1.0, -0.05, 0.0]]) / np.linalg.norm([1.0, -0.05, 0.0])  # reaches it at x = 0
    with_hull = su.cast_height_field(origin, direction, field, SIZE, depth, "carve")
    without = su.cast_height_field(origin, direction, field, SIZE, depth, "carve", hull=False)
    assert not with_hull["hit"][0] and np.isnan(with_hull["entry_uv"][0]).all()
    assert without["hit"][0] and np.isclose(without["position"][0, 1], -0.15)


# --------------------------------------------------------------------------- height field conventions


def test_bilinear_conventions():
    field = np.random.default_rng(3).uniform(0, 1, (5, 7))
    centres = su.texel_centres(field.shape)
    assert np.allclose(su.height_at(field, centres), field, atol=1e-12)  # row 0 = top: v = 1 − 0.5/H
    assert np.isclose(centres[0, 0, 1], 1 - 0.5 / 5) and np.isclose(centres[0, 0, 0], 0.5 / 7)
    # Wrapping: u = 0 is halfway between the last and first column's centres; v = 1 between the top and bottom row.
    assert np.isclose(su.height_at(field, (0.0, centres[2, 0, 1])), 0.5 * (field[2, 0] + field[2, -1]))
    assert np.isclose(su.height_at(field, (centres[0, 3, 0], 1.0)), 0.5 * (field[0, 3] + field[-1, 3]))
    assert np.isclose(su.height_at(field, (1.3, -0.6)), su.height_at(field, (0.3, 0.4)))
    # The gradient against central differences, away from the creases through texel centres.
    uv = np.random.default_rng(4).uniform(0, 1, (400, 2))
    x, y = uv[:, 0] * 7 - 0.5, (1 - uv[:, 1]) * 5 - 0.5
    away = (np.abs(x - np.round(x)) > 1e-3) & (np.abs(y - np.round(y)) > 1e-3)
    step = 1e-7
    fd = np.stack([su.height_at(field, uv + (step, 0)) - su.height_at(field, uv - (step, 0)),
                   su.height_at(field, uv + (0, step)) - su.height_at(field, uv - (0, step))], -1) / (2 * step)
    assert np.abs(su.height_gradient(field, uv)[away] - fd[away]).max() < 1e-5
    # On a crease: the mean of the two sides.
    crease = np.array([centres[1, 2, 0], 0.37])
    left, right = su.height_gradient(field, crease - (1e-9, 0)), su.height_gradient(field, crease + (1e-9, 0))
    assert np.allclose(su.height_gradient(field, crease), 0.5 * (left + right), atol=1e-6)


def test_displaced_plane_layout():
    field = np.random.default_rng(5).uniform(0, 1, (4, 6))
    depth = 0.2
    for mode, base in (("raise", 0.0), ("carve", -depth)):
        mesh = su.displaced_plane(field, SIZE, depth, mode)
        uv = mesh.vertex_attributes["uv"]
        assert len(mesh.vertices) == (2 * 6 + 1) * (2 * 4 + 1)
        top_left = np.flatnonzero(np.all(np.isclose(uv, (0.5 / 6, 1 - 0.5 / 4)), 1))
        assert len(top_left) == 1  # texel (0, 0): at −x, −z (v near 1), at height h[0, 0]
        assert np.allclose(mesh.vertices[top_left[0]], (SIZE[0] * (0.5 / 6 - 0.5), base + depth * field[0, 0],
                                                        -SIZE[1] * (0.5 - 0.5 / 4)))
        assert np.all(mesh.face_normals[:, 1] > 0)  # counter-clockwise seen from +y
        assert np.all(mesh.vertex_normals[:, 1] > 0)
    moved = su.displaced_plane(field, SIZE, depth, "raise", transform=_placed())
    flat = su.displaced_plane(field, SIZE, depth, "raise")
    m = _placed()
    assert np.allclose(moved.vertices, flat.vertices @ m[:3, :3].T + m[:3, 3])
    carried = flat.vertex_normals @ np.linalg.inv(m[:3, :3])
    assert np.allclose(moved.vertex_normals, carried / np.linalg.norm(carried, axis=1, keepdims=True))


def test_analytic_sines_gradient_matches_finite_differences():
    h, grad = su.analytic_sines(SINES)
    uv = np.random.default_rng(1).uniform(-1, 2, (500, 2))
    step = 1e-6
    fd_u = (h(uv[:, 0] + step, uv[:, 1]) - h(uv[:, 0] - step, uv[:, 1])) / (2 * step)
    fd_v = (h(uv[:, 0], uv[:, 1] + step) - h(uv[:, 0], uv[:, 1] - step)) / (2 * step)
    g = grad(uv[:, 0], uv[:, 1])
    assert g.shape == (500, 2)
    assert np.abs(g - np.stack([fd_u, fd_v], -1)).max() < 1e-6
    values = h(*np.random.default_rng(2).uniform(0, 1, (2, 10000)))
    assert values.min() >= 0.0 and values.max() <= 1.0 and values.max() - values.min() > 0.5
    assert np.allclose(h(uv[:, 0] + 1, uv[:, 1] - 2), h(uv[:, 0], uv[:, 1]))  # integer frequencies tile


def test_exact_search_on_a_flat_field():
    """The dense search against z = c: t = (z0 − c)/−dz exactly (to bisection precision)."""
    o = np.array([[0.2, 0.3, 1.5], [0.5, 0.5, 0.9], [0.1, 0.1, 0.2]])
    d = np.array([[0.3, -0.1, -1.0], [0.0, 0.0, -1.0], [0.2, 0.1, 1.0]])
    t = su.exact_height_field_hit(o, d, lambda u, v: np.full(np.shape(u), 0.4))
    assert np.allclose(t[:2], [1.1, 0.5], atol=1e-12)
    assert t[2] == 0.0  # starts below the surface
    assert np.isinf(su.exact_height_field_hit(o[0], -d[0], lambda u, v: np.full(np.shape(u), 0.4)))


# --------------------------------------------------------------------------- depth values vs the renderer


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(64, 64)


@pytest.mark.parametrize("kind", ["finite", "infinite", "ortho"])
def test_depth_values_match_the_renderer(renderer, kind):
    size = (2.0, 2.0)
    camera = cs.Camera.look_at((0.3, 1.4, 1.6), (0.0, 0.0, 0.0), fov_y=50.0, near=0.3,
                               far={"finite": 8.0, "infinite": None, "ortho": 8.0}[kind],
                               orthographic=kind == "ortho", ortho_height=2.5)
    scene = cs.Scene()
    scene.add(cs.Mesh.plane(size))
    frame = renderer.render(scene, camera)
    hits = su.height_field_hits(camera, 64, 64, size, np.ones((4, 4)), 0.1, "carve")
    keep = ~rc.silhouette_band(hits["hit"], 1)
    assert np.array_equal(frame.coverage[keep], hits["hit"][keep])
    covered = keep & hits["hit"]
    assert covered.sum() > 1000
    ndc = np.abs(frame.depth_ndc[covered] - hits["depth"][covered])
    rel = np.abs(frame.depth[covered] - hits["distance"][covered]) / hits["distance"][covered]
    print(f"\n[depth {kind}] {int(covered.sum())} px: max |Δdepth buffer| {ndc.max():.1e}, "
          f"max relative Δdistance {rel.max():.1e}")
    # float32 depth: a few ulps of values in (0, 1]; distances to 1e-5 relative as the other depth tests
    assert ndc.max() < 2e-6 and rel.max() < 1e-5
    assert np.all(hits["depth"][~hits["hit"]] == 0.0) and np.all(frame.depth_ndc[~frame.coverage] == 0.0)


def test_displaced_mesh_rendered_plainly_matches_its_hits(renderer):
    """The raised surface as the normal-map oracles draw it (scene_mesh of displaced_plane, plain renderer):
    its depth is the exact hits' within the grid's sag, its normal AOV the exact normals' off the creases."""
    size, depth = (2.0, 2.0), 0.25
    field = _sines_field(16, 16)
    camera = cs.Camera.look_at((0.2, 1.5, 1.5), (0.0, 0.0, 0.0), fov_y=50.0, near=0.3, far=8.0)
    scene = cs.Scene()
    scene.add(su.scene_mesh(su.displaced_plane(field, size, depth, "raise", resolution=16)))
    frame = renderer.render(scene, camera, cs.Recipe(color_format="rgba32float"))
    hits = su.height_field_hits(camera, 64, 64, size, field, depth, "raise")
    keep = ~rc.silhouette_band(hits["hit"], 1)
    assert np.array_equal(frame.coverage[keep], hits["hit"][keep])
    covered = keep & hits["hit"]
    rel = np.abs(frame.depth[covered] - hits["distance"][covered]) / hits["distance"][covered]
    # The bilinear surface creases along lines through texel centres, where the grid's interpolated vertex
    # normals blend both sides over 1/16 texel: normals are compared a tenth of a texel away from them.
    cell = hits["uv"] * (16, 16) - 0.5
    smooth = covered & np.all(np.abs(cell - np.round(cell)) > 0.1, -1)
    cos = np.clip(np.einsum("...i,...i", frame.aov("normal")[smooth], hits["normal"][smooth]), -1, 1)
    angle = np.degrees(np.arccos(cos))
    print(f"\n[displaced mesh] {int(covered.sum())} px: relative Δdistance max {rel.max():.1e}; "
          f"normal angle mean {angle.mean():.3f}°, max {angle.max():.3f}°")
    # the grid's sag, triangulation_error·depth, is 4.7e-5 world units here; along rays ≥ 25° off the surface
    # and at distances ≥ 1.5 that is < 1e-4 relative
    assert rel.max() < 1e-4 and smooth.sum() > 1000 and angle.max() < 0.1


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("call, words", [
    (lambda: su.height_at(np.full((3, 3), np.nan), (0.5, 0.5)), "NaN"),
    (lambda: su.height_at(np.ones(5), (0.5, 0.5)), "H×W"),
    (lambda: su.height_at(np.full((3, 3), 2.0), (0.5, 0.5)), "[0, 1]"),
    (lambda: su.displaced_plane(np.ones((2, 2)), mode="sideways"), "mode"),
    (lambda: su.displaced_plane(np.ones((2, 2)), resolution=3), "even"),
    (lambda: su.displaced_plane(np.ones((2, 2)), size=(1, -1)), "size"),
    (lambda: su.displaced_plane(np.ones((2, 2)), depth=0), "depth"),
    (lambda: su.displaced_plane(np.ones((4096, 4096)), resolution=2), "budget"),
    (lambda: su.analytic_sines([(0.4, 1, 0, 0), (0.3, 0, 1, 0)]), "amplitudes"),
    (lambda: su.exact_height_field_hit((0.5, 0.5, 0.5), (1.0, 0.0, 0.0), lambda u, v: u * 0), "t_max"),
])
def test_bad_input_is_one_sentence(call, words):
    with pytest.raises(InputError) as info:
        call()
    message = str(info.value)
    assert words in message and "\n" not in message
