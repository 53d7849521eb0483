"""How reading and normalising large OpenSCAD models scales (issue #8: 90,000 cubes, 2,000 chained subtractions).

Speed is never asserted in the normal suite: these run only with CHIAROSCURO_SLOW=1 (they take minutes), and
check that twice the input takes at most three times as long (linear, with room for noise), printing the figures.
"""

from __future__ import annotations

import os
import time
import warnings

import pytest

from chiaroscuro.techniques.csg import openscad
from chiaroscuro.techniques.csg.normalize import CsgNormalizationWarning, normalize

pytestmark = pytest.mark.skipif(os.environ.get("CHIAROSCURO_SLOW") != "1",
                                reason="timing runs: set CHIAROSCURO_SLOW=1 (minutes; speed is not asserted otherwise)")


def _grid(n):
    side = int(n ** 0.5 + 0.999)
    return [divmod(k, side) for k in range(n)]


def cubes_csg(n):
    """What `openscad -o` writes for `for (i, j) translate([2i, 2j, 0]) cube(1);` over n cells."""
    rows = [f"\tmultmatrix([[1, 0, 0, {2 * i}], [0, 1, 0, {2 * j}], [0, 0, 1, 0], [0, 0, 0, 1]]) {{\n"
            f"\t\tcube(size = [1, 1, 1], center = false);\n\t}}" for i, j in _grid(n)]
    return "group() {\n" + "\n".join(rows) + "\n}\n"


def subtractions_csg(n):
    """A slab minus n small cylinders: one difference() with n + 1 children."""
    rows = [f"\tmultmatrix([[1, 0, 0, {1 + 2 * i}], [0, 1, 0, {1 + 2 * j}], [0, 0, 1, -1], [0, 0, 0, 1]]) {{\n"
            f"\t\tcylinder($fn = 8, $fa = 12, $fs = 2, h = 4, r1 = 0.5, r2 = 0.5, center = false);\n\t}}"
            for i, j in _grid(n)]
    return "difference() {\n\tcube(size = [200, 200, 2], center = false);\n" + "\n".join(rows) + "\n}\n"


def _seconds(text, limit):
    t0 = time.perf_counter()
    node = openscad.parse_csg(text, "big.csg")
    t1 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CsgNormalizationWarning)
        normalize(node, limit=limit)
    return t1 - t0, time.perf_counter() - t1


@pytest.mark.parametrize("make,n,limit", [(cubes_csg, 45_000, 100_000), (subtractions_csg, 1_000, 4096)])
def test_twice_the_model_takes_at_most_three_times_as_long(make, n, limit):
    small, large = _seconds(make(n), limit), _seconds(make(2 * n), limit)
    print(f"{make.__name__}: {n}: parse {small[0]:.2f} s, normalise {small[1]:.2f} s; "
          f"{2 * n}: parse {large[0]:.2f} s, normalise {large[1]:.2f} s")
    assert large[0] <= 3 * small[0] + 0.5 and large[1] <= 3 * small[1] + 0.5
