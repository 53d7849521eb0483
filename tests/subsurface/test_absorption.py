"""Depth-map absorption (TECHNIQUES.md §6b) against the physics: the analytic chord of a sphere, embree ray casts
of the path from each shaded point back to where the light enters (chiaroscuro.reference.subsurface), and
numpy's exp(−σ·d) per channel with that thickness.

The scenes are black but for the light that comes through the solids (no ambient, no diffuse or specular
term), so a pixel's linear colour is Σ_i radiance_i · color · exp(−σ·thickness_i): with one light of unit
radiance and colour 1, −ln(colour)/σ is the GPU's thickness.  The shaded points are the frame's own world
position AOV, so the oracle measures at the very points the GPU shaded.
"""

from __future__ import annotations

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro import math3d
from chiaroscuro.reference import subsurface as ref
from chiaroscuro.reference.raycast import silhouette_band
from chiaroscuro.reference.shading import light_sample

W, H = 128, 112
SIGMA = (0.5, 1.3, 3.0)
BLACK = dict(diffuse=(0.0, 0.0, 0.0), specular=(0.0, 0.0, 0.0))


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def absorbing(**kw):
    return cs.Material(**BLACK, subsurface=cs.Absorption(**{"sigma": SIGMA, "color": (1.0, 1.0, 1.0), "lut_size": 1024, **kw}))


def float_frame(renderer, scene, *options, **fields):
    return renderer.render(scene, scene.camera, cs.Recipe(*options, color_format="rgba32float", **fields))


def gpu_thickness(color, channel=0):
    return -np.log(np.clip(color[..., channel], 1e-30, None)) / SIGMA[channel]


# --------------------------------------------------------------------------- the analytic sphere
def sphere_scene():
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.0, 0.0, 0.0))
    scene.add(cs.Mesh.icosphere(5, 1.0, name="sphere"), material=absorbing(map_size=1024))
    # The light travels towards +z; the camera at +z looks at the side where it leaves the sphere.
    scene.add_light(cs.DirectionalLight(direction=(0.0, 0.0, 1.0), color=(1.0, 1.0, 1.0), intensity=1.0))
    scene.camera = cs.Camera.look_at(eye=(0.0, 0.0, 6.0), target=(0.0, 0.0, 0.0), fov_y=24.0, near=0.5, far=20.0)
    return scene


def test_sphere_chord_within_one_percent(renderer):
    """s = 2√(R² − b²) for the far-side points whose light ray passes b < 0.9 R from the centre (1024² map)."""
    scene = sphere_scene()
    frame = float_frame(renderer, scene)
    p = frame.aov("position")
    covered = np.isfinite(p[..., 0])
    b = np.linalg.norm(np.nan_to_num(p[..., :2]), axis=-1)
    keep = covered & (b < 0.9) & (np.nan_to_num(p[..., 2]) > 0)
    assert keep.sum() > 3000
    s = gpu_thickness(frame.color[..., :3])[keep]
    exact = ref.sphere_thickness(1.0, b[keep])
    rel = np.abs(s - exact) / exact
    assert rel.max() < 0.01, f"max relative chord error {rel.max():.4f}"


# --------------------------------------------------------------------------- embree, each light kind
def solids_scene(light):
    """A tilted box, a sphere and a torus (concave: some rays leave and re-enter it) seen from the side the
    light leaves them, on an open ground that does not absorb (it has no Absorption and no inside)."""
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.0, 0.0, 0.0))
    scene.add(cs.Mesh.box((1.0, 1.4, 0.8), name="box"), material=absorbing(),
              transform=math3d.compose(math3d.translate((-1.3, 0.2, 0.0)), math3d.rotate((0.3, 1.0, 0.2), 35)))
    scene.add(cs.Mesh.icosphere(4, 0.7, name="sphere"), material=absorbing(), transform=math3d.translate((0.2, 0.0, 0.3)))
    scene.add(cs.Mesh.torus(0.55, 0.22, 64, 24, name="torus"), material=absorbing(),
              transform=math3d.compose(math3d.translate((1.5, 0.1, -0.2)), math3d.rotate((1.0, 0.2, 0.0), 60)))
    scene.add_light(light)
    scene.camera = cs.Camera.look_at(eye=(0.4, 1.2, 6.0), target=(0.1, 0.0, 0.0), fov_y=40.0, near=0.5, far=30.0)
    return scene


LIGHTS = {
    "directional": cs.DirectionalLight(direction=(0.25, -0.3, 1.0), color=(1.0, 1.0, 1.0), intensity=1.0),
    "spot": cs.SpotLight(position=(0.3, 1.5, -5.0), direction=(-0.05, -0.3, 1.0), color=(1.0, 1.0, 1.0),
                         intensity=1.0, inner_angle=40.0, outer_angle=45.0),
    "point": cs.PointLight(position=(0.0, 1.0, -3.5), color=(1.0, 1.0, 1.0), intensity=1.0),
}


@pytest.fixture(scope="module", params=sorted(LIGHTS))
def lit_solids(request, renderer):
    scene = solids_scene(LIGHTS[request.param])
    frame = float_frame(renderer, scene)
    p = frame.aov("position")
    ids = frame.aov("object_id")
    keep = (ids >= 0) & ~silhouette_band(ids, 1)
    points = p[keep].astype(np.float64)
    return request.param, scene, frame, keep, points


def _radiance(light, points):
    return light_sample(light, points)[1]


def test_thickness_vs_embree_p99_within_two_texels(lit_solids):
    kind, scene, frame, keep, points = lit_solids
    light = scene.lights[0]
    radiance = _radiance(light, points)[:, 0]
    lit = radiance > 1e-3  # inside the spot's cone
    d = ref.entry_distance(ref.absorbing_items(scene, range(3)), points, light)
    gpu = -np.log(np.clip(frame.color[..., 0][keep] / np.maximum(radiance, 1e-30), 1e-30, None)) / SIGMA[0]
    through = lit & (d > 0.05)  # points the light reaches through a solid
    assert through.sum() > 1000, f"{kind}: only {through.sum()} back-lit pixels"
    err = np.abs(gpu - d)[lit] / ref.map_texel(scene, light, points, cs.Absorption().map_size)[lit]
    p99 = float(np.percentile(err, 99))
    assert p99 <= 2.0, f"{kind}: p99 thickness error {p99:.2f} light-map texels"


def test_absorbed_colour_per_channel_vs_numpy(lit_solids):
    """The colour, every channel: numpy's Σ radiance · color · exp(−σ·d) with the embree thickness d."""
    kind, scene, frame, keep, points = lit_solids
    choices = {i: (scene.objects[i].material.subsurface, frame.aov("object_id")[keep] == i) for i in range(3)}
    expected = ref.transmitted_light(scene, points, choices)
    gpu = frame.color[..., :3][keep]
    light = scene.lights[0]
    # Where the thickness is within 2 texels (above), exp(−σd) is within σ·2 texels·T of it.
    slack = 2.0 * ref.map_texel(scene, light, points, cs.Absorption().map_size)[:, None] * np.asarray(SIGMA) * expected
    bad = np.abs(gpu - expected) > slack + 2e-3
    assert bad.mean() < 0.01, f"{kind}: {100 * bad.mean():.2f} % of pixel channels off numpy's exp(−σd)"


# --------------------------------------------------------------------------- with shadows, on one frame
def shadowed_scene(absorb: bool):
    """Coloured solids over an open ground, lit from behind (directional) and by a point light in front: the
    shadows darken the surface lighting; the light through the solids is added outside them."""
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.05, 0.05, 0.05))
    scene.add(cs.Mesh.plane((8, 8), (1, 1), name="ground"), material=cs.Material(diffuse=(0.6, 0.6, 0.6)),
              transform=math3d.translate((0.0, -0.75, 0.0)))
    extra = {"subsurface": cs.Absorption(sigma=SIGMA, color=(1.0, 0.8, 0.6), lut_size=1024)} if absorb else {}
    scene.add(cs.Mesh.icosphere(4, 0.7, name="sphere"), material=cs.Material(diffuse=(0.5, 0.3, 0.2), **extra))
    scene.add(cs.Mesh.box((0.8, 1.2, 0.8), name="box"), material=cs.Material(diffuse=(0.2, 0.4, 0.5), **extra),
              transform=math3d.compose(math3d.translate((1.4, -0.15, -0.6)), math3d.rotate((0, 1, 0), 30)))
    scene.add_light(cs.DirectionalLight(direction=(0.3, -0.6, 1.0), color=(1.0, 0.9, 0.8), intensity=1.0))
    scene.add_light(cs.PointLight(position=(-1.5, 2.5, 3.0), color=(0.8, 0.9, 1.0), intensity=1.0))
    scene.camera = cs.Camera.look_at(eye=(0.3, 1.4, 5.0), target=(0.3, -0.2, 0.0), fov_y=45.0, near=0.5, far=30.0)
    return scene


@pytest.mark.parametrize("shadows", ["map", "volumes"])
def test_with_shadows_on_the_same_frame(renderer, shadows):
    """Shadows and absorption in one frame: the shadows are what they are without absorption, and the light
    through the solids is what it is without shadows (the composition adds it outside vis_i) — and that term is
    numpy's Σ radiance · color · exp(−σd) with the embree thickness."""
    both = float_frame(renderer, shadowed_scene(True), shadows=shadows)
    shadowed = float_frame(renderer, shadowed_scene(False), shadows=shadows)
    absorbed = float_frame(renderer, shadowed_scene(True))
    plain = float_frame(renderer, shadowed_scene(False))
    for i in range(2):
        np.testing.assert_array_equal(both.aov("visibility", light=i), shadowed.aov("visibility", light=i))
    transmitted = absorbed.color[..., :3] - plain.color[..., :3]
    # 1e-4: with absorption the absorbers' shadow maps are looked up by a pass of their own (ctx.masked_objects),
    # without it inside the shading pass — the same PCF of the same points up to the float rounding of the
    # positions that pass rebuilds from the depth (measured: 8 channels of 43,008 off by 2.3e-5 at shadow edges).
    np.testing.assert_allclose(both.color[..., :3] - shadowed.color[..., :3], transmitted, atol=1e-4 if shadows == "map" else 2e-5)
    scene = shadowed_scene(True)
    ids = absorbed.aov("object_id")
    keep = (ids >= 1) & ~silhouette_band(ids, 1)
    points = absorbed.aov("position")[keep].astype(np.float64)
    # Left out: where a light grazes the surface, the light's silhouette of the solid, where the depth along
    # the map changes faster than 6 texels per texel and a texel's offset is a large thickness (TECHNIQUES §6b).
    grazing = ref.grazed(scene.lights, points, absorbed.aov("normal")[keep], 0.16)
    points, ids_kept = points[~grazing], ids[keep][~grazing]
    keep[keep] = ~grazing
    choices = {i: (scene.objects[i].material.subsurface, ids_kept == i) for i in (1, 2)}
    expected = ref.transmitted_light(scene, points, choices)
    assert transmitted[keep].max() > 0.3  # the solids do glow
    slack = 2.0 * 0.01 * np.asarray(SIGMA) * expected  # 2 texels of ≤ 0.01 world units
    bad = np.abs(transmitted[keep] - expected) > slack + 2e-3
    assert bad.mean() < 0.01, f"{100 * bad.mean():.2f} % of pixel channels off numpy"


def test_own_maps_beside_the_shadow_maps(renderer):
    """The absorption maps are the shadow-map pass's, at their own size and without bias, beside the shadow
    technique's maps of another size; both are reused while the scene stays still."""
    scene = shadowed_scene(True)
    recipe = cs.Recipe(shadows="map", shadow_map_size=2048)
    frame = renderer.render(scene, scene.camera, recipe)
    assert frame.aov("shadow_map0").shape == (2048, 2048) and frame.aov("shadow_map1").shape == (6, 2048, 2048)
    assert frame.aov("absorption_map0").shape == (1024, 1024) and frame.aov("absorption_map1").shape == (6, 1024, 1024)
    assert {"absorption map 0", "absorption map 1 +x", "shadow map 0", "shadow map 1 -z"} <= set(frame.steps)
    # The absorption maps hold the solids only, the ground (no Absorption) is not in them, and the directional
    # light's view is fitted to the solids rather than to the 8-unit ground: they cover much of its map.
    assert (frame.aov("absorption_map0") > 0).mean() < (frame.aov("shadow_map0") > 0).mean()
    assert (frame.aov("absorption_map0") > 0).mean() > 0.25
    again = renderer.render(scene, scene.camera, recipe)
    assert not [s for s in again.steps if s.startswith(("absorption map", "shadow map"))]
    scene.objects[1].transform = math3d.translate((0.0, 0.1, 0.0))
    moved = renderer.render(scene, scene.camera, recipe)
    assert {"absorption map 0", "shadow map 0"} <= set(moved.steps)


# --------------------------------------------------------------------------- frame-wide
def test_frame_wide_closed_meshes_only_and_own_choice_kept(renderer):
    """Recipe(cs.Absorption(...)): the closed solids without a subsurface of their own transmit with its σ and
    (color None) their own diffuse colour; the open ground is unchanged; a material's own Absorption keeps its own."""
    scene = shadowed_scene(False)
    own = cs.Absorption(sigma=(4.0, 4.0, 4.0), color=(0.0, 1.0, 0.0), lut_size=1024)
    scene.objects[2].material = cs.Material(diffuse=(0.2, 0.4, 0.5), subsurface=own)
    style = cs.Absorption(sigma=SIGMA, lut_size=1024)
    wide = float_frame(renderer, scene, style)
    ids = wide.aov("object_id")
    base = float_frame(renderer, shadowed_scene(False))
    transmitted = wide.color[..., :3] - base.color[..., :3]
    ground = (ids == 0) & ~silhouette_band(ids, 1)
    assert np.abs(transmitted[ground]).max() < 1e-6
    keep = (ids >= 1) & ~silhouette_band(ids, 1)
    points = wide.aov("position")[keep].astype(np.float64)
    choices = {1: (style, ids[keep] == 1), 2: (own, ids[keep] == 2)}
    expected = ref.transmitted_light(scene, points, choices)
    bad = np.abs(transmitted[keep] - expected) > 2.0 * 0.01 * np.asarray(SIGMA).max() * expected + 2e-3
    assert bad.mean() < 0.01
    assert np.abs(transmitted[ids == 2][:, [0, 2]]).max() < 1e-6  # the box's own colour: green only


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kw, words", [
    ({"sigma": -1.0}, "sigma"), ({"sigma": (1.0, 2.0)}, "sigma"), ({"sigma": "fog"}, "sigma"),
    ({"sigma": (1.0, float("nan"), 1.0)}, "sigma"), ({"color": (1.0, -1.0, 0.0)}, "color"),
    ({"map_size": 8}, "map_size"), ({"map_size": 512.5}, "map_size"), ({"map_size": True}, "map_size"),
    ({"lut_size": 4}, "lut_size"), ({"lut_size": 10_000}, "lut_size"),
    ({"max_distance": 0.0}, "max_distance"), ({"max_distance": float("inf")}, "max_distance"),
    ({"max_distance": "far"}, "max_distance"),
])
def test_bad_options_one_sentence(kw, words):
    with pytest.raises(cs.InputError) as e:
        cs.Absorption(**kw)
    message = str(e.value)
    assert words in message and "\n" not in message


def test_open_mesh_with_own_absorption_refused():
    scene = cs.Scene()
    with pytest.raises(cs.InputError, match="open mesh.*no inside"):
        scene.add(cs.Mesh.plane((2, 2), (1, 1), name="sheet"), material=cs.Material(subsurface=cs.Absorption()))


def test_frame_wide_errors(renderer):
    scene = cs.Scene()
    scene.add(cs.Mesh.plane((2, 2), (1, 1), name="sheet"))
    scene.add_light(cs.DirectionalLight())
    camera = cs.Camera.look_at(eye=(0, 3, 3), target=(0, 0, 0))
    with pytest.raises(cs.InputError, match="no object of this scene.*closed mesh"):
        renderer.render(scene, camera, cs.Recipe(cs.Absorption()))
    with pytest.raises(cs.InputError, match="unlit shading"):
        renderer.render(shadowed_scene(False), camera, cs.Recipe(cs.Absorption(), shading="unlit"))


@pytest.mark.parametrize("argv", [["npr", "-t", "absorption", "-t", "unlit"]])
def test_cli_bad_combination_exit_2(argv, capsys, tmp_path):
    from chiaroscuro.cli import main

    out_file = tmp_path / "out.png"
    rc = main(["render", *argv, "--size", "64x48", "-o", str(out_file)])
    out, err = capsys.readouterr()
    assert rc == 2 and out == "" and not out_file.exists()
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("chiaroscuro: ") and "unlit" in lines[0], err


def test_cli_open_mesh_file_exit_2(capsys, tmp_path):
    from chiaroscuro.cli import main

    sheet = tmp_path / "sheet.obj"
    sheet.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    out_file = tmp_path / "out.png"
    rc = main(["render", str(sheet), "-t", "absorption", "--no-ground", "--size", "64x48", "-o", str(out_file)])
    out, err = capsys.readouterr()
    assert rc == 2 and out == "" and not out_file.exists()
    assert len(err.splitlines()) == 1 and "closed mesh" in err, err


def test_frame_wide_passes_csg_objects_by(renderer):
    """A CSG object is drawn by its primitives (closed meshes each): frame-wide absorption is for the scene's
    closed meshes, so the CSG solid's pixels are what they are without it, while the sphere beside it glows."""
    def scene_with_csg():
        scene = shadowed_scene(False)
        scene.add(cs.csg.box((0.9, 0.9, 0.9)) - cs.csg.sphere(0.55, 24), material=cs.Material(diffuse=(0.4, 0.4, 0.4)),
                  transform=math3d.translate((-1.5, -0.3, 0.2)), name="csg")
        return scene

    style = cs.Absorption(sigma=SIGMA, lut_size=1024)
    wide = float_frame(renderer, scene_with_csg(), style)
    base = float_frame(renderer, scene_with_csg())
    ids = wide.aov("object_id")
    change = np.abs(wide.color[..., :3] - base.color[..., :3]).max(-1)
    assert (ids == 3).sum() > 200
    assert change[(ids == 3) & ~silhouette_band(ids, 1)].max() < 1e-6
    assert change[ids == 1].max() > 0.05


def test_map_debug_view_near_white_nothing_blue(renderer):
    """The absorption_map{i} debug view (the shadow maps' view): reversed-Z depth, so the texel nearest the light
    is white and the texels where nothing was drawn (depth 0) dark blue."""
    from chiaroscuro.techniques.subsurface.absorption import PART

    scene = shadowed_scene(True)
    frame = renderer.render(scene, scene.camera, cs.Recipe())
    depth = frame.aov("absorption_map0")
    view = PART["debug_views"]["absorption_map0"](frame)
    nothing = depth == 0.0
    assert nothing.any() and np.allclose(view[nothing], (0.05, 0.05, 0.2))
    nearest = np.unravel_index(np.argmax(depth), depth.shape)
    assert np.allclose(view[nearest], 1.0)


@pytest.mark.parametrize("light", ["directional", "spot"])
def test_an_opaque_wall_between_the_light_and_the_solid_blocks_the_transmitted_light(light):
    """Review finding: the absorbers' own maps do not see an opaque object in front of them, so a candle behind a
    wall glowed as if the wall were not there (T = 1 on its lit side).  The same views drawn with every caster
    block it: the sphere gets nothing through the wall, and without the wall it glows."""
    from chiaroscuro import math3d

    def scene(wall: bool):
        s = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
        s.add(cs.Mesh.icosphere(3, 1.0), material=cs.Material(diffuse=(0, 0, 0), specular=(0, 0, 0),
                                                              subsurface=cs.Absorption(sigma=(0.5, 1.3, 3.0), color=(1, 1, 1), map_size=256)))
        if wall:
            s.add(cs.Mesh.box((6, 6, 0.2)), material=cs.Material(diffuse=(0.5, 0.5, 0.5)), transform=math3d.translate((0, 0, -3)))
        if light == "directional":
            s.add_light(cs.DirectionalLight(direction=(0.0, 0.0, 1.0)))
        else:
            s.add_light(cs.SpotLight(position=(0, 0, -6), direction=(0, 0, 1), outer_angle=30.0, inner_angle=25.0))
        s.camera = cs.Camera.look_at(eye=(4.5, 0, -1.0), target=(0, 0, 0), fov_y=35, near=0.5, far=20)
        return s

    r = cs.Renderer(64, 64)
    seen = {}
    for wall in (False, True):
        s = scene(wall)
        c = r.render(s, s.camera, cs.Recipe(color_format="rgba32float")).color[24:40, 24:40, :3]
        seen[wall] = float(c.mean())
    assert seen[False] > 0.1, seen
    assert seen[True] < 1e-6, seen


def test_a_turning_object_keeps_its_table():
    """Review finding: the default table length was the world bounding box's diagonal, which changes as the object
    turns, so a turning absorber made a new table, uniform and bind group every frame (10 misses in 10 frames)."""
    from chiaroscuro.techniques.subsurface.absorption import object_extent

    s = cs.Scene()
    o = s.add(cs.Mesh.box((1, 0.3, 0.6)), material=cs.Material(subsurface=cs.Absorption(map_size=64)))
    lengths = set()
    for k in range(10):
        o.transform = math3d.rotate((0, 1, 0), 7 * k) @ math3d.scale(2.0)
        lengths.add(object_extent(o))
    assert len(lengths) == 1 and lengths.pop() == pytest.approx(2.0 * float(np.linalg.norm((1, 0.3, 0.6))), rel=1e-5)


def test_a_map_larger_than_the_device_allows_names_absorptions_option(monkeypatch):
    """Review finding: the size check shared with the shadow maps told the user to change Recipe(shadow_map_size)
    when it was Absorption.map_size that was too big."""
    r = cs.Renderer(32, 32)
    s = cs.Scene()
    s.add(cs.Mesh.icosphere(2, 1.0), material=cs.Material(subsurface=cs.Absorption(map_size=2048)))
    s.add_light(cs.DirectionalLight(direction=(0, 0, 1)))
    monkeypatch.setitem(r.gpu.limits, "max-texture-dimension-2d", 1024)
    with pytest.raises(cs.InputError, match=r"Absorption.map_size 2048 exceeds this device's largest texture \(1024"):
        r.render(s, cs.Camera.look_at(eye=(0, 0, -4), target=(0, 0, 0)))

