"""The subsurface demo scenes: the procedural head's mesh is fit for texture-space diffusion (closed, its uv
atlas inside the unit square, no two triangles overlapping in uv, bounded stretch; checked with trimesh and a
numpy rasteriser, not with the code that builds it), the other translucent solids are closed, and each scene
renders with its objects where the camera looks."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import chiaroscuro as cs
from chiaroscuro.render import registry
from chiaroscuro.techniques.subsurface import head, scenes

SCENES = ("translucent", "translucent-opaque", "head", "head-opaque")


@pytest.fixture(scope="module")
def head_mesh():
    return head.head()


def uv_jacobians(mesh):
    """Per render triangle: the 3 × 2 Jacobian d(position)/d(uv), its 3D and uv areas."""
    r = mesh.render
    p = r.positions.astype(np.float64)[r.indices]
    t = r.uvs.astype(np.float64)[r.indices]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    d1, d2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    dp_du = (d2[:, 1, None] * e1 - d1[:, 1, None] * e2) / det[:, None]
    dp_dv = (d1[:, 0, None] * e2 - d2[:, 0, None] * e1) / det[:, None]
    return np.stack([dp_du, dp_dv], axis=2), 0.5 * np.linalg.norm(np.cross(e1, e2), axis=1), 0.5 * det


def uv_coverage(uvs, triangles, size):
    """How many triangles cover each of size² sample points (cell centres nudged off the grid lines, so no
    sample falls on a shared edge), by barycentric tests over each triangle's bounding box."""
    t = uvs[triangles] * size - 0.5 - 1e-3 * np.array([1.0, np.sqrt(2.0)])  # samples at integers after this shift
    low = np.floor(t.min(axis=1)).astype(int) + 1
    span = int((np.ceil(t.max(axis=1)) - low).max()) + 1
    counts = np.zeros((size, size), dtype=np.int32)
    a, b, c = t[:, 0], t[:, 1], t[:, 2]
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    for dy in range(span):
        for dx in range(span):
            x, y = low[:, 0] + dx, low[:, 1] + dy

            def edge(p, q):
                return ((q[:, 0] - p[:, 0]) * (y - p[:, 1]) - (q[:, 1] - p[:, 1]) * (x - p[:, 0])) * np.sign(area)

            inside = (edge(a, b) > 0) & (edge(b, c) > 0) & (edge(c, a) > 0) & (x >= 0) & (x < size) & (y >= 0) & (y < size)
            np.add.at(counts, (y[inside], x[inside]), 1)
    return counts


def test_head_is_a_closed_outward_manifold(head_mesh):
    tm = trimesh.Trimesh(vertices=head_mesh.vertices, faces=head_mesh.faces, process=False)
    assert tm.is_watertight and tm.is_winding_consistent
    assert tm.volume > 0.0  # outward winding
    assert head_mesh.is_closed and head_mesh.edges.nonmanifold_edge_count == 0
    # A head, not a ball: taller than wide, the nose the frontmost point, the ears the widest.
    size = tm.bounds[1] - tm.bounds[0]
    assert size[1] > size[2] > size[0] * 0.9
    front = tm.vertices[np.argmax(tm.vertices[:, 2])]
    assert abs(front[0]) < 0.05 and -0.4 < front[1] < 0.1


def test_head_uvs_in_the_unit_square_and_without_overlap(head_mesh):
    r = head_mesh.render
    assert r.uvs.min() > 0.0 and r.uvs.max() < 1.0
    _, _, uv_area = uv_jacobians(head_mesh)
    assert (uv_area > 0).all(), "every triangle keeps its orientation in uv (none mirrored or collapsed)"
    counts = uv_coverage(r.uvs.astype(np.float64), r.indices.astype(np.int64), 1024)
    assert counts.max() == 1, f"{int((counts > 1).sum())} uv samples are covered by more than one triangle"
    # The samples covered add up to the triangles' uv area: coverage counted every triangle.
    assert abs(counts.sum() / 1024**2 - uv_area.sum()) < 0.01 * uv_area.sum()


def test_the_overlap_check_finds_an_overlap(head_mesh):
    """The rasteriser above can fail: a second copy of one chart's triangle is found."""
    r = head_mesh.render
    triangles = np.concatenate([r.indices, r.indices[:1]]).astype(np.int64)
    assert uv_coverage(r.uvs.astype(np.float64), triangles, 1024).max() == 2


def test_head_uv_stretch_is_bounded(head_mesh):
    """The uv → surface Jacobian's singular values: anisotropy (σ1/σ2) and scale relative to the mean."""
    jacobian, area, uv_area = uv_jacobians(head_mesh)
    sigma = np.linalg.svd(jacobian, compute_uv=False)
    anisotropy = sigma[:, 0] / sigma[:, 1]
    scale = np.sqrt(area.sum() / uv_area.sum())
    assert np.percentile(anisotropy, 99) < 2.0 and anisotropy.max() < 3.0
    assert sigma[:, 0].max() < 3.5 * scale and sigma[:, 1].min() > 0.5 * scale


def test_head_normals_are_smooth_across_the_chart_seams(head_mesh):
    """Render vertices split at a seam (one position, two uvs) carry one normal, which points outward."""
    r = head_mesh.render
    normals = r.normals.astype(np.float64)
    order = np.argsort(r.topology_vertex, kind="stable")
    same = r.topology_vertex[order][1:] == r.topology_vertex[order][:-1]
    assert same.sum() > 100  # there are seams
    assert np.abs(normals[order][1:][same] - normals[order][:-1][same]).max() < 1e-6
    p = r.positions.astype(np.float64)
    assert (np.einsum("ij,ij->i", normals, p - p.mean(0)) > 0).mean() > 0.97


@pytest.mark.parametrize("build", [scenes.candle, lambda: head.blob(0.5),
                                   lambda: cs.Mesh.torus_knot(2, 3, radius=0.34, tube=0.13, segments=384, sides=32)],
                         ids=["candle", "blob", "knot"])
def test_the_translucent_solids_are_closed_with_uvs(build):
    mesh = build()
    tm = trimesh.Trimesh(vertices=mesh.vertices, faces=mesh.faces, process=False)
    assert tm.is_watertight and tm.is_winding_consistent and tm.volume > 0.0
    assert mesh.has_uvs


def test_candle_dimensions():
    tm = scenes.candle().to_trimesh()
    r, h = scenes.CANDLE_RADIUS, scenes.CANDLE_HEIGHT + scenes.DOME
    assert np.allclose(tm.bounds, [[-r, 0, -r], [r, h, r]], atol=1e-3 * h)
    # Straight sides then a half-ellipse dome: the volume of the cylinder plus half an ellipsoid (64 sides: 1 %).
    want = np.pi * r * r * scenes.CANDLE_HEIGHT + 2.0 / 3.0 * np.pi * r * r * scenes.DOME
    assert abs(tm.volume - want) < 0.01 * want


def _implemented(scene) -> bool:
    """Every material choice of the scene has a slot on this branch (the Wrap, Absorption and diffusion parts)."""
    for obj in scene.objects:
        m = obj.material
        if not isinstance(m.brdf, cs.BlinnPhong) and registry.material_slot("brdf", m.brdf.slot_name) is None:
            return False
        if m.subsurface is not None and registry.material_slot("subsurface", m.subsurface.slot_name) is None:
            return False
    return True


def test_the_demos_are_registered_with_their_materials():
    for name in SCENES:
        assert name in cs.demo_scene_names()
    translucent, opaque = cs.demo_scene("translucent"), cs.demo_scene("translucent-opaque")
    assert [o.name for o in translucent.objects] == [o.name for o in opaque.objects]
    for own, plain in zip(translucent.objects[1:], opaque.objects[1:]):
        assert isinstance(own.material.brdf, cs.Wrap) and isinstance(own.material.subsurface, cs.Absorption)
        assert isinstance(plain.material.brdf, cs.BlinnPhong) and plain.material.subsurface is None
        assert own.material.diffuse == plain.material.diffuse
    skin = cs.demo_scene("head").objects[0].material
    assert isinstance(skin.brdf, cs.Wrap) and isinstance(skin.subsurface, cs.TextureSpaceDiffusion)
    assert cs.demo_scene("head-opaque").objects[0].material.subsurface is None


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(160, 120)


@pytest.mark.parametrize("name", SCENES)
def test_each_scene_renders_its_objects_in_view(renderer, name):
    scene = cs.demo_scene(name)
    if not _implemented(scene):
        pytest.skip(f"a material choice of {name!r} has no slot on this branch yet (its part is not merged)")
    frame = renderer.render(scene, scene.camera)
    ids = frame.aov("object_id")
    color = frame.color[..., :3]
    assert np.isfinite(color).all()
    for index, obj in enumerate(scene.objects):
        if obj.name == "ground":
            continue
        mask = ids == index
        assert mask.sum() > 200, f"{obj.name} covers {int(mask.sum())} pixels"
        assert color[mask].mean() > 0.01, f"{obj.name} is black"


def test_the_back_light_shows_through_the_translucent_objects(renderer):
    """Lit from behind, each translucent object is brighter where the camera sees it than the same object in plain
    Blinn-Phong (the light the absorption transmits and the wrap carries past the terminator), the ground the same."""
    frames = {}
    for name in ("translucent", "translucent-opaque"):
        scene = cs.demo_scene(name)
        if not _implemented(scene):
            pytest.skip(f"a material choice of {name!r} has no slot on this branch yet (its part is not merged)")
        frame = renderer.render(scene, scene.camera)
        frames[name] = frame.color[..., :3], frame.aov("object_id"), scene
    (own, ids, scene), (plain, plain_ids, _) = frames["translucent"], frames["translucent-opaque"]
    assert (ids == plain_ids).all()
    for index, obj in enumerate(scene.objects):
        mask = ids == index
        gain = own[mask].mean() / max(plain[mask].mean(), 1e-6)
        print(f"{obj.name}: {gain:.2f}× the opaque object's mean")
        if obj.name == "ground":
            assert abs(gain - 1.0) < 1e-3
        else:
            assert gain > 1.5
