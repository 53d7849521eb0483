"""Ray origins of vertices that lie on another surface's plane (issue #8): a room corner's edge vertices.

With the origin only nudged along its own normal, a floor vertex on the wall's edge starts its rays on the
wall's plane: embree 4 counts every ray as hitting the wall at t = 0 (A = 0), embree 3 lets them all pass
(A ≈ 1); the truth, approached from inside the room, is what the form factors of the two walls leave."""

import numpy as np

from chiaroscuro import math3d
from chiaroscuro.bake.ambient import bake_ambient_occlusion
from chiaroscuro.scene.mesh import Mesh
from chiaroscuro.scene.scene import Scene

from .oracles import polygon_form_factor, within_4_sigma

L = 40.0
RAYS = 4096


def _room():
    """Floor y = 0, back wall z = 0 and side wall x = 0, each an L×L square with a corner at the origin,
    facing into the room; the grids' edge vertices lie exactly on the neighbouring planes."""
    scene = Scene()
    half = L / 2
    scene.add(Mesh.plane((L, L), (8, 8), name="floor"), transform=math3d.translate((half, 0, half)))
    scene.add(Mesh.plane((L, L), (8, 8), name="back wall"),
              transform=math3d.compose(math3d.translate((half, half, 0)), math3d.rotate((1, 0, 0), 90)))
    scene.add(Mesh.plane((L, L), (8, 8), name="side wall"),
              transform=math3d.compose(math3d.translate((0, half, half)), math3d.rotate((0, 0, 1), -90)))
    return scene


#: The three squares (world corners) and their inward normals.
SQUARES = {
    0: (np.array([(0, 0, 0), (L, 0, 0), (L, 0, L), (0, 0, L)], float), (0, 1, 0)),
    1: (np.array([(0, 0, 0), (L, 0, 0), (L, L, 0), (0, L, 0)], float), (0, 0, 1)),
    2: (np.array([(0, 0, 0), (0, L, 0), (0, L, L), (0, 0, L)], float), (1, 0, 0)),
}


def test_oracle_matches_the_square_value_of_techniques_md():
    a, h = 0.5, 0.7
    square = [(-a, h, -a), (a, h, -a), (a, h, a), (-a, h, a)]
    assert abs(1 - polygon_form_factor((0, 0, 0), (0, 1, 0), square) - 0.61035) < 1e-5
    # a point at a wall's foot, as the test below approaches it: half the hemisphere
    wall = [(-1e3, 0, 0), (1e3, 0, 0), (1e3, 1e3, 0), (-1e3, 1e3, 0)]
    assert abs(polygon_form_factor((0, 0, 1e-9), (0, 1, 0), wall) - 0.5) < 1e-5


def test_room_corner_vertices_on_the_neighbouring_planes_match_the_form_factors():
    scene = _room()
    bake = bake_ambient_occlusion(scene, rays=RAYS)
    checked_edges = 0
    for index, (_, normal) in SQUARES.items():
        obj = scene.objects[index]
        r = obj.mesh.render
        world = np.asarray(r.positions, np.float64) @ obj.transform[:3, :3].T + obj.transform[:3, 3]
        normals = np.asarray(r.normals, np.float64) @ obj.transform[:3, :3].T
        normal = np.asarray(normal, np.float64)
        np.testing.assert_allclose(normals, np.tile(normal, (len(normals), 1)), atol=1e-6)
        # The room's far rims (a coordinate = L) are open ends whose limit depends on the approach: left out.
        keep = np.all(world < L - 1e-3, axis=1)
        # The limit from inside the room, within the receiver's plane (so every square lies in front of it).
        probe = world[keep] + 1e-7 * L * (1 - np.abs(normal))
        exact = np.array([1 - sum(polygon_form_factor(p, normal, SQUARES[k][0]) for k in SQUARES if k != index)
                          for p in probe])
        got = bake.objects[index].accessibility[keep]
        on_edge = np.sum(np.abs(world[keep]) < 1e-3, axis=1) >= 2  # on the plane of its own square and a neighbour
        checked_edges += int(on_edge.sum())
        print(f"{obj.name}: edge vertices A = {np.round(got[on_edge], 3)} vs exact {np.round(exact[on_edge], 3)}")
        assert within_4_sigma(got, exact, RAYS, obj.name)
    assert checked_edges == 3 * 15  # 8 + 7 edge vertices per square (the corner counted once per square)
