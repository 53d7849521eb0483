"""Procedural closed meshes with a uv atlas fit for texture-space diffusion: a radially deformed cube-sphere.

Texture-space diffusion (diffusion.py) renders a mesh's irradiance into its uv layout and blurs it there, so
the layout must not overlap and must stretch little.  A cube-sphere gives that: each of the cube's six faces is
one chart, a regular grid in uv; the grid's points are pushed onto the unit sphere with the equal-angle map
(t = tan(π/4 · s), which keeps the cells' sizes within about 1.4× of each other) and then out to the radius
`radius_of(direction)` of a star-shaped solid.  The six charts sit in a 3 × 2 atlas with a gutter around each
(the diffusion's dilation fills it), so no two charts meet in uv.

`head()` is such a solid: an egg-shaped skull with a brow ridge, eye sockets, nose, cheeks, lips, chin and ears
as smooth bumps (the face looks along +z, y is up); `blob()` a lumpy pebble.  Positions shared by two charts
are computed once, so the seams weld into a closed surface; the normals are the welded surface's (smooth
across the seams) and the tangents follow each chart's u.
"""

from __future__ import annotations

import numpy as np

from ...scene.mesh import Mesh

#: Each cube face (outward axis, +u axis, +v axis), with u × v = the axis so every chart is counter-clockwise
#: seen from outside, like the triangles; the order is the charts' order in the atlas (+z, the face, first).
CUBE_FACES = (
    ((0, 0, 1), (1, 0, 0), (0, 1, 0)),
    ((1, 0, 0), (0, 0, -1), (0, 1, 0)),
    ((0, 0, -1), (-1, 0, 0), (0, 1, 0)),
    ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
    ((0, 1, 0), (1, 0, 0), (0, 0, -1)),
    ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
)
ATLAS_COLUMNS, ATLAS_ROWS = 3, 2
#: The gap between a chart and its atlas cell's edge, as a fraction of the cell (2·gutter between charts).
GUTTER = 0.03


def _grid_triangles(n: int) -> np.ndarray:
    """Counter-clockwise (in uv) triangles of an (n+1) × (n+1) grid, vertex (i, j) = j·(n+1) + i, i along u."""
    j, i = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    a = (j * (n + 1) + i).ravel()
    b, c, d = a + 1, a + n + 2, a + n + 1
    return np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])


def _smooth_normals(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals of a welded surface."""
    corners = positions[faces]
    weighted = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    sums = np.zeros_like(positions)
    for k in range(3):
        np.add.at(sums, faces[:, k], weighted)
    return sums / np.linalg.norm(sums, axis=1, keepdims=True)


def cube_sphere(radius_of, resolution: int = 48, *, name: str = "cube sphere") -> Mesh:
    """A closed mesh of 12·resolution² triangles: the star-shaped solid whose boundary lies at distance
    `radius_of(directions)` (N × 3 unit vectors -> N radii > 0) from the origin, one atlas chart per cube face."""
    n = int(resolution)
    # Cube coordinates as integers in [-n, n] (step 2), so the points two charts share are found exactly.
    steps = np.arange(-n, n + 1, 2)
    i, j = np.meshgrid(steps, steps, indexing="xy")  # i along u, j along v; row-major like _grid_triangles
    keys, uvs, faces = [], [], []
    side_u, side_v = 1.0 / ATLAS_COLUMNS, 1.0 / ATLAS_ROWS
    chart = min(side_u, side_v) * (1.0 - 2.0 * GUTTER)
    for index, (axis, u_axis, v_axis) in enumerate(CUBE_FACES):
        lattice = n * np.array(axis) + i.reshape(-1, 1) * np.array(u_axis) + j.reshape(-1, 1) * np.array(v_axis)
        keys.append(lattice)
        column, row = index % ATLAS_COLUMNS, index // ATLAS_COLUMNS
        origin = np.array([(column + 0.5) * side_u, (row + 0.5) * side_v]) - chart / 2
        uvs.append(origin + chart * np.stack([(i.ravel() + n) / (2 * n), (j.ravel() + n) / (2 * n)], axis=1))
        faces.append(_grid_triangles(n) + index * len(lattice))
    keys, uvs, faces = np.concatenate(keys), np.concatenate(uvs), np.concatenate(faces)
    unique, welded = np.unique(keys, axis=0, return_inverse=True)
    welded = welded.ravel()
    # Equal-angle map: tan is odd and tan(±π/4) is made exactly ±1, so a shared point gets one direction.
    table = np.tan(np.pi / 4 * np.arange(-n, n + 1) / n)
    table = (table - table[::-1]) / 2
    table[[0, -1]] = (-1.0, 1.0)
    cube = table[unique + n]
    directions = cube / np.linalg.norm(cube, axis=1, keepdims=True)
    radii = np.asarray(radius_of(directions), dtype=np.float64)
    points = directions * radii[:, None]
    normals = _smooth_normals(points, welded[faces])
    return Mesh(points[welded], faces, normals[welded], uvs, name=name)


def _bump(directions, centre, width, height, amplitude) -> np.ndarray:
    """A smooth bump of `amplitude` (relative radius) centred on the direction `centre`: a Gaussian with
    angular half-widths `width` (across, in the horizontal plane) and `height` (up the head), zero behind."""
    c = np.asarray(centre, dtype=np.float64)
    c = c / np.linalg.norm(c)
    across = np.cross((0.0, 1.0, 0.0), c)
    across = across / np.linalg.norm(across)
    up = np.cross(c, across)
    facing = directions @ c
    x, y = directions @ across, directions @ up
    return amplitude * np.exp(-(x / width) ** 2 - (y / height) ** 2) * np.clip(facing, 0.0, 1.0) ** 2


#: The head's features: (centre direction, across, up, amplitude); mirrored features list both sides.
HEAD_FEATURES = (
    ((0.0, -0.08, 1.0), 0.075, 0.17, 0.21),  # nose bridge and tip
    ((0.0, -0.28, 1.0), 0.11, 0.06, 0.06),  # nostrils' base
    ((0.0, 0.22, 1.0), 0.42, 0.07, 0.05),  # brow ridge
    ((0.33, 0.08, 1.0), 0.12, 0.08, -0.07),  # eye sockets
    ((-0.33, 0.08, 1.0), 0.12, 0.08, -0.07),
    ((0.45, -0.22, 1.0), 0.18, 0.14, 0.035),  # cheekbones
    ((-0.45, -0.22, 1.0), 0.18, 0.14, 0.035),
    ((0.0, -0.44, 1.0), 0.16, 0.035, 0.035),  # upper lip
    ((0.0, -0.55, 1.0), 0.15, 0.035, 0.03),  # lower lip
    ((0.0, -0.80, 1.0), 0.2, 0.12, 0.07),  # chin
    ((1.0, 0.0, -0.1), 0.1, 0.26, 0.24),  # ears
    ((-1.0, 0.0, -0.1), 0.1, 0.26, 0.24),
)


def head_radius(directions: np.ndarray) -> np.ndarray:
    """The head's distance from its centre along each unit direction: an egg narrowing towards the jaw, with
    HEAD_FEATURES added (relative to the egg's radius there)."""
    x, y, z = directions.T
    width = 0.72 - 0.2 * np.clip(-y, 0.0, 1.0) ** 1.5  # the jaw narrower than the temples
    height = np.where(y > 0, 0.92, 1.08)  # the chin further below the centre than the crown above
    depth = 0.86 + 0.1 * np.clip(-z, 0.0, 1.0) * np.clip(y + 0.3, 0.0, 1.0)  # the back of the skull fuller
    egg = 1.0 / np.sqrt((x / width) ** 2 + (y / height) ** 2 + (z / depth) ** 2)
    relief = sum(_bump(directions, *feature) for feature in HEAD_FEATURES)
    return egg * (1.0 + relief)


def head(resolution: int = 64, *, name: str = "head") -> Mesh:
    """The procedural head: about 1 unit from its centre to the crown, facing +z (12·resolution² triangles)."""
    return cube_sphere(head_radius, resolution, name=name)


def blob(radius: float = 0.5, resolution: int = 32, *, name: str = "blob") -> Mesh:
    """A smooth pebble of about `radius`: a sphere flattened a little and dented by three low waves."""

    def radius_of(d):
        x, y, z = d.T
        waves = 0.08 * np.sin(3 * x + 1) * np.cos(2 * z) + 0.06 * np.sin(4 * y + 2 * x) + 0.05 * np.cos(5 * z - y)
        return radius * (1.0 + waves) / np.sqrt(x ** 2 + (y / 0.8) ** 2 + z ** 2)

    return cube_sphere(radius_of, resolution, name=name)
