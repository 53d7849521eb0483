"""Exposure and tone mapping: applied where linear colour becomes the 8-bit image, checked against the
published curves written out in numpy; Frame.color stays linear."""

import numpy as np
import pytest

import chiaroscuro as cs


def srgb_encoded(c):
    c = np.clip(c, 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


CURVES = {
    "none": lambda x: x,
    "reinhard": lambda x: x / (1 + x),  # Reinhard et al. 2002, eq. 3
    "aces": lambda x: x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14),  # Narkowicz 2015
}


@pytest.mark.parametrize("tone_mapping", sorted(CURVES))
@pytest.mark.parametrize("exposure", [1.0, 0.25, 3.0])
@pytest.mark.parametrize("background", [(0.05, 0.6, 12.0), (0.25, 1.0, 3.0)])
def test_image_is_the_tone_mapped_exposed_linear_colour(tone_mapping, exposure, background):
    scene = cs.Scene(background=background)
    frame = cs.Renderer(8, 8).render(scene, cs.Camera.look_at((0, 0, 1), (0, 0, 0)),
                                     cs.Recipe(exposure=exposure, tone_mapping=tone_mapping, color_format="rgba32float"))
    assert np.allclose(frame.color[..., :3], background, rtol=1e-6)  # linear, untouched by exposure
    expected = srgb_encoded(CURVES[tone_mapping](exposure * np.asarray(background))) * 255
    # Within one 8-bit step: the sRGB store (hardware or shader) need not round exactly.
    assert np.abs(frame.image_array()[..., :3] - expected).max() <= 1.0


def test_tone_mapping_keeps_highlights_below_white():
    """A scene at 4× white clips everywhere without tone mapping; Reinhard and ACES keep it below 255."""
    scene = cs.Scene(background=(4.0, 2.0, 1.0))
    cam = cs.Camera.look_at((0, 0, 1), (0, 0, 0))
    clipped = cs.Renderer(4, 4).render(scene, cam).image_array()
    assert (clipped[..., :3] == 255).all()
    for curve in ("reinhard", "aces"):
        image = cs.Renderer(4, 4).render(scene, cam, cs.Recipe(tone_mapping=curve)).image_array()
        assert (image[..., :3] < 255).all() and image[0, 0, 0] > image[0, 0, 1] > image[0, 0, 2]


@pytest.mark.parametrize("changes, message", [
    ({"exposure": 0}, "exposure must be a positive number"), ({"exposure": float("nan")}, "exposure"),
    ({"exposure": "2"}, "exposure"), ({"tone_mapping": "filmic"}, "unknown tone mapping 'filmic'"),
])
def test_bad_exposure_or_tone_mapping(changes, message):
    with pytest.raises(cs.InputError, match=message):
        cs.Recipe(**changes)


def test_cli_exposure_and_tone_mapping(tmp_path, capsys):
    from PIL import Image

    from chiaroscuro.cli import main

    plain, mapped = tmp_path / "plain.png", tmp_path / "mapped.png"
    assert main(["render", "spheres", "--size", "32x24", "-o", str(plain)]) == 0
    assert main(["render", "spheres", "--size", "32x24", "--exposure", "4", "--tone-mapping", "reinhard", "-o", str(mapped)]) == 0
    a, b = (np.asarray(Image.open(p).convert("RGB"), float) for p in (plain, mapped))
    assert not np.array_equal(a, b)
    capsys.readouterr()
    bad = tmp_path / "bad.png"
    for flags, message in ((["--exposure", "0"], "exposure must be a positive number"), (["--tone-mapping", "filmic"], "filmic")):
        assert main(["render", "spheres", "--size", "8x8", *flags, "-o", str(bad)]) == 2
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err and not bad.exists()
