"""Image-space CSG (Goldfeather, SCS) against the exact Boolean mesh (manifold3d) ray cast with embree.

Tolerance (TECHNIQUES.md §13, issue 4): outside one-pixel bands around every
primitive's silhouette (computed from the ORACLE's ray casts of each
primitive alone), coverage equal and eye depth within 1e-4 relative on
≥ 99.5 % of pixels.  Run with ``pytest -s`` to see the measured figures.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.errors import InputError

from .oracle import cast_depth, compare, exact_depth

W, H = 112, 96
FOV = 40.0
EYE, TARGET = (3.2, 2.4, 4.4), (0.0, 0.0, 0.0)
RECIPES = {algo: cs.Recipe(csg=algo, color_format="rgba32float") for algo in ("scs", "goldfeather", "auto")}


def _rot(axis, deg):
    return cs.math3d.rotate(axis, deg)


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def _camera(eye=EYE, target=TARGET, near=0.5):
    return cs.Camera.look_at(eye, target, fov_y=FOV, near=near, far=None)


def _scene(*nodes, materials=None):
    scene = cs.Scene(background=(0, 0, 0), ambient=(0.2, 0.2, 0.2))
    for k, node in enumerate(nodes):
        scene.add(node, material=(materials or {}).get(k) or cs.Material(diffuse=(0.8, 0.6, 0.3)))
    scene.add_light(cs.DirectionalLight(direction=(-1, -2, -1.5)))
    return scene


def _render(renderer, node, algo, eye=EYE, target=TARGET, near=0.5):
    return renderer.render(_scene(node), _camera(eye, target, near), RECIPES[algo])


def _check(renderer, node, algo, label, eye=EYE, target=TARGET, near=0.5, need=0.995):
    frame = _render(renderer, node, algo, eye, target, near)
    ref, band = exact_depth(node, eye, target, FOV, W, H, near=near)
    r = compare(frame.depth, ref, band)
    print(f"{label:>28} {algo:>11}: agree {r['agree']:.4%} coverage {r['coverage_equal']:.4%} "
          f"max rel {r['max_rel']:.2e} (99.9% {r['p999_rel']:.2e}), {r['covered']} covered px, passes {len(frame.passes)}")
    assert r["agree"] >= need, r
    return frame, ref, r


# --------------------------------------------------------------------------- random trees


def _random_primitive(rng, convex_only):
    kind = rng.choice(["box", "sphere", "cylinder", "cone"] + ([] if convex_only else ["torus"]))
    m = cs.math3d.compose(cs.math3d.translate(rng.uniform(-0.7, 0.7, 3)),
                          _rot(rng.normal(size=3) + 1e-3, rng.uniform(0, 360)))
    if kind == "box":
        p = cs.csg.box(tuple(rng.uniform(0.5, 1.5, 3)))
    elif kind == "sphere":
        p = cs.csg.sphere(rng.uniform(0.4, 0.9), 24)
    elif kind == "cylinder":
        p = cs.csg.cylinder(rng.uniform(0.8, 1.8), rng.uniform(0.2, 0.6), segments=20)
    elif kind == "cone":
        p = cs.csg.cylinder(rng.uniform(0.8, 1.6), rng.uniform(0.3, 0.7), rng.uniform(0.0, 0.3), segments=20)
    else:
        p = cs.csg.solid(cs.Mesh.torus(rng.uniform(0.5, 0.7), rng.uniform(0.15, 0.25), 32, 16, name="torus"))
    return p.transformed(m)


def _random_tree(rng, n, convex_only):
    nodes = [_random_primitive(rng, convex_only) for _ in range(n)]
    ops = ["|", "&", "-"]
    while len(nodes) > 1:
        i = rng.integers(len(nodes) - 1)
        a, b = nodes[i], nodes[i + 1]
        op = ops[rng.integers(3)]
        nodes[i:i + 2] = [a | b if op == "|" else (a & b if op == "&" else a - b)]
    return nodes[0]


@pytest.mark.parametrize("seed,n", [(1, 2), (2, 3), (3, 5), (4, 7), (5, 10)])
@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
def test_random_trees_match_the_exact_boolean(renderer, seed, n, algo):
    rng = np.random.default_rng(seed)
    # All three operators appear in every tree of 3+ primitives (re-draw until they do).
    for _ in range(50):
        tree = _random_tree(rng, n, convex_only=(algo == "scs") or seed % 2 == 1)
        ops = {type(x).__name__ for x in _walk(tree)}
        if n < 3 or {"Union", "Intersection", "Difference"} <= ops:
            break
    _check(renderer, tree, algo, f"seed {seed}, {n} primitives")


def _walk(node):
    yield node
    for c in getattr(node, "children", ()):
        yield from _walk(c)


def test_non_convex_primitives_goldfeather_layers(renderer):
    """A torus (convexity 2, computed) subtracted and intersected: Goldfeather peels it into 2 layers."""
    torus = cs.csg.solid(cs.Mesh.torus(0.7, 0.28, 48, 24, name="torus"))
    assert not torus.convex and torus.convexity == 2
    tree = (cs.csg.box(1.6) - torus.transformed(_rot((1, 0, 0), 70))) | (cs.csg.sphere(0.8, 32) & torus)
    _check(renderer, tree, "goldfeather", "box - torus | sphere & torus")
    frame = _render(renderer, tree, "auto")
    assert "csg goldfeather" in frame.passes and "csg scs" not in frame.passes


# --------------------------------------------------------------------------- invariants


def _twin(p):
    """The same solid as a distinct primitive (so normalisation cannot simplify it away)."""
    return cs.csg.Primitive(p.mesh, p.transform)


A = cs.csg.box((1.6, 1.2, 1.0)).transformed(_rot((0.3, 1, 0.2), 25))
B = cs.csg.sphere(0.8, 32).transformed(cs.math3d.translate((0.5, 0.3, 0.2)))
C = cs.csg.cylinder(2.0, 0.45, segments=24).transformed(_rot((1, 0, 0), 60))
D = cs.csg.sphere(0.5, 24).transformed(cs.math3d.translate((-0.5, 0.2, 0.5)))


@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
def test_a_minus_a_is_empty(renderer, algo):
    frame = _render(renderer, A - _twin(A), algo)
    assert not frame.coverage.any(), f"{int(frame.coverage.sum())} pixels drawn"
    assert not _render(renderer, A - A, algo).coverage.any()


@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
def test_a_and_a_is_a_bit_identical(renderer, algo):
    alone = _render(renderer, A, algo).depth_ndc.copy()
    both = _render(renderer, A & _twin(A), algo).depth_ndc
    assert np.array_equal(alone, both), f"{int((alone != both).sum())} pixels differ"


@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
def test_distributive_law(renderer, algo):
    left = _render(renderer, (A | B) & C, algo).depth_ndc.copy()
    right = _render(renderer, (A & C) | (B & C), algo).depth_ndc
    assert np.array_equal(left, right), f"{int((left != right).sum())} pixels differ"
    _check(renderer, (A | B) & C, algo, "(A | B) & C")


@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
def test_order_of_subtracted_primitives_does_not_matter(renderer, algo):
    s = [cs.csg.sphere(0.45, 20).transformed(cs.math3d.translate(p)) for p in
         [(0.5, 0.5, 0.5), (0.2, 0.6, 0.6), (-0.1, 0.5, 0.7), (0.5, -0.2, 0.6), (0.6, 0.3, 0.1)]]
    body = cs.csg.box(1.6)
    reference = _render(renderer, cs.csg.Difference(body, *s), algo).depth_ndc.copy()
    for order in ([4, 3, 2, 1, 0], [2, 0, 4, 1, 3]):
        other = _render(renderer, cs.csg.Difference(body, *[s[i] for i in order]), algo).depth_ndc
        assert np.array_equal(reference, other), f"order {order}: {int((reference != other).sum())} pixels differ"
    _check(renderer, cs.csg.Difference(body, *s), algo, "box - 5 overlapping spheres")


# --------------------------------------------------------------------------- where OpenSCAD's preview fails


@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
def test_coplanar_faces_are_cut_cleanly(renderer, algo):
    """A pocket flush with the top face, a slot through the whole box, a union with a shared face plane."""
    body = cs.csg.box((2.0, 1.0, 1.6))
    pocket = cs.csg.box((0.8, 0.4, 0.6)).transformed(cs.math3d.translate((-0.4, 0.3, 0.2)))  # top at y = 0.5
    slot = cs.csg.box((0.3, 1.0, 1.6)).transformed(cs.math3d.translate((0.55, 0.0, 0.0)))  # flush on 4 faces
    side = cs.csg.box((1.0, 1.0, 0.8)).transformed(cs.math3d.translate((1.0, 0.0, 0.4)))  # top/bottom coplanar
    tree = (body - pocket - slot) | side
    _check(renderer, tree, algo, "flush pocket, slot, union")
    # No speckle: the union's shared top plane takes one primitive's colour on either side of a sub-pixel shift.
    mats = [cs.Material(diffuse=(1, 0, 0)), cs.Material(diffuse=(0, 0, 1))]
    tree2 = body.with_material(mats[0]) | side.with_material(mats[1])
    for jitter in ((0.0, 0.0), (0.3, 0.2), (-0.25, 0.4)):
        cam = _camera(eye=(1.5, 3.5, 3.0), target=(0.5, 0.0, 0.0)).with_jitter(*jitter)
        frame = renderer.render(_scene(tree2), cam, RECIPES[algo].with_(shading="unlit"))
        c = frame.color[..., :3]
        red, blue = c[..., 0] > 0.5, c[..., 2] > 0.5
        # Both colours drawn, no pixel mixing, and the coplanar strip (x in 0.5..1, top) is one colour:
        assert red.any() and blue.any() and not (red & blue).any()
        strip = _top_strip_mask(cam)
        colours = {int(v) for v in (red[strip] * 1 + blue[strip] * 2)}
        assert len(colours - {0}) == 1, f"jitter {jitter}: the shared face shows {colours}"


def _top_strip_mask(camera):
    """Pixels whose ray hits the plane y = 0.5 inside x in [0.55, 0.95], z in [0.05, 0.75] (the shared top face)."""
    from oracles import raycast as rc

    eye = camera.eye
    target = eye + camera.forward
    o, d, _ = rc.perspective_rays(eye, target, (0, 1, 0), FOV, W, H)
    t = (0.5 - o[..., 1]) / d[..., 1]
    p = o + t[..., None] * d
    return (t > 0) & (p[..., 0] > 0.6) & (p[..., 0] < 0.9) & (p[..., 2] > 0.1) & (p[..., 2] < 0.7)


@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
def test_camera_inside_a_subtracted_solid(renderer, algo):
    """The eye sits in a spherical hole of a slab: the picture is the hole's inside, as the exact mesh shows it."""
    slab = cs.csg.box((6.0, 6.0, 6.0))
    hole = cs.csg.sphere(1.5, 48)
    tree = slab - hole - cs.csg.cylinder(8.0, 0.4, segments=24).transformed(_rot((0, 1, 0), 90))
    _check(renderer, tree, algo, "eye inside a subtracted sphere", eye=(0.3, 0.2, 0.6), target=(-1, -0.2, -2.0), near=0.2)


@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
def test_camera_inside_an_intersected_solid(renderer, algo):
    """The eye inside the product (a box ∩ sphere − cylinder): the first surface beyond the near plane."""
    tree = (cs.csg.box(3.0) & cs.csg.sphere(1.9, 48)) - cs.csg.cylinder(4.0, 0.5, segments=24).transformed(
        cs.math3d.translate((0.6, 0, 0)))
    _check(renderer, tree, algo, "eye inside the product", eye=(-0.5, 0.3, 0.4), target=(0.8, -0.1, -1.5), near=0.1)


def test_more_than_255_primitives_in_one_product(renderer, monkeypatch):
    """SCS: a tunnel of 40 overlapping spheres along the view ray (a chain of 40 subtractions: planned, a
    1 524-step sequence, stencil references wrap at 255 six times) and 260 intersected boxes (counts in
    chunks); Goldfeather: the same 260 boxes, each candidate classified against 260 primitives (two chunks).
    The planned sequence is drawn with the sequence found on the GPU switched off (scs.DISCOVER), which the
    test after this one covers."""
    from chiaroscuro.techniques.csg import scs

    monkeypatch.setattr(scs, "DISCOVER", False)
    eye, target = np.array(EYE), np.array(TARGET)
    axis = (target - eye) / np.linalg.norm(target - eye)
    start = target - 1.9 * axis + np.array([0.15, 0.1, 0.0])
    # Listed far to near: the worst order for the sequence, so even the sampled sequence stays long.
    tunnel = [cs.csg.sphere(0.22, 12).transformed(cs.math3d.translate(start + 0.1 * k * axis)) for k in range(40)][::-1]
    drilled = cs.csg.Difference(cs.csg.box(1.6), *tunnel)
    frame, ref, _ = _check(renderer, drilled, "scs", "box - 40-sphere tunnel")
    assert np.isfinite(ref).sum() > 1000 and (~np.isfinite(ref)[40:56, 48:64]).any()  # the tunnel goes through
    steps = _last_plan(renderer, frame).products[0].detail["sequence"]
    assert len(steps) > 254, len(steps)  # the stencil references wrapped
    facets = [cs.csg.box((1.0, 3.0, 3.0)).transformed(_rot((0, 1, 0), 360.0 * k / 260) @ cs.math3d.translate((0.3, 0, 0)))
              for k in range(260)]
    rounded = cs.csg.Intersection(*facets) - cs.csg.sphere(0.5, 16).transformed(cs.math3d.translate((0.3, 1.0, 0.5)))
    for algo in ("scs", "goldfeather"):
        _, ref, r = _check(renderer, rounded, algo, "260 intersected boxes")
        assert r["covered"] > 300


@pytest.mark.parametrize("max_ref", [254, 5])
def test_sequence_found_on_the_gpu_for_a_tunnel(renderer, monkeypatch, max_ref):
    """The 40-sphere tunnel's first frame finds its sequence on the GPU (scs.discover_sequence): rounds of
    class steps until none can move the surface; the depth is the exact Boolean's, and bit-identical to the
    planned 1 524-step sequence's.  With references wrapping every 5 steps the stencil clears inside rounds."""
    from chiaroscuro.techniques.csg import scs

    eye, target = np.array(EYE), np.array(TARGET)
    axis = (target - eye) / np.linalg.norm(target - eye)
    start = target - 1.9 * axis + np.array([0.15, 0.1, 0.0])
    tunnel = [cs.csg.sphere(0.22, 12).transformed(cs.math3d.translate(start + 0.1 * k * axis)) for k in range(40)][::-1]
    drilled = cs.csg.Difference(cs.csg.box(1.6), *tunnel)
    monkeypatch.setattr(scs, "_MAX_REF", max_ref)
    found, ref, _ = _check(renderer, drilled, "scs", "tunnel, found on the GPU")
    product = _last_plan(renderer, found).products[0]
    assert "csg scs rounds" in found.passes and product.detail["bound"] is None
    steps = sum(map(len, product.detail["sequence"]))
    monkeypatch.setattr(scs, "DISCOVER", False)
    planned = _render(renderer, drilled, "scs", EYE, TARGET, 0.5)
    planned_steps = sum(map(len, _last_plan(renderer, planned).products[0].detail["sequence"]))
    print(f"tunnel: {steps} pushes found, {planned_steps} planned")
    assert steps < planned_steps / 10
    assert np.array_equal(found.depth_ndc, planned.depth_ndc)


def test_scs_refuses_a_non_convex_primitive(renderer):
    torus = cs.csg.solid(cs.Mesh.torus(0.7, 0.25, 32, 16, name="donut"))
    with pytest.raises(InputError, match=r"csg='scs' needs convex primitives.*'donut' in object 'csg difference'.*convexity [2-4].*goldfeather"):
        renderer.render(_scene(cs.csg.box(1.5) - torus), _camera(), RECIPES["scs"])


# --------------------------------------------------------------------------- materials, AOVs, composition


def test_each_primitive_shades_with_its_own_material_and_normal(renderer):
    """Box − sphere cavity − tube, seen down the tube: each visible face has its own primitive's colour."""
    from oracles import raycast as rc

    red, green, blue = (cs.Material(diffuse=c) for c in ((1, 0, 0), (0, 1, 0), (0, 0, 1)))
    body = cs.csg.box(1.6, material=red)
    hole = cs.csg.sphere(0.75, 48, material=green)  # a cavity, seen through the tube
    tube = cs.csg.cylinder(2.4, 0.5, segments=32, material=blue).transformed(_rot((1, 0, 0), 90))  # along y
    tree = body - hole - tube
    eye = (0.9, 2.6, 1.2)
    ref, band = exact_depth(tree, eye, TARGET, FOV, W, H, near=0.5)
    # Which surface the oracle sees: the box (|coordinate| = 0.8), the sphere (r = 0.75) or the tube (r = 0.5 about y).
    o, d, _ = rc.perspective_rays(eye, TARGET, (0, 1, 0), FOV, W, H)
    fwd = (np.asarray(TARGET) - eye) / np.linalg.norm(np.asarray(TARGET) - eye)
    t = ref / (d @ fwd)
    p = o + np.where(np.isfinite(t), t, 0)[..., None] * d
    on_box = np.isclose(np.abs(p).max(axis=-1), 0.8, atol=2e-3)
    on_sphere = np.isclose(np.linalg.norm(p, axis=-1), 0.75, atol=1e-2) & ~on_box
    on_tube = np.isclose(np.hypot(p[..., 0], p[..., 2]), 0.5, atol=1e-2) & ~on_box & ~on_sphere
    keep = np.isfinite(ref) & ~band
    for algo in ("scs", "goldfeather"):
        frame = renderer.render(_scene(tree), _camera(eye=eye), RECIPES[algo].with_(shading="unlit"))
        c = frame.color[..., :3]
        for mask, channel, name in ((on_box, 0, "box"), (on_sphere, 1, "sphere cavity"), (on_tube, 2, "tube")):
            m = mask & keep
            share = float((c[m].argmax(axis=-1) == channel).mean())
            print(f"{algo}: {name} pixels {int(m.sum())}, own colour on {share:.2%}")
            assert m.sum() > 200 and share >= 0.99
        # Normals face the viewer: the inner faces of the subtracted solids are turned around.
        n = frame.aov("normal")
        facing = np.einsum("...i,...i", np.nan_to_num(n), p - np.asarray(eye))
        assert (facing[keep] < 0).mean() >= 0.995
        ids = frame.aov("object_id")
        assert np.all(ids[np.isfinite(frame.depth)] == 0) and np.all(ids[~np.isfinite(frame.depth)] == -1)
        assert np.abs(frame.aov("position")[keep] - p[keep]).max() < 2e-3


def test_csg_composites_with_ordinary_objects_through_the_depth_buffer(renderer):
    """A plane through the middle of a CSG object and a sphere in front: the shared depth buffer decides."""
    tree = cs.csg.box(1.6) - cs.csg.sphere(1.0, 32)
    scene = _scene(tree)
    scene.add(cs.Mesh.plane((3, 3)), material=cs.Material(diffuse=(0.2, 0.9, 0.2), two_sided=True),
              transform=cs.math3d.translate((0, 0.1, 0)))
    ball = cs.Mesh.icosphere(4, 0.3)
    scene.add(ball, transform=cs.math3d.translate((0.9, 0.5, 1.2)))
    frame = renderer.render(scene, _camera(), RECIPES["auto"])
    ref, band = exact_depth(tree, EYE, TARGET, FOV, W, H, near=0.5)
    import trimesh

    plane = trimesh.Trimesh([[-1.5, 0.1, -1.5], [1.5, 0.1, -1.5], [1.5, 0.1, 1.5], [-1.5, 0.1, 1.5]], [[0, 2, 1], [0, 3, 2]])
    sphere_tm = trimesh.Trimesh(ball.vertices + [0.9, 0.5, 1.2], ball.faces, process=False)
    others = np.minimum(cast_depth(plane, EYE, TARGET, FOV, W, H, 0.5), cast_depth(sphere_tm, EYE, TARGET, FOV, W, H, 0.5))
    from oracles import raycast as rc

    band |= rc.silhouette_band(np.isfinite(others), 1) | rc.silhouette_band(others < ref, 1)
    r = compare(frame.depth, np.minimum(ref, others), band, rel_tol=2e-4)
    print("composite:", r)
    assert r["agree"] >= 0.995
    ids = frame.aov("object_id")
    front = (others < ref) & ~band
    assert np.all(ids[(ref < others) & ~band & np.isfinite(ref)] == 0) and np.all(ids[front] > 0)
    # The CSG depth (written straight by "csg scs" or through scratch layers by "csg merge") must be in the
    # shared buffer before "scene" draws the plane and the ball against it, and the solid is shaded.
    depth_writes = [i for i, name in enumerate(frame.passes) if name in ("csg scs", "csg merge")]
    assert depth_writes and max(depth_writes) < frame.passes.index("scene"), frame.passes
    assert "csg shade" in frame.passes, frame.passes


def test_depth_complexity_debug_view(renderer):
    tree = cs.csg.box(1.6) - cs.csg.sphere(1.0, 32)
    frame = renderer.render(_scene(tree), _camera(), RECIPES["scs"])
    count = frame.aov("csg_depth_complexity")
    # Oracle: every convex primitive a ray crosses adds exactly 2 faces.
    prims = [(p.mesh.to_trimesh(), p.transform) for p in tree.primitives]
    expected = sum(2 * np.isfinite(cast_depth(m.copy().apply_transform(t), EYE, TARGET, FOV, W, H)).astype(int) for m, t in prims)
    from oracles import raycast as rc

    band = np.zeros_like(expected, bool)
    for m, t in prims:
        band |= rc.silhouette_band(np.isfinite(cast_depth(m.copy().apply_transform(t), EYE, TARGET, FOV, W, H)), 1)
    agree = (count[~band] == expected[~band]).mean()
    print(f"depth complexity agrees on {agree:.3%}, max {count.max()}")
    assert agree >= 0.995 and count.max() == 4


def test_moving_a_primitive_is_an_edit_not_a_rebuild(renderer):
    scene = _scene(cs.csg.box(1.6) - cs.csg.sphere(0.9, 32))
    obj = scene.objects[0]
    cam = _camera()
    renderer.render(scene, cam, RECIPES["scs"])
    moved = cs.csg.box(1.6) - cs.csg.sphere(0.9, 32).transformed(cs.math3d.translate((0.4, 0.3, 0.0)))
    obj.csg = moved
    frame = renderer.render(scene, cam, RECIPES["scs"])
    ref, band = exact_depth(moved, EYE, TARGET, FOV, W, H, near=0.5)
    assert compare(frame.depth, ref, band)["agree"] >= 0.995
    assert scene.triangle_count == moved.triangle_count
    lo, hi = scene.bounds()
    assert np.allclose(lo, -0.8) and np.allclose(hi, 0.8)


@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
def test_primitives_cut_by_a_finite_far_plane(renderer, algo):
    """A slab behind the origin, facing the camera and reaching past the far plane, cuts away the far half
    of a box.  Its back face is clipped, so rays inside it never meet it: the product is drawn by
    Goldfeather counting that primitive's faces in front of the surface instead of behind it."""
    u = np.asarray(TARGET, float) - np.asarray(EYE, float)
    u /= np.linalg.norm(u)
    e1 = np.cross(u, (0.0, 1.0, 0.0))
    e1 /= np.linalg.norm(e1)
    frame_of_view = np.eye(4)
    frame_of_view[:3, :3] = np.stack([e1, np.cross(u, e1), u], axis=1)
    slab = cs.csg.box((60.0, 60.0, 30.0)).transformed(frame_of_view @ cs.math3d.translate((0, 0, 15.0)))
    tree = cs.csg.box(1.6).transformed(_rot((0.2, 1, 0.1), 20)) - slab
    frame = renderer.render(_scene(tree), cs.Camera.look_at(EYE, TARGET, fov_y=FOV, near=0.5, far=12.0), RECIPES[algo])
    ref, band = exact_depth(tree, EYE, TARGET, FOV, W, H, near=0.5)
    r = compare(frame.depth, ref, band)
    print(f"slab past the far plane {algo}: {r}")
    assert r["agree"] >= 0.995 and r["covered"] > 300 and "csg goldfeather" in frame.passes


@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
def test_the_camera_stencil_is_left_clear(renderer, algo):
    """Techniques after the CSG stage (shadow volumes, planar shadows) find a zero stencil."""
    tree = (cs.csg.box(1.6) & cs.csg.sphere(1.05, 32)) - cs.csg.cylinder(2.4, 0.4, segments=24)
    frame = _render(renderer, tree, algo)
    assert frame.coverage.sum() > 500 and not frame.aov("stencil").any()


def _last_plan(renderer, frame):
    from chiaroscuro.techniques.csg import stage

    tables = stage.scene_tables(renderer.gpu, frame._scene, frame.recipe.csg)
    return tables.plans[(frame.camera.view_projection(W, H).tobytes(), W, H, frame.recipe.csg)]


def test_sampled_sequences_are_bit_exact(renderer, monkeypatch):
    """Sampling keeps the steps of the subtraction sequence that moved a pixel (occlusion queries, once per
    view): the picture is bit-identical to the full conservative sequence, and shorter."""
    from chiaroscuro.techniques.csg import scs

    monkeypatch.setattr(scs, "DISCOVER", False)  # the planned sequence's first frame (else it is found on the GPU)
    ball = cs.csg.sphere(0.58, 20)
    grid = cs.csg.Difference(cs.csg.box(2.0), *[ball.transformed(cs.math3d.translate((x, y, z)))
                                                for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1)])
    cam = _camera(eye=(3.0, 2.5, 4.5))
    scene = _scene(grid)
    first = renderer.render(scene, cam, RECIPES["scs"]).depth_ndc.copy()  # a view's first frame: conservative
    sampled = renderer.render(scene, cam, RECIPES["scs"])  # the same view again: the sampled sequence
    short = len(_last_plan(renderer, sampled).products[0].detail["sequence"])
    sampled_depth = sampled.depth_ndc.copy()
    monkeypatch.setattr(scs, "sample_sequence", lambda *args: None)
    full = renderer.render(_scene(grid), cam, RECIPES["scs"])
    long = len(_last_plan(renderer, full).products[0].detail["sequence"])
    print(f"grid of 27: {long} steps conservative, {short} sampled")
    assert short < long and np.array_equal(sampled_depth, full.depth_ndc) and np.array_equal(first, sampled_depth)
    ref, band = exact_depth(grid, (3.0, 2.5, 4.5), TARGET, FOV, W, H, near=0.5)
    assert compare(full.depth, ref, band)["agree"] >= 0.995


def test_sampled_sequence_runs_no_draw_that_moves_nothing(renderer):
    """OpenCSG's SCS with occlusion queries runs a batch only while batches still move the surface; the
    sampled sequence used to keep every step up to the last one that moved a pixel (the grid of 27 at
    112×96: 64 steps of 113, 31 of them pushing nothing), and every solid of a kept step.  Counted again with
    the same queries, every kept solid's push moves samples, and the depth is bit-identical to the full
    sequence's and within the exact surface's band."""
    from chiaroscuro.techniques.csg import scs, stage

    ball = cs.csg.sphere(0.58, 20)
    grid = cs.csg.Difference(cs.csg.box(2.0), *[ball.transformed(cs.math3d.translate((x, y, z)))
                                                for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1)])
    cam = _camera(eye=(3.0, 2.5, 4.5))
    scene = _scene(grid)
    full = renderer.render(scene, cam, RECIPES["scs"]).depth_ndc.copy()  # a view's first frame: every step
    sampled = renderer.render(scene, cam, RECIPES["scs"])  # the second: the sampled sequence
    product = _last_plan(renderer, sampled).products[0]
    tables = stage.scene_tables(renderer.gpu, scene, "scs")
    pushed, per, _ = scs.member_pushes(renderer.gpu, tables, renderer.scene_gpu(scene).frame_group,
                                    stage.scratch_for(renderer).layer_views[0], product, W, H)
    sizes = [len(step) for step in product.detail["sequence"]]
    print(f"grid of 27: {len(sizes)} sampled steps of {sum(sizes)} solids, pushes {pushed.tolist()}")
    assert per == 1 and len(pushed) == sum(sizes) and np.all(pushed > 0)
    assert np.array_equal(sampled.depth_ndc, full)
    ref, band = exact_depth(grid, (3.0, 2.5, 4.5), TARGET, FOV, W, H, near=0.5)
    assert compare(sampled.depth, ref, band)["agree"] >= 0.995


def test_sampled_frame_skips_shading_draws_that_shade_nothing(renderer, monkeypatch):
    """The shading pass drew every primitive again with depth `equal`, also subtracted spheres whose cut
    faces nowhere reach the surface (the grid of 27's inner spheres from this view).  The sampling pass
    counts what each shading draw shades; the sampled frame draws fewer, and its picture and depth are
    bit-identical to a frame that draws them all."""
    from chiaroscuro.techniques.csg import scs

    ball = cs.csg.sphere(0.58, 20)
    grid = cs.csg.Difference(cs.csg.box(2.0), *[ball.transformed(cs.math3d.translate((x, y, z)))
                                                for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1)])
    cam = _camera(eye=(3.0, 2.5, 4.5))
    scene = _scene(grid)
    renderer.render(scene, cam, RECIPES["scs"])
    sampled = renderer.render(scene, cam, RECIPES["scs"])
    kept = len(_last_plan(renderer, sampled).shade_draws)
    image, depth = sampled.color.copy(), sampled.depth_ndc.copy()
    monkeypatch.setattr(scs, "sample_sequence", lambda *args: None)
    full = renderer.render(_scene(grid), cam, RECIPES["scs"])
    drawn = len(_last_plan(renderer, full).shade_draws)
    print(f"grid of 27: {kept} of {drawn} shading draws kept")
    assert kept < drawn
    assert np.array_equal(image, full.color) and np.array_equal(depth, full.depth_ndc)


@pytest.mark.parametrize("algo,recipe", [("scs", {}), ("auto", {}), ("scs", {"samples": 4})])
def test_a_moving_camera_finds_each_views_sequence(renderer, monkeypatch, algo, recipe):
    """A camera moving every frame (each frame a view's first): the grid of 27 finds each view's sequence on the
    GPU, and every frame is bit-identical to the planned sequence's (scs.DISCOVER off); csg="auto" decides from
    the draws the last view's discovery made (tables.discovered_draws), without a bound."""
    from chiaroscuro.techniques.csg import scs, stage

    ball = cs.csg.sphere(0.58, 20)
    grid = cs.csg.Difference(cs.csg.box(2.0), *[ball.transformed(cs.math3d.translate((x, y, z)))
                                                for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1)])
    eyes = [(3.0 * np.cos(a) - 4.5 * np.sin(a), 2.5, 3.0 * np.sin(a) + 4.5 * np.cos(a)) for a in np.radians([0, 7, 14])]
    pictures = {}
    for discover in (True, False):
        monkeypatch.setattr(scs, "DISCOVER", discover)
        scene = _scene(grid)
        pictures[discover] = []
        for eye in eyes:
            frame = renderer.render(scene, _camera(eye), cs.Recipe(csg=algo, **recipe))
            pictures[discover].append((frame.color.copy(), frame.depth_ndc.copy(), frame.depth.copy()))
            assert ("csg scs rounds" in frame.passes) == discover
        if discover:
            tables = stage.scene_tables(renderer.gpu, scene, algo)
            assert tables.discovered_draws and all(p.detail["bound"] is None for p in _last_plan(renderer, frame).products)
    for (c1, d1, _), (c2, d2, _) in zip(pictures[True], pictures[False]):
        assert np.array_equal(c1, c2) and np.array_equal(d1, d2)
    ref, band = exact_depth(grid, eyes[-1], TARGET, FOV, W, H, near=0.5)
    assert compare(pictures[True][-1][2], ref, band)["agree"] >= 0.995


def test_several_products_find_their_sequences_in_one_frame(renderer, monkeypatch):
    """Two grids (each worth finding on the GPU, each in a scratch layer of its own) and a box minus a sphere
    (planned) in one scene: every frame of a moving camera is bit-identical to the planned sequences'."""
    from chiaroscuro.techniques.csg import scs, stage

    ball = cs.csg.sphere(0.3, 12)
    grid = cs.csg.Difference(cs.csg.box(1.0), *[ball.transformed(cs.math3d.translate((x, y, z)))
                                                for x in (-0.5, 0, 0.5) for y in (-0.5, 0, 0.5) for z in (-0.5, 0, 0.5)])

    def scene():
        s = cs.Scene(background=(1, 1, 1))
        s.add(grid, transform=cs.math3d.translate((-0.8, 0, 0)), name="grid a")
        s.add(grid, transform=cs.math3d.translate((0.8, 0, 0.3)), name="grid b")
        s.add(cs.csg.box(0.8) - cs.csg.sphere(0.5, 16), transform=cs.math3d.translate((0, 0.9, -0.5)), name="cube")
        s.add_light(cs.DirectionalLight(direction=(-0.4, -1.0, -0.6)))
        return s

    eyes = [(3.2, 2.4, 4.4), (3.6, 2.2, 4.0)]
    pictures = {}
    for discover in (True, False):
        monkeypatch.setattr(scs, "DISCOVER", discover)
        sc, pictures[discover] = scene(), []
        for eye in eyes:
            frame = renderer.render(sc, _camera(eye), cs.Recipe(csg="scs"))
            pictures[discover].append((frame.color.copy(), frame.depth_ndc.copy()))
            plan = _last_plan(renderer, frame)
            found = [p for p in plan.products if p.detail["bound"] is None]
            assert len(found) == (2 if discover else 0) and len(plan.products) == 3
            assert frame.passes.count("csg scs rounds") >= (4 if discover else 0)
    for (c1, d1), (c2, d2) in zip(pictures[True], pictures[False]):
        assert np.array_equal(c1, c2) and np.array_equal(d1, d2)


def test_a_discovery_past_its_round_cap_draws_the_full_sequence(renderer, monkeypatch):
    """Should the rounds not settle (scs.ROUND_CAP; n + 2 rounds always suffice), the sequence embedding every
    order is drawn from where they left the surface: still exact, and said with a CsgPlanWarning."""
    from chiaroscuro.techniques.csg import scs

    ball = cs.csg.sphere(0.58, 16)
    grid = cs.csg.Difference(cs.csg.box(2.0), *[ball.transformed(cs.math3d.translate((x, y, z)))
                                                for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1)])
    monkeypatch.setattr(scs, "ROUND_CAP", 1)
    with pytest.warns(scs.CsgPlanWarning, match="still moving after 1 rounds"):
        capped = _render(renderer, grid, "scs", (3.0, 2.5, 4.5)).depth_ndc.copy()
    monkeypatch.setattr(scs, "DISCOVER", False)
    assert np.array_equal(capped, _render(renderer, grid, "scs", (3.0, 2.5, 4.5)).depth_ndc)


def test_a_moving_view_starts_from_the_last_views_steps(renderer, monkeypatch):
    """Round 0 of a view's discovery draws the steps the last view kept (scs.WARM_START), then pushes every solid
    it did not: fewer rounds for a camera moving a little, and the same pixels as rounds from scratch."""
    from chiaroscuro.techniques.csg import scs

    ball = cs.csg.sphere(0.58, 20)
    grid = cs.csg.Difference(cs.csg.box(2.0), *[ball.transformed(cs.math3d.translate((x, y, z)))
                                                for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1)])
    eyes = [(3.0 * np.cos(a) - 4.5 * np.sin(a), 2.5, 3.0 * np.sin(a) + 4.5 * np.cos(a)) for a in np.radians([0, 1, 2, 3])]
    runs = {}
    for warm in (True, False):
        monkeypatch.setattr(scs, "WARM_START", warm)
        scene, runs[warm] = _scene(grid), []
        for eye in eyes:
            frame = renderer.render(scene, _camera(eye), RECIPES["scs"])
            runs[warm].append((frame.depth_ndc.copy(), frame.color.copy(), frame.passes.count("csg scs rounds")))
    print("rounds per view, warm:", [r[2] for r in runs[True]], "cold:", [r[2] for r in runs[False]])
    assert sum(r[2] for r in runs[True][1:]) < sum(r[2] for r in runs[False][1:])
    for a, b in zip(runs[True], runs[False]):
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def _grid_of_27(fn=20):
    ball = cs.csg.sphere(0.58, fn)
    return cs.csg.Difference(cs.csg.box(2.0), *[ball.transformed(cs.math3d.translate((x, y, z)))
                                                for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1)])


def test_round_one_drawn_with_round_zero_changes_no_pixel(renderer, monkeypatch):
    """A warm-started discovery draws round 1 in round 0's submission (scs.SPECULATE): one submission for a camera
    moving a little, and the same pixels as one round a submission — also after a jump, where the speculated round
    is not the last and the rounds after it go on from there — and the same depth as manifold3d's Boolean."""
    from chiaroscuro.techniques.csg import scs

    eyes = [(3.0 * np.cos(a) - 4.5 * np.sin(a), 2.5, 3.0 * np.sin(a) + 4.5 * np.cos(a)) for a in np.radians([0, 1, 2, 70, 71])]
    runs = {}
    for speculate in (True, False):
        monkeypatch.setattr(scs, "SPECULATE", speculate)
        scene, runs[speculate] = _scene(_grid_of_27()), []
        for eye in eyes:
            frame = renderer.render(scene, _camera(eye), RECIPES["scs"])
            runs[speculate].append((frame.depth_ndc.copy(), frame.color.copy(), frame.passes.count("csg scs rounds"),
                                    _last_plan(renderer, frame).products[0].detail["sweeps"], frame.depth.copy()))
            again = renderer.render(scene, _camera(eye), RECIPES["scs"])  # the view's sequence, drawn without queries
            assert "csg scs rounds" not in again.passes and np.array_equal(again.depth_ndc, frame.depth_ndc)
    print("submissions per view, speculated:", [r[2] for r in runs[True]], "one round each:", [r[2] for r in runs[False]])
    assert [r[2] for r in runs[True]][1:3] == [1, 1] and all(r[2] >= 2 for r in runs[False][1:3])
    assert runs[True][3][3] > 2  # the jump: rounds past the speculated one
    for a, b in zip(runs[True], runs[False]):
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    ref, band = exact_depth(_grid_of_27(), eyes[3], TARGET, FOV, W, H, near=0.5)
    r = compare(runs[True][3][4], ref, band)
    assert r["agree"] >= 0.995, r


def test_a_discovery_waits_for_its_queries_only_before_the_frame_is_submitted(renderer, monkeypatch):
    """render() lets the other stages encode while the discovery's rounds run (FrameContext.before_submit): the
    same pixels as a frame whose discovery waits at once, every pass timed, the rounds listed before the clip."""
    from chiaroscuro.render import renderer as renderer_module

    whole = renderer_module.Renderer.encode_frame

    def in_one_piece(self, plan, camera, encoder, colour_discarded=False, finish_later=False):
        return whole(self, plan, camera, encoder, colour_discarded, False)

    eyes = [(3.0 * np.cos(a) - 4.5 * np.sin(a), 2.5, 3.0 * np.sin(a) + 4.5 * np.cos(a)) for a in np.radians([0, 1, 40])]
    runs, waits = {}, []
    for deferred in (True, False):
        if not deferred:
            monkeypatch.setattr(renderer_module.Renderer, "encode_frame", in_one_piece)
        scene, runs[deferred] = _scene(_grid_of_27(), cs.csg.box(0.5).transformed(cs.math3d.translate((0, 1.6, 0)))), []
        for eye in eyes:
            frame = renderer.render(scene, _camera(eye), RECIPES["auto"])
            assert frame.timings["untimed_passes"] == 0 and "csg scs rounds" in frame.timings["passes"]
            rounds = [k for k, name in enumerate(frame.passes) if name == "csg scs rounds"]
            assert rounds == list(range(rounds[0], rounds[0] + len(rounds))) and rounds[-1] < frame.passes.index("csg shade")
            runs[deferred].append((frame.depth_ndc.copy(), frame.color.copy()))
    for a, b in zip(runs[True], runs[False]):
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_a_stage_raising_after_a_discovery_leaves_no_stale_sequence(monkeypatch):
    """A discovery's wait runs just before the frame is submitted (before_submit); a later stage raising before that
    left the cached plan without a sequence, and the view's next frame sampled it as its second use: TypeError
    (review of b6cb525). Now the next frame finds the sequence again: the depth of a renderer that never failed."""
    from chiaroscuro.techniques.csg import stage

    recipe = cs.Recipe(color_format="rgba32float")
    other = cs.demo_scene("csg-grid")
    want = cs.Renderer(96, 96).render(other, other.camera, recipe).depth.copy()
    scene, r = cs.demo_scene("csg-grid"), cs.Renderer(96, 96)
    real = stage._stage_shade

    def boom(ctx, shared):
        raise RuntimeError("a later stage fails (an InputError at encode time, say)")

    monkeypatch.setattr(stage, "_stage_shade", boom)
    with pytest.raises(RuntimeError):
        r.render(scene, scene.camera, recipe)
    monkeypatch.setattr(stage, "_stage_shade", real)
    for _ in range(2):  # the rediscovering frame, then the sampled one
        got = r.render(scene, scene.camera, recipe).depth
        assert np.array_equal(np.nan_to_num(got, nan=-1), np.nan_to_num(want, nan=-1))


@pytest.mark.parametrize("seed", range(6))
def test_counting_the_intersection_once_at_the_end_changes_no_pixel(renderer, monkeypatch, seed):
    """encode_product counts the samples inside every intersected solid once, after the pushes (scs.COUNT_LAST),
    instead of also after the intersection: the same depth and colour in a view's planned, sampled and replayed
    frames, for 2-4 intersected and 1-4 subtracted solids, perspective and orthographic, with counts in chunks and
    stencil references wrapping (seeds 3-5), and the exact Boolean's depth."""
    from chiaroscuro.techniques.csg import scs, stage

    rng = np.random.default_rng(300 + seed)
    if seed >= 3:
        monkeypatch.setattr(scs, "_COUNT_CHUNK", 2)
        monkeypatch.setattr(scs, "_MAX_REF", 2)
    kept = [cs.csg.sphere(rng.uniform(0.7, 1.0), 32).transformed(cs.math3d.translate(rng.uniform(-0.25, 0.25, 3)))
            for _ in range(int(rng.integers(1, 3)))]
    body = cs.csg.intersection(cs.csg.box(tuple(rng.uniform(1.2, 1.6, 3))), *kept,
                               *([cs.csg.cylinder(3.0, 0.75, segments=24)] if seed % 2 else []))
    cutters = [cs.csg.cylinder(3.0, rng.uniform(0.15, 0.35), segments=20).transformed(
        cs.math3d.compose(cs.math3d.translate(rng.uniform(-0.3, 0.3, 3)), cs.math3d.rotate(rng.normal(size=3), rng.uniform(0, 360))))
        for _ in range(int(rng.integers(1, 5)))]
    node = cs.csg.difference(body, *cutters)
    cameras = [_camera(EYE, TARGET, near=0.5),
               cs.Camera.look_at(EYE, TARGET, fov_y=FOV, near=0.5, far=20.0, orthographic=True, ortho_height=3.0)]
    out = {}
    for last in (True, False):
        monkeypatch.setattr(scs, "COUNT_LAST", last)
        scene, out[last] = _scene(node), []
        for camera in cameras:
            for _ in range(3):  # planned, sampled, replayed
                frame = renderer.render(scene, camera, RECIPES["scs"])
                out[last].append((frame.depth_ndc.copy(), frame.color.copy(), frame.depth.copy()))
        plans = stage.scene_tables(renderer.gpu, scene, "scs").plans.values()
        assert {p.algorithm for plan in plans for p in plan.products} == {"scs"}
    for a, b in zip(out[True], out[False]):
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    ref, band = exact_depth(node, EYE, TARGET, FOV, W, H, near=0.5)
    r = compare(out[True][0][2], ref, band)
    assert r["agree"] >= 0.995, r


class _CountingWriter:
    """A PassWriter stand-in counting what encode_product submits (primitive draws and screen quads)."""

    def __init__(self):
        self.n, self.rp = 0, None

    def scissor(self, rect):
        pass

    def use(self, state):
        pass

    def ref(self, value):
        pass

    def draw(self, record, bias=0, box=None):
        self.n += 1

    def draw_many(self, records, bias=0, boxes=None):
        self.n += len(records)

    def screen(self, state, depth=None):
        self.n += 1


@pytest.mark.parametrize("count_last", [True, False])
@pytest.mark.parametrize("intersected", [1, 2, 3])
def test_the_draw_estimate_is_what_encode_product_draws(monkeypatch, count_last, intersected):
    """scs.draws (what csg="auto" compares) against the draws and quads encode_product submits, with stencil
    references wrapping every 2 steps and counts in chunks of 2 (review of 6605823: a clear the count at the end no
    longer takes was counted, and each count chunk was counted twice)."""
    from chiaroscuro.techniques.csg import scs, stage

    monkeypatch.setattr(scs, "_MAX_REF", 2)
    monkeypatch.setattr(scs, "_COUNT_CHUNK", 2)
    monkeypatch.setattr(scs, "COUNT_LAST", count_last)
    for steps in range(0, 7):
        product = stage.ProductPlan("scs", list(range(intersected)), [10, 11] if steps else [], (0, 0, 8, 8),
                                    detail={"sequence": [[10 + k % 2] for k in range(steps)]})
        writer = _CountingWriter()
        scs.encode_product(writer, product)
        assert scs.draws(product) == writer.n, (steps, scs.draws(product), writer.n)


@pytest.mark.parametrize("seed", range(4))
def test_shading_only_the_triangles_inside_the_products_boxes_changes_no_pixel(renderer, monkeypatch, seed):
    """A view's shading draws before any depth is read back submit only the triangles that meet their products'
    intersection boxes (stage.INSIDE_BOXES, facing.InsideIndices): the same colour and depth as whole meshes, for
    unions split into products that share a subtracted solid, several objects, an orthographic view, a distant
    eye (the margin grows with the depth bias's reach) and an eye inside a product (its whole meshes)."""
    from chiaroscuro.techniques.csg import stage

    rng = np.random.default_rng(500 + seed)
    holes = [cs.csg.sphere(rng.uniform(0.25, 0.5), 24).transformed(cs.math3d.translate(rng.uniform(-0.9, 0.9, 3)))
             for _ in range(4)]
    body = cs.csg.union(cs.csg.box(1.2) & cs.csg.sphere(0.8, 32), cs.csg.box((0.5, 1.8, 0.5)).transformed(cs.math3d.translate((0.6, 0, 0))))
    node = cs.csg.difference(body, *holes)  # (A ∩ B) ∪ C − holes: two products sharing every hole
    cameras = [_camera(EYE), _camera(tuple(60 * np.asarray(EYE)), near=5.0),
               cs.Camera.look_at(EYE, TARGET, fov_y=FOV, near=0.5, far=20.0, orthographic=True, ortho_height=3.0),
               _camera((0.05, 0.05, 0.05), (1.0, 0.2, -0.5), near=0.02)]
    out = {}
    for inside in (True, False):
        monkeypatch.setattr(stage, "INSIDE_BOXES", inside)
        scene, out[inside] = _scene(node), []
        scene.add(cs.csg.cylinder(1.0, 0.4, segments=24) - cs.csg.box(0.5), transform=cs.math3d.translate((1.6, 0.3, -0.4)))
        for camera in cameras:
            frame = renderer.render(scene, camera, cs.Recipe(csg="scs" if seed % 2 else "auto", color_format="rgba32float"))
            out[inside].append((frame.depth_ndc.copy(), frame.color.copy()))
        if inside:
            assert stage.scene_tables(renderer.gpu, scene, "scs" if seed % 2 else "auto").inside  # the cull ran
    for a, b in zip(out[True], out[False]):
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


# Review of a0e0c0c (stage.INSIDE_BOXES): each of these failed before its fix (an empty index buffer; the margin
# of orthographic views without a far plane, whose projection still spans 1e4; the margin under far_epsilon).
_SMALL = {}


def _small_renderer():
    if "r" not in _SMALL:
        _SMALL["r"] = cs.Renderer(96, 72)
    return _SMALL["r"]


def _hovering_cut(gap):
    # A unit box minus a pancake tilted 10 degrees about y: over the box's +z face its underside hovers `gap` and
    # more above the face (it never touches the box), beyond x = 0.5 it dips below z = 0.5, so its world box meets
    # the box's (the normal form keeps it) while none of its finely cut underside's triangles come near the box.
    t = np.radians(10.0)
    zc = 0.5 + gap + 0.1 / np.cos(t) + 0.5 * np.tan(t)
    m = cs.math3d.translate((0.0, 0.0, zc)) @ cs.math3d.rotate((0, 1, 0), 10.0) @ cs.math3d.scale((1.0, 1.0, 0.1))
    # (a hole at a corner too, so some range is not empty: see test_a_record_with_no_triangle_left_renders)
    corner = cs.csg.sphere(0.3, 24).transformed(cs.math3d.translate((-0.5, -0.5, 0.5)))
    node = cs.csg.difference(cs.csg.box(1.0), cs.csg.sphere(1.0, 64).transformed(m), corner)
    scene = cs.Scene(background=(0, 0, 0), ambient=(0.2, 0.2, 0.2))
    scene.add(node, material=cs.Material(diffuse=(0.8, 0.6, 0.3)))
    scene.add_light(cs.DirectionalLight(direction=(-1, -2, -1.5)))
    return scene


def _inside_on_and_off(monkeypatch, camera, gap):
    renderer = _small_renderer()
    from chiaroscuro.techniques.csg import stage
    out = {}
    for inside in (True, False):
        monkeypatch.setattr(stage, "INSIDE_BOXES", inside)
        frame = renderer.render(_hovering_cut(gap), camera, cs.Recipe(csg="scs", color_format="rgba32float"))
        out[inside] = (frame.depth_ndc.copy(), frame.color.copy())
    return out


def _differing(out):
    (d1, c1), (d0, c0) = out[True], out[False]
    return int(np.sum(d1 != d0)), int(np.sum(np.any(c1 != c0, axis=-1)))


def test_inside_boxes_orthographic_infinite_far_renders(monkeypatch):
    # far=inf is a valid orthographic camera (projection uses 1e4); plan.reach = inf -> int(inf) in inside_indices.
    camera = cs.Camera.look_at((0, 0, 5), (0, 0, 0), near=0.5, far=float("inf"), orthographic=True, ortho_height=3.0)
    out = _inside_on_and_off(monkeypatch, camera, 0.05)
    assert _differing(out) == (0, 0)


def test_inside_boxes_orthographic_far_none_same_pixels(monkeypatch):
    # far=None: the projection's far plane is 1e4 (Camera.projection), so the bias moves depth by about
    # 2e-5 * 1e4 = 0.2 world units; plan.reach only counts the corners' distance (~6): margin 2^-12.
    camera = cs.Camera.look_at((0, 0, 5), (0, 0, 0), near=0.5, far=None, orthographic=True, ortho_height=3.0)
    out = _inside_on_and_off(monkeypatch, camera, 0.05)
    assert _differing(out) == (0, 0), _differing(out)


def test_inside_boxes_far_epsilon_same_pixels(monkeypatch):
    # far_epsilon: reversed depth eps + (1-eps) n/d, so a relative change δ of it moves d by δ d (1 + eps d/((1-eps) n)).
    camera = cs.Camera.look_at((0, 0, 5), (0, 0, 0), fov_y=40.0, near=0.01, far=None, far_epsilon=0.9)
    out = _inside_on_and_off(monkeypatch, camera, 0.02)
    assert _differing(out) == (0, 0), _differing(out)


def test_inside_boxes_a_record_with_no_triangle_left_renders(monkeypatch):
    # A box ∩ a small sphere well inside it: the box's twelve triangles all miss the sphere's box, the sphere
    # keeps all of its own (no range): the only chunk is empty, create_buffer_with_data(b"") raises.
    from chiaroscuro.techniques.csg import stage
    renderer = _small_renderer()
    node = cs.csg.box(2.0) & cs.csg.sphere(0.3, 24)
    out = {}
    for inside in (True, False):
        monkeypatch.setattr(stage, "INSIDE_BOXES", inside)
        scene = cs.Scene(background=(0, 0, 0), ambient=(0.2, 0.2, 0.2))
        scene.add(node, material=cs.Material(diffuse=(0.8, 0.6, 0.3)))
        scene.add_light(cs.DirectionalLight(direction=(-1, -2, -1.5)))
        camera = cs.Camera.look_at((3.2, 2.4, 4.4), (0, 0, 0), fov_y=40.0, near=0.5, far=None)
        frame = renderer.render(scene, camera, cs.Recipe(csg="scs", color_format="rgba32float"))
        out[inside] = (frame.depth_ndc.copy(), frame.color.copy())
    assert _differing(out) == (0, 0)
