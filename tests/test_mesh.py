"""Mesh topology, render arrays, procedural shapes and file loading.

Each check compares against a fact computed independently of chiaroscuro:
closed-form volumes, Euler's formula, brute-force adjacency, trimesh/scipy.
"""

import math
import time

import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull, cKDTree

from chiaroscuro.errors import InputError
from chiaroscuro.scene.loaders import load_mesh
from chiaroscuro.scene.mesh import Mesh, _tangent_frames


# ---------------------------------------------------------------- helpers


def brute_force_edges(faces):
    """{undirected edge: [(face, a, b), ...]} by plain Python, for comparison."""
    table = {}
    for f, tri in enumerate(faces.tolist()):
        for k in range(3):
            a, b = tri[k], tri[(k + 1) % 3]
            table.setdefault((min(a, b), max(a, b)), []).append((f, a, b))
    return table


def triangle_normals(positions, triangles):
    p = positions[triangles]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def knot_length(p, q, radius, samples=400_000):
    t = np.linspace(0.0, 2.0 * np.pi, samples + 1)
    a = radius / 2.0
    rho = radius + a * np.cos(q * t)
    c = np.stack([rho * np.cos(p * t), a * np.sin(q * t), rho * np.sin(p * t)], axis=1)
    return float(np.linalg.norm(np.diff(c, axis=0), axis=1).sum())


def polygon_area(sides, r):
    return 0.5 * sides * r * r * math.sin(2.0 * math.pi / sides)


# ---------------------------------------------------------------- volumes and measures


@pytest.mark.parametrize("size", [(1, 1, 1), (1, 2, 3), (0.5, 4.0, 0.25)])
def test_box_volume_is_product_of_size(size):
    mesh = Mesh.box(size)
    assert mesh.volume == pytest.approx(np.prod(size), rel=1e-12)
    np.testing.assert_allclose(mesh.bounds, [np.negative(size) / 2, np.array(size) / 2])
    np.testing.assert_allclose(mesh.centroid, 0.0, atol=1e-12)
    assert mesh.face_areas.sum() == pytest.approx(2 * (size[0] * size[1] + size[1] * size[2] + size[0] * size[2]))
    assert mesh.triangle_count == 12 and mesh.vertex_count == 8


@pytest.mark.parametrize("subdivisions", [1, 2, 3, 4])
def test_icosphere_volume_within_polyhedral_bounds(subdivisions):
    radius = 1.7
    mesh = Mesh.icosphere(subdivisions, radius)
    # An inscribed polyhedron lies inside the sphere and contains the ball
    # touching its nearest face plane.
    p = mesh.vertices[mesh.faces]
    n = triangle_normals(mesh.vertices, mesh.faces)
    nearest_plane = np.abs(np.einsum("ij,ij->i", n, p[:, 0])).min()
    ball = 4.0 / 3.0 * math.pi
    assert ball * nearest_plane**3 <= mesh.volume <= ball * radius**3
    np.testing.assert_allclose(np.linalg.norm(mesh.vertices, axis=1), radius, rtol=1e-12)
    assert mesh.volume == pytest.approx(trimesh.Trimesh(mesh.vertices, mesh.faces).volume, rel=1e-12)


def test_icosphere_volume_error_shrinks_with_subdivision():
    errors = [4.0 / 3.0 * math.pi - Mesh.icosphere(s).volume for s in range(1, 5)]
    assert all(e > 0 for e in errors)
    # Each subdivision quarters the faces: the error falls by roughly 4.
    ratios = [errors[i] / errors[i + 1] for i in range(3)]
    assert all(3.0 < r < 4.5 for r in ratios), ratios


def test_cylinder_volume_is_prism_volume():
    radius, height, sections = 0.7, 2.5, 20
    mesh = Mesh.cylinder(radius, height, sections)
    assert mesh.is_closed
    assert mesh.volume == pytest.approx(polygon_area(sections, radius) * height, rel=1e-12)
    np.testing.assert_allclose(mesh.bounds[:, 1], [-height / 2, height / 2])


def test_torus_volume_and_uv_sphere_volume():
    torus = Mesh.torus(2.0, 0.5, 96, 48)
    assert torus.is_closed and torus.volume > 0
    # Pappus: the polygonal cross-section swept round a polygonal path.
    expected = polygon_area(48, 0.5) * 2 * math.pi * 2.0
    assert torus.volume == pytest.approx(expected, rel=2e-3)
    sphere = Mesh.uv_sphere(1.5, 64, 32)
    assert sphere.is_closed
    assert sphere.volume == pytest.approx(4 / 3 * math.pi * 1.5**3, rel=5e-3)
    assert sphere.volume < 4 / 3 * math.pi * 1.5**3


def test_torus_knot_closed_with_tube_volume():
    p, q, radius, tube, sides = 2, 3, 1.0, 0.3, 24
    mesh = Mesh.torus_knot(p, q, radius, tube, segments=512, sides=sides)
    assert mesh.is_closed
    assert mesh.edges.nonmanifold_edge_count == 0
    assert mesh.volume > 0
    # The topology has no seam duplicates: one vertex per (segment, side).
    assert mesh.vertex_count == 512 * sides
    assert 3 * mesh.triangle_count == 2 * mesh.edges.count  # closed: every edge in two faces
    assert mesh.vertex_count - mesh.edges.count + mesh.triangle_count == 0  # a torus: genus 1
    # A tube's volume is its cross-section times the length of its core curve.
    expected = polygon_area(sides, tube) * knot_length(p, q, radius)
    assert mesh.volume == pytest.approx(expected, rel=5e-3)


def test_centroid_of_moved_solids():
    matrix = np.eye(4)
    matrix[:3, 3] = (1.0, -2.0, 3.0)
    for mesh in (Mesh.box((1, 2, 3)), Mesh.torus(), Mesh.icosphere(2)):
        np.testing.assert_allclose(mesh.transformed(matrix).centroid, (1.0, -2.0, 3.0), atol=1e-9)
    # A solid whose bounding box centre is not its centre of mass: trimesh agrees.
    tetra = Mesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]]), np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]))
    np.testing.assert_allclose(tetra.centroid, 0.25, atol=1e-12)
    assert tetra.volume == pytest.approx(1 / 6)


# ---------------------------------------------------------------- adjacency


def test_icosphere_adjacency_closed_euler():
    mesh = Mesh.icosphere(3)
    edges = mesh.edges
    assert mesh.is_closed
    assert edges.count * 2 == mesh.triangle_count * 3
    assert mesh.vertex_count - edges.count + mesh.triangle_count == 2
    assert edges.open_edge_count == 0 and edges.nonmanifold_edge_count == 0
    assert (edges.faces >= 0).all()


def test_adjacency_matches_brute_force():
    mesh = Mesh.torus(1.0, 0.3, 12, 8)
    table = brute_force_edges(mesh.faces)
    edges = mesh.edges
    assert edges.count == len(table)
    for e, (a, b) in enumerate(edges.vertices.tolist()):
        uses = table[(min(a, b), max(a, b))]
        first_face, fa, fb = uses[0]
        assert (edges.faces[e, 0], a, b) == (first_face, fa, fb)
        second = [f for f, x, y in uses[1:] if (x, y) == (b, a)]
        assert edges.faces[e, 1] == (second[0] if second else -1)
        # halfedges name the directed edge's corner in each face.
        h0, h1 = edges.halfedges[e]
        assert mesh.faces[h0 // 3, h0 % 3] == a and mesh.faces[h0 // 3, (h0 % 3 + 1) % 3] == b
        assert mesh.faces[h1 // 3, h1 % 3] == b and mesh.faces[h1 // 3, (h1 % 3 + 1) % 3] == a
    for f, tri in enumerate(mesh.faces.tolist()):
        for k in range(3):
            a, b = edges.vertices[edges.face_edges[f, k]]
            assert {a, b} == {tri[k], tri[(k + 1) % 3]}


def test_box_with_one_side_removed_has_four_open_edges():
    box = trimesh.creation.box()
    normals = box.face_normals
    keep = ~np.isclose(normals[:, 1], 1.0)  # both triangles of the +y side go
    assert keep.sum() == 10
    mesh = Mesh(box.vertices, box.faces[keep])
    assert not mesh.is_closed
    assert mesh.open_edge_count == 4
    open_rows = mesh.edges.faces[:, 1] < 0
    assert open_rows.sum() == 4
    open_vertices = mesh.vertices[np.unique(mesh.edges.vertices[open_rows])]
    np.testing.assert_allclose(open_vertices[:, 1], 0.5)  # the rim of the missing side
    # One triangle fewer: its three edges are open.
    single = Mesh(box.vertices, box.faces[1:])
    assert single.open_edge_count == 3


def test_nonmanifold_edges_are_counted():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1.0]])
    fan = Mesh(vertices, np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]]))  # edge 0-1 in three faces
    assert fan.edges.nonmanifold_edge_count == 1
    assert not fan.is_closed
    same_direction = Mesh(vertices, np.array([[0, 1, 2], [0, 1, 3]]))  # inconsistent orientation
    assert same_direction.edges.nonmanifold_edge_count == 1
    assert same_direction.edges.open_edge_count == 4
    row = np.flatnonzero((same_direction.edges.vertices == (0, 1)).all(axis=1))
    assert same_direction.edges.faces[row, 1] == -1


def test_welding_restores_adjacency_of_triangle_soup():
    reference = Mesh.icosphere(2)
    soup_positions = reference.vertices[reference.faces].reshape(-1, 3)
    soup = Mesh(soup_positions, np.arange(len(soup_positions)).reshape(-1, 3))
    assert soup.vertex_count == reference.vertex_count
    assert soup.is_closed
    assert soup.volume == pytest.approx(reference.volume, rel=1e-12)
    # Without uvs, a soup shades as smoothly as the indexed mesh.
    assert soup.render.vertex_count == reference.vertex_count


def test_uv_seams_weld_in_topology_but_not_in_render():
    sphere = Mesh.uv_sphere(1.0, 16, 8)
    assert sphere.is_closed
    assert sphere.vertex_count == 16 * 7 + 2
    positions, uvs = sphere._input_vertices, sphere._input_uvs
    plain = Mesh(positions, sphere._input_faces, uvs=uvs, crease_angle=180.0)
    used = np.unique(sphere._input_faces)
    distinct = np.unique(np.concatenate([positions, uvs], axis=1)[used], axis=0)
    assert plain.render.vertex_count == len(distinct)
    assert plain.render.vertex_count > plain.vertex_count


def test_welding_is_exact_and_drops_degenerate_faces():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0], [1e-12, 0, 0], [-0.0, 0, 0]])
    mesh = Mesh(vertices, np.array([[0, 1, 2], [0, 3, 1], [4, 2, 0], [5, 1, 2]]))
    # 3 duplicates 1 (face [0, 3, 1] collapses); 4 is 1e-12 away and stays; -0.0 is 0.0.
    assert mesh.vertex_count == 4
    assert mesh.triangle_count == 3


# ---------------------------------------------------------------- convexity


def test_is_convex():
    assert Mesh.box((1, 2, 3)).is_convex
    assert Mesh.icosphere(3).is_convex
    assert Mesh.cylinder().is_convex
    assert Mesh.uv_sphere().is_convex
    assert Mesh.from_trimesh(trimesh.creation.box()).is_convex
    assert not Mesh.torus().is_convex
    assert not Mesh.torus_knot().is_convex
    assert not Mesh.plane().is_convex  # open


def test_is_convex_rejects_dents_inside_out_and_two_shells():
    box = trimesh.creation.box()
    dented = box.vertices.copy()
    dented[0] *= 0.8  # pull one corner inwards
    assert not Mesh(dented, box.faces).is_convex
    assert not Mesh(box.vertices, box.faces[:, ::-1]).is_convex  # inside out
    moved = box.vertices + (3.0, 0.0, 0.0)
    two = Mesh(np.concatenate([box.vertices, moved]), np.concatenate([box.faces, box.faces + 8]))
    assert two.is_closed and not two.is_convex
    # Independent check of the hull volume used by the test.
    assert ConvexHull(Mesh.box((1, 2, 3)).vertices).volume == pytest.approx(6.0)


# ---------------------------------------------------------------- render arrays


def test_flat_box_has_24_render_vertices_with_axis_normals():
    for mesh in (Mesh.box(), Mesh.from_trimesh(trimesh.creation.box())):
        render = mesh.render
        assert render.vertex_count == 24
        assert render.positions.dtype == np.float32 and render.indices.dtype == np.uint32
        normals = render.normals
        assert (np.sort(np.abs(normals), axis=1) == (0, 0, 1)).all()  # one axis each
        # Every corner's normal is its face's outward normal.
        face_n = triangle_normals(render.positions.astype(np.float64), render.indices.astype(np.int64))
        np.testing.assert_allclose(normals[render.indices[:, 0]], face_n, atol=1e-6)
        np.testing.assert_allclose(normals[render.indices[:, 2]], face_n, atol=1e-6)
        assert len(np.unique(normals, axis=0)) == 6


def test_crease_angle_extremes():
    box = trimesh.creation.box()
    assert Mesh.from_trimesh(box, crease_angle=180.0).render.vertex_count == 8
    sphere = trimesh.creation.icosphere(3)
    assert Mesh.from_trimesh(sphere).render.vertex_count == len(sphere.vertices)
    assert Mesh.from_trimesh(sphere, crease_angle=0.0).render.vertex_count == 3 * len(sphere.faces)
    # A cylinder given without normals: sides smooth, caps split off at the 90 degree rim.
    cylinder = trimesh.creation.cylinder(radius=1.0, height=1.0, sections=24)
    render = Mesh.from_trimesh(cylinder).render
    assert render.vertex_count == 24 * 4 + 2


def test_smooth_normals_of_icosphere_are_radial():
    tm = trimesh.creation.icosphere(3)
    render = Mesh.from_trimesh(tm).render
    radial = render.positions / np.linalg.norm(render.positions, axis=1, keepdims=True)
    assert np.einsum("ij,ij->i", radial, render.normals).min() > 0.999


def test_render_arrays_describe_the_same_triangles():
    for mesh in (Mesh.torus(), Mesh.box(), Mesh.from_trimesh(trimesh.creation.icosphere(2), crease_angle=10.0)):
        render = mesh.render
        np.testing.assert_allclose(render.positions, mesh.vertices[render.topology_vertex], atol=1e-6)
        np.testing.assert_array_equal(render.topology_vertex[render.indices.astype(np.int64)], mesh.faces)
        assert render.uvs.shape == (render.vertex_count, 2)
        np.testing.assert_allclose(np.linalg.norm(render.normals, axis=1), 1.0, atol=1e-6)
        # Normals point out of their faces.
        face_n = triangle_normals(mesh.vertices, mesh.faces)
        for k in range(3):
            assert (np.einsum("ij,ij->i", render.normals[render.indices[:, k]], face_n) > 0).all()


def test_arrays_are_read_only():
    mesh = Mesh.box()
    with pytest.raises(ValueError):
        mesh.vertices[0, 0] = 5.0
    with pytest.raises(ValueError):
        mesh.render.positions[0, 0] = 5.0


# ---------------------------------------------------------------- tangents


def test_plane_tangent_handedness_plus_one_with_standard_uvs():
    plane = Mesh.plane((2.0, 3.0), (4, 2))
    render = plane.render
    np.testing.assert_allclose(render.normals, np.tile((0, 1, 0), (render.vertex_count, 1)))
    np.testing.assert_allclose(render.tangents, np.tile((1, 0, 0, 1), (render.vertex_count, 1)), atol=1e-6)
    # With u mirrored, the tangent turns round and so does the handedness.
    mirrored_uvs = plane._input_uvs * (-1.0, 1.0) + (1.0, 0.0)
    mirrored = Mesh(plane._input_vertices, plane._input_faces, plane._input_normals, mirrored_uvs)
    np.testing.assert_allclose(mirrored.render.tangents, np.tile((-1, 0, 0, -1), (render.vertex_count, 1)), atol=1e-6)


def test_tangent_frames_match_surface_derivatives():
    # One triangle with a sheared uv map: dP/du and dP/dv solved directly.
    positions = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.5, 1.0, 0.0]])
    uvs = np.array([[0.1, 0.2], [0.9, 0.3], [0.3, 0.8]])
    normals = np.tile((0.0, 0.0, 1.0), (3, 1))
    frames = _tangent_frames(positions, normals, uvs, np.array([[0, 1, 2]]))
    jacobian = np.linalg.solve((uvs[1:] - uvs[0]), positions[1:] - positions[0])  # rows: dP/du, dP/dv
    dp_du, dp_dv = jacobian
    np.testing.assert_allclose(frames[:, :3], np.tile(dp_du / np.linalg.norm(dp_du), (3, 1)), atol=1e-12)
    assert (frames[:, 3] == np.sign(np.dot(np.cross(normals[0], dp_du), dp_dv))).all()
    # Degenerate uvs: any unit tangent perpendicular to the normal, w = +1.
    flat = _tangent_frames(positions, normals, np.zeros((3, 2)), np.array([[0, 1, 2]]))
    np.testing.assert_allclose(np.linalg.norm(flat[:, :3], axis=1), 1.0)
    np.testing.assert_allclose(flat[:, :3] @ normals[0], 0.0, atol=1e-12)
    assert (flat[:, 3] == 1.0).all()


@pytest.mark.parametrize("shape", ["box", "uv_sphere", "cylinder", "torus", "torus_knot", "icosphere"])
def test_procedural_tangents_are_right_handed_and_orthogonal(shape):
    render = getattr(Mesh, shape)().render
    tangents, normals = render.tangents[:, :3].astype(np.float64), render.normals.astype(np.float64)
    np.testing.assert_allclose(np.linalg.norm(tangents, axis=1), 1.0, atol=1e-5)
    assert np.abs(np.einsum("ij,ij->i", tangents, normals)).max() < 1e-5
    assert (render.tangents[:, 3] == 1.0).all()


# ---------------------------------------------------------------- procedural shapes


@pytest.mark.parametrize(
    "mesh",
    [Mesh.box((2, 1, 1)), Mesh.icosphere(2), Mesh.uv_sphere(1.0, 12, 6), Mesh.cylinder(1.0, 2.0, 9), Mesh.torus(), Mesh.torus_knot(3, 2, segments=300, sides=10)],
    ids=lambda m: m.name,
)
def test_solids_are_closed_and_outward(mesh):
    assert mesh.is_closed
    assert mesh.volume > 0
    # Outward: trimesh's independent winding check agrees, and it sees one watertight body.
    tm = mesh.to_trimesh()
    assert tm.is_watertight and tm.is_winding_consistent
    assert tm.volume == pytest.approx(mesh.volume, rel=1e-9)


def test_plane_grid_faces_up():
    width, depth, nx, nz = 2.0, 3.0, 4, 5
    plane = Mesh.plane((width, depth), (nx, nz))
    assert plane.vertex_count == (nx + 1) * (nz + 1)
    assert plane.triangle_count == 2 * nx * nz
    np.testing.assert_allclose(plane.vertices[:, 1], 0.0)
    np.testing.assert_allclose(plane.face_normals, np.tile((0, 1, 0), (plane.triangle_count, 1)))
    assert plane.open_edge_count == 2 * (nx + nz)
    assert plane.face_areas.sum() == pytest.approx(width * depth)
    np.testing.assert_allclose(plane.bounds, [[-1.0, 0.0, -1.5], [1.0, 0.0, 1.5]])


def test_bad_shape_parameters():
    with pytest.raises(InputError, match="radius must be a positive number"):
        Mesh.icosphere(2, radius=-1.0)
    with pytest.raises(InputError, match="segments must be a whole number >= 3"):
        Mesh.uv_sphere(1.0, 2, 4)
    with pytest.raises(InputError, match="box size must be a positive number"):
        Mesh.box((1, 0, 1))


# ---------------------------------------------------------------- construction and transforms


def test_validation_errors():
    good_v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.0]])
    good_f = np.array([[0, 1, 2]])
    bad_v = good_v.copy()
    bad_v[1, 2] = np.nan
    bad_v[2, 0] = np.inf
    with pytest.raises(InputError, match="mesh 'broken' has 2 vertices that are NaN or infinite"):
        Mesh(bad_v, good_f, name="broken")
    with pytest.raises(InputError, match="mesh 'm' has no triangles"):
        Mesh(good_v, np.zeros((0, 3), dtype=int), name="m")
    with pytest.raises(InputError, match="has no triangles: all 1 faces are degenerate"):
        Mesh(good_v, np.array([[0, 1, 1]]))
    with pytest.raises(InputError, match="outside 0..2"):
        Mesh(good_v, np.array([[0, 1, 3]]))
    with pytest.raises(InputError, match="outside 0..2"):
        Mesh(good_v, np.array([[0, -1, 2]]))
    with pytest.raises(InputError, match="vertices must be an N x 3 array"):
        Mesh(good_v[:, :2], good_f)
    with pytest.raises(InputError, match="faces must be an M x 3 array"):
        Mesh(good_v, np.array([[0, 1, 2, 0]]))
    with pytest.raises(InputError, match="faces must be integer"):
        Mesh(good_v, np.array([[0, 1, 2.5]]))
    with pytest.raises(InputError, match="uvs must be an N x 2 array"):
        Mesh(good_v, good_f, uvs=np.zeros((3, 3)))
    with pytest.raises(InputError, match="uvs has 2 rows but the mesh has 3 vertices"):
        Mesh(good_v, good_f, uvs=np.zeros((2, 2)))
    with pytest.raises(InputError, match="normals has 4 rows"):
        Mesh(good_v, good_f, normals=np.zeros((4, 3)))
    with pytest.raises(InputError, match="crease_angle"):
        Mesh(good_v, good_f, crease_angle=-5)
    assert isinstance(InputError("x"), ValueError)


def test_transformed_scales_volume_and_keeps_outward_under_mirror():
    torus = Mesh.torus()
    scale = np.diag([2.0, 3.0, 0.5, 1.0])
    assert torus.transformed(scale).volume == pytest.approx(torus.volume * 3.0, rel=1e-12)
    mirror = np.diag([-1.0, 1.0, 1.0, 1.0])
    flipped = torus.transformed(mirror)
    assert flipped.volume == pytest.approx(torus.volume, rel=1e-12)
    assert flipped.is_closed
    render = flipped.render
    face_n = triangle_normals(flipped.vertices, flipped.faces)
    assert (np.einsum("ij,ij->i", render.normals[render.indices[:, 0]], face_n) > 0).all()
    rotation = trimesh.transformations.rotation_matrix(0.7, (1, 2, 3))
    rotated = Mesh.uv_sphere().transformed(rotation)
    assert rotated.is_closed  # seam vertices stay bit-identical after the transform
    radial = rotated.render.positions / np.linalg.norm(rotated.render.positions, axis=1, keepdims=True)
    assert np.einsum("ij,ij->i", radial, rotated.render.normals).min() > 0.9999
    with pytest.raises(InputError, match="4 x 4"):
        torus.transformed(np.eye(3))


def test_trimesh_round_trip_and_uvs():
    sphere = Mesh.uv_sphere()
    tm = trimesh.Trimesh(
        sphere._input_vertices, sphere._input_faces, process=False,
        visual=trimesh.visual.TextureVisuals(uv=sphere._input_uvs),
    )
    mesh = Mesh.from_trimesh(tm, name="ball")
    assert mesh.has_uvs and mesh.name == "ball"
    def corners(render):  # (position, uv) of every render vertex, in a canonical order
        rows = np.concatenate([render.positions, render.uvs], axis=1).astype(np.float64)
        return rows[np.lexsort(rows.T[::-1])]

    np.testing.assert_allclose(corners(mesh.render), corners(sphere.render), atol=1e-7)
    back = mesh.to_trimesh()
    assert back.volume == pytest.approx(tm.volume, rel=1e-12)
    assert len(back.vertices) == mesh.vertex_count
    with_normals = Mesh.from_trimesh(trimesh.creation.box(), use_file_normals=True)
    assert with_normals.render.vertex_count == 8
    assert Mesh.from_arrays(tm.vertices, tm.faces).triangle_count == len(tm.faces)


def test_repr_names_the_mesh():
    text = repr(Mesh.box(name="crate"))
    assert "crate" in text and "12 triangles" in text and "closed" in text
    assert "open edges" in repr(Mesh.plane())


# ---------------------------------------------------------------- loaders


@pytest.mark.parametrize("extension", ["obj", "ply", "stl", "off", "glb", "gltf"])
def test_load_each_format(tmp_path, extension):
    source = trimesh.creation.icosphere(2, radius=1.3)
    path = tmp_path / f"ball.{extension}"
    exported = source.export(str(path))
    if isinstance(exported, dict):  # .gltf comes with separate buffer files
        for name, data in exported.items():
            (tmp_path / name).write_bytes(data)
    mesh = load_mesh(path)
    assert mesh.name == "ball"
    assert mesh.is_closed
    assert mesh.vertex_count == len(source.vertices)
    distance, _ = cKDTree(source.vertices).query(mesh.vertices)
    assert distance.max() < 1e-6  # float32 formats round
    assert mesh.volume == pytest.approx(source.volume, rel=1e-6)
    assert mesh.render.vertex_count == len(source.vertices)  # smooth, even from STL's soup


def test_load_scene_applies_node_transforms(tmp_path):
    scene = trimesh.Scene()
    shift = trimesh.transformations.translation_matrix((5.0, 0.0, 0.0))
    turn = trimesh.transformations.rotation_matrix(0.5, (0, 1, 0))
    turn[:3, 3] = (-5.0, 1.0, 0.0)
    scene.add_geometry(trimesh.creation.box(), transform=shift, geom_name="a")
    scene.add_geometry(trimesh.creation.box(extents=(1, 2, 3)), transform=turn, geom_name="b")
    path = tmp_path / "two.glb"
    scene.export(str(path))
    mesh = load_mesh(path)
    assert mesh.is_closed
    assert mesh.volume == pytest.approx(1.0 + 6.0, rel=1e-6)
    expected = np.concatenate([
        trimesh.transform_points(trimesh.creation.box().vertices, shift),
        trimesh.transform_points(trimesh.creation.box(extents=(1, 2, 3)).vertices, turn),
    ])
    distance, _ = cKDTree(expected).query(mesh.vertices)
    assert distance.max() < 1e-6 and mesh.vertex_count == 16


def test_load_keeps_uvs(tmp_path):
    sphere = Mesh.uv_sphere(1.0, 16, 8)
    tm = trimesh.Trimesh(
        sphere._input_vertices, sphere._input_faces, process=False,
        visual=trimesh.visual.TextureVisuals(uv=sphere._input_uvs),
    )
    path = tmp_path / "globe.obj"
    tm.export(str(path))
    mesh = load_mesh(path)
    assert mesh.has_uvs and mesh.is_closed
    assert mesh.render.vertex_count == sphere.render.vertex_count
    assert (mesh.render.tangents[:, 3] == 1.0).all()


def test_load_errors(tmp_path):
    with pytest.raises(InputError, match="no such file: .*missing.obj"):
        load_mesh(tmp_path / "missing.obj")
    odd = tmp_path / "points.xyz"
    odd.write_text("0 0 0\n")
    with pytest.raises(
        InputError,
        match=r"unknown mesh format '\.xyz'; chiaroscuro reads \.obj, \.ply, \.stl, \.off, \.glb, \.gltf",
    ):
        load_mesh(odd)
    garbage = tmp_path / "garbage.ply"
    garbage.write_text("this is not a ply file\n")
    with pytest.raises(InputError, match=r"could not read mesh from .*garbage\.ply: .+"):
        load_mesh(garbage)
    broken_glb = tmp_path / "broken.glb"
    broken_glb.write_bytes(b"\x00\x01 definitely not glTF")
    with pytest.raises(InputError, match=r"could not read mesh from .*broken\.glb: .+"):
        load_mesh(broken_glb)
    points = tmp_path / "points.obj"
    points.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    with pytest.raises(InputError, match="has no triangles"):
        load_mesh(points)
    nan = tmp_path / "nan.obj"
    nan.write_text("v nan 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 inf\nf 1 2 3\nf 1 2 4\n")
    with pytest.raises(InputError, match="mesh 'nan' has 2 vertices that are NaN or infinite"):
        load_mesh(nan)
    with pytest.raises(InputError, match="not a file"):
        load_mesh(tmp_path)


# ---------------------------------------------------------------- speed (reported, not asserted)


def test_time_edges_and_render_for_200k_triangles(capsys):
    knot = Mesh.torus_knot(segments=2000, sides=50)
    # Without given normals, so the crease split runs; positions only, as from a file.
    mesh = Mesh(knot._input_vertices, knot._input_faces, uvs=knot._input_uvs)
    assert mesh.triangle_count == 200_000
    mesh.render  # warm the imports (scipy.sparse) on a different object
    fresh = Mesh(knot._input_vertices, knot._input_faces, uvs=knot._input_uvs)
    start = time.perf_counter()
    fresh.edges
    middle = time.perf_counter()
    render = fresh.render
    end = time.perf_counter()
    assert fresh.is_closed and render.vertex_count > fresh.vertex_count
    with capsys.disabled():
        print(f"\n200k triangles: edges {1e3 * (middle - start):.0f} ms, render {1e3 * (end - middle):.0f} ms")
