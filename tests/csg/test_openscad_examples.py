"""Every example shipped with openscad renders with both CSG algorithms, within a time limit per model, and
its coverage matches the exact Boolean mesh (manifold3d, ray cast with embree) where manifold3d computes it.

`make test` renders SUBSET (the Menger sponge of issue #7 among them); set CHIAROSCURO_ALL_EXAMPLES=1 to
render every `.scad` under /usr/share/openscad/examples.  Each model is converted once per session
(`openscad -o x.csg`); models openscad cannot export (fonts, imports, 2-D only) or whose tree holds nodes
image-space CSG refuses (linear_extrude, …) are skipped with the reason.  Run with `pytest -s` to see the
figures.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.errors import InputError
from chiaroscuro.techniques.csg import openscad
from chiaroscuro.techniques.csg.scs import CsgPlanWarning

from oracles import raycast as rc

from .oracle import compare, exact_depth

W = H = 64
FOV = 40.0
Z_UP = cs.math3d.rotate((1, 0, 0), -90.0)
EXAMPLES = Path("/usr/share/openscad/examples")
#: Seconds one model may take per algorithm (planning and the frame; the first frame also builds pipelines).
TIME_LIMIT = 90.0
SUBSET = ["Old/example024.scad", "Old/example002.scad", "Old/example005.scad", "Basics/CSG-modules.scad",
          "Old/example012.scad"]
ALL = os.environ.get("CHIAROSCURO_ALL_EXAMPLES") == "1"


def _examples():
    if not EXAMPLES.is_dir():
        return SUBSET
    found = sorted(str(p.relative_to(EXAMPLES)) for p in EXAMPLES.rglob("*.scad"))
    return found if ALL else [e for e in SUBSET if e in found]


@pytest.fixture(scope="session")
def converted(tmp_path_factory):
    """example → (.csg path or None, reason): each model converted by openscad at most once per session."""
    if shutil.which("openscad") is None:
        pytest.skip("the openscad program is not installed (apt-get install openscad)")
    folder = tmp_path_factory.mktemp("openscad-examples")
    cache: dict = {}

    def convert(example):
        if example not in cache:
            out = folder / (example.replace("/", "_")[:-5] + ".csg")
            try:
                run = subprocess.run(["openscad", "-o", str(out), str(EXAMPLES / example)], capture_output=True,
                                     text=True, timeout=120, cwd=folder)
                ok = run.returncode == 0 and out.is_file()
                reason = (run.stderr.strip().splitlines() or ["no output"])[-1]
            except subprocess.TimeoutExpired:
                ok, reason = False, "openscad took more than 120 s"
            cache[example] = (out if ok else None, reason)
        return cache[example]

    return convert


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def _camera(node):
    scene = cs.Scene()
    scene.add(node, transform=Z_UP)
    lo, hi = scene.bounds()
    centre, radius = (lo + hi) / 2, max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)
    eye = centre + radius * 2.8 * np.array([0.55, 0.45, 1.0]) / np.linalg.norm([0.55, 0.45, 1.0])
    near = radius * 0.5
    return scene, tuple(eye), tuple(centre), near, cs.Camera.look_at(tuple(eye), tuple(centre), fov_y=FOV, near=near,
                                                                      far=None)


@pytest.mark.parametrize("example", _examples())
def test_openscad_example_renders_with_both_algorithms(example, converted, renderer):
    if not (EXAMPLES / example).is_file():
        pytest.skip(f"{EXAMPLES / example} is not installed with this openscad")
    path, reason = converted(example)
    if path is None:
        pytest.skip(f"openscad cannot export {example}: {reason}")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # normalisation limits name themselves; not this test's subject
            # Parsed beside the source, so a relative import() (example012's STL) finds its file.
            node = openscad.parse_csg(path.read_text(), path.name, base_dir=(EXAMPLES / example).parent)
    except InputError as exc:
        pytest.skip(f"image-space CSG refuses {example}: {exc}")
    scene, eye, target, near, camera = _camera(node)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ref, band = exact_depth(node, eye, target, FOV, W, H, world=Z_UP, near=near)
    except Exception as exc:  # manifold3d may reject a mesh (e.g. a non-manifold polyhedron): no oracle then
        ref, band = None, None
        print(f"{example}: no manifold3d oracle ({type(exc).__name__}: {exc})")
    convex = all(p.convex for p in node.primitives)
    for algo in (("scs", "goldfeather") if convex else ("auto", "goldfeather")):
        start = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", CsgPlanWarning)
            frame = renderer.render(scene, camera, cs.Recipe(csg=algo))
        took = time.perf_counter() - start
        capped = sum(issubclass(w.category, CsgPlanWarning) for w in caught)
        assert took < TIME_LIMIT, f"{example} with csg={algo!r} took {took:.1f} s (limit {TIME_LIMIT} s)"
        covered = int(np.isfinite(frame.depth).sum())
        line = f"{example} {algo}: {took:.1f} s, {covered} px covered, {capped} plan cap(s)"
        if ref is not None:
            rep = compare(frame.depth, ref, band, rel_tol=2e-4)
            # Coverage away from the result's own outline only: a model of hundreds of primitives (the Menger
            # sponge) has every pixel in some primitive's band, but its holes are outlines of the result.
            outline = rc.silhouette_band(np.isfinite(ref), 1)
            same = float((np.isfinite(frame.depth) == np.isfinite(ref))[~outline].mean())
            print(f"{line}, coverage off the outline {same:.4f}, oracle {rep}")
            assert same >= 0.995, (example, algo, same)
            assert rep["coverage_equal"] >= 0.99 and rep["agree"] >= 0.98, (example, algo, rep)
        else:
            print(line)
            assert covered > 0, f"{example} with csg={algo!r} drew nothing"
