"""OpenSCAD models: the flattened .csg reader (hand-written text, no openscad needed), its errors,
and OpenSCAD's own example files against the exact mesh of `openscad --render`, ray cast with embree.

The `openscad` tests skip with a reason when the program is not installed
(`benchmarks/peers/opencsg/setup.sh` installs it on Debian/Ubuntu).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import trimesh

import chiaroscuro as cs
from chiaroscuro.cli import main
from chiaroscuro.errors import InputError
from chiaroscuro.techniques.csg import openscad, tree

from .oracle import cast_depth, compare, exact_depth, primitive_band

W, H = 112, 96
Z_UP = cs.math3d.rotate((1, 0, 0), -90.0)
HAVE_OPENSCAD = shutil.which("openscad") is not None
EXAMPLES = Path("/usr/share/openscad/examples")
needs_openscad = pytest.mark.skipif(not HAVE_OPENSCAD, reason="the openscad program is not installed (apt-get install openscad)")

HAND_WRITTEN = """// a hand-written model using every node the reader knows
group() {
	difference() {
		multmatrix([[1, 0, 0, -0.5], [0, 1, 0, -0.5], [0, 0, 1, -0.5], [0, 0, 0, 1]]) {
			cube(size = [1, 1, 1], center = false);
		}
		color([0, 0.5, 1, 1]) sphere($fn = 24, $fa = 12, $fs = 2, r = 0.62);
		%cube(size = 3, center = true); /* background: not part of the model */
		*sphere(r = 5);
		#multmatrix([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]]) {
			cylinder($fn = 16, $fa = 12, $fs = 2, h = 2, r1 = 0.25, r2 = 0.1, center = true);
		}
	}
	multmatrix([[1, 0, 0, 1.2], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) {
		intersection() {
			union() { cube(size = [0.8, 0.8, 0.8], center = true); group(); }
			render(convexity = 2) polyhedron(points = [[0.5, 0, 0], [-0.4, 0.6, 0], [-0.4, -0.6, 0], [0, 0, 0.7], [0, 0, -0.7]],
				faces = [[0, 1, 3], [1, 2, 3], [2, 0, 3], [1, 0, 4], [2, 1, 4], [0, 2, 4]], convexity = 1);
		}
	}
}
"""


def test_hand_written_csg_is_read_node_by_node():
    node = cs.csg.parse_csg(HAND_WRITTEN, "hand.csg")
    prims = node.primitives
    kinds = [p.name for p in prims]
    assert kinds == ["cube", "sphere", "cylinder", "cube", "polyhedron"]
    cube, ball, cone, small, poly = prims
    assert np.allclose(cube.world_bounds, [[-0.5] * 3, [0.5] * 3])  # center=false then moved by multmatrix
    assert ball.mesh.vertex_count == 24 * 12  # $fn = 24: 12 rings of 24 (OpenSCAD's sphere)
    assert np.allclose(cone.world_bounds[:, 1], [-1, 1]) and cone.mesh.vertex_count == 32  # rotated, r1 ≠ r2
    assert np.allclose(poly.world_bounds, [[0.8, -0.6, -0.7], [1.7, 0.6, 0.7]])
    assert poly.mesh.volume > 0  # OpenSCAD's clockwise faces turned outward
    # The colour became the sphere's material (sRGB 0.5 -> linear 0.214); the others keep the object's.
    assert ball.material is not None and np.allclose(ball.material.diffuse, (0, 0.2140, 1), atol=1e-3)
    assert cube.material is None
    assert "hand.csg:" in ball.source and "%" not in kinds
    nf = cs.csg.normalize(node)
    assert len(nf.products) == 2  # cube − sphere − cone, and cube ∩ polyhedron


def test_hand_written_csg_renders_like_its_exact_boolean():
    node = cs.csg.parse_csg(HAND_WRITTEN, "hand.csg")
    r = cs.Renderer(W, H)
    eye, target, fov = (1.8, 2.4, 3.6), (0.6, 0.0, 0.0), 40.0
    for algo in ("scs", "goldfeather"):
        scene = cs.Scene()
        scene.add(node, transform=Z_UP)
        frame = r.render(scene, cs.Camera.look_at(eye, target, fov_y=fov, near=0.5, far=None), cs.Recipe(csg=algo))
        ref, band = exact_depth(node, eye, target, fov, W, H, world=Z_UP, near=0.5)
        rep = compare(frame.depth, ref, band)
        print(f"hand.csg {algo}: {rep}")
        assert rep["agree"] >= 0.995 and rep["covered"] > 500


def test_fragments_follow_openscads_formula():
    # get_fragments_from_r: $fn > 0 wins (at least 3); else ceil(max(min(360/$fa, 2πr/$fs), 5)).
    assert tree.fragments(10) == 30 and tree.fragments(1) == 5 and tree.fragments(25) == 30
    assert tree.fragments(1, fs=0.5) == 13 and tree.fragments(1, fa=5, fs=0.1) == 63
    assert tree.fragments(3, fn=2) == 3 and tree.fragments(3, fn=48) == 48 and tree.fragments(1e-7) == 3
    assert tree.sphere_mesh(1, 5).vertex_count == 3 * 5  # (5 + 1) // 2 rings


@pytest.mark.parametrize("text,where,what", [
    ("cube(1);\nsphere(r = 1;\n", "2:13", "expected ',' or '\\)' in the arguments of sphere"),
    ("difference() {\n  cube(1);\n", "3:1", "missing '}'"),
    ("cube(size = [1, 2, 3);", "1:21", "expected ',' or '\\]' in a vector"),
    ("group() { cube(1) }", "1:19", "expected ';' or '\\{' after cube"),
    ("union() {\n\tteapot(size = 2);\n}", "2:2", "unknown OpenSCAD node teapot"),
    ("linear_extrude(height = 2) square(1);", "1:1", "linear_extrude\\(\\) cannot be drawn by image-space CSG"),
    ("multmatrix(m = [[1, 0], [0, 1]]) cube(1);", "1:1", "multmatrix.*4x4"),
    ("cube(size = 1) @;", "1:16", "unexpected character '@'"),
    ("sphere(r = \"big\");", "1:8", "r must be a number"),
    ("/* never closed\ncube(1);", "1:1", "comment /\\* is never closed"),
])
def test_malformed_csg_names_line_and_column(text, where, what):
    with pytest.raises(InputError, match=rf"model\.csg:{where}: .*{what}"):
        cs.csg.parse_csg(text, "model.csg")


def test_empty_models_are_refused():
    with pytest.raises(InputError, match="holds no solid"):
        cs.csg.parse_csg("group() { group(); %cube(1); }", "empty.csg")
    with pytest.raises(InputError, match="holds no solid"):
        cs.csg.parse_csg("difference() { group(); cube(1); }", "empty.csg")  # nothing minus a cube


def test_scad_without_openscad_says_how_to_get_it(tmp_path, monkeypatch):
    model = tmp_path / "part.scad"
    model.write_text("cube(1);")
    monkeypatch.setattr(openscad.shutil, "which", lambda name: None)
    with pytest.raises(InputError, match=r"needs the openscad program.*apt-get install openscad.*openscad -o part\.csg"):
        openscad.load_openscad(model)


def test_cli_renders_a_csg_file(tmp_path, capsys):
    model = tmp_path / "hand.csg"
    model.write_text(HAND_WRITTEN)
    out = tmp_path / "hand.png"
    assert main(["render", str(model), "-o", str(out), "--size", "96x72", "-t", "csg-goldfeather"]) == 0
    assert out.is_file() and "csg goldfeather" in capsys.readouterr().out
    bad = tmp_path / "bad.csg"
    bad.write_text("difference() {\n  cube(1);\n  sphere(r = );\n}\n")
    assert main(["render", str(bad), "-o", str(tmp_path / "bad.png")]) == 2
    assert "bad.csg:3:14: expected a value" in capsys.readouterr().err and not (tmp_path / "bad.png").exists()


# --------------------------------------------------------------------------- OpenSCAD's own examples


def _openscad(args, tmp_path):
    run = subprocess.run(["openscad", *args], capture_output=True, text=True, timeout=240, cwd=tmp_path)
    assert run.returncode == 0, run.stderr


@needs_openscad
@pytest.mark.parametrize("example", ["Basics/CSG.scad", "Basics/logo.scad", "Old/example001.scad", "Old/example011.scad"])
def test_openscad_examples_match_openscad_render(example, tmp_path):
    """The example read through `openscad -o x.csg` and drawn by CSG, against CGAL's exact mesh
    (`openscad -o x.stl`, which renders with --render semantics) ray cast the same way."""
    source = EXAMPLES / example
    if not source.is_file():
        pytest.skip(f"{source} is not installed with this openscad")
    stl = tmp_path / "exact.stl"
    _openscad(["-o", str(stl), str(source)], tmp_path)  # STL export always renders with CGAL (--render)
    node = openscad.load_openscad(source)
    exact = trimesh.load(stl, process=False)
    exact.apply_transform(Z_UP)
    lo, hi = exact.bounds
    centre, radius = (lo + hi) / 2, float(np.linalg.norm(hi - lo)) / 2
    eye = centre + radius * np.array([1.1, 1.3, 2.1])
    fov = 40.0
    scene = cs.Scene()
    scene.add(node, transform=Z_UP)
    camera = cs.Camera.look_at(tuple(eye), tuple(centre), fov_y=fov, near=radius * 0.2, far=None)
    ref = cast_depth(exact, tuple(eye), tuple(centre), fov, W, H, near=radius * 0.2)
    from oracles import raycast as rc

    band = primitive_band(node, tuple(eye), tuple(centre), fov, W, H, world=Z_UP, near=radius * 0.2) | \
        rc.silhouette_band(np.isfinite(ref), 1)
    r = cs.Renderer(W, H)
    for algo in ("auto", "goldfeather"):
        frame = r.render(scene, camera, cs.Recipe(csg=algo))
        # STL stores float32 vertices: allow 2e-4 relative (the CSG side tessellates in float64).
        rep = compare(frame.depth, ref, band, rel_tol=2e-4)
        print(f"{example} {algo}: {rep}")
        assert rep["agree"] >= 0.995 and rep["covered"] > 300
