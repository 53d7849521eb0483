"""Readback in bands of rows (issue #8): a 16384² float colour readback needed one 2–4 GiB staging buffer,
over the device's max-buffer-size (GPUValidationError), and depth/stencil over 128 MiB failed the storage
binding limit.  Each band's buffers now stay within gpu/readback.BAND_BYTES and the device limits."""

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.gpu import readback


def _frame(renderer):
    scene = cs.Scene(background=(0.1, 0.2, 0.3))
    scene.add(cs.Mesh.plane((4, 4)), material=cs.Material(two_sided=True))
    scene.add(cs.Mesh.icosphere(2, 0.6), transform=cs.math3d.translate((0.3, 0.6, 0)), material=cs.Material(diffuse=(0.9, 0.3, 0.1)))
    scene.add_light(cs.DirectionalLight(direction=(-0.3, -1, -0.2)))
    camera = cs.Camera.look_at((0, 2.5, 3), (0, 0.4, 0))
    return renderer.render(scene, camera, cs.Recipe(shadows="volumes", color_format="rgba32float"))


def _everything(frame):
    return (frame.color, frame.image_array(), frame.depth, frame.depth_ndc, frame.aov("stencil"),
            frame.aov("visibility", light=0), frame.aov("normal"), frame.aov("object_id"))


def test_bands_of_a_few_rows_read_the_same_pixels(monkeypatch):
    renderer = cs.Renderer(72, 53)  # 53 rows: the last band is a partial one
    whole = _everything(_frame(renderer))
    monkeypatch.setattr(readback, "BAND_BYTES", 5 * 512)  # 2–10 rows per band whatever the texel size
    banded = _everything(_frame(renderer))
    for a, b in zip(whole, banded):
        assert a.shape == b.shape and np.array_equal(a, b, equal_nan=True)


def test_a_depth_readback_over_the_storage_binding_limit():
    """5800² depth (134.6 MB) is over this device's 128 MiB storage binding: one band failed before.
    Oracle: the plane 3 below the eye, facing it, is at depth 3 along the view axis everywhere."""
    gpu = cs.Renderer(8, 8).gpu
    side = 5800
    if side * side * 4 <= gpu.limits["max-storage-buffer-binding-size"]:
        pytest.skip("this device binds the whole depth buffer at once")
    scene = cs.Scene()
    scene.add(cs.Mesh.plane((2, 2)), material=cs.Material(two_sided=True))
    frame = cs.Renderer(side, side).render(scene, cs.Camera.look_at((0, 3, 0), (0, 0, 0), up=(0, 0, -1), fov_y=60))
    depth = frame.depth
    drawn = np.isfinite(depth)
    # The plane spans ±1 at distance 3 in a ±tan(30°)·3 = ±1.73 view: 1/1.73 of each side.
    assert abs(drawn.mean() - (1 / np.tan(np.radians(30)) / 3) ** 2) < 1e-3
    assert np.allclose(depth[drawn], 3.0, rtol=1e-5)
