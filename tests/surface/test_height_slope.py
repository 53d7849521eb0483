"""The height field's slope map (techniques/surface/detail.py height_slope_texels): the bump, parallax and
distance-map normals read it once where they took four heights.  Its claim: the map, filtered bilinearly at
uv, is the central difference of the bilinearly filtered heights one texel either side of uv.  The oracle is
reference/surface.height_at (numpy bilinear, wrapping), on a non-square field so that rows and columns, and
+v against the image's rows, cannot be swapped unnoticed."""

from __future__ import annotations

import numpy as np

from chiaroscuro.reference import surface as sf
from chiaroscuro.techniques.surface.detail import height_slope_texels


def test_filtered_slope_map_is_the_central_difference_of_the_filtered_heights():
    rng = np.random.default_rng(7)
    height = rng.random((24, 40)).astype(np.float32)
    held = height.astype(np.float16).astype(np.float64)  # what the GPU's r16float height map holds
    slope = height_slope_texels(height).astype(np.float64)
    assert slope.shape == (24, 40, 2)
    uv = rng.random((4000, 2)) * 3.0 - 1.0  # beyond [0, 1]: the maps tile
    du, dv = np.array([1.0 / 40, 0.0]), np.array([0.0, 1.0 / 24])
    along_u = 0.5 * (sf.height_at(held, uv + du) - sf.height_at(held, uv - du))
    along_v = 0.5 * (sf.height_at(held, uv + dv) - sf.height_at(held, uv - dv))
    # height_at takes values in [0, 1]: the slopes (in [−0.5, 0.5]) shifted there and back (filtering is affine).
    filtered = np.stack([sf.height_at(slope[..., k] + 0.5, uv) - 0.5 for k in range(2)], -1)
    assert np.abs(along_u).mean() > 0.05 and np.abs(along_v).mean() > 0.05  # the field has real slopes
    # float16 slopes: within half an ulp of values below 1 (2^-12), the filter a convex combination of them.
    np.testing.assert_allclose(filtered, np.stack([along_u, along_v], -1), rtol=0, atol=2.5e-4)
