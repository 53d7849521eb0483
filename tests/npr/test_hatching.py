"""Pen-and-ink hatching (techniques/npr/hatching.py, tonal_art_map.py; TECHNIQUES.md §17).

Oracle: a flat white Lambertian patch facing the camera under one directional light at angle θ, no ambient,
reflects luminance L = cos θ (written out here, not read from the GPU), so the target darkness is t = 1 − cos θ;
the hatched image's mean darkness (1 − luminance, paper white, ink black) must be within 0.05 of t and increase
with t, in both stroke spaces.  The maps themselves: nested (a lighter tone's ink inside every darker tone's)
and mip-consistent (each level's mean darkness the tone's, strokes as wide in texels at every level).
Temporal and mip stability: a 2 % dolly changes the patch's mean tone by < 0.01; at 1×, 2×, 4× the distance
(the map read one and two levels coarser) it stays within 0.05 of t.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.cli import main
from chiaroscuro.techniques.npr.tonal_art_map import TARGETS, TONES, tonal_art_map

W = H = 128
FOV = 40.0
#: The patch: a 64 × 64 plane seen from above; at 0.25 map tiles per unit of length one tile is 4 × 4.
PATCH = 64.0
TILES = 0.25
LUMINANCE = np.array([0.2126, 0.7152, 0.0722])
TONE_TOL = 0.05


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def _patch_scene(cos_theta, tone=None, ambient=0.0, caster=False):
    theta = math.acos(cos_theta)
    scene = cs.Scene(background=(1.0, 1.0, 1.0), ambient=(ambient,) * 3)
    scene.add(cs.Mesh.plane((PATCH, PATCH), (1, 1), name="patch"),
              material=cs.Material(diffuse=(1.0, 1.0, 1.0), ambient=(1.0, 1.0, 1.0), tone=tone))
    if caster:
        scene.add(cs.Mesh.box((0.8, 0.8, 0.8), name="caster"), material=cs.Material(diffuse=(1.0, 1.0, 1.0)),
                  transform=cs.math3d.translate((0.6, 1.2, 0.0)))
    # Light travelling down at θ from the patch's normal (+y), tilted towards −x.
    scene.add_light(cs.DirectionalLight(direction=(-math.sin(theta), -math.cos(theta), 0.0), color=(1, 1, 1), intensity=1.0))
    return scene


def _camera(height=5.0):
    return cs.Camera.look_at((0.0, height, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0), fov_y=FOV, near=0.1, far=200.0)


def _darkness(frame):
    return 1.0 - frame.color[..., :3].astype(np.float64) @ LUMINANCE


def _recipe(space):
    return cs.Recipe(cs.Hatching(space=space, scale=TILES if space == "texture" else 1.0), color_format="rgba32float")


TARGET_TONES = np.linspace(0.04, 0.96, 9)


@pytest.mark.parametrize("space", ["texture", "screen"])
def test_mean_darkness_follows_the_target_tone(renderer, space):
    means = []
    for t in TARGET_TONES:
        frame = renderer.render(_patch_scene(1.0 - t), _camera(), _recipe(space))
        darkness = _darkness(frame)
        values = np.unique(np.round(darkness, 2))
        means.append(float(darkness.mean()))
        assert len(values) > 2 or t < 0.01  # really strokes, not a flat grey
    errors = np.array(means) - TARGET_TONES
    print(f"\n[hatching {space}] target → mean darkness: "
          + ", ".join(f"{t:.2f}→{m:.3f}" for t, m in zip(TARGET_TONES, means)) + f"; max |error| {np.abs(errors).max():.4f}")
    assert np.all(np.diff(means) > 0)
    assert np.abs(errors).max() < TONE_TOL


def test_the_maps_are_nested():
    tam = tonal_art_map()
    assert len(tam.levels[0]) == TONES
    for level, stack in enumerate(tam.levels):
        for k in range(TONES - 1):
            lighter, darker = stack[k], stack[k + 1]
            assert np.all(darker >= lighter), f"level {level}: tone {k + 2} lacks ink of tone {k + 1}"
            assert darker.mean() > lighter.mean()


def _run_lengths(ink):
    """Lengths of the runs of inked texels (coverage ≥ ½) down each column (repeating): a horizontal stroke's width."""
    runs = []
    for column in (ink >= 128).T:
        if column.all() or not column.any():
            continue
        start = int(np.argmin(column))  # begin at paper, so no run wraps
        rolled = np.roll(column, -start).astype(np.int8)
        edges = np.diff(np.concatenate([[0], rolled, [0]]))
        runs += list(np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1))
    return np.array(runs)


def test_the_maps_are_mip_consistent():
    tam = tonal_art_map()
    sizes = [stack.shape[1] for stack in tam.levels]
    assert sizes == [256 >> l for l in range(len(sizes))] and len(sizes) >= 4
    means = np.array([[float(t.mean()) / 255.0 for t in stack] for stack in tam.levels])
    print("\n[tonal art map] mean darkness per level (rows) and tone (columns):\n" + np.array2string(means, precision=3))
    spread = means.max(axis=0) - means.min(axis=0)
    assert spread.max() < 0.02
    np.testing.assert_allclose(means.mean(axis=0), TARGETS, atol=0.01)
    # Strokes keep their width in texels at every level (not a filtered copy of the finest level's):
    # the lightest tone's horizontal strokes are one texel wide in most columns of every level.
    for level, stack in enumerate(tam.levels):
        runs = _run_lengths(stack[0])
        assert np.median(runs) == 1, f"level {level}: stroke runs {np.bincount(runs)}"


@pytest.mark.parametrize("space", ["texture", "screen"])
def test_a_small_dolly_keeps_the_mean_tone(renderer, space):
    for t in (0.3, 0.6):
        tones = [float(_darkness(renderer.render(_patch_scene(1.0 - t), _camera(h), _recipe(space))).mean())
                 for h in (5.0, 5.0 * 1.02)]
        print(f"\n[hatching {space} dolly 2 %] t={t}: {tones[0]:.4f} → {tones[1]:.4f}")
        assert abs(tones[1] - tones[0]) < 0.01


def test_coarser_levels_keep_the_tone(renderer):
    """Texture space at 1×, 2×, 4× the distance: the map is read about one and two levels coarser."""
    t = 0.45
    tones = [float(_darkness(renderer.render(_patch_scene(1.0 - t), _camera(h), _recipe("texture"))).mean())
             for h in (5.0, 10.0, 20.0)]
    print(f"\n[hatching texture, distance ×1, ×2, ×4] t={t}: " + ", ".join(f"{m:.4f}" for m in tones))
    assert max(abs(m - t) for m in tones) < TONE_TOL
    assert max(tones) - min(tones) < 0.02


def _erode(mask, r):
    out = mask.copy()
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            out &= np.roll(np.roll(mask, dy, 0), dx, 1)
    return out


@pytest.mark.parametrize("shadows", ["map", "volumes"])
def test_shadows_darken_the_hatching(renderer, shadows):
    """The tone sees the shadowed colour: shadowed patch pixels hatch at 1 − ambient, lit ones at 1 − A − cos θ."""
    cos_theta, ambient = 0.6, 0.1
    scene = _patch_scene(cos_theta, cs.Hatching(scale=TILES), ambient=ambient, caster=True)
    frame = renderer.render(scene, _camera(), cs.Recipe(shadows=shadows, color_format="rgba32float"))
    darkness = _darkness(frame)
    patch = frame.aov("object_id") == 0
    visibility = frame.aov("visibility", light=0)
    shadowed = _erode(patch & (visibility < 0.5), 2)
    lit = _erode(patch & (visibility > 0.5), 2)
    in_shadow, in_light = float(darkness[shadowed].mean()), float(darkness[lit].mean())
    print(f"\n[hatching + {shadows}] {int(shadowed.sum())} shadowed px: {in_shadow:.3f} (target {1 - ambient:.3f}); "
          f"{int(lit.sum())} lit px: {in_light:.3f} (target {1 - ambient - cos_theta:.3f})")
    assert shadowed.sum() > 300 and lit.sum() > 3000
    assert abs(in_shadow - (1 - ambient)) < TONE_TOL
    assert abs(in_light - (1 - ambient - cos_theta)) < TONE_TOL


def test_a_materials_own_hatching_and_the_frame_wide_style(renderer):
    """Material(tone=Hatching()) hatches that object only; Recipe(Hatching()) hatches every object but keeps a
    material's own Hatching."""
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.1, 0.1, 0.1))
    own = cs.Hatching(scale=4.0, ink=(0.2, 0.0, 0.0), paper=(1.0, 1.0, 0.8))
    left = scene.add(cs.Mesh.plane((2, 2), (1, 1), name="hatched"), material=cs.Material(diffuse=(0.8, 0.8, 0.8), tone=own),
                     transform=cs.math3d.translate((-1.1, 0.0, 0.0)))
    scene.add(cs.Mesh.plane((2, 2), (1, 1), name="plain"), material=cs.Material(diffuse=(0.8, 0.8, 0.8)),
              transform=cs.math3d.translate((1.1, 0.0, 0.0)))
    assert left is not None
    scene.add_light(cs.DirectionalLight(direction=(-0.3, -1.0, 0.0), intensity=0.9))
    camera = cs.Camera.look_at((0.0, 5.0, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0), fov_y=FOV)
    plain_recipe = cs.Recipe(color_format="rgba32float")
    own_frame = renderer.render(scene, camera, plain_recipe)
    ids = own_frame.aov("object_id")
    bare = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.1, 0.1, 0.1))
    for obj in scene.objects:
        bare.add(obj.mesh, material=cs.Material(diffuse=(0.8, 0.8, 0.8)), transform=obj.transform)
    bare.add_light(scene.lights[0])
    shaded = renderer.render(bare, camera, plain_recipe).color[..., :3]
    color = own_frame.color[..., :3]
    hatched, plain = _erode(ids == 0, 1), _erode(ids == 1, 1)
    np.testing.assert_allclose(color[plain], shaded[plain], atol=1e-6)
    # The own Hatching's colours: mixes of its ink and paper only (red ink, yellowish paper).
    inked = color[hatched]
    assert np.all(inked[:, 2] <= 0.8 + 1e-3) and np.ptp(inked[:, 0]) > 0.3
    framewide = renderer.render(scene, camera, cs.Recipe(cs.Hatching(space="screen"), color_format="rgba32float"))
    np.testing.assert_allclose(framewide.color[..., :3][hatched], inked, atol=1e-6)
    assert np.abs(framewide.color[..., :3][plain] - shaded[plain]).max() > 0.3  # black-and-white strokes now
    assert "hatching" in framewide.steps


@pytest.mark.parametrize("kwargs, words", [
    ({"space": "paper"}, "space"),
    ({"scale": 0}, "scale"),
    ({"scale": "big"}, "scale"),
    ({"stroke_width": 20}, "stroke_width"),
    ({"stroke_length": 0.9}, "stroke_length"),
    ({"size": 100}, "power of two"),
    ({"seed": -1}, "seed"),
    ({"ink": "inky"}, "colour name"),
    ({"paper": (1, 1)}, "paper"),
])
def test_bad_hatching_inputs(kwargs, words):
    with pytest.raises(cs.InputError, match=words):
        cs.Hatching(**kwargs)


def test_texture_space_hatching_needs_uvs(renderer):
    scene = cs.Scene()
    scene.add(cs.Mesh.icosphere(2, 1.0, name="ball"), material=cs.Material(tone=cs.Hatching()))
    scene.add_light(cs.DirectionalLight(direction=(0, -1, -1)))
    with pytest.raises(cs.InputError, match="'ball' has no texture coordinates.*screen"):
        renderer.render(scene, cs.Camera.look_at((0, 0, 4), (0, 0, 0)), cs.Recipe())
    # Screen-space strokes need none.
    screen = cs.Scene()
    screen.add(cs.Mesh.icosphere(2, 1.0, name="ball"), material=cs.Material(tone=cs.Hatching(space="screen")))
    screen.add_light(cs.DirectionalLight(direction=(0, -1, -1)))
    frame = renderer.render(screen, cs.Camera.look_at((0, 0, 4), (0, 0, 0)), cs.Recipe())
    assert np.isfinite(frame.color).all()


def test_cli_hatching(tmp_path, capsys):
    out = tmp_path / "npr.png"
    assert main(["render", "npr", "-t", "hatching", "--size", "64x48", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "no texture coordinates" in err and "hatching-screen" in err and "Traceback" not in err
    assert not out.exists()
    assert main(["render", "hatching", "-t", "hatching", "-t", "hatching-screen", "--size", "64x48", "-o", str(out)]) == 2
    assert "Hatching" in capsys.readouterr().err and not out.exists()
    assert main(["render", "npr", "-t", "hatching-screen", "-t", "contours", "--size", "64x48", "-o", str(out)]) == 0
    assert out.exists()


def test_the_gallery_check_passes_hatching_and_fails_shading_or_wrong_tones():
    """The cards' check (reference/checks.py HATCHING): met by the hatching card's frame; not by the plain shaded
    frame (right tones, but no strokes) nor by hatching with ink and paper swapped (strokes, wrong tones)."""
    from chiaroscuro.reference import checks
    from chiaroscuro.render import recipe_from_techniques

    scene = cs.demo_scene("hatching")
    renderer = cs.Renderer(160, 120)
    hatched = renderer.render(scene, scene.camera, recipe_from_techniques(["shadow-map", "hatching", "contours"]))
    measure = checks.HATCHING.measure(hatched, scene)
    print(f"\n[hatching card check] {measure.sentence}")
    assert measure.ok
    plain = renderer.render(scene, scene.camera, recipe_from_techniques(["shadow-map"]))
    assert not checks.HATCHING.measure(plain, scene).ok
    swapped = renderer.render(scene, scene.camera, cs.Recipe(cs.Hatching(ink=(1, 1, 1), paper=(0, 0, 0)), shadows="map"))
    assert not checks.HATCHING.measure(swapped, scene).ok


@pytest.mark.parametrize("cos_theta, band", [(0.2, 0.0), (0.45, 0.5), (0.6, 0.5), (0.9, 1.0)])
def test_hatching_over_toon_bands(renderer, cos_theta, band):
    """Toon × hatching: the tone hatches the toon band, q(N·L) = min(⌊N·L·3⌋, 2)/2 (TECHNIQUES.md §17), not N·L:
    two angles in one band hatch alike, like a comic's flat screen tones."""
    recipe = cs.Recipe(cs.Hatching(scale=TILES), shading="toon", color_format="rgba32float")
    frame = renderer.render(_patch_scene(cos_theta), _camera(), recipe)
    mean = float(_darkness(frame).mean())
    print(f"\n[hatching over toon] N·L {cos_theta}: band {band}, mean darkness {mean:.3f} (target {1 - band:.3f})")
    assert abs(mean - (1.0 - band)) < TONE_TOL
