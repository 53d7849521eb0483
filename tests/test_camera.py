"""Camera conventions on the GPU: sub-pixel jitter moves the image by exactly that many pixels."""

import numpy as np

import chiaroscuro as cs


def tilted_plane_scene():
    scene = cs.Scene()
    # A large plane tilted about y: in screen space 1/depth is an affine function of the pixel position.
    scene.add(cs.Mesh.plane((40, 40)), material=cs.Material(two_sided=True),
              transform=cs.math3d.compose(cs.math3d.rotate((0, 1, 0), 35), cs.math3d.rotate((1, 0, 0), 90)))
    return scene


def test_jitter_shifts_the_image_by_the_given_pixels():
    scene = tilted_plane_scene()
    cam = cs.Camera.look_at((0, 0, 6), (0, 0, 0), near=0.5, far=100)
    r = cs.Renderer(80, 60)
    base = 1.0 / r.render(scene, cam).depth.astype(np.float64)
    for dx, dy in ((0.5, 0.0), (-0.25, 0.0), (0.0, 0.375)):
        moved = 1.0 / r.render(scene, cam.with_jitter(dx, dy)).depth.astype(np.float64)
        # +dx moves the image right: pixel x now shows what x - dx showed; +dy moves it up (row y + dy).
        gx = np.gradient(base, axis=1)
        gy = np.gradient(base, axis=0)
        predicted = base - dx * gx + dy * gy
        inner = (slice(5, -5), slice(5, -5))
        rel = np.abs(moved - predicted)[inner] / np.abs(base[inner])
        assert rel.max() < 2e-5, (dx, dy, rel.max())


def test_infinite_and_orthographic_cameras_report_depth_modes():
    assert cs.Camera.look_at((0, 0, 5), (0, 0, 0), far=None).depth_mode == "infinite"
    assert cs.Camera.look_at((0, 0, 5), (0, 0, 0), orthographic=True).depth_mode == "orthographic"
    assert cs.Camera.look_at((0, 0, 5), (0, 0, 0)).depth_mode == "perspective"
