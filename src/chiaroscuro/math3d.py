"""Matrices, frames and sampling patterns for chiaroscuro.

Conventions (DESIGN.md):

- numpy float64, column vectors: a matrix acts as ``M @ v``; ``compose(A, B)``
  is ``A @ B`` (B is applied first).
- World: right-handed, y up. View space: the camera sits at the origin and
  looks down **-z**, x right, y up.
- Clip space is WebGPU's: x, y in [-1, 1] (y up), **z in [0, 1]**.
  ``perspective``/``frustum``/``orthographic`` put the near plane at 0 (the
  lecture's convention, kept for its formulas); the renderer draws with
  ``reverse_depth`` of them — reversed-Z, near at 1, far and infinity at 0 —
  read back by ``linearize_reversed_depth``.
- The lecture (``seed/advanced-gpu-techniques.txt``) writes row vectors
  (``v · M``); where a function here implements one of its matrices the
  docstring says so, and the column-vector matrix is the transpose.

Every degenerate input raises :class:`chiaroscuro.errors.InputError` with a
sentence saying what to change.
"""

from __future__ import annotations

import math
from functools import reduce

import numpy as np

from chiaroscuro.errors import InputError

__all__ = [
    "normalize",
    "look_at",
    "frustum",
    "perspective",
    "orthographic",
    "perspective_gl",
    "lecture_infinite_projection",
    "linearize_depth",
    "linearize_depth_orthographic",
    "reverse_depth",
    "linearize_reversed_depth",
    "clip_depth_sides",
    "planar_shadow_matrix",
    "normal_matrix",
    "transform_points",
    "transform_directions",
    "translate",
    "scale",
    "rotate",
    "compose",
    "tangent_frames",
    "JITTER",
    "jitter_table",
    "halton_jitter",
    "lens_ring_counts",
    "lens_samples",
    "jitter_projection",
]


# ---------------------------------------------------------------------------
# input checking helpers (private)


def _vector(name, value, size):
    """Return ``value`` as a finite float64 vector of ``size`` components."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be {size} numbers, got {value!r}.") from None
    if array.shape != (size,):
        raise InputError(f"{name} must be {size} numbers, got shape {array.shape}.")
    if not np.all(np.isfinite(array)):
        raise InputError(f"{name} must be finite, got {array.tolist()}.")
    return array


def _matrix(name, value, shapes=((4, 4),)):
    """Return ``value`` as a finite float64 matrix of one of ``shapes``."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a numeric matrix.") from None
    if array.shape not in shapes:
        wanted = " or ".join(f"{r}x{c}" for r, c in shapes)
        raise InputError(f"{name} must be a {wanted} matrix, got shape {array.shape}.")
    if not np.all(np.isfinite(array)):
        raise InputError(f"{name} must contain only finite numbers.")
    return array


def _number(name, value):
    """Return ``value`` as a Python float, rejecting non-numbers and NaN."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}.") from None
    if math.isnan(number):
        raise InputError(f"{name} must be a number, got NaN.")
    return number


def _points(name, value, width=3):
    """Return ``value`` as a finite (..., width) float64 array."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be an array of {width}-vectors.") from None
    if array.ndim == 0 or array.shape[-1] != width:
        raise InputError(f"{name} must have {width} components per row, got shape {array.shape}.")
    return array


def _is_infinite_far(far):
    """True when ``far`` asks for the infinite far plane (None or +inf)."""
    return far is None or (isinstance(far, (int, float, np.floating)) and math.isinf(far) and far > 0)


def _check_near_far(near, far):
    """Validate a perspective near/far pair; returns (near, far or math.inf)."""
    near = _number("near", near)
    if not (near > 0.0) or math.isinf(near):
        raise InputError(f"near must be a finite distance greater than 0, got {near}.")
    if _is_infinite_far(far):
        return near, math.inf
    far = _number("far", far)
    if not (far > near):
        raise InputError(
            f"far must be greater than near ({near}), got {far}; pass far=None for an infinite far plane."
        )
    return near, far


def _check_epsilon(epsilon):
    """Validate the Everitt–Kilgard epsilon: 0 <= epsilon < 1."""
    epsilon = _number("epsilon", epsilon)
    if not (0.0 <= epsilon < 1.0):
        raise InputError(f"epsilon must be in [0, 1), got {epsilon}.")
    return epsilon


# ---------------------------------------------------------------------------
# vectors and view


def normalize(v, eps=1e-300):
    """Unit vectors along the last axis; zero-length vectors come back as zeros (never NaN)."""
    array = np.asarray(v, dtype=np.float64)
    length = np.linalg.norm(array, axis=-1, keepdims=True)
    safe = np.where(length > eps, length, 1.0)
    return np.where(length > eps, array / safe, 0.0)


def look_at(eye, target, up):
    """World-to-view matrix for a camera at ``eye`` looking at ``target`` (view space looks down -z)."""
    eye = _vector("eye", eye, 3)
    target = _vector("target", target, 3)
    up = _vector("up", up, 3)
    forward = target - eye
    forward_length = np.linalg.norm(forward)
    if forward_length <= 1e-12 * max(1.0, np.linalg.norm(eye)):
        raise InputError("look_at needs eye and target to be different points; they coincide.")
    up_length = np.linalg.norm(up)
    if up_length == 0.0:
        raise InputError("look_at needs a non-zero up vector; up has zero length.")
    forward = forward / forward_length
    side = np.cross(forward, up / up_length)
    side_length = np.linalg.norm(side)
    if side_length < 1e-9:
        raise InputError(
            "look_at needs an up vector that is not parallel to the view direction; choose another up."
        )
    side = side / side_length
    true_up = np.cross(side, forward)
    view = np.eye(4)
    # Rows are the camera's axes in world space; -forward is view +z.
    view[0, :3] = side
    view[1, :3] = true_up
    view[2, :3] = -forward
    view[:3, 3] = -view[:3, :3] @ eye
    return view


# ---------------------------------------------------------------------------
# projections (WebGPU, z in [0, 1])


def frustum(left, right, bottom, top, near, far, epsilon=0.0):
    """Off-centre perspective for WebGPU (z_ndc 0 at near, 1 at far); far=None/inf gives P-infinity."""
    left, right = _number("left", left), _number("right", right)
    bottom, top = _number("bottom", bottom), _number("top", top)
    near, far = _check_near_far(near, far)
    epsilon = _check_epsilon(epsilon)
    if not (right > left):
        raise InputError(f"frustum needs right > left, got left={left}, right={right}.")
    if not (top > bottom):
        raise InputError(f"frustum needs top > bottom, got bottom={bottom}, top={top}.")
    matrix = _frustum_xy(left, right, bottom, top, near)
    if math.isinf(far):
        # P-infinity: z_ndc = 1 - n/d, and a w = 0 point lands exactly on 1.
        z_scale, z_offset = -1.0, -near
    else:
        z_scale, z_offset = -far / (far - near), -far * near / (far - near)
    # Everitt & Kilgard's round-off tweak, WebGPU form: scale the z row by
    # (1 - epsilon), so points at infinity land at 1 - epsilon, not on 1.
    matrix[2, 2] = z_scale * (1.0 - epsilon)
    matrix[2, 3] = z_offset * (1.0 - epsilon)
    matrix[3, 2] = -1.0
    return matrix


def _frustum_extent(fov_y_deg, aspect, near):
    """Half-height and half-width of the near-plane window for a symmetric frustum."""
    fov = _number("fov_y_deg", fov_y_deg)
    if not (0.0 < fov < 180.0):
        raise InputError(f"fov_y_deg must be strictly between 0 and 180 degrees, got {fov}.")
    aspect = _number("aspect", aspect)
    if not (aspect > 0.0) or math.isinf(aspect):
        raise InputError(f"aspect must be a finite width/height ratio greater than 0, got {aspect}.")
    near = _number("near", near)
    if not (near > 0.0) or math.isinf(near):
        raise InputError(f"near must be a finite distance greater than 0, got {near}.")
    half_height = near * math.tan(math.radians(fov) / 2.0)
    return half_height, half_height * aspect


def perspective(fov_y_deg, aspect, near, far, epsilon=0.0):
    """Symmetric WebGPU perspective (z_ndc 0 at near, 1 at far); far=None/inf gives P-infinity, see frustum."""
    half_height, half_width = _frustum_extent(fov_y_deg, aspect, near)
    matrix = frustum(-half_width, half_width, -half_height, half_height, near, far, epsilon)
    # Exact f/aspect and f = cot(fov/2) (TECHNIQUES §3), free of the 2n/(r-l) round trip.
    focal = 1.0 / math.tan(math.radians(float(fov_y_deg)) / 2.0)
    matrix[0, 0] = focal / float(aspect)
    matrix[1, 1] = focal
    return matrix


def orthographic(left, right, bottom, top, near, far):
    """Orthographic projection for WebGPU: view z = -near maps to 0, z = -far to 1."""
    left, right = _number("left", left), _number("right", right)
    bottom, top = _number("bottom", bottom), _number("top", top)
    near, far = _number("near", near), _number("far", far)
    if not (right > left):
        raise InputError(f"orthographic needs right > left, got left={left}, right={right}.")
    if not (top > bottom):
        raise InputError(f"orthographic needs top > bottom, got bottom={bottom}, top={top}.")
    if not (far > near) or math.isinf(far) or math.isinf(near):
        raise InputError(f"orthographic needs finite near < far, got near={near}, far={far}.")
    matrix = np.eye(4)
    matrix[0, 0] = 2.0 / (right - left)
    matrix[0, 3] = -(right + left) / (right - left)
    matrix[1, 1] = 2.0 / (top - bottom)
    matrix[1, 3] = -(top + bottom) / (top - bottom)
    matrix[2, 2] = -1.0 / (far - near)
    matrix[2, 3] = -near / (far - near)
    return matrix


def _frustum_xy(left, right, bottom, top, near):
    """The x and y rows shared by every off-centre perspective (WebGPU and OpenGL alike)."""
    matrix = np.zeros((4, 4))
    matrix[0, 0] = 2.0 * near / (right - left)
    matrix[0, 2] = (right + left) / (right - left)
    matrix[1, 1] = 2.0 * near / (top - bottom)
    matrix[1, 2] = (top + bottom) / (top - bottom)
    return matrix


def _frustum_gl(left, right, bottom, top, near, far):
    """OpenGL glFrustum (column vectors, view looks down -z, z_ndc in [-1, 1]); far may be inf."""
    matrix = _frustum_xy(left, right, bottom, top, near)
    if math.isinf(far):
        matrix[2, 2], matrix[2, 3] = -1.0, -2.0 * near
    else:
        matrix[2, 2] = -(far + near) / (far - near)
        matrix[2, 3] = -2.0 * far * near / (far - near)
    matrix[3, 2] = -1.0
    return matrix


def perspective_gl(fov_y_deg, aspect, near, far):
    """OpenGL gluPerspective (column vectors, view looks down -z, z_ndc in [-1, 1]); far=None/inf allowed."""
    half_height, half_width = _frustum_extent(fov_y_deg, aspect, near)
    near, far = _check_near_far(near, far)
    return _frustum_gl(-half_width, half_width, -half_height, half_height, near, far)


def lecture_infinite_projection(n, r, l, t, b):  # noqa: E741 - the lecture's own names
    """The lecture's M(n,inf,r,l,t,b) exactly as printed: ROW-vector form, use as ``p_row @ M``.

    ``M = [[A,0,0,0],[0,C,0,0],[-B,-D,1,1],[0,0,-2n,0]]`` with A = 2n/(r-l),
    B = (r+l)/(r-l), C = 2n/(t-b), D = (t+b)/(t-b). As printed, the lecture's
    eye space has the camera looking down **+z** (points in front have z > 0):
    ``[x,y,z,1]·M / w = [x/z·A - B, y/z·C - D, 1 - 2n/z]`` and
    ``[x,y,z,0]·M / w = [x/z·A - B, y/z·C - D, 1]`` (OpenGL z_ndc in [-1, 1]).
    The column-vector matrix is ``M.T``, and ``M.T == glFrustum(l,r,b,t,n,inf) @
    diag(1,1,-1,1)``: the lecture's point (x, y, z) is our view point (x, y, -z),
    and its z_gl corresponds to WebGPU depth (z_gl + 1) / 2 = 1 - n/z.
    """
    n, r, l, t, b = (_number(name, v) for name, v in zip("nrltb", (n, r, l, t, b)))
    if not (n > 0.0) or math.isinf(n):
        raise InputError(f"n (the near distance) must be a finite number greater than 0, got {n}.")
    if r == l:
        raise InputError(f"r and l must differ, got r = l = {r}.")
    if t == b:
        raise InputError(f"t and b must differ, got t = b = {t}.")
    a_coef = 2.0 * n / (r - l)
    b_coef = (r + l) / (r - l)
    c_coef = 2.0 * n / (t - b)
    d_coef = (t + b) / (t - b)
    return np.array(
        [
            [a_coef, 0.0, 0.0, 0.0],
            [0.0, c_coef, 0.0, 0.0],
            [-b_coef, -d_coef, 1.0, 1.0],
            [0.0, 0.0, -2.0 * n, 0.0],
        ]
    )


# ---------------------------------------------------------------------------
# depth


def linearize_depth(z_ndc, near, far):
    """View-axis distance from WebGPU perspective depth (epsilon=0); far=None/inf allowed; z_ndc == 1 gives inf."""
    near, far = _check_near_far(near, far)
    z = np.asarray(z_ndc, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        if math.isinf(far):
            distance = near / (1.0 - z)
        else:
            # Inverse of z = f(d - n) / ((f - n) d).
            distance = far * near / (far - z * (far - near))
    # 1.0 is the cleared depth: nothing was drawn there (Frame.depth is inf).
    return np.where(z == 1.0, np.inf, distance)


def linearize_depth_orthographic(z_ndc, near, far):
    """View-axis distance from WebGPU orthographic depth: near + z(far - near); z_ndc == 1 gives inf."""
    near, far = _number("near", near), _number("far", far)
    if not (far > near) or math.isinf(far) or math.isinf(near):
        raise InputError(f"orthographic depth needs finite near < far, got near={near}, far={far}.")
    z = np.asarray(z_ndc, dtype=np.float64)
    # Same cleared-depth rule as linearize_depth, so Frame.depth is inf where nothing was drawn.
    return np.where(z == 1.0, np.inf, near + z * (far - near))


def reverse_depth(projection):
    """Reversed-Z form of a WebGPU projection: clip z' = w − z, so z_ndc' = 1 − z_ndc (near -> 1, far -> 0).

    Float depth has a roughly constant *relative* precision, largest near 0; putting the far
    plane (and infinity, where P-infinity sends w = 0 exactly) at 0 spends it on distant
    surfaces, so depth resolution in distance no longer grows with distance / near.  For
    P-infinity the z row becomes (0, 0, -epsilon, near (1 - epsilon)): z_ndc' = epsilon +
    (1 - epsilon) near / d, exact for every d.  Rows x, y and w are unchanged (same pixels).
    """
    projection = _matrix("projection", projection)
    out = projection.copy()
    out[2] = projection[3] - projection[2]
    return out


def linearize_reversed_depth(z_ndc, near, far, orthographic=False):
    """View-axis distance from reversed-Z depth (``reverse_depth`` of perspective/orthographic, epsilon=0);
    far=None/inf allowed for perspective; z_ndc == 0 (the cleared depth) gives inf."""
    z = np.asarray(z_ndc, dtype=np.float64)
    if orthographic:
        near, far = _number("near", near), _number("far", far)
        if not (far > near) or math.isinf(far) or math.isinf(near):
            raise InputError(f"orthographic depth needs finite near < far, got near={near}, far={far}.")
        distance = far - z * (far - near)
    else:
        near, far = _check_near_far(near, far)
        with np.errstate(divide="ignore", invalid="ignore"):
            # Inverse of z = n (f - d) / ((f - n) d), and of z = n / d for f = inf.
            distance = near / z if math.isinf(far) else far * near / (near + z * (far - near))
    # 0.0 is the cleared depth: nothing was drawn there (Frame.depth is inf).
    return np.where(z == 0.0, np.inf, distance)


def clip_depth_sides(clip):
    """For reversed-Z clip points (..., 4): (nearer than the near plane or behind the eye, beyond the far plane)."""
    clip = np.asarray(clip, dtype=np.float64)
    z, w = clip[..., 2], clip[..., 3]
    return z > w, z < 0.0


# ---------------------------------------------------------------------------
# shadows and transforms


def planar_shadow_matrix(plane, light):
    """Blinn's planar shadow projection M = (P·L)I - L Pᵀ (column vectors), flattening onto P·X = 0.

    ``plane`` = (a, b, c, d) with a·x + b·y + c·z + d = 0 on the plane.
    ``light`` = homogeneous L: (x, y, z, 1) for a point light at (x, y, z), or
    (dx, dy, dz, 0) for a directional light where (dx, dy, dz) points
    **towards the light** (the negated direction the light travels).
    M·X = (P·L)X - (P·X)L lies on the plane and on the line through X and L.
    The plane is flipped, if needed, so that P·L > 0: M is then defined up to
    that sign only, and shadowed points (0 < P·X < P·L) get w > 0, which
    clipping requires. M is singular; never invert it.
    """
    plane = _vector("plane", plane, 4)
    light = _vector("light", light, 4)
    if np.linalg.norm(plane[:3]) == 0.0:
        raise InputError("plane must have a non-zero normal (a, b, c).")
    if light[3] == 0.0 and np.linalg.norm(light[:3]) == 0.0:
        raise InputError("light is all zeros: a directional light (dx, dy, dz, 0) needs a non-zero direction.")
    dot = float(plane @ light)
    scale = np.linalg.norm(plane) * np.linalg.norm(light)
    if abs(dot) <= 1e-12 * scale:
        raise InputError(
            "the light lies in the shadow plane (or a directional light runs parallel to it), so no shadow can be cast."
        )
    if dot < 0.0:
        plane, dot = -plane, -dot
    return dot * np.eye(4) - np.outer(light, plane)


def normal_matrix(model):
    """Inverse-transpose of the upper 3x3 of ``model`` (4x4 or 3x3), for transforming normals."""
    model = _matrix("model", model, ((4, 4), (3, 3)))
    linear = model[:3, :3]
    determinant = np.linalg.det(linear)
    if not np.isfinite(determinant) or abs(determinant) <= 1e-300 or np.linalg.cond(linear) > 1e14:
        raise InputError("the model matrix is singular (it flattens space), so normals cannot be transformed.")
    return np.linalg.inv(linear).T


def transform_points(matrix, points):
    """Apply a 4x4 matrix to (..., 3) points with w = 1 and divide by the resulting w."""
    matrix = _matrix("matrix", matrix)
    points = _points("points", points)
    homogeneous = points @ matrix[:3, :3].T + matrix[:3, 3]
    w = points @ matrix[3, :3] + matrix[3, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        return homogeneous / w[..., None]


def transform_directions(matrix, directions):
    """Apply the linear part (upper 3x3) of a 4x4 or 3x3 matrix to (..., 3) directions (w = 0, not renormalised)."""
    matrix = _matrix("matrix", matrix, ((4, 4), (3, 3)))
    directions = _points("directions", directions)
    return directions @ matrix[:3, :3].T


def translate(t):
    """4x4 translation by the 3-vector ``t``."""
    t = _vector("t", t, 3)
    matrix = np.eye(4)
    matrix[:3, 3] = t
    return matrix


def scale(s):
    """4x4 scale by a scalar (uniform) or a 3-vector (per axis)."""
    array = np.asarray(s, dtype=np.float64)
    if array.shape == ():
        array = np.full(3, float(array))
    array = _vector("s", array, 3)
    return np.diag([array[0], array[1], array[2], 1.0])


def rotate(axis, angle_deg):
    """4x4 rotation by ``angle_deg`` about ``axis`` (right-hand rule: counter-clockwise looking down the axis)."""
    axis = _vector("axis", axis, 3)
    length = np.linalg.norm(axis)
    if length == 0.0:
        raise InputError("rotate needs a non-zero axis; the axis has zero length.")
    x, y, z = axis / length
    angle = math.radians(_number("angle_deg", angle_deg))
    c, s = math.cos(angle), math.sin(angle)
    k = 1.0 - c
    # Rodrigues' formula.
    matrix = np.eye(4)
    matrix[:3, :3] = [
        [c + x * x * k, x * y * k - z * s, x * z * k + y * s],
        [y * x * k + z * s, c + y * y * k, y * z * k - x * s],
        [z * x * k - y * s, z * y * k + x * s, c + z * z * k],
    ]
    return matrix


def compose(*matrices):
    """Product ``A @ B @ C`` of ``compose(A, B, C)``: the rightmost is applied first; no arguments gives I."""
    if not matrices:
        return np.eye(4)
    checked = [_matrix(f"matrix {i}", m, ((4, 4), (3, 3))) for i, m in enumerate(matrices)]
    shapes = {m.shape for m in checked}
    if len(shapes) != 1:
        raise InputError("compose needs matrices of one size (all 4x4 or all 3x3).")
    return reduce(np.matmul, checked)


# ---------------------------------------------------------------------------
# tangent frames (Lengyel, "Computing Tangent Space Basis Vectors for an Arbitrary Mesh")


def _any_orthogonal(normals):
    """A unit vector orthogonal to each row of ``normals`` (x axis where a normal is zero)."""
    normals = np.asarray(normals, dtype=np.float64)
    # Cross with the world axis least aligned with n, which is never parallel to it.
    least = np.argmin(np.abs(normals), axis=-1)
    axes = np.eye(3)[least]
    result = normalize(np.cross(normals, axes))
    zero = np.linalg.norm(result, axis=-1) == 0.0
    result[zero] = (1.0, 0.0, 0.0)
    return result


def tangent_frames(positions, normals, uvs, faces):
    """Per-vertex tangents (N×4: unit xyz orthogonal to n, w = ±1 handedness) by Lengyel's method.

    The bitangent is recovered in a shader as ``w * cross(n, t.xyz)``.
    Triangles whose uv area is zero are skipped; a vertex with no usable
    tangent gets some unit vector orthogonal to its normal, with w = +1.
    """
    positions = _points("positions", positions)
    normals = _points("normals", normals)
    uvs = _points("uvs", uvs, width=2)
    if positions.ndim != 2:
        raise InputError(f"positions must be an N×3 array, got shape {positions.shape}.")
    count = positions.shape[0]
    if normals.shape != (count, 3) or uvs.shape != (count, 2):
        raise InputError(
            f"positions, normals and uvs must have one row per vertex: got {positions.shape}, {normals.shape}, {uvs.shape}."
        )
    faces = np.asarray(faces)
    if faces.size == 0:
        faces = faces.reshape(0, 3)
    if faces.ndim != 2 or faces.shape[1] != 3 or not (faces.dtype.kind in "iu" or faces.size == 0):
        raise InputError(f"faces must be an M×3 array of integer vertex indices, got shape {faces.shape}.")
    faces = faces.astype(np.int64)
    if faces.size and (faces.min() < 0 or faces.max() >= count):
        raise InputError(f"faces index vertices outside 0..{count - 1}.")

    i0, i1, i2 = faces[:, 0], faces[:, 1], faces[:, 2]
    edge1 = positions[i1] - positions[i0]
    edge2 = positions[i2] - positions[i0]
    duv1 = uvs[i1] - uvs[i0]
    duv2 = uvs[i2] - uvs[i0]
    s1, t1 = duv1[:, 0], duv1[:, 1]
    s2, t2 = duv2[:, 0], duv2[:, 1]
    det = s1 * t2 - s2 * t1
    magnitude = np.abs(s1 * t2) + np.abs(s2 * t1)
    usable = (np.abs(det) > 1e-12 * magnitude) & np.isfinite(det) & (magnitude > 0.0)
    inverse = np.zeros_like(det)
    inverse[usable] = 1.0 / det[usable]
    # Solve [e1; e2] = [[s1, t1], [s2, t2]] [T; B] for each triangle.
    tri_tangent = (t2[:, None] * edge1 - t1[:, None] * edge2) * inverse[:, None]
    tri_bitangent = (s1[:, None] * edge2 - s2[:, None] * edge1) * inverse[:, None]

    # Accumulate onto the three corners: bincount is a fast scatter-add.
    corners = faces.reshape(-1)
    tangent = np.empty((count, 3))
    bitangent = np.empty((count, 3))
    for axis in range(3):
        tangent[:, axis] = np.bincount(corners, np.repeat(tri_tangent[:, axis], 3), minlength=count)
        bitangent[:, axis] = np.bincount(corners, np.repeat(tri_bitangent[:, axis], 3), minlength=count)

    unit_normals = normalize(normals)
    # Gram–Schmidt: remove the normal component, then normalise.
    ortho = tangent - unit_normals * np.sum(unit_normals * tangent, axis=-1, keepdims=True)
    length = np.linalg.norm(ortho, axis=-1)
    scale_ref = np.linalg.norm(tangent, axis=-1)
    good = (length > 1e-12 * np.maximum(scale_ref, 1e-300)) & (length > 0.0)
    result = np.empty((count, 4))
    result[:, :3] = _any_orthogonal(unit_normals)
    result[good, :3] = ortho[good] / length[good, None]
    handed = np.sum(np.cross(unit_normals, result[:, :3]) * bitangent, axis=-1)
    result[:, 3] = np.where(handed < 0.0, -1.0, 1.0)
    result[~good, 3] = 1.0
    return result


# ---------------------------------------------------------------------------
# sampling patterns for the accumulation buffer (TECHNIQUES §14)

# OpenGL Programming Guide ("Red Book") jitter.h, (x, y) in pixel units.
_RED_BOOK_JITTER = {
    2: [(0.246490, 0.249999), (-0.246490, -0.249999)],
    3: [(-0.373411, -0.250550), (0.256263, 0.368119), (0.117148, -0.117570)],
    4: [(-0.208147, 0.353730), (0.203849, -0.353780), (-0.292626, -0.149945), (0.296924, 0.149994)],
    8: [
        (-0.334818, 0.435331), (0.286438, -0.393495), (0.459462, 0.141540), (-0.414498, -0.192829),
        (-0.183790, 0.082102), (-0.079263, -0.317383), (0.102254, 0.299133), (0.164216, -0.054399),
    ],
    15: [
        (0.285561, 0.188437), (0.360176, -0.065688), (-0.111751, 0.275019), (-0.055918, -0.215197),
        (-0.080231, -0.470965), (0.138721, 0.409168), (0.384120, 0.458500), (-0.454968, 0.134088),
        (0.179271, -0.331196), (-0.307049, -0.364927), (0.105354, -0.010099), (-0.154180, 0.021794),
        (-0.370135, -0.116425), (0.451636, -0.300013), (-0.370610, 0.387504),
    ],
    24: [
        (0.030245, 0.136384), (0.018865, -0.348867), (-0.350114, -0.472309), (0.222181, 0.149524),
        (-0.393670, -0.266873), (0.404568, 0.230436), (0.098381, 0.465337), (0.462671, 0.442116),
        (0.400373, -0.212720), (-0.409988, 0.263345), (-0.115878, -0.001981), (0.348425, -0.009237),
        (-0.464016, 0.066467), (-0.138674, -0.468006), (0.144932, -0.022780), (-0.250195, 0.150161),
        (-0.181400, -0.264219), (0.196097, -0.234139), (-0.311082, -0.078815), (0.268379, 0.366778),
        (-0.040601, 0.327109), (-0.234392, 0.354659), (-0.003102, -0.154402), (0.297997, -0.417965),
    ],
    66: [
        (0.266377, -0.218171), (-0.170919, -0.429368), (0.047356, -0.387135), (-0.430063, 0.363413),
        (-0.221638, -0.313768), (0.124758, -0.197109), (-0.400021, 0.482195), (0.247882, 0.152010),
        (-0.286709, -0.470214), (-0.426790, 0.004977), (-0.361249, -0.104549), (-0.040643, 0.123453),
        (-0.189296, 0.438963), (-0.453521, -0.299889), (0.408216, -0.457699), (0.328973, -0.101914),
        (-0.055540, -0.477952), (0.194421, 0.453510), (0.404051, 0.224974), (0.310136, 0.419700),
        (-0.021743, 0.403898), (-0.466210, 0.248839), (0.341369, 0.081490), (0.124156, -0.016859),
        (-0.461321, -0.176661), (0.013210, 0.234401), (0.174258, -0.311854), (0.294061, 0.263364),
        (-0.114836, 0.328189), (0.041206, -0.106205), (0.079227, 0.345021), (-0.109319, -0.242380),
        (0.425005, -0.332397), (0.009146, 0.015098), (-0.339084, -0.355707), (-0.224596, -0.189548),
        (0.083475, 0.117028), (0.295962, -0.334699), (0.452998, 0.025397), (0.206511, -0.104668),
        (0.447544, -0.096004), (-0.108006, -0.002471), (-0.380810, 0.130036), (-0.242440, 0.186934),
        (-0.200363, 0.070863), (-0.344844, -0.230814), (0.408660, 0.345826), (-0.233016, 0.305203),
        (0.158475, -0.430762), (0.486972, 0.139163), (-0.301610, 0.009319), (0.282245, -0.458671),
        (0.482046, 0.443890), (-0.121527, 0.210223), (-0.477606, -0.424878), (-0.083941, -0.121440),
        (-0.345773, 0.253779), (0.234646, 0.034549), (0.394102, -0.210901), (-0.312571, 0.397656),
        (0.200906, 0.333293), (0.018703, -0.261792), (-0.209349, -0.065383), (0.076248, 0.478538),
        (-0.073036, -0.355064), (0.145087, 0.221726),
    ],
}

JITTER = {n: np.array(points, dtype=np.float64) for n, points in _RED_BOOK_JITTER.items()}
for _table in JITTER.values():
    _table.setflags(write=False)
del _table


def jitter_table(n):
    """The Red Book jitter.h table with ``n`` sub-pixel offsets (n×2, pixels, in (-0.5, 0.5))."""
    if n not in JITTER:
        raise InputError(f"there is no Red Book jitter table with {n} samples; choose one of {sorted(JITTER)}.")
    return JITTER[n].copy()


def _radical_inverse(indices, base):
    """Van der Corput radical inverse of integer ``indices`` in ``base``."""
    indices = np.asarray(indices, dtype=np.int64).copy()
    result = np.zeros(indices.shape)
    fraction = 1.0 / base
    while np.any(indices > 0):
        result += (indices % base) * fraction
        indices //= base
        fraction /= base
    return result


def _check_count(function, n, least=1):
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < least:
        raise InputError(f"{function} needs a whole number of samples >= {least}, got {n!r}.")
    return int(n)


def halton_jitter(n):
    """``n`` sub-pixel offsets from the Halton sequence in bases 2 and 3, centred to zero mean, inside (-0.5, 0.5)."""
    n = _check_count("halton_jitter", n)
    # Start at index 1: index 0 is (0, 0), which would sit on the -0.5 pixel edge.
    indices = np.arange(1, n + 1)
    points = np.stack([_radical_inverse(indices, 2), _radical_inverse(indices, 3)], axis=-1)
    # A Halton prefix's mean is not the pixel centre (n = 16: 0.03 px off), and a non-zero mean shifts the image.
    points -= points.mean(axis=0)
    largest = np.max(np.abs(points))
    if largest >= 0.5:  # centring can push a point up to 0.0013 px past the pixel edge; shrinking keeps the mean
        points *= 0.4999 / largest
    return points


_GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))


def lens_ring_counts(n):
    """How `lens_samples` splits ``n`` samples into concentric rings: about sqrt(n/π) rings of equal width, counts
    ∝ their areas (2i + 1), at least 3 per ring (fewer than 3 equally spaced points are not isotropic)."""
    n = _check_count("lens_samples", n, least=3)
    rings = min(max(1, int(round(math.sqrt(n / math.pi)))), n // 3)
    share = n * (2.0 * np.arange(rings) + 1.0) / rings**2
    counts = np.floor(share).astype(np.int64)
    counts[np.argsort(counts - share, kind="stable")[: n - counts.sum()]] += 1
    while counts.min() < 3:  # the inner rings are the small ones: fill them from the largest ring
        counts[np.argmin(counts)] += 1
        counts[np.argmax(counts)] -= 1
    return counts


def lens_samples(n):
    """``n`` lens positions in the unit disk with exactly a uniform disk's low moments: mean 0, E[x²] = E[y²] = 1/4,
    E[xy] = 0 (so E[r²] = 1/2), for every n >= 3 — the blur of a point off the focus plane then has the thin-lens
    circle of confusion's second moment in every direction.

    Stratified in polar form: ring i gets m_i equally spaced points (m_i >= 3, so the ring alone has zero mean and
    an isotropic second moment) at the radius whose square is the middle of its equal-area annulus,
    r_i² = (c_(i-1) + c_i)/2 with c_i the cumulative fraction of samples; then Σ m_i/n·r_i² = Σ (c_i² − c_(i-1)²)/2
    = 1/2 exactly.  Successive rings are turned by the golden angle so no spokes line up."""
    counts = lens_ring_counts(n)
    edges = np.concatenate([[0], np.cumsum(counts)]) / counts.sum()
    rings = []
    for i, m in enumerate(counts):
        radius = math.sqrt((edges[i] + edges[i + 1]) / 2.0)
        angle = 2.0 * math.pi * np.arange(m) / m + i * _GOLDEN_ANGLE
        rings.append(radius * np.stack([np.cos(angle), np.sin(angle)], axis=-1))
    return np.concatenate(rings)


def jitter_projection(projection, dx_px, dy_px, width, height):
    """``T @ projection`` shifting the image by (+dx, +dy) pixels; +dy moves the image up (NDC y is up)."""
    projection = _matrix("projection", projection)
    dx_px, dy_px = _number("dx_px", dx_px), _number("dy_px", dy_px)
    width, height = _number("width", width), _number("height", height)
    if not (width > 0.0 and height > 0.0) or math.isinf(width) or math.isinf(height):
        raise InputError(f"width and height must be positive pixel counts, got {width}x{height}.")
    # Adds (2dx/W·w, 2dy/H·w) to clip x, y: a clip-space translation that moves
    # NDC by exactly 2dx/W, 2dy/H whatever the point's depth (TECHNIQUES §14).
    shift = np.eye(4)
    shift[0, 3] = 2.0 * dx_px / width
    shift[1, 3] = 2.0 * dy_px / height
    return shift @ projection
