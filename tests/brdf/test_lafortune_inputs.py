"""Lafortune materials as a user builds them: presets and their fitted ρd, and every bad input refused with an
InputError whose one sentence says what to change (issue 11)."""

from __future__ import annotations

import numpy as np
import pytest

import chiaroscuro as cs
from time_limit import time_limit

NAN = float("nan")
LOBE = cs.LafortuneLobe()


@pytest.mark.parametrize("name", list(cs.LAFORTUNE_PRESETS))
def test_a_preset_material_takes_the_fits_diffuse(name):
    brdf = cs.Lafortune.preset(name)
    material = cs.Material(brdf=brdf)
    assert brdf.name == name and 1 <= len(brdf.lobes) <= 3
    assert np.allclose(material.diffuse, brdf.diffuse)
    # The ambient colour defaults to the diffuse one, the fitted ρd here too.
    assert np.allclose(material.ambient, brdf.diffuse)


def test_an_explicit_diffuse_wins_and_lobes_without_a_fit_take_the_default():
    assert np.allclose(cs.Material(brdf=cs.Lafortune.preset("clay"), diffuse=(0.1, 0.2, 0.3)).diffuse, (0.1, 0.2, 0.3))
    assert np.allclose(cs.Material(brdf=cs.Lafortune(lobes=(LOBE,))).diffuse, (0.8, 0.8, 0.8))


def test_preset_changes_replace_fields():
    brdf = cs.Lafortune.preset("felt", environment_weights="table", diffuse=(0.5, 0.5, 0.5))
    assert brdf.environment_weights == "table" and np.allclose(brdf.diffuse, 0.5)
    assert len(brdf.lobes) == 3 and brdf.name == "felt"


def test_anisotropic_lobes_get_the_tangent_frame():
    material = cs.Material(brdf=cs.Lafortune.preset("anisotropic"))
    assert isinstance(material.surface, cs.VertexNormal) and material.surface.tangent_frame
    assert not cs.Material(brdf=cs.Lafortune.preset("isotropic")).surface.tangent_frame


def _render_on(mesh, brdf):
    scene = cs.Scene()
    scene.add(mesh, material=cs.Material(brdf=brdf))
    scene.add_light(cs.DirectionalLight())
    cs.Renderer(16, 16).render(scene, cs.Camera.look_at((0, 2, 3), (0, 0, 0)))


CASES = {
    "no-lobes": (lambda: cs.Lafortune(lobes=()), "1 to 3"),
    "four-lobes": (lambda: cs.Lafortune(lobes=(LOBE,) * 4), "1 to 3"),
    "lobes-not-lobes": (lambda: cs.Lafortune(lobes=((-1, 1, -1, 10),)), "LafortuneLobe"),
    "lobes-number": (lambda: cs.Lafortune(lobes=5), "LafortuneLobe"),
    "lobe-ct-nan": (lambda: cs.LafortuneLobe(ct=NAN), "ct"),
    "lobe-cn-two": (lambda: cs.LafortuneLobe(cn=(1.0, 0.5)), "cn"),
    "lobe-cb-text": (lambda: cs.LafortuneLobe(cb="left"), "cb"),
    "lobe-n-nan": (lambda: cs.LafortuneLobe(n=NAN), "n"),
    "lobe-n-text-number": (lambda: cs.LafortuneLobe(n="30"), "n must be a number"),
    "lobe-n-bool": (lambda: cs.LafortuneLobe(n=True), "n must be a number"),
    "lobe-ct-bools": (lambda: cs.LafortuneLobe(ct=(True, False, True)), "ct must be a number"),
    "lobe-n-negative": (lambda: cs.LafortuneLobe(n=-2.0), "exponent"),
    "lobe-n-negative-channel": (lambda: cs.LafortuneLobe(n=(10.0, -1.0, 10.0)), "exponent"),
    "lobe-n-huge": (lambda: cs.LafortuneLobe(n=1e6), "exponent"),
    "lobe-n-inf": (lambda: cs.LafortuneLobe(n=float("inf")), "n"),
    "lobe-albedo-nan": (lambda: cs.LafortuneLobe(albedo=(1.0, NAN, 1.0)), "albedo"),
    "lobe-albedo-negative": (lambda: cs.LafortuneLobe(albedo=(1.0, -0.5, 1.0)), "albedo"),
    "diffuse-nan": (lambda: cs.Lafortune(lobes=(LOBE,), diffuse=(NAN, 0, 0)), "diffuse"),
    "weights-unknown": (lambda: cs.Lafortune(lobes=(LOBE,), environment_weights="sampled"), "environment_weights"),
    "weights-list": (lambda: cs.Lafortune(lobes=(LOBE,), environment_weights=["table"]), "environment_weights"),
    "name-number": (lambda: cs.Lafortune(lobes=(LOBE,), name=3), "name"),
    "preset-unknown": (lambda: cs.Lafortune.preset("velvet"), "presets are"),
    "preset-none": (lambda: cs.Lafortune.preset(None), "presets are"),
    "preset-list": (lambda: cs.Lafortune.preset(["clay"]), "presets are"),
    "preset-unknown-change": (lambda: cs.Lafortune.preset("clay", shininess=3.0), "shininess"),
    "anisotropic-without-uvs": (lambda: _render_on(cs.Mesh.icosphere(1), cs.Lafortune.preset("anisotropic")),
                                "texture coordinates"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_lafortune_input_raises_an_input_error(case):
    build, words = CASES[case]
    with time_limit(20, "the call"), pytest.raises(cs.InputError) as raised:
        build()
    message = str(raised.value)
    assert words in message and "\n" not in message.strip() and len(message) > 20, message
