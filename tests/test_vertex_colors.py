"""Per-vertex colours: interpolated across each triangle, multiplying the material's diffuse colour."""

import numpy as np
import pytest
import trimesh

import chiaroscuro as cs

# A unit quad in the z = 0 plane, seen head-on by an orthographic camera: pixel (row, col) of an N×N
# image sees the point x = (col + 0.5)/N, y = 1 − (row + 0.5)/N, so the oracle is plain barycentric
# interpolation on the plane.
QUAD = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
FACES = np.array([[0, 1, 2], [0, 2, 3]])
COLORS = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]], float)
N = 32


def barycentric_colours(colors):
    """The colour of every pixel centre, from the two triangles' barycentric coordinates."""
    centres = (np.arange(N) + 0.5) / N
    x, y = np.meshgrid(centres, 1.0 - centres)
    out = np.zeros((N, N, 3))
    for tri in FACES:
        a, b, c = QUAD[tri, :2]
        t = np.array([b - a, c - a]).T
        lam = np.linalg.solve(t, np.stack([x - a[0], y - a[1]], axis=-1)[..., None])[..., 0]
        w = np.stack([1 - lam[..., 0] - lam[..., 1], lam[..., 0], lam[..., 1]], axis=-1)
        inside = (w >= -1e-12).all(axis=-1)
        out[inside] = (w @ colors[tri])[inside]
    return out


def head_on():
    return cs.Camera.look_at((0.5, 0.5, 2), (0.5, 0.5, 0), orthographic=True, ortho_height=1.0, near=0.5, far=5)


def render_quad(mesh, material, recipe=None, scene=None):
    scene = scene or cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    scene.add(mesh, material=material)
    recipe = recipe or cs.Recipe(shading="unlit", color_format="rgba32float")
    return cs.Renderer(N, N).render(scene, head_on(), recipe)


def away_from_the_diagonal():
    """Pixels not on the shared edge (x = y), where either triangle may own the pixel."""
    centres = (np.arange(N) + 0.5) / N
    x, y = np.meshgrid(centres, 1.0 - centres)
    return np.abs(x - y) > 1.5 / N


def test_vertex_colours_are_interpolated_and_multiply_the_diffuse_colour():
    mesh = cs.Mesh(QUAD, FACES, colors=COLORS)
    assert mesh.has_colors
    frame = render_quad(mesh, cs.Material(diffuse=(0.5, 1.0, 0.25)))
    expected = barycentric_colours(COLORS) * (0.5, 1.0, 0.25)
    err = np.abs(frame.color[..., :3] - expected)[away_from_the_diagonal()].max()
    assert err < 1e-5, err


def test_vertex_colours_under_a_light():
    """Blinn-Phong: N·L = 1 for a head-on directional light, so the colour is radiance × diffuse × vertex colour."""
    scene = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    scene.add_light(cs.DirectionalLight(direction=(0, 0, -1), intensity=0.8))
    frame = render_quad(cs.Mesh(QUAD, FACES, colors=COLORS), cs.Material(diffuse=(1.0, 0.5, 1.0)),
                        cs.Recipe(color_format="rgba32float"), scene)
    expected = 0.8 * barycentric_colours(COLORS) * (1.0, 0.5, 1.0)
    err = np.abs(frame.color[..., :3] - expected)[away_from_the_diagonal()].max()
    assert err < 1e-5, err


def test_uint8_colours_are_srgb_and_meshes_without_colours_are_untouched():
    srgb = np.array([[255, 0, 0, 255], [0, 128, 0, 255], [0, 0, 255, 255], [255, 255, 255, 255]], np.uint8)
    mesh = cs.Mesh(QUAD, FACES, colors=srgb)
    g = ((128 / 255 + 0.055) / 1.055) ** 2.4
    assert np.allclose(mesh.render.colors[:, :3], [[1, 0, 0], [0, g, 0], [0, 0, 1], [1, 1, 1]])
    plain = render_quad(cs.Mesh(QUAD, FACES), cs.Material(diffuse=(0.3, 0.6, 0.9)))
    assert np.allclose(plain.color[..., :3][away_from_the_diagonal()], (0.3, 0.6, 0.9), atol=1e-6)


def test_colour_seams_split_render_vertices():
    """Two triangles sharing an edge but giving its vertices different colours keep a hard edge."""
    vertices = np.concatenate([QUAD[[0, 1, 2]], QUAD[[0, 2, 3]]])
    colors = np.repeat([[1.0, 0, 0], [0, 0, 1.0]], 3, axis=0)
    mesh = cs.Mesh(vertices, [[0, 1, 2], [3, 4, 5]], colors=colors)
    assert mesh.vertex_count == 4 and mesh.render.vertex_count == 6
    frame = render_quad(mesh, cs.Material(diffuse=(1, 1, 1)))
    centres = (np.arange(N) + 0.5) / N
    x, y = np.meshgrid(centres, 1.0 - centres)
    below = x > y  # the first (red) triangle
    colour = frame.color[..., :3]
    ok = away_from_the_diagonal()
    assert np.allclose(colour[ok & below], (1, 0, 0), atol=1e-6)
    assert np.allclose(colour[ok & ~below], (0, 0, 1), atol=1e-6)


def test_trimesh_vertex_and_face_colours_are_kept():
    tm = trimesh.Trimesh(QUAD, FACES, vertex_colors=(COLORS * 255).astype(np.uint8), process=False)
    mesh = cs.Mesh.from_trimesh(tm)
    assert np.allclose(mesh.render.colors[:, :3], COLORS)
    tm = trimesh.Trimesh(QUAD, FACES, face_colors=[[255, 0, 0, 255], [0, 0, 255, 255]], process=False)
    mesh = cs.Mesh.from_trimesh(tm)
    assert mesh.vertex_count == 4 and sorted(map(tuple, np.unique(mesh.render.colors[:, :3], axis=0))) == [(0, 0, 1), (1, 0, 0)]


def test_vertex_colours_survive_a_transform():
    mesh = cs.Mesh(QUAD, FACES, colors=COLORS).transformed(np.diag([2.0, 1.0, 1.0, 1.0]))
    assert np.allclose(mesh.render.colors[:, :3], COLORS)


@pytest.mark.parametrize("colors, message", [
    (np.zeros((3, 3)), "colors has 3 rows"), (np.zeros((4, 2)), "N x 3 or N x 4"),
    (np.full((4, 3), 2.0), r"linear RGB in \[0, 1\]"), (np.full((4, 3), np.nan), r"linear RGB in \[0, 1\]"),
])
def test_bad_vertex_colours(colors, message):
    with pytest.raises(cs.InputError, match=message):
        cs.Mesh(QUAD, FACES, colors=colors)
