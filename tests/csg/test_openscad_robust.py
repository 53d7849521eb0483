"""The .csg reader on hostile input (issue #8): every malformed file gives the reader's own error with line
and column, absurd facet counts and nesting are refused early with a sentence naming the node.

Each test here reproduces one reported crash, hang or blow-up; the time bound of each is the
`_quick` helper (a hang fails the test instead of stalling the suite).
"""

from __future__ import annotations


import pytest

import chiaroscuro as cs
from chiaroscuro.errors import InputError
from chiaroscuro.techniques.csg import openscad, tree
from time_limit import time_limit


def _quick(seconds=20):
    """Fail (rather than hang) when the block runs longer than `seconds`."""
    return time_limit(seconds, "reading the model")


def _refused(text, where, what):
    with _quick():
        with pytest.raises(openscad.OpenScadError, match=rf"model\.csg:{where}: .*{what}") as info:
            cs.csg.parse_csg(text, "model.csg")
    line, col = (int(x) for x in where.split(":"))
    assert (info.value.line, info.value.column) == (line, col) and isinstance(info.value, InputError)
    return info.value


def test_a_bad_escape_in_a_string_is_a_syntax_error_not_a_unicode_error():
    _refused('color("\\x") cube(1);', "1:7", r"escape")
    _refused('cube(1);\ncolor("a\\q") cube(1);', "2:7", r"escape")


def test_openscad_string_escapes_are_read():
    node = cs.csg.parse_csg('color("\\x72ed") cube(1);', "model.csg")  # \x72 is 'r'
    assert node.material.diffuse[0] == pytest.approx(1.0) and node.material.diffuse[1] == pytest.approx(0.0)
    node = cs.csg.parse_csg('color("\\u0062lue") cube(1);', "model.csg")
    assert node.material.diffuse[2] == pytest.approx(1.0)


def test_import_of_an_overlong_or_invalid_path_names_the_node(tmp_path):
    with pytest.raises(openscad.OpenScadError, match=r"model\.csg:2:1: import\(\)"):
        cs.csg.parse_csg("cube(1);\nimport(file = \"" + "a" * 300 + ".stl\");", "model.csg", tmp_path)
    with pytest.raises(openscad.OpenScadError, match=r"model\.csg:1:1: import\(\)"):
        cs.csg.parse_csg('import(file = "a\\x01b.stl");', "model.csg", tmp_path)
    with pytest.raises(openscad.OpenScadError, match=r"model\.csg:1:1: import\(\)"):
        cs.csg.parse_csg('import(file = "' + str(tmp_path) + '");', "model.csg", tmp_path)


def test_deep_nesting_is_refused_with_a_sentence():
    # The 495 nested unions: a RecursionError before; now the reader's own error at the first too-deep node.
    err = _refused("union() {\n" * 495 + "cube(1);" + "}" * 495, f"{openscad.MAX_NESTING + 1}:1", r"nested deeper than")
    assert str(openscad.MAX_NESTING) in str(err)
    with pytest.raises(openscad.OpenScadError, match=r"model\.csg:1:\d+: .*vectors nested deeper"):
        cs.csg.parse_csg("cube(size = " + "[" * 10000 + "1" + "]" * 10000 + ");", "model.csg")


def test_nesting_up_to_the_limit_is_read_and_normalised():
    # Alternating operations, so the tree really is MAX_NESTING deep (nested unions would collapse); each
    # level's cube sits apart from the others so pruning keeps the normal form small.
    depth = openscad.MAX_NESTING - 1  # each level's multmatrix (one child, no braces) is a level too

    def at(i):
        return f"multmatrix([[1, 0, 0, {3 * i}], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) cube(1);"
    text = "".join(("difference() { " if i % 2 else "union() { ") + at(i) for i in range(depth))
    text += "sphere(r = 1);" + "}" * depth
    with _quick():
        node = cs.csg.parse_csg(text, "model.csg")
        assert len(node.primitives) == depth + 1
        cs.csg.normalize(node)


@pytest.mark.parametrize("text,where,what", [
    ("sphere($fn = 1e9, r = 1);", "1:1", r"sphere.*\$fn = 1000000000.*triangles"),
    ("cube(1);\ncylinder($fn = 3000, h = 1, r = 1); sphere($fn = 3000, r = 1);", "2:37", r"sphere.*triangles"),
    ("sphere($fn = 1e300, r = 1);", "1:1", r"sphere.*triangles"),
    ("cylinder($fn = 1e12, h = 1, r = 1);", "1:1", r"cylinder.*triangles"),
    ("sphere($fa = 1e-9, $fs = 1e-9, r = 100);", "1:1", r"sphere.*triangles"),
])
def test_absurd_facet_counts_are_refused_before_any_mesh_is_built(text, where, what):
    err = _refused(text, where, what)
    assert f"{openscad.MAX_TRIANGLES:,}" in str(err)


def test_the_triangle_budget_counts_the_whole_model():
    one = "sphere($fn = 400, r = 1);\n"  # 160,000 triangles, fine alone
    per = cs.csg.parse_csg(one, "model.csg").triangle_count  # counted from the built mesh
    count = openscad.MAX_TRIANGLES // per + 1
    _refused(one * count, f"{count}:1", r"sphere.*model would have more than")


@pytest.mark.parametrize("n", [3, 4, 5, 17, 64])
def test_predicted_triangle_counts_match_the_meshes(n):
    assert tree.sphere_triangle_count(n) == tree.sphere_mesh(1.0, n).triangle_count
    assert tree.cylinder_triangle_count(n) == tree.cylinder_mesh(1.0, 1.0, 0.5, n).triangle_count
    assert tree.cylinder_triangle_count(n, cone=True) == tree.cylinder_mesh(1.0, 1.0, 0.0, n).triangle_count


@pytest.mark.parametrize("text,where,what", [
    ("cube(size = 1e999);", "1:1", r"cube\(\).*finite"),
    ("sphere(r = 1e999);", "1:1", r"sphere\(\)"),
    ("cylinder(h = 1e999, r = 1);", "1:1", r"cylinder\(\)"),
    ("polyhedron(points = [[0,0,0],[1,0,0],[0,1,0],[0,0,1]], faces = [[0,1,2],[0,1,1e999],[0,2,3],[1,2,3]]);", "1:1",
     r"polyhedron\(\)"),
    ("multmatrix(m = [[1e999,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]) cube(1);", "1:1", r"multmatrix\(\)"),
    ("sphere($fa = 0, r = 1);", "1:1", r"sphere\(\).*\$fa"),
])
def test_out_of_range_numbers_name_the_node(text, where, what):
    _refused(text, where, what)


def test_cli_refuses_an_absurd_facet_count_at_once(tmp_path, capsys):
    from chiaroscuro.cli import main

    model = tmp_path / "big.csg"
    model.write_text("cube(1);\nsphere($fn = 1e9, r = 1);\n")
    out = tmp_path / "big.png"
    with _quick():
        assert main(["render", str(model), "-o", str(out), "--size", "32x32"]) == 2
    err = capsys.readouterr().err
    assert "big.csg:2:1: sphere() with $fn = 1000000000 would have" in err and "Traceback" not in err
    assert not out.exists()
