"""Wrap lighting as a material's own BRDF and as a frame-wide style (stage "wrap", `-t wrap`, `-t tinted-wrap`),
and its refusals: which BRDF each material is drawn with, checked against numpy (reference/subsurface.py,
reference/shading.py) at analytic hit points of planes facing an orthographic camera."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.cli import main
from chiaroscuro.reference import subsurface as ss

N = 32
FLOAT = cs.Recipe(color_format="rgba32float")
#: Light 100° from the planes' normal (N·L = cos 100° ≈ −0.17): Lambert and Blinn-Phong give 0, wrap w ≥ 0.2 light.
N_DOT_L = float(np.cos(np.radians(100.0)))
KD = (0.8, 0.7, 0.6)


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(2 * N, N)


def _two_planes(left, right):
    """Two planes facing +z (left, right), lit at N·L = cos 100°, seen head on: their centre pixels' colours."""
    scene = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    scene.add_light(cs.DirectionalLight(direction=(-np.sin(np.radians(100.0)), 0.0, -N_DOT_L), intensity=1.0))
    facing = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], np.float64)  # +y normal → +z
    for x, material in ((-1.0, left), (1.0, right)):
        placed = facing.copy()
        placed[0, 3] = x
        scene.add(cs.Mesh.plane((1.8, 1.8)), material=material, transform=placed)
    cam = cs.Camera.look_at((0, 0, 3), (0, 0, 0), (0, 1, 0), near=0.1, far=10.0, orthographic=True, ortho_height=2.0)
    return scene, cam


def _centres(renderer, scene, cam, recipe):
    color = renderer.render(scene, cam, recipe).color[..., :3].astype(np.float64)
    return color[N // 2, N // 2], color[N // 2, N + N // 2]


def _wrapped(wrap):
    d = ss.wrap_diffuse(N_DOT_L, wrap.wrap, wrap.normalised)
    return np.asarray(KD) * d + ss.wrap_scatter(d, wrap.scatter_width) * np.asarray(wrap.scatter_color)


def _material(brdf=None):
    return cs.Material(diffuse=KD, specular=(0.5, 0.5, 0.5), ambient=(0, 0, 0), brdf=brdf)


def test_material_own_wrap_and_default_brdf(renderer):
    own = cs.Wrap(wrap=0.5, scatter_color=(0.2, 0.0, 0.0))
    scene, cam = _two_planes(_material(own), _material())
    left, right = _centres(renderer, scene, cam, FLOAT)
    np.testing.assert_allclose(left, _wrapped(own), atol=1e-5)
    np.testing.assert_array_equal(right, 0.0)  # Blinn-Phong past the terminator


def test_frame_wide_wrap_keeps_a_material_own_wrap(renderer):
    own, style = cs.Wrap(wrap=0.5), cs.Wrap(wrap=0.25, scatter_color=(0.15, 0.0, 0.0))
    scene, cam = _two_planes(_material(own), _material())
    left, right = _centres(renderer, scene, cam, FLOAT.with_(style))
    np.testing.assert_allclose(left, _wrapped(own), atol=1e-5)
    np.testing.assert_allclose(right, _wrapped(style), atol=1e-5)
    assert np.all(right > 0.0)


def test_frame_wide_wrap_replaces_toon_as_the_toon_style_does(renderer):
    style = cs.Wrap(wrap=0.3)
    scene, cam = _two_planes(_material(cs.Toon(bands=4)), _material(cs.Lafortune.preset("clay")))
    left, right = _centres(renderer, scene, cam, FLOAT.with_(style))
    np.testing.assert_allclose(left, _wrapped(style), atol=1e-5)
    np.testing.assert_allclose(right, _wrapped(style), atol=1e-5)


def test_cli_names():
    from chiaroscuro.render import registry

    cli = registry.cli_names()
    assert cli["wrap"][1] == {"options": (cs.Wrap(),)}
    assert cli["tinted-wrap"][1] == {"options": (cs.Wrap(scatter_color=(0.15, 0.0, 0.0)),)}


@pytest.mark.parametrize("kwargs, words", [
    ({"wrap": -0.1}, "Wrap.wrap must be a number from 0"),
    ({"wrap": 1.5}, "Wrap.wrap must be a number from 0"),
    ({"wrap": float("nan")}, "Wrap.wrap must be a number from 0"),
    ({"wrap": "wide"}, "Wrap.wrap must be a number from 0"),
    ({"wrap": True}, "Wrap.wrap must be a number from 0"),
    ({"scatter_width": 0.0}, "Wrap.scatter_width must be a number above 0"),
    ({"scatter_width": 1.2}, "Wrap.scatter_width must be a number above 0"),
    ({"scatter_width": None}, "Wrap.scatter_width must be a number above 0"),
    ({"scatter_color": (-0.1, 0.0, 0.0)}, "Wrap.scatter_color must be three non-negative numbers"),
    ({"scatter_color": (0.1, 0.0)}, "Wrap.scatter_color must be three non-negative numbers"),
    ({"normalised": "yes"}, "Wrap.normalised must be True"),
])
def test_bad_wrap_is_refused_in_one_sentence(kwargs, words):
    with pytest.raises(cs.InputError) as caught:
        cs.Wrap(**kwargs)
    message = str(caught.value)
    assert words in message and "\n" not in message


def test_frame_wide_wrap_with_toon_or_unlit_shading_is_refused(renderer):
    scene, cam = _two_planes(_material(), _material())
    for shading in ("toon", "unlit"):
        with pytest.raises(cs.InputError, match="frame-wide wrap lighting replaces the BRDF"):
            renderer.render(scene, cam, cs.Recipe(cs.Wrap(), shading=shading))


def test_two_frame_wide_wraps_are_refused():
    with pytest.raises(cs.InputError, match="two Wrap objects"):
        cs.Recipe(cs.Wrap(), cs.Wrap(wrap=0.4))


@pytest.mark.parametrize("argv_tail", [["-t", "wrap", "-t", "tinted-wrap"], ["-t", "wrap", "-t", "toon"]])
def test_cli_refuses_conflicting_styles(tmp_path, argv_tail):
    out = tmp_path / "x.png"
    proc = subprocess.run([sys.executable, "-m", "chiaroscuro.cli", "render", "npr", *argv_tail, "--size", "32x24",
                           "-o", str(out)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("chiaroscuro: ") and "Traceback" not in proc.stderr
    assert not out.exists() and proc.stdout == ""


def test_cli_renders_tinted_wrap(tmp_path):
    out = tmp_path / "t.png"
    assert main(["render", "npr", "-t", "tinted-wrap", "--size", "32x24", "-o", str(out)]) in (0, None)
    assert out.exists()


def test_card_check_tells_wrap_from_blinn_phong():
    """The cards' check (reference/checks.py WRAP) passes a wrapped frame and fails it against Blinn-Phong's
    oracle, and fails a Blinn-Phong frame read as wrapped: it sees the light past the terminator."""
    from chiaroscuro.reference import checks

    scene = cs.Scene(background=(0.02, 0.02, 0.03), ambient=(0.03, 0.03, 0.03))
    scene.add(cs.Mesh.icosphere(4, 1.0), material=cs.Material(diffuse=(0.9, 0.85, 0.6), specular=(0.3, 0.3, 0.3)))
    scene.add_light(cs.DirectionalLight(direction=(1.0, -0.2, 0.2), intensity=1.0))
    cam = cs.Camera.look_at((0, 0.3, 3.5), (0, 0, 0), fov_y=45.0)
    renderer = cs.Renderer(96, 72)
    wrapped = renderer.render(scene, cam, cs.Recipe(cs.Wrap(wrap=0.5, scatter_color=(0.15, 0.0, 0.0))))
    plain = renderer.render(scene, cam, cs.Recipe())
    assert checks.WRAP.measure(wrapped, scene).ok
    assert not checks.BLINN_PHONG.measure(wrapped, scene).ok
    assert checks.WRAP.measure(plain, scene).ok  # no Wrap in the recipe: Blinn-Phong's oracle
    plain.recipe = wrapped.recipe  # measured as if it were the wrapped frame
    assert not checks.WRAP.measure(plain, scene).ok


def test_environment_light_through_phong_environment():
    """A white furnace (L ≡ 1, no lights): the wrap BRDF's environment term is phong_environment's, albedo + ks —
    the same furnace value as Blinn-Phong's (the wrap changes only the response to the lights)."""
    from chiaroscuro.techniques.environment.cubemap import Environment

    albedo, ks = np.array([0.6, 0.5, 0.4]), 0.25
    scene = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    scene.environment = Environment.constant((1.0, 1.0, 1.0), 16)
    scene.add(cs.Mesh.icosphere(3, 1.0), material=cs.Material(brdf=cs.Wrap(wrap=0.5, scatter_color=(0.15, 0, 0)),
                                                              diffuse=tuple(albedo), specular=(ks, ks, ks), shininess=64,
                                                              environment_lighting=1.0))
    frame = cs.Renderer(48, 48).render(scene, cs.Camera.look_at((0, 0, 4), (0, 0, 0), fov_y=40.0), FLOAT)
    seen = frame.aov("object_id") >= 0
    assert seen.sum() > 300
    assert np.max(np.abs(frame.color[..., :3][seen] / (albedo + ks) - 1)) < 0.01


def test_bench_figure_times_the_three_cards():
    """The bench figure runs the three cards' recipes interleaved (tiny here; the timing itself is the bench's)."""
    from chiaroscuro.render import registry
    from chiaroscuro.techniques.subsurface import wrap

    assert wrap.interleaved_cost in registry.bench_figures()
    rows = [tuple(row.techniques) for row in registry.bench_rows() if row.scene == wrap.CARD_SCENE]
    assert {("blinn-phong",), ("wrap",), ("tinted-wrap",)} <= set(rows)  # other parts bench this scene too
    figure = wrap.interleaved_cost(48, 36, frames=1, warmup=0)
    assert figure["value"] > 0 and np.isfinite(figure["value"]) and "tinted wrap vs Blinn-Phong" in figure["name"]


def test_numpy_numbers_are_kept_as_python_values():
    """numpy scalars (from a parameter sweep) make the same Wrap as Python's: equal, so they share a pipeline."""
    swept = cs.Wrap(wrap=np.float64(0.25), scatter_width=np.float32(0.5), scatter_color=np.array([0.15, 0.0, 0.0]),
                    normalised=np.bool_(True))
    assert swept == cs.Wrap(wrap=0.25, scatter_width=0.5, scatter_color=(0.15, 0.0, 0.0), normalised=True)
    assert type(swept.normalised) is bool and type(swept.wrap) is float
