"""Shadows seen by a camera with a tiny near plane (issue #7): d/near = 1e4 and 1e5.

Both techniques compare depths taken from the camera: the shadow-map lookup pass turns the camera's depth
back into a world point, shadow volumes z-test their faces against it.  With the old z = 1 − n/d depth the
point's distance was off by ~6e-8·d/near (6e-3 at 1e5), so the lookups compared the wrong point (point
light: 0.21 agreement at 1e4, directional 0.82 at 1e5) and the volume counts slipped (0.9955 at 1e5).
Oracle: embree ray casts (tests/shadows/oracle.py), outside the same bands as test_shadow_map.
Tolerance: the agreement of the ordinary tests (>= 0.995) for maps; >= 0.999 for volumes, whose counts
are exact wherever the depth is.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import chiaroscuro as cs

from .test_shadow_map import SIZE, W, H, map_agreement


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


@pytest.mark.parametrize("technique, need", [("map", 0.995), ("volumes", 0.999)])
@pytest.mark.parametrize("ratio", [1e4, 1e5])
def test_shadows_with_a_tiny_near_plane(renderer, ratio, technique, need):
    scene = cs.demo_scene("shadows")
    distance = float(np.linalg.norm(scene.camera.eye - scene.bounds().mean(axis=0)))
    camera = replace(scene.camera, near=distance / ratio, far=None)
    frame = renderer.render(scene, camera, cs.Recipe(shadows=technique, shadow_map_size=SIZE))
    for light in (0, 1):
        agree, visible, keep = map_agreement(frame, scene, camera, light, SIZE)
        assert (~visible[keep]).sum() > 1000
        assert agree >= need, (technique, ratio, light, agree)
