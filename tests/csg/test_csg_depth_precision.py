"""CSG depth far from the camera with a tiny near plane (issue #7: the subtracted surfaces' bias grew with
distance / near, and at large ratios Goldfeather dropped part of a cup's floor).

The model is OpenSCAD's example005 cup (a cylinder minus a smaller one raised 10 mm, and a notch cut out of
the rim by a cube), in millimetres, seen from about 2 m.  The oracle is the exact Boolean mesh
(manifold3d) ray cast with embree (tests/csg/oracle.py), which knows nothing of depth buffers.

Tolerances, the same at every d/near: outside one-pixel bands around every primitive's silhouette,
(1) no pixel the oracle covers shows the background (the floor stays whole); (2) coverage equal and depth
within 1e-4 relative on >= 99.5 % of the pixels; (3) on the subtracted surfaces (floor, inner wall, notch:
the back faces the CSG passes bias away from the eye), the median depth error stays within 5e-5 relative
and every pixel within 1e-4 — the subtraction bias is 2e-5 of the distance whatever d/near.  Before
reversed-Z it was (2e-5 + 7.2e-7·d/near)·d: 7e-3 relative at d/near = 1e4 and 7e-2 at 1e5.
"""

from __future__ import annotations

import numpy as np
import pytest

import chiaroscuro as cs
from oracles import raycast as rc

from .oracle import compare, exact_depth

W, H = 112, 96
FOV = 9.0
Z_UP = cs.math3d.rotate((1, 0, 0), -90.0)
CENTRE = np.array([0.0, 25.0, 0.0])  # the cup's middle in the y-up world (mm)
EYE = CENTRE + 2000.0 * np.array([0.45, 0.75, 0.55]) / np.linalg.norm([0.45, 0.75, 0.55])
RIM_Z, FLOOR_Z, INNER_R = 50.0, 10.0, 80.0


def _cup():
    csg = cs.csg
    body = csg.cylinder(h=50, r1=100, center=False, segments=60)
    hollow = csg.cylinder(h=50, r1=80, center=False, segments=60).transformed(cs.math3d.translate((0, 0, 10)))
    notch = csg.box(50).transformed(cs.math3d.translate((100, 0, 35)))
    return csg.difference(body, hollow, notch).transformed(Z_UP)


def _subtracted_surface(depth):
    """Pixels whose exact hit lies on a subtracted solid's surface: inside the hollow (r <= 80, z >= 10) or in
    the notch (x >= 75, z >= 10), from the oracle's own rays."""
    o, d, fwd = rc.perspective_rays(tuple(EYE), tuple(CENTRE), (0, 1, 0), FOV, W, H)
    with np.errstate(invalid="ignore"):
        t = depth / (d @ fwd)
    p = o + np.where(np.isfinite(t), t, 0.0)[..., None] * d
    x, z_up = p[..., 0], -p[..., 2]  # model (z-up) coordinates: world y = model z, world z = -model y
    height = p[..., 1]
    inside = (np.hypot(x, z_up) <= INNER_R + 0.5) & (height >= FLOOR_Z - 0.5)
    notch = (x >= 75.0 - 0.5) & (height >= FLOOR_Z - 0.5)
    return np.isfinite(depth) & (inside | notch)


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
@pytest.mark.parametrize("ratio", [1e4, 1e5])
def test_cup_depth_does_not_depend_on_the_near_plane(renderer, algo, ratio):
    node = _cup()
    distance = float(np.linalg.norm(EYE - CENTRE))
    near = distance / ratio
    scene = cs.Scene(background=(0, 0, 0), ambient=(0.2, 0.2, 0.2))
    scene.add(node)
    scene.add_light(cs.DirectionalLight(direction=(-1, -2, -1.5)))
    camera = cs.Camera.look_at(tuple(EYE), tuple(CENTRE), fov_y=FOV, near=near, far=None)
    frame = renderer.render(scene, camera, cs.Recipe(csg=algo, color_format="rgba32float"))
    ref, band = exact_depth(node, tuple(EYE), tuple(CENTRE), FOV, W, H, near=near)
    gpu = frame.depth
    keep = ~band
    holes = keep & np.isfinite(ref) & ~np.isfinite(gpu)
    r = compare(gpu, ref, band)
    cut = _subtracted_surface(ref) & keep & np.isfinite(gpu)
    rel = (gpu[cut] - ref[cut]) / ref[cut] if cut.any() else np.full(1, np.inf)
    print(f"\ncup at d/near = {ratio:.0e} ({algo}): agree {r['agree']:.4%}, {int(holes.sum())} background px through "
          f"the cup, subtracted surfaces {int(cut.sum())} px: median rel err {np.median(rel):+.2e}, "
          f"max |rel| {np.abs(rel).max():.2e}; all surfaces max rel {r['max_rel']:.2e}")
    assert holes.sum() == 0
    assert r["covered"] > 2000 and cut.sum() > 500  # the floor and inner wall are really in view
    assert r["agree"] >= 0.995, r
    assert abs(np.median(rel)) <= 5e-5 and np.abs(rel).max() <= 1e-4
