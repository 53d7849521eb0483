"""Silhouette contours (Recipe(contours=True)) vs the CPU silhouette polyline of the mesh.

Oracle: the silhouette edges of the mesh found on the CPU (Mesh.edges adjacency; an edge is on the
silhouette when its two faces' projected signed areas differ in sign), projected with the camera's
own matrix to pixels.  Every pixel whose centre lies within 0.5 px of that polyline must be covered by
the contour colour (≥ 99 %), and pixels farther than width + 1 px from it must not be (≥ 99 %).
Scene: a white unlit sphere on a white background, so the only dark pixels are contours.  Occlusion:
a face nearer than the outline, its coverage an analytic ray/plane hit per pixel centre: no contour
pixel there at any width, and the whole line where the outline is visible.
CSG objects: against the outline of the exact Boolean solid ray cast with embree (see the CSG section).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

import chiaroscuro as cs
from chiaroscuro import math3d
from chiaroscuro.reference.csg import boolean_mesh, cast_depth
from chiaroscuro.techniques.npr.contours import INNER_PX

W, H = 128, 112


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def _pixels(vp, points):
    p = np.c_[points, np.ones(len(points))] @ vp.T
    ndc = p[:, :2] / p[:, 3:4]
    return np.stack([(ndc[:, 0] * 0.5 + 0.5) * W, (0.5 - 0.5 * ndc[:, 1]) * H], -1)


def silhouette_edges(mesh, model, camera):
    """E×2 vertex indices of the silhouette edges and the mesh's vertices in pixels."""
    vp = camera.view_projection(W, H) @ model
    v = np.asarray(mesh.vertices, np.float64)
    faces = np.asarray(mesh.faces)
    s = _pixels(vp, v)
    s_up = s * np.array([1.0, -1.0])  # y up for the winding
    a, b, c = s_up[faces[:, 0]], s_up[faces[:, 1]], s_up[faces[:, 2]]
    area = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    adj = mesh.edges
    ok = adj.faces[:, 1] >= 0
    front = area > 0
    sil = ok & (front[adj.faces[:, 0]] != front[np.maximum(adj.faces[:, 1], 0)])
    return adj.vertices[sil], s


def silhouette_segments(mesh, model, camera):
    e, s = silhouette_edges(mesh, model, camera)
    return s[e[:, 0]], s[e[:, 1]]


def distance_to_segments(p0, p1):
    ys, xs = np.mgrid[0:H, 0:W] + 0.5
    q = np.stack([xs.ravel(), ys.ravel()], -1)[:, None, :]
    d = (p1 - p0)[None]
    t = np.clip(np.einsum("psk,psk->ps", q - p0[None], d) / np.maximum(np.einsum("psk,psk->ps", d, d), 1e-12), 0, 1)
    closest = p0[None] + t[..., None] * d
    return np.linalg.norm(q - closest, axis=-1).min(axis=1).reshape(H, W)


def _scene(model, extra=None):
    scene = cs.Scene(background=(1.0, 1.0, 1.0))
    mesh = cs.Mesh.icosphere(2, 1.0)
    scene.add(mesh, material=cs.Material(diffuse=(1.0, 1.0, 1.0)), transform=model)
    if extra is not None:
        scene.add(*extra[:1], **extra[1])
    return scene, mesh


@pytest.mark.parametrize("width", [2.0, 4.0])
def test_contours_cover_the_cpu_silhouette(renderer, width):
    model = math3d.translate((0.3, 0.1, 0.0)) @ np.diag([1.2, 0.9, 1.0, 1.0])
    scene, mesh = _scene(model)
    cam = cs.Camera.look_at((0.5, 1.2, 4.0), (0.0, 0.0, 0.0), fov_y=45.0, near=0.1, far=50.0)
    frame = renderer.render(scene, cam, cs.Recipe(shading="unlit", contours=True, contour_width=width, color_format="rgba32float"))
    assert "contours" in frame.passes
    dark = frame.color[..., :3].max(axis=-1) < 0.5
    p0, p1 = silhouette_segments(mesh, model, cam)
    dist = distance_to_segments(p0, p1)
    on = dist <= 0.5
    far = dist > width + 1.0
    covered = dark[on].mean()
    clean = 1.0 - dark[far].mean()
    print(f"\n[contours w={width}] {len(p0)} silhouette edges; {int(on.sum())} polyline px covered {covered * 100:.2f} %; "
          f"{int(far.sum())} px beyond w+1 clean {clean * 100:.3f} %; dark px {int(dark.sum())}, max distance of a dark px "
          f"{dist[dark].max():.2f}")
    assert len(p0) > 20 and on.sum() > 100
    assert covered >= 0.99
    assert clean >= 0.99


def test_contours_hidden_behind_nearer_surface(renderer):
    model = np.eye(4)
    # A white box between the camera and the sphere's left half hides its silhouette there.
    scene, mesh = _scene(model, (cs.Mesh.box((1.2, 3.0, 0.2)), {"material": cs.Material(diffuse=(1.0, 1.0, 1.0)),
                                                                  "transform": math3d.translate((-0.9, 0.0, 2.0))}))
    cam = cs.Camera.look_at((0.0, 0.0, 4.0), (0.0, 0.0, 0.0), fov_y=45.0, near=0.1, far=50.0)
    frame = renderer.render(scene, cam, cs.Recipe(shading="unlit", contours=True, color_format="rgba32float"))
    dark = frame.color[..., :3].max(axis=-1) < 0.5
    ids = frame.aov("object_id")
    p0, p1 = silhouette_segments(mesh, model, cam)
    dist = distance_to_segments(p0, p1)
    box = ids == 1
    box_inner = ndimage.binary_erosion(box, iterations=4)
    on = dist <= 0.5
    print(f"\n[contours occluded] polyline px behind the box {int((on & box_inner).sum())}, dark there "
          f"{int((dark & box_inner & on).sum())}; visible polyline covered {dark[on & ~box].mean() * 100:.2f} %")
    assert (on & box_inner).sum() > 20
    assert not np.any(dark & box_inner & (dist > 0))  # the box's own silhouette lies on its border, eroded away
    assert dark[on & ~ndimage.binary_dilation(box, iterations=4)].mean() >= 0.99


OCCLUDER_Z, OCCLUDER_X = 0.87, (-3.0, -0.7)  # a face over the sphere's left outline, clear of the sphere


def _occluder(z, xs):
    """(mesh, add() keywords) of a white square face in the plane z spanning x in xs, y in ±3, facing +z."""
    return (cs.Mesh.plane((xs[1] - xs[0], 6.0)),
            {"material": cs.Material(diffuse=(1.0, 1.0, 1.0)),
             "transform": math3d.translate((0.5 * sum(xs), 0.0, z)) @ math3d.rotate((1, 0, 0), 90.0)})


def _occluder_coverage(camera, z=OCCLUDER_Z, xs=OCCLUDER_X):
    """Pixels whose centre ray hits the occluding face (analytic ray/plane, 1e-3 inside its border)."""
    origins, dirs = camera.pixel_rays(W, H)
    t = (z - origins[..., 2]) / dirs[..., 2]
    hit = origins + t[..., None] * dirs
    x, y = hit[..., 0], hit[..., 1]
    return (t > 0) & (x > xs[0] + 1e-3) & (x < xs[1] - 1e-3) & (np.abs(y) < 3.0 - 1e-3)


@pytest.mark.parametrize("width, orthographic", [(1.0, False), (2.0, False), (4.0, False), (8.0, False), (16.0, False),
                                                 (2.0, True), (16.0, True)])
def test_contours_do_not_leak_through_a_nearer_face(renderer, width, orthographic):
    # The case: the sphere's outline behind a face 0.55 nearer than the outline; the face is a
    # single square (no silhouette of its own), so every dark pixel over it would be a leak.
    model = np.eye(4)
    scene, mesh = _scene(model, _occluder(OCCLUDER_Z, OCCLUDER_X))
    cam = cs.Camera.look_at((0.0, 0.0, 4.0), (0.0, 0.0, 0.0), fov_y=45.0, near=0.1, far=50.0,
                            orthographic=orthographic, ortho_height=3.0)
    frame = renderer.render(scene, cam, cs.Recipe(shading="unlit", contours=True, contour_width=width, color_format="rgba32float"))
    dark = frame.color[..., :3].max(axis=-1) < 0.5
    covered = _occluder_coverage(cam)
    p0, p1 = silhouette_segments(mesh, model, cam)
    edges, _ = silhouette_edges(mesh, model, cam)
    outline = np.c_[np.asarray(mesh.vertices, np.float64)[edges.ravel()], np.ones(edges.size)] @ (cam.view @ model).T
    gap = (-outline[:, 2]).min() - (-(cam.view @ np.array([0.0, 0.0, OCCLUDER_Z, 1.0]))[2])
    dist = distance_to_segments(p0, p1)
    near_face = ndimage.binary_dilation(covered, iterations=int(width) + 2)
    on = dist <= min(0.5, 0.5 * width - 0.05)
    # Where visible the line is whole: INNER_PX (or half the width) over the sphere, the rest outside it.
    outside = (frame.aov("object_id") != 0) & (dist <= width - min(INNER_PX, 0.5 * width) - 0.5) & ~near_face
    print(f"\n[contours behind a face, w={width}{', orthographic' if orthographic else ''}] face {gap:.3f} nearer than the outline; outline px under the face "
          f"{int((on & covered).sum())}; dark px over the face {int((dark & covered).sum())}; visible outline covered "
          f"{dark[on & ~near_face].mean() * 100:.2f} %, its outer band ({int(outside.sum())} px) "
          f"{dark[outside].mean() * 100 if outside.any() else 100:.2f} %")
    assert gap >= 0.55 and (on & covered).sum() > 20
    assert not np.any(dark & covered)
    assert dark[on & ~near_face].mean() >= 0.99
    assert not outside.any() or dark[outside].mean() >= 0.99


def test_contour_bad_inputs():
    with pytest.raises(cs.InputError, match="contour_width"):
        cs.Recipe(contours=True, contour_width=0.0)
    with pytest.raises(cs.InputError, match="contour_width"):
        cs.Recipe(contour_width=float("nan"))
    with pytest.raises(cs.InputError, match="contours"):
        cs.Recipe(contours=1)


# --------------------------------------------------------------------------- CSG objects
# Contours of a CSG object come from its exact Boolean solid (render.scene_gpu.caster_mesh), tested
# against the outline of the oracle's own manifold3d mesh ray cast with embree (chiaroscuro.reference.csg):
# no chiaroscuro rendering code in the reference.  Pixels of the outline, like the mesh test's within
# 0.5 px of the silhouette: those whose SUB×SUB sub-pixel rays within 0.5 px of the centre disagree
# (some hit the solid, some miss), so the outline passes within 0.5 px (± 1/(2 SUB)) of the centre.
SUB = 4

CSG_EYE, CSG_FOV, CSG_WIDTH = (3.2, 2.4, 4.4), 40.0, 3.0
CSG_TREES = {
    "box - sphere": lambda: (cs.csg.box((1.6, 1.2, 1.0)).transformed(math3d.rotate((0.3, 1, 0.2), 25))
                             - cs.csg.sphere(0.8, 32).transformed(math3d.translate((0.5, 0.3, 0.2)))),
    "box & sphere": lambda: cs.csg.box(1.4) & cs.csg.sphere(0.9, 32),
}


def _csg_render(renderer, tree, algo, eye=CSG_EYE, extra=None):
    scene = cs.Scene(background=(1.0, 1.0, 1.0))
    scene.add(tree, material=cs.Material(diffuse=(1.0, 1.0, 1.0)))
    if extra is not None:
        scene.add(*extra[:1], **extra[1])
    cam = cs.Camera.look_at(eye, (0.0, 0.0, 0.0), fov_y=CSG_FOV, near=0.5, far=None)
    frame = renderer.render(scene, cam, cs.Recipe(csg=algo, shading="unlit", contours=True, contour_width=CSG_WIDTH,
                                                  color_format="rgba32float"))
    return frame, cam, frame.color[..., :3].max(axis=-1) < 0.5


def _oracle_depth(tree, eye, sub=1):
    return cast_depth(boolean_mesh(tree), eye, (0.0, 0.0, 0.0), CSG_FOV, sub * W, sub * H, near=0.5)


def _outline_pixels(tree, eye):
    hits = np.isfinite(_oracle_depth(tree, eye, SUB)).reshape(H, SUB, W, SUB).transpose(0, 2, 1, 3)
    offsets = (np.arange(SUB) + 0.5) / SUB - 0.5
    near = np.hypot(*np.meshgrid(offsets, offsets)) <= 0.5
    inside = hits[..., near]
    return inside.any(axis=-1) & ~inside.all(axis=-1)


@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
@pytest.mark.parametrize("name, eye", [("box - sphere", CSG_EYE), ("box & sphere", CSG_EYE),
                                       # the cavity's silhouette edges lie behind the box's faces from here
                                       ("box - sphere", (-3.2, -2.4, -4.4))])
def test_contours_of_a_csg_object_cover_its_exact_outline(renderer, name, eye, algo):
    tree = CSG_TREES[name]()
    frame, _, dark = _csg_render(renderer, tree, algo, eye=eye)
    depth = _oracle_depth(tree, eye)
    solid = np.isfinite(depth)
    outline = _outline_pixels(tree, eye)
    # Every dark pixel lies near the outline or near a visible edge of the solid (a jump of the oracle's
    # depth): a silhouette edge of the solid hidden behind its own nearer faces must not show through.
    with np.errstate(invalid="ignore"):
        jump = np.zeros_like(solid)
        for axis in (0, 1):
            d = np.abs(np.diff(depth, axis=axis)) > 0.02 * np.fmin(depth[:-1, :] if axis == 0 else depth[:, :-1],
                                                                  depth[1:, :] if axis == 0 else depth[:, 1:])
            pad = [(0, 0), (0, 0)]
            pad[axis] = (0, 1)
            jump |= np.pad(d, pad) | np.pad(d, [(p[1], p[0]) for p in pad])
    near_edges = ndimage.binary_dilation(outline | jump, iterations=int(CSG_WIDTH) + 1)
    outer = outline & ~solid  # centre ray misses the solid: behind the line only farther things (background)
    covered, covered_outer = dark[outline].mean(), dark[outer].mean()
    print(f"\n[contours csg {name} from {eye}, {algo}] outline {int(outline.sum())} px covered {covered * 100:.2f} %, its outer "
          f"side ({int(outer.sum())} px) {covered_outer * 100:.2f} %; dark px {int(dark.sum())}, away from every edge "
          f"{int((dark & ~near_edges).sum())}; passes {frame.passes}")
    assert outline.sum() > 80 and outer.sum() > 30
    assert covered_outer >= 0.995
    # Inside the outline the line's inner INNER_PX lies on the front face's plane, clamped at its third
    # corner (contours.wgsl): over manifold3d's sliver triangles along the cut curves the surface beyond
    # the sliver is nearer and hides a few of those pixels (measured 93.6 % for "box & sphere").
    assert covered >= 0.9
    assert not np.any(dark & ~near_edges)


@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
def test_contours_of_a_csg_object_hidden_behind_a_nearer_face(renderer, algo):
    # A plain face 0.5 in front of the solid's nearest point covers its left part: no contour pixel over it.
    z, xs, eye = 1.6, (-3.0, -0.2), (0.0, 0.0, 5.0)
    tree = CSG_TREES["box - sphere"]()
    frame, cam, dark = _csg_render(renderer, tree, algo, eye=eye, extra=_occluder(z, xs))
    covered = _occluder_coverage(cam, z, xs)
    outline = _outline_pixels(tree, eye)
    solid = np.isfinite(_oracle_depth(tree, eye))
    visible = outline & ~solid & ~ndimage.binary_dilation(covered, iterations=int(CSG_WIDTH) + 2)
    print(f"\n[contours csg behind a face, {algo}] outline px under the face {int((outline & covered).sum())}, dark "
          f"px over the face {int((dark & covered).sum())}; visible outline's outer side covered {dark[visible].mean() * 100:.2f} %")
    assert boolean_mesh(tree).bounds[1][2] <= z - 0.5
    assert (outline & covered).sum() > 20 and visible.sum() > 30
    assert not np.any(dark & covered)
    assert dark[visible].mean() >= 0.995


@pytest.mark.parametrize("algo", ["scs", "goldfeather"])
def test_contours_of_an_empty_csg_object_draw_nothing(renderer, algo):
    box = CSG_TREES["box & sphere"]().children[0]
    frame, _, dark = _csg_render(renderer, box - cs.csg.Primitive(box.mesh, box.transform), algo)
    assert "contours" in frame.passes
    assert not dark.any()
