"""CSG objects with every shadow technique: they cast the shadow of their exact solid and receive shadows.

Oracle (independent of chiaroscuro's CSG code): the exact Boolean mesh of the same tree by manifold3d
(tests/csg/oracle.boolean_mesh, the tree walked directly) put in place of the CSG object's stand-in box,
ray cast with embree from the oracle's own primary hit points (tests/shadows/oracle.visibility_raycast).
Compared: Frame.aov("visibility") > 0.5 against the ray cast, outside one-pixel bands around silhouettes
(object-id changes and every primitive's own silhouette, tests/csg/oracle.primitive_band) and around
the oracle's shadow boundaries, plus 1.5 shadow texels for shadow maps.  Negative control: the pixels
the stand-in box would shadow but the exact solid does not (light through the holes) must be lit.
Run with ``pytest -s`` to see the measured figures.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import chiaroscuro as cs
from chiaroscuro import math3d
from chiaroscuro.errors import InputError
from chiaroscuro.render.scene_gpu import caster_mesh
from oracles import raycast as rc
from shadows.oracle import SURFACE_OFFSET, boundary_band, texel_band, visibility_raycast

from .oracle import boolean_mesh, primitive_band

W, H = 160, 120
FOV = 45.0
EYE, TARGET = (0.3, 3.4, 4.6), (0.0, 0.5, 0.0)
MAP_SIZE = 1024
TECHNIQUES = ("map", "volumes", "planar")
NEED = 0.995


def cube_minus_sphere():
    """A cube with a spherical hollow that breaks through all six faces (holes of radius 0.45)."""
    return cs.csg.box(1.2) - cs.csg.sphere(0.75, 32)


def drilled_box():
    """A slab with a vertical cylindrical hole through it."""
    return cs.csg.box((1.2, 0.5, 1.2)) - cs.csg.cylinder(1.0, 0.3, segments=32).transformed(math3d.rotate((1, 0, 0), 90))


def build_scene():
    """Ground plane (0), cube minus sphere (1), drilled box (2), a small sphere above the cube casting onto it (3);
    a directional light (0) and a point light (1)."""
    scene = cs.Scene(background=(0, 0, 0), ambient=(0.1, 0.1, 0.1))
    grey = cs.Material(diffuse=(0.7, 0.7, 0.7))
    scene.add(cs.Mesh.plane((8, 8), name="ground"), material=grey)
    scene.add(cube_minus_sphere(), material=grey, transform=math3d.translate((-1.1, 1.15, -0.2)), name="cube minus sphere")
    scene.add(drilled_box(), material=grey, transform=math3d.compose(math3d.translate((1.2, 0.9, 0.4)),
                                                                     math3d.rotate((0, 1, 0), 20)), name="drilled box")
    scene.add(cs.Mesh.icosphere(2, 0.22, name="ball"), material=grey, transform=math3d.translate((-1.9, 2.4, -0.95)))
    scene.add_light(cs.DirectionalLight(direction=(0.55, -1.0, 0.45)))
    scene.add_light(cs.PointLight(position=(-0.8, 5.0, -1.6)))
    return scene


def camera():
    return cs.Camera.look_at(EYE, TARGET, fov_y=FOV, near=0.1, far=60.0)


def exact_meshes(scene):
    """The oracle's stand-ins for the CSG objects: their trees' Boolean meshes (manifold3d), model space
    (no triangles for an empty solid)."""
    return {i: boolean_mesh(o.csg) or trimesh.Trimesh() for i, o in enumerate(scene.objects) if o.csg is not None}


def silhouettes(scene, ids):
    band = boundary_band(ids, 1)
    for o in scene.objects:
        if o.csg is not None:
            band |= primitive_band(o.csg, EYE, TARGET, FOV, W, H, world=o.transform)
    return band


def texel_radius(scene, light, points):
    """World size of 1.5 shadow texels (as tests/shadows/test_shadow_map.py)."""
    if isinstance(light, cs.DirectionalLight):
        return 1.5 * float(np.linalg.norm(np.subtract(*scene.bounds()))) / MAP_SIZE
    offset = np.nan_to_num(np.abs(points - np.asarray(light.position)))
    return 1.5 * 2 * offset.max(axis=-1) / MAP_SIZE


def lit_by_stand_ins(scene, points, normals, covered, light_index):
    """The control: visibility of the same hit points when every object (CSG ones by their stand-in box,
    obj.mesh) occludes."""
    light = scene.lights[light_index]
    start = points[covered] + SURFACE_OFFSET * normals[covered]
    if isinstance(light, cs.DirectionalLight):
        dirs, positional = np.broadcast_to(-np.asarray(light.direction, float), start.shape), False
    else:
        dirs, positional = np.asarray(light.position, float) - start, True
    t = rc.cast_meshes([(o.mesh.to_trimesh(), o.transform) for o in scene.objects], start, dirs, require_embree=True)["t"]
    lit = np.ones(covered.shape, bool)
    lit[covered] = t >= 1.0 if positional else ~np.isfinite(t)
    return lit


class Reference:
    """The oracle's visibility per light with the exact solids, and with the stand-in boxes (the control)."""

    def __init__(self, scene, technique):
        self.scene = scene
        meshes = exact_meshes(scene)
        self.lights = []
        for light in range(len(scene.lights)):
            visible, covered, points, normals, ids = visibility_raycast(scene, camera(), W, H, light, meshes)
            boxed = lit_by_stand_ins(scene, points, normals, covered, light)
            band = silhouettes(scene, ids) | boundary_band(visible, 1) | boundary_band(boxed, 1)
            if technique == "map":
                radius = texel_radius(scene, scene.lights[light], points)
                band |= texel_band(scene, points, normals, visible, covered, light, radius, meshes)
            keep = covered & ~band
            if technique == "planar":
                keep &= ids == 0  # planar shadows fall on the flat receivers only
            self.lights.append((visible, boxed, ids, keep))


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


@pytest.mark.parametrize("technique", TECHNIQUES)
def test_csg_objects_cast_their_exact_solid_and_receive(renderer, technique):
    scene = build_scene()
    recipe = cs.Recipe(shadows=technique, shadow_map_size=MAP_SIZE)
    frame = renderer.render(scene, camera(), recipe)
    ids = frame.aov("object_id")
    ref = Reference(scene, technique)
    for light, (visible, boxed, oracle_ids, keep) in enumerate(ref.lights):
        lit = frame.aov("visibility", light=light) > 0.5
        agree = float((lit == visible)[keep].mean())
        on_csg = keep & np.isin(oracle_ids, (1, 2))
        through = keep & visible & ~boxed  # shadowed by the stand-in box, lit through the exact solid's holes
        box_agree = float((lit == boxed)[keep].mean())
        print(f"{technique:>8} light {light} ({type(scene.lights[light]).__name__}): {agree:.4%} agreement on "
              f"{keep.sum()} px ({(~visible[keep]).sum()} in shadow, {on_csg.sum()} on CSG objects, "
              f"{(on_csg & ~visible).sum()} of them shadowed); light through the holes: {through.sum()} px, "
              f"{lit[through].mean():.4%} lit; against the stand-in boxes' shadows: {box_agree:.4%}")
        assert agree >= NEED
        assert (~visible[keep]).sum() > 300
        assert through.sum() > 40 and lit[through].mean() >= NEED  # the negative control
        if technique != "planar":  # planar shadows darken only the flat receivers
            assert (on_csg & ~visible).sum() > 100  # CSG objects receive (self-shadowing and the ball's shadow)
    if technique == "planar":
        assert np.all(frame.aov("visibility", light=1)[np.isin(ids, (1, 2))] == 1.0)


def agreement(frame, scene, technique, light):
    """(agreement, pixels compared) of one light's mask with the oracle, as in the test above."""
    visible, _, _, keep = Reference(scene, technique).lights[light]
    lit = frame.aov("visibility", light=light) > 0.5
    return float((lit == visible)[keep].mean()), int(keep.sum())


def test_exact_solid_is_computed_lazily_once_per_tree_and_follows_edits(renderer):
    scene = build_scene()
    cube, drilled = scene.objects[1], scene.objects[2]
    renderer.render(scene, camera(), cs.Recipe()).image()
    assert "_exact_mesh" not in cube.csg.__dict__  # the camera view alone never computes the Boolean
    recipe = cs.Recipe(shadows="volumes")
    frame = renderer.render(scene, camera(), recipe)
    solid = caster_mesh(cube)
    assert solid is not cube.mesh and solid.is_closed and "_exact_mesh" in cube.csg.__dict__
    assert abs(solid.volume - boolean_mesh(cube.csg).volume) < 1e-6 * solid.volume
    sg = renderer.scene_gpu(scene)
    assert sg.caster_mesh(1) is sg.caster_mesh(1) and sg.caster_mesh(3) is sg.meshes[3]

    # A transform edit moves the shadow without a new Boolean (the mesh is in the tree's coordinates).
    cube.transform = math3d.translate((-1.4, 1.25, 0.1))
    frame = renderer.render(scene, camera(), recipe)
    assert caster_mesh(cube) is solid
    agree, n = agreement(frame, scene, "volumes", 0)
    print(f"after moving the cube: {agree:.4%} on {n} px")
    assert agree >= NEED

    # A tree edit (a wider hole) is a new node: its own solid, and the shadow follows it.
    narrow = caster_mesh(drilled)
    drilled.csg = cs.csg.box((1.2, 0.5, 1.2)) - cs.csg.cylinder(1.0, 0.45, segments=32).transformed(math3d.rotate((1, 0, 0), 90))
    for technique in ("volumes", "map", "planar"):
        frame = renderer.render(scene, camera(), cs.Recipe(shadows=technique, shadow_map_size=MAP_SIZE))
        agree, n = agreement(frame, scene, technique, 1)
        print(f"{technique} after widening the hole: {agree:.4%} on {n} px")
        assert agree >= NEED
    assert caster_mesh(drilled) is not narrow and caster_mesh(drilled).volume < narrow.volume - 0.1


def test_shadow_maps_use_the_full_screen_lookup_when_csg_is_drawn(renderer):
    """CSG pixels are shaded by the "csg shade" pass, not the forward pass: the lookup must fill the masks."""
    scene = build_scene()
    frame = renderer.render(scene, camera(), cs.Recipe(shadows="map", shadow_map_size=MAP_SIZE))
    assert "shadow lookup 0" in frame.passes and "shadow lookup 1" in frame.passes
    assert frame.passes.index("csg shade") > frame.passes.index("shadow lookup 0")
    plain = cs.Scene()
    plain.add(cs.Mesh.plane((4, 4)))
    plain.add(cs.Mesh.box((1, 1, 1)), transform=math3d.translate((0, 0.8, 0)))
    plain.add_light(cs.DirectionalLight(direction=(0.3, -1, 0.2)))
    inline = renderer.render(plain, camera(), cs.Recipe(shadows="map", shadow_map_size=MAP_SIZE))
    assert "shadow lookup 0" in inline.steps and "shadow lookup 0" not in inline.passes  # inside the shading pass


@pytest.mark.parametrize("technique", TECHNIQUES)
def test_an_empty_csg_solid_casts_nothing(renderer, technique):
    scene = build_scene()
    scene.objects[2].csg = cs.csg.box(1.0) - cs.csg.box(1.5)  # nothing left
    assert caster_mesh(scene.objects[2]) is None
    frame = renderer.render(scene, camera(), cs.Recipe(shadows=technique, shadow_map_size=MAP_SIZE))
    assert not np.isin(frame.aov("object_id"), 2).any()
    for light in (0, 1):
        agree, n = agreement(frame, scene, technique, light)
        print(f"{technique} light {light}, the drilled box emptied: {agree:.4%} on {n} px")
        assert agree >= NEED


def test_occlusion_intervals_bake_the_exact_solid(renderer, tmp_path, monkeypatch):
    """The bake ray casts a CSG object's exact solid (light through its holes reaches the ground), keys its
    cache on it, and never bakes onto or draws the stand-in box: CSG pixels stay lit."""
    from chiaroscuro.bake import SunPath, bake_intervals
    from chiaroscuro.bake import intervals as bake_module

    monkeypatch.setenv("CHIAROSCURO_CACHE", str(tmp_path))
    scene = build_scene()
    scene.sun_path = SunPath(elevation=75.0, azimuth=200.0, light=0)
    with pytest.raises(InputError, match="is a CSG object, which casts occlusion-interval shadows but cannot receive"):
        bake_intervals(scene, 16, 8, receivers=["drilled box"])
    with pytest.raises(InputError, match="'ball' has no texture coordinates"):
        bake_intervals(scene, 16, 8)  # every receiver but the CSG objects, which are left out without asking
    bake = bake_intervals(scene, 128, 64, receivers=["ground"], progress=False)
    assert [o.object_index for o in bake.objects] == [0]
    frame = renderer.render(scene, camera(), cs.Recipe(shadows=("intervals", None), sun_time=0.5, sun_angular_size=0.01))
    assert np.allclose(scene.lights[0].direction, scene.sun_path.direction(0.5), atol=1e-12)
    ids = frame.aov("object_id")
    vis = frame.aov("visibility", light=0)
    assert np.all(vis[np.isin(ids, (1, 2))] == 1.0)
    visible, covered, points, normals, oracle_ids = visibility_raycast(scene, camera(), W, H, 0, exact_meshes(scene))
    boxed = lit_by_stand_ins(scene, points, normals, covered, 0)
    # Bands: silhouettes, 1 px around the shadow edges, and 10 cm: 1.5 of the bake's texels (6.25 cm) plus
    # the sun's half width (dt = 0.01 of a 180° arc: under 1.6 cm per metre of height).
    band = silhouettes(scene, oracle_ids) | boundary_band(visible, 1) | boundary_band(boxed, 1) | \
        texel_band(scene, points, normals, visible, covered, 0, 0.1, exact_meshes(scene))
    keep = covered & ~band & (oracle_ids == 0)
    through = keep & visible & ~boxed
    agree = float(((vis > 0.5) == visible)[keep].mean())
    print(f"intervals: {agree:.4%} agreement on {keep.sum()} ground px ({(~visible[keep]).sum()} in shadow); "
          f"light through the holes: {through.sum()} px, {(vis[through] > 0.5).mean():.4%} lit")
    assert agree >= NEED and (~visible[keep]).sum() > 300
    assert through.sum() > 40 and (vis[through] > 0.5).mean() >= NEED

    # The cache key sees the solid, not its stand-in box: a narrower hole has the same box, another key.
    key = bake_module.scene_key(scene, scene.sun_path, 128, 64, [0])
    scene.objects[2].csg = cs.csg.box((1.2, 0.5, 1.2)) - cs.csg.cylinder(1.0, 0.2, segments=32).transformed(
        math3d.rotate((1, 0, 0), 90))
    assert np.array_equal(scene.objects[2].mesh.bounds, build_scene().objects[2].mesh.bounds)
    assert bake_module.scene_key(scene, scene.sun_path, 128, 64, [0]) != key


def test_csg_shading_and_the_forward_pass_share_one_visibility_function():
    """light_visibility, the mask binding and the light-loop overrides live in render/shaders/visibility.wgsl only;
    CSG shades through the forward module itself (its vertex stage csg_forward.wgsl assembled after it), and
    the CSG depth passes and that vertex stage share one clip function (csg_clip.wgsl)."""
    import re

    from chiaroscuro.gpu.shaders import load_wgsl
    from chiaroscuro.render.shading import DEFAULT_SHADER
    from chiaroscuro.techniques.csg.stage import FORWARD_VERTEX

    csg_shading = DEFAULT_SHADER + (FORWARD_VERTEX,)
    for name in ("render/forward.wgsl", csg_shading, "techniques/shadows/shadow_map.wgsl"):
        source = load_wgsl(name)
        for declaration in (r"fn light_visibility\(", r"override SHADOWED_LIGHTS\b", r"override LIGHT_COUNT\b",
                            r"var visibility_masks\b", r"struct VertexIn\b"):
            assert len(re.findall(declaration, source)) == 1, (name, declaration)
    for name in ("techniques/csg/csg.wgsl", csg_shading):
        assert len(re.findall(r"fn csg_clip\(", load_wgsl(name))) == 1, name
    text = open(cs.__path__[0] + "/techniques/csg/csg.wgsl", encoding="utf-8").read()
    assert "@fragment\nfn fs_shade" not in text and "light_visibility" not in text and "struct AovOut" not in text


def test_a_solid_manifold3d_cannot_use_is_named():
    """manifold3d 3.x reports the bad solid by a status, 4.x raises ManifoldError: the same sentence on both."""
    assert (cs.csg.box(1e38) - cs.csg.sphere(1.0)).exact_mesh() is not None  # control: still within float32
    with pytest.raises(InputError, match=r"manifold3d cannot use primitive 'box' as a solid \(NonFiniteVertex\)"):
        (cs.csg.box(1e39) - cs.csg.sphere(1.0)).exact_mesh()


def test_cli_shadows_of_a_solid_manifold3d_cannot_use_give_the_sentence(tmp_path, capsys):
    """A .csg model beyond float32 with shadows: exit 2, one sentence, no traceback, no image.  Such a model
    is too big for a camera to frame, which is found first; the manifold3d sentence itself (reached when
    the camera is the user's) is checked by the test above and below."""
    from chiaroscuro.cli import main

    model = tmp_path / "huge.csg"
    model.write_text("difference() {\n  cube(size = 1e39, center = true);\n  sphere(r = 1);\n}\n")
    out = tmp_path / "huge.png"
    assert main(["render", str(model), "-o", str(out), "--size", "64x48", "-t", "shadow-map"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "more than a camera can frame" in err, err
    assert "Traceback" not in err and not out.exists()


def test_shadows_of_a_solid_manifold3d_cannot_use_give_the_sentence():
    """The same model through the library with a camera of the user's: the manifold3d sentence, naming the
    primitive and its place in the file."""
    from chiaroscuro.techniques.csg.openscad import parse_csg

    tree = parse_csg("difference() {\n  cube(size = 1e39, center = true);\n  sphere(r = 1);\n}\n", "huge.csg")
    scene = cs.Scene()
    scene.add(tree)
    scene.add(cs.Mesh.plane((4, 4)), transform=cs.math3d.translate((0, -2, 0)))
    scene.add_light(cs.DirectionalLight(direction=(0.3, -1, 0.2)))
    camera = cs.Camera.look_at((0, 1, 6), (0, 0, 0))
    with pytest.raises(InputError, match=r"manifold3d cannot use primitive 'cube' at huge.csg:2:3 as a solid \(NonFiniteVertex\)"):
        cs.Renderer(64, 48).render(scene, camera, cs.Recipe(shadows="map"))
