"""Tests for chiaroscuro.math3d against independently computed values."""

import math
import time

import numpy as np
import pytest

from chiaroscuro import math3d as m3
from chiaroscuro.errors import InputError


def _project(matrix, point4):
    """Clip -> NDC by hand (independent of transform_points)."""
    clip = np.asarray(matrix) @ np.asarray(point4, dtype=float)
    return clip[:3] / clip[3]


# --------------------------------------------------------------------------- look_at


def test_look_at_maps_eye_to_origin_and_target_onto_negative_z():
    eye = np.array([3.0, 2.0, 5.0])
    target = np.array([-1.0, 0.5, -2.0])
    view = m3.look_at(eye, target, [0.0, 1.0, 0.0])
    assert np.allclose(view @ np.append(eye, 1.0), [0, 0, 0, 1], atol=1e-12)
    mapped = view @ np.append(target, 1.0)
    distance = np.linalg.norm(target - eye)
    assert np.allclose(mapped, [0.0, 0.0, -distance, 1.0], atol=1e-12)
    rotation = view[:3, :3]
    assert np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
    assert np.isclose(np.linalg.det(rotation), 1.0)
    assert np.allclose(view[3], [0, 0, 0, 1])
    # World up stays "up" on screen: its view-space y component is positive.
    assert (rotation @ [0.0, 1.0, 0.0])[1] > 0.0


def test_look_at_axis_aligned_is_a_pure_translation():
    view = m3.look_at([0, 0, 5], [0, 0, 0], [0, 1, 0])
    expected = np.eye(4)
    expected[2, 3] = -5.0
    assert np.allclose(view, expected, atol=1e-15)


@pytest.mark.parametrize(
    "eye, target, up, message",
    [
        ([1, 2, 3], [1, 2, 3], [0, 1, 0], "different points"),
        ([0, 0, 0], [0, 0, -1], [0, 0, 0], "non-zero up"),
        ([0, 0, 0], [0, 2, 0], [0, 1, 0], "not parallel"),
        ([0, 0, 0], [0, -2, 0], [0, 3, 0], "not parallel"),
    ],
)
def test_look_at_degenerate_inputs(eye, target, up, message):
    with pytest.raises(InputError, match=message):
        m3.look_at(eye, target, up)


# --------------------------------------------------------------------------- perspective


def test_perspective_matches_textbook_entries():
    fov, aspect, near, far = 60.0, 1.5, 0.5, 100.0
    f = 1.0 / math.tan(math.radians(30.0))
    expected = np.array(
        [
            [f / aspect, 0, 0, 0],
            [0, f, 0, 0],
            [0, 0, far / (near - far), near * far / (near - far)],
            [0, 0, -1, 0],
        ]
    )
    assert np.allclose(m3.perspective(fov, aspect, near, far), expected, rtol=1e-14, atol=1e-15)


def test_perspective_finite_near_maps_to_zero_far_to_one():
    near, far = 0.25, 40.0
    proj = m3.perspective(50.0, 4 / 3, near, far)
    assert abs(_project(proj, [0.3, -0.2, -near, 1])[2]) < 1e-14
    assert abs(_project(proj, [5.0, 2.0, -far, 1])[2] - 1.0) < 1e-14
    d = 7.0
    assert np.isclose(_project(proj, [0, 0, -d, 1])[2], far * (d - near) / ((far - near) * d), rtol=1e-14)


def test_perspective_agrees_with_frustum():
    fov, aspect, near, far = 70.0, 16 / 9, 0.1, 500.0
    top = near * math.tan(math.radians(fov / 2))
    right = top * aspect
    assert np.allclose(m3.perspective(fov, aspect, near, far), m3.frustum(-right, right, -top, top, near, far), rtol=1e-13)
    assert np.allclose(m3.perspective(fov, aspect, near, None), m3.frustum(-right, right, -top, top, near, math.inf), rtol=1e-13)


def test_infinite_perspective_matches_printed_form():
    fov, aspect, near = 45.0, 2.0, 0.3
    f = 1.0 / math.tan(math.radians(fov / 2))
    expected = np.array([[f / aspect, 0, 0, 0], [0, f, 0, 0], [0, 0, -1, -near], [0, 0, -1, 0]])
    assert np.allclose(m3.perspective(fov, aspect, near, None), expected, rtol=1e-15)
    assert np.array_equal(m3.perspective(fov, aspect, near, math.inf), m3.perspective(fov, aspect, near, None))


def test_infinite_perspective_depth_in_float32():
    near = 0.1
    proj32 = m3.perspective(60.0, 1.0, near, None).astype(np.float32)
    distances = np.geomspace(near, 1e6, 200)
    for d in distances:
        clip = proj32 @ np.array([0.0, 0.0, -d, 1.0], dtype=np.float32)
        assert clip.dtype == np.float32
        z = clip[2] / clip[3]
        assert abs(float(z) - (1.0 - near / d)) < 1e-7
    # A point at infinity (w = 0) lands exactly on the far plane.
    for direction in ([0.0, 0.0, -1.0], [0.3, -0.2, -1.0], [5.0, 1.0, -0.01]):
        clip = proj32 @ np.array(direction + [0.0], dtype=np.float32)
        assert np.float32(clip[2] / clip[3]) == np.float32(1.0)


def test_infinite_perspective_epsilon():
    epsilon = 2.4e-7
    near = 0.5
    proj = m3.perspective(60.0, 1.0, near, None, epsilon=epsilon)
    assert np.isclose(proj[2, 2], epsilon - 1.0, rtol=0, atol=1e-16)
    assert np.isclose(proj[2, 3], (epsilon - 1.0) * near, rtol=0, atol=1e-16)
    proj32 = proj.astype(np.float32)
    clip = proj32 @ np.array([0.2, 0.1, -1.0, 0.0], dtype=np.float32)
    z = clip[2] / clip[3]
    assert abs(float(z) - 0.99999976) <= 1e-7
    assert z < np.float32(1.0)


@pytest.mark.parametrize(
    "args, message",
    [
        ((0.0, 1.0, 0.1, 10.0), "fov_y_deg"),
        ((180.0, 1.0, 0.1, 10.0), "fov_y_deg"),
        ((-5.0, 1.0, 0.1, 10.0), "fov_y_deg"),
        ((60.0, 0.0, 0.1, 10.0), "aspect"),
        ((60.0, -1.0, 0.1, 10.0), "aspect"),
        ((60.0, 1.0, 0.0, 10.0), "near"),
        ((60.0, 1.0, -1.0, 10.0), "near"),
        ((60.0, 1.0, 1.0, 1.0), "far must be greater than near"),
        ((60.0, 1.0, 1.0, 0.5), "far must be greater than near"),
    ],
)
def test_perspective_degenerate_inputs(args, message):
    with pytest.raises(InputError, match=message):
        m3.perspective(*args)


def test_frustum_and_orthographic_degenerate_inputs():
    with pytest.raises(InputError, match="right > left"):
        m3.frustum(1, 1, -1, 1, 0.1, 10)
    with pytest.raises(InputError, match="top > bottom"):
        m3.frustum(-1, 1, 1, -1, 0.1, 10)
    with pytest.raises(InputError, match="near"):
        m3.frustum(-1, 1, -1, 1, 0.0, 10)
    with pytest.raises(InputError, match="epsilon"):
        m3.frustum(-1, 1, -1, 1, 0.1, None, epsilon=1.0)
    with pytest.raises(InputError, match="near < far"):
        m3.orthographic(-1, 1, -1, 1, 5, 5)
    with pytest.raises(InputError, match="right > left"):
        m3.orthographic(2, 1, -1, 1, 0, 5)


def test_frustum_off_centre_maps_window_corners():
    left, right, bottom, top, near, far = -0.2, 0.6, -0.1, 0.3, 0.5, 20.0
    proj = m3.frustum(left, right, bottom, top, near, far)
    # Near-plane window corners map to NDC corners at depth 0.
    assert np.allclose(_project(proj, [left, bottom, -near, 1]), [-1, -1, 0], atol=1e-14)
    assert np.allclose(_project(proj, [right, top, -near, 1]), [1, 1, 0], atol=1e-14)
    # The far-plane window is the near one scaled by far/near.
    s = far / near
    assert np.allclose(_project(proj, [right * s, bottom * s, -far, 1]), [1, -1, 1], atol=1e-13)


def test_orthographic_maps_box_to_webgpu_cube():
    left, right, bottom, top, near, far = -3.0, 1.0, -2.0, 4.0, 0.5, 9.5
    proj = m3.orthographic(left, right, bottom, top, near, far)
    assert np.allclose(proj @ [left, bottom, -near, 1], [-1, -1, 0, 1], atol=1e-14)
    assert np.allclose(proj @ [right, top, -far, 1], [1, 1, 1, 1], atol=1e-14)
    assert np.allclose(proj @ [-1.0, 1.0, -5.0, 1], [0, 0, 0.5, 1], atol=1e-14)


# --------------------------------------------------------------------------- lecture matrix


def test_lecture_matrix_is_exactly_as_printed():
    n, r, l, t, b = 0.5, 0.7, -0.3, 0.4, -0.6
    A, B, C, D = 2 * n / (r - l), (r + l) / (r - l), 2 * n / (t - b), (t + b) / (t - b)
    expected = np.array([[A, 0, 0, 0], [0, C, 0, 0], [-B, -D, 1, 1], [0, 0, -2 * n, 0]])
    assert np.array_equal(m3.lecture_infinite_projection(n, r, l, t, b), expected)


def test_lecture_matrix_intrinsic_and_extrinsic_points():
    n, r, l, t, b = 0.5, 0.7, -0.3, 0.4, -0.6
    A, B, C, D = 2 * n / (r - l), (r + l) / (r - l), 2 * n / (t - b), (t + b) / (t - b)
    M = m3.lecture_infinite_projection(n, r, l, t, b)
    rng = np.random.default_rng(1)
    for _ in range(50):
        x, y = rng.uniform(-5, 5, 2)
        z = rng.uniform(0.5, 100.0)  # the lecture's camera looks down +z
        row = np.array([x, y, z, 1.0]) @ M
        assert np.allclose(row[:3] / row[3], [x / z * A - B, y / z * C - D, 1 - 2 * n / z], rtol=1e-12, atol=1e-14)
        row = np.array([x, y, z, 0.0]) @ M
        assert np.allclose(row[:3] / row[3], [x / z * A - B, y / z * C - D, 1.0], rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("window", [(0.5, 0.4, -0.4, 0.3, -0.3), (0.5, 0.7, -0.3, 0.4, -0.6)])
def test_lecture_matrix_relates_to_webgpu_infinite_perspective(window):
    n, r, l, t, b = window
    lecture = m3.lecture_infinite_projection(n, r, l, t, b)
    ours = m3.frustum(l, r, b, t, n, None)
    if math.isclose(r, -l) and math.isclose(t, -b):
        fov = 2 * math.degrees(math.atan(t / n))
        assert np.allclose(m3.perspective(fov, r / t, n, None), ours, rtol=1e-12)
    rng = np.random.default_rng(2)
    for _ in range(50):
        x, y = rng.uniform(-3, 3, 2)
        z = rng.uniform(n, 1e4)
        for w in (1.0, 0.0):
            row = np.array([x, y, z, w]) @ lecture
            gl = row[:3] / row[3]
            # Mirror the lecture's +z-looking eye space into ours (-z) ...
            mine = _project(ours, [x, y, -z, w])
            assert np.allclose(mine[:2], gl[:2], rtol=1e-12, atol=1e-12)
            # ... and map GL depth [-1, 1] to WebGPU [0, 1].
            assert np.isclose(mine[2], (gl[2] + 1) / 2, rtol=1e-12, atol=1e-15)


def test_perspective_gl_matches_glu_and_lecture():
    fov, aspect, near, far = 60.0, 1.25, 0.5, 50.0
    f = 1.0 / math.tan(math.radians(fov / 2))
    glu = np.array(
        [
            [f / aspect, 0, 0, 0],
            [0, f, 0, 0],
            [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)],
            [0, 0, -1, 0],
        ]
    )
    assert np.allclose(m3.perspective_gl(fov, aspect, near, far), glu, rtol=1e-14)
    # Infinite GL form is the lecture matrix transposed, with eye z mirrored.
    t = near / f
    r = t * aspect
    lecture = m3.lecture_infinite_projection(near, r, -r, t, -t)
    mirror = np.diag([1.0, 1.0, -1.0, 1.0])
    assert np.allclose(m3.perspective_gl(fov, aspect, near, None) @ mirror, lecture.T, rtol=1e-13, atol=1e-15)
    with pytest.raises(InputError, match="fov_y_deg"):
        m3.perspective_gl(200.0, 1.0, 0.1, 10.0)


def test_lecture_matrix_degenerate_inputs():
    with pytest.raises(InputError, match="near distance"):
        m3.lecture_infinite_projection(0.0, 1, -1, 1, -1)
    with pytest.raises(InputError, match="r and l must differ"):
        m3.lecture_infinite_projection(1.0, 1, 1, 1, -1)
    with pytest.raises(InputError, match="t and b must differ"):
        m3.lecture_infinite_projection(1.0, 1, -1, 2, 2)


# --------------------------------------------------------------------------- depth


def test_linearize_depth_round_trips_finite_perspective():
    near, far = 0.2, 80.0
    proj = m3.perspective(55.0, 1.0, near, far)
    distances = np.linspace(near, far * 0.999, 101)
    z = np.array([_project(proj, [0.1, 0.1, -d, 1])[2] for d in distances])
    assert np.allclose(m3.linearize_depth(z, near, far), distances, rtol=1e-9)
    assert np.isclose(m3.linearize_depth(0.0, near, far), near)


def test_linearize_depth_round_trips_infinite_perspective():
    near = 0.1
    proj = m3.perspective(55.0, 1.0, near, None)
    distances = np.geomspace(near, 1e5, 60)
    z = np.array([_project(proj, [0.0, 0.0, -d, 1])[2] for d in distances])
    assert np.allclose(m3.linearize_depth(z, near, None), distances, rtol=1e-7)
    assert np.allclose(m3.linearize_depth(z, near, math.inf), distances, rtol=1e-7)


def test_linearize_depth_cleared_depth_is_infinite():
    z = np.array([[0.0, 0.5], [1.0, 1.0]])
    finite = m3.linearize_depth(z, 1.0, 10.0)
    infinite = m3.linearize_depth(z, 1.0, None)
    assert finite.shape == (2, 2) and infinite.shape == (2, 2)
    assert np.all(np.isinf(finite[1])) and np.all(np.isinf(infinite[1]))
    assert np.isclose(finite[0, 1], 10.0 / (10.0 - 0.5 * 9.0))
    assert np.isclose(infinite[0, 1], 2.0)
    assert np.isinf(m3.linearize_depth_orthographic(1.0, 0.0, 5.0))


def test_linearize_depth_orthographic_round_trips():
    near, far = -2.0, 30.0
    proj = m3.orthographic(-1, 1, -1, 1, near, far)
    distances = np.linspace(near, far, 41)[:-1]
    z = np.array([(proj @ [0.2, -0.3, -d, 1])[2] for d in distances])
    assert np.allclose(m3.linearize_depth_orthographic(z, near, far), distances, rtol=1e-12, atol=1e-12)
    with pytest.raises(InputError, match="near < far"):
        m3.linearize_depth_orthographic(0.5, 3.0, 1.0)
    with pytest.raises(InputError, match="far must be greater than near"):
        m3.linearize_depth(0.5, 3.0, 1.0)


# --------------------------------------------------------------------------- planar shadows


def _random_points(rng, count):
    return np.column_stack([rng.uniform(-10, 10, (count, 3)), np.ones(count)])


@pytest.mark.parametrize("plane", [(0, 1, 0, 0), (0.3, 0.9, -0.2, 1.5), (0, -1, 0, 2)])
def test_planar_shadow_point_light(plane):
    rng = np.random.default_rng(3)
    plane = np.asarray(plane, float)
    light = np.array([2.0, 8.0, -1.0, 1.0])
    M = m3.planar_shadow_matrix(plane, light)
    for X in _random_points(rng, 200):
        S = M @ X
        assert abs(plane @ S) <= 1e-9 * np.linalg.norm(plane) * np.linalg.norm(S)
        s = S[:3] / S[3]
        assert np.linalg.norm(np.cross(s - light[:3], X[:3] - light[:3])) <= 1e-9 * (
            np.linalg.norm(s - light[:3]) * np.linalg.norm(X[:3] - light[:3])
        )


def test_planar_shadow_directional_light_and_positive_w():
    rng = np.random.default_rng(4)
    plane = np.array([0.0, 1.0, 0.0, 0.0])  # the ground y = 0
    travel = np.array([0.3, -1.0, 0.2])  # the light shines down and sideways
    towards_light = -travel / np.linalg.norm(travel)
    M = m3.planar_shadow_matrix(plane, np.append(towards_light, 0.0))
    for X in _random_points(rng, 200):
        S = M @ X
        assert abs(plane @ S) <= 1e-9 * np.linalg.norm(S)
        s = S[:3] / S[3]
        assert np.linalg.norm(np.cross(s - X[:3], towards_light)) <= 1e-9 * max(1.0, np.linalg.norm(s - X[:3]))
    # A point 2 m above the ground lands where the ray along `travel` meets it.
    X = np.array([1.0, 2.0, -3.0, 1.0])
    expected = X[:3] + travel * (2.0 / -travel[1])
    S = M @ X
    assert S[3] > 0
    assert np.allclose(S[:3] / S[3], expected, atol=1e-12)
    # Orientation does not matter: a flipped plane gives the same shadow with w > 0.
    S2 = m3.planar_shadow_matrix(-plane, np.append(towards_light, 0.0)) @ X
    assert S2[3] > 0 and np.allclose(S2[:3] / S2[3], expected, atol=1e-12)


def test_planar_shadow_degenerate_inputs():
    with pytest.raises(InputError, match="lies in the shadow plane"):
        m3.planar_shadow_matrix((0, 1, 0, 0), (3, 0, 2, 1))
    with pytest.raises(InputError, match="parallel"):
        m3.planar_shadow_matrix((0, 1, 0, 0), (1, 0, 0, 0))
    with pytest.raises(InputError, match="non-zero normal"):
        m3.planar_shadow_matrix((0, 0, 0, 1), (0, 5, 0, 1))
    with pytest.raises(InputError, match="non-zero direction"):
        m3.planar_shadow_matrix((0, 1, 0, 0), (0, 0, 0, 0))


# --------------------------------------------------------------------------- transforms


def test_translate_scale_rotate_compose():
    p = np.array([1.0, 2.0, 3.0, 1.0])
    assert np.allclose(m3.translate([1, -1, 2]) @ p, [2, 1, 5, 1])
    assert np.allclose(m3.scale(2.0) @ p, [2, 4, 6, 1])
    assert np.allclose(m3.scale([1, 2, 3]) @ p, [1, 4, 9, 1])
    # +90 degrees about +z takes +x to +y (right-hand rule).
    assert np.allclose(m3.rotate([0, 0, 1], 90) @ [1, 0, 0, 1], [0, 1, 0, 1], atol=1e-15)
    assert np.allclose(m3.rotate([0, 2, 0], 90) @ [0, 0, 1, 1], [1, 0, 0, 1], atol=1e-15)
    axis = np.array([1.0, 1.0, 1.0]) / math.sqrt(3)
    R = m3.rotate(axis, 120)  # cycles the axes
    assert np.allclose(R[:3, :3], [[0, 0, 1], [1, 0, 0], [0, 1, 0]], atol=1e-15)
    # compose(A, B) = A @ B: B (scale) is applied first.
    combined = m3.compose(m3.translate([1, 0, 0]), m3.scale(3.0))
    assert np.allclose(combined @ [1, 1, 1, 1], [4, 3, 3, 1])
    assert np.array_equal(m3.compose(), np.eye(4))
    with pytest.raises(InputError, match="non-zero axis"):
        m3.rotate([0, 0, 0], 10)


def test_transform_points_and_directions():
    pts = np.array([[1.0, 0.0, 0.0], [0.0, 2.0, -1.0]])
    M = m3.compose(m3.translate([0, 0, 5]), m3.rotate([0, 0, 1], 90))
    assert np.allclose(m3.transform_points(M, pts), [[0, 1, 5], [-2, 0, 4]], atol=1e-15)
    assert np.allclose(m3.transform_directions(M, pts), [[0, 1, 0], [-2, 0, -1]], atol=1e-15)
    # Perspective divide: a point at depth 2 through P-infinity.
    P = m3.perspective(90.0, 1.0, 1.0, None)
    assert np.allclose(m3.transform_points(P, [[1.0, 1.0, -2.0]]), [[0.5, 0.5, 0.5]], atol=1e-15)


def test_normal_matrix_keeps_normals_perpendicular():
    model = m3.compose(m3.rotate([1, 2, 3], 37), m3.scale([1.0, 4.0, 0.5]))
    rng = np.random.default_rng(5)
    tangent_a, tangent_b = rng.normal(size=(2, 3))
    normal = np.cross(tangent_a, tangent_b)
    n = m3.normal_matrix(model) @ normal
    assert abs(n @ (model[:3, :3] @ tangent_a)) < 1e-10
    assert abs(n @ (model[:3, :3] @ tangent_b)) < 1e-10
    assert np.allclose(m3.normal_matrix(m3.rotate([0, 1, 0], 30)), m3.rotate([0, 1, 0], 30)[:3, :3])
    with pytest.raises(InputError, match="singular"):
        m3.normal_matrix(m3.scale([1.0, 0.0, 1.0]))


def test_normalize_is_vectorised_and_safe():
    v = np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 0.0], [0.0, -2.0, 0.0]])
    assert np.allclose(m3.normalize(v), [[0.6, 0.8, 0.0], [0, 0, 0], [0, -1, 0]])
    assert np.allclose(m3.normalize([0.0, 0.0, 5.0]), [0, 0, 1])


# --------------------------------------------------------------------------- tangent frames


def _quad(mirror):
    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    normals = np.tile([0.0, 0.0, 1.0], (4, 1))
    uvs = positions[:, :2].copy()
    if mirror:
        uvs[:, 0] = 1.0 - uvs[:, 0]
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    return positions, normals, uvs, faces


def test_tangent_frames_unit_quad():
    tangents = m3.tangent_frames(*_quad(mirror=False))
    assert tangents.shape == (4, 4)
    assert np.allclose(tangents, np.tile([1.0, 0.0, 0.0, 1.0], (4, 1)), atol=1e-12)


def test_tangent_frames_mirrored_uv_flips_handedness():
    tangents = m3.tangent_frames(*_quad(mirror=True))
    assert np.allclose(tangents, np.tile([-1.0, 0.0, 0.0, -1.0], (4, 1)), atol=1e-12)


def test_tangent_frames_degenerate_uv_falls_back_to_orthogonal_unit():
    positions, normals, uvs, faces = _quad(mirror=False)
    uvs[:] = 0.5  # every triangle has zero uv area
    tangents = m3.tangent_frames(positions, normals, uvs, faces)
    assert np.allclose(np.linalg.norm(tangents[:, :3], axis=1), 1.0)
    assert np.allclose(tangents[:, :3] @ [0, 0, 1], 0.0, atol=1e-12)
    assert np.all(tangents[:, 3] == 1.0)


def _uv_sphere(rings, segments):
    theta = np.linspace(0.0, np.pi, rings + 1)  # from +y down to -y
    phi = np.linspace(0.0, 2 * np.pi, segments + 1)  # seam duplicated
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    positions = np.stack([np.sin(th) * np.sin(ph), np.cos(th), np.sin(th) * np.cos(ph)], axis=-1).reshape(-1, 3)
    uvs = np.stack([ph / (2 * np.pi), 1.0 - th / np.pi], axis=-1).reshape(-1, 2)
    index = np.arange((rings + 1) * (segments + 1)).reshape(rings + 1, segments + 1)
    a, b = index[:-1, :-1], index[1:, :-1]
    c, d = index[1:, 1:], index[:-1, 1:]
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    # Drop the zero-area triangles at the poles.
    area = np.linalg.norm(
        np.cross(positions[faces[:, 1]] - positions[faces[:, 0]], positions[faces[:, 2]] - positions[faces[:, 0]]),
        axis=1,
    )
    return positions, positions.copy(), uvs, faces[area > 1e-12], th.reshape(-1), ph.reshape(-1)


def test_tangent_frames_uv_sphere():
    positions, normals, uvs, faces, theta, phi = _uv_sphere(24, 48)
    tangents = m3.tangent_frames(positions, normals, uvs, faces)
    assert np.all(np.abs(np.sum(tangents[:, :3] * normals, axis=1)) < 1e-6)
    assert np.allclose(np.linalg.norm(tangents[:, :3], axis=1), 1.0, atol=1e-12)
    assert set(np.unique(tangents[:, 3])) <= {-1.0, 1.0}
    # Away from the poles, t follows dP/du, the direction of increasing phi.
    body = (theta > 0.2) & (theta < np.pi - 0.2)
    expected = np.stack([np.cos(phi), np.zeros_like(phi), -np.sin(phi)], axis=-1)
    # (within the 7.5 degree facet size: per-triangle tangents follow the chords)
    assert np.all(np.sum(tangents[body, :3] * expected[body], axis=1) > 0.99)
    # u grows along +phi and v grows towards +y: cross(n, t) points along dP/dv, so w = +1.
    assert np.all(tangents[body, 3] == 1.0)


def test_tangent_frames_large_mesh_is_fast():
    positions, normals, uvs, faces, _, _ = _uv_sphere(300, 340)
    assert len(faces) > 200_000
    start = time.perf_counter()
    tangents = m3.tangent_frames(positions, normals, uvs, faces)
    elapsed = time.perf_counter() - start
    assert tangents.shape == (len(positions), 4)
    assert np.all(np.isfinite(tangents))
    assert elapsed < 5.0  # generous: the point is vectorisation, not a benchmark


def test_tangent_frames_bad_input():
    positions, normals, uvs, faces = _quad(mirror=False)
    with pytest.raises(InputError, match="one row per vertex"):
        m3.tangent_frames(positions, normals[:3], uvs, faces)
    with pytest.raises(InputError, match="outside"):
        m3.tangent_frames(positions, normals, uvs, faces + 2)
    with pytest.raises(InputError, match="integer vertex indices"):
        m3.tangent_frames(positions, normals, uvs, faces.astype(float))


# --------------------------------------------------------------------------- jitter


RED_BOOK_J2 = [(0.246490, 0.249999), (-0.246490, -0.249999)]
RED_BOOK_J8_FIRST = (-0.334818, 0.435331)


@pytest.mark.parametrize("n", sorted(m3.JITTER))
def test_jitter_tables_zero_mean_and_inside_pixel(n):
    table = m3.jitter_table(n)
    assert table.shape == (n, 2) and table.dtype == np.float64
    assert np.all(np.abs(table.mean(axis=0)) < 1e-6)
    assert np.all(np.abs(table) < 0.5)
    assert len(np.unique(table, axis=0)) == n


def test_jitter_tables_known_values():
    assert set(m3.JITTER) >= {2, 3, 4, 8}
    assert np.array_equal(m3.jitter_table(2), np.array(RED_BOOK_J2))
    assert tuple(m3.jitter_table(8)[0]) == RED_BOOK_J8_FIRST
    table = m3.jitter_table(4)
    table[0, 0] = 99.0  # a copy: the shared table is untouched
    assert m3.JITTER[4][0, 0] == -0.208147
    with pytest.raises(InputError, match="no Red Book jitter table with 5 samples"):
        m3.jitter_table(5)


def test_halton_jitter():
    points = m3.halton_jitter(4)
    raw = np.array([[1 / 2, 1 / 3], [1 / 4, 2 / 3], [3 / 4, 1 / 9], [1 / 8, 4 / 9]])
    assert np.allclose(points, raw - raw.mean(axis=0), atol=1e-15)  # the Halton points, centred
    for bad in (0, -3, 2.0, True):
        with pytest.raises(InputError, match="whole number of samples >= 1"):
            m3.halton_jitter(bad)


def test_halton_jitter_has_zero_mean_inside_the_pixel_for_every_n():
    # An uncentred Halton prefix is off by 0.03 px at n = 16 and 0.009 px at n = 128: the image drifts by that much.
    for n in range(1, 1025):
        points = m3.halton_jitter(n)
        assert points.shape == (n, 2)
        assert np.all(np.abs(points.mean(axis=0)) < 1e-15), n
        assert np.all(np.abs(points) < 0.5), n
        assert len(np.unique(points, axis=0)) == n, n


def test_lens_samples_have_the_uniform_disks_moments_for_every_n():
    # A uniform disk of radius 1: mean 0, E[x²] = E[y²] = 1/4, E[xy] = 0 (E[r²] = 1/2) — what the thin lens's
    # circle of confusion has, so a blurred point's spread matches it in every direction.
    for n in range(3, 1025):
        u = m3.lens_samples(n)
        assert u.shape == (n, 2)
        assert np.all(np.abs(u.mean(axis=0)) < 1e-15), n
        second = u.T @ u / n
        assert np.allclose(second, np.eye(2) / 4, rtol=0, atol=1e-15), (n, second)
        assert np.all(np.linalg.norm(u, axis=1) < 1.0), n
        if n <= 128 or n % 128 == 0:  # (all pairs: quadratic, so not for every large n)
            # Well spread: the closest pair is at least 1.1/sqrt(n) apart (a hexagonal packing of n points in the
            # disk has about 1.9/sqrt(n); n uniform random points' closest pair is ~ 0.5/n).
            gaps = np.linalg.norm(u[:, None] - u[None], axis=-1) + np.eye(n) * 10
            assert gaps.min() * np.sqrt(n) > 1.1, n
        counts = m3.lens_ring_counts(n)
        assert counts.sum() == n and counts.min() >= 3, (n, counts)


def test_lens_samples_bad_input():
    for bad in (2, 0, 8.0, True):
        with pytest.raises(InputError, match="whole number of samples >= 3"):
            m3.lens_samples(bad)


@pytest.mark.parametrize("dx, dy", [(0.25, -0.375), (-0.334818, 0.435331), (3.0, 2.0)])
def test_jitter_projection_moves_by_exact_pixels(dx, dy):
    width, height = 640, 480
    P = m3.perspective(60.0, width / height, 0.1, 100.0)
    J = m3.jitter_projection(P, dx, dy, width, height)

    def to_pixels(matrix, point):
        ndc = _project(matrix, point)
        # NDC -> framebuffer pixels, rows counted downward (TECHNIQUES §0).
        return np.array([(ndc[0] + 1) / 2 * width, (1 - ndc[1]) / 2 * height, ndc[2]])

    for point in ([0.3, -0.2, -2.0, 1.0], [-4.0, 3.0, -40.0, 1.0], [0.0, 0.0, -1.0, 0.0]):
        before, after = to_pixels(P, point), to_pixels(J, point)
        assert np.isclose(after[0] - before[0], dx, atol=1e-9)
        # +dy moves the image up: fewer framebuffer rows from the top.
        assert np.isclose(before[1] - after[1], dy, atol=1e-9)
        assert np.isclose(after[2], before[2], atol=1e-15)
    with pytest.raises(InputError, match="positive pixel counts"):
        m3.jitter_projection(P, 0.1, 0.1, 0, 480)
