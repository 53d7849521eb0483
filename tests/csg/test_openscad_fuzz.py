"""Fuzzing the .csg reader (issue #8): OpenSCAD's own example files, mutated, must each give a model or the
reader's own error (OpenScadError) with a line and column — no other exception, no hang, no memory blow-up.

`make test` runs a short derandomised round (the same inputs every run); `make fuzz` sets
CHIAROSCURO_FUZZ_SECONDS (600 by default) and runs fresh random rounds for that long.  The seeds in
openscad_seeds/ are OpenSCAD 2021.01's examples exported with `openscad -o NAME.csg NAME.scad`.
"""

from __future__ import annotations

import os
import resource
import time
from pathlib import Path

import pytest

from chiaroscuro.techniques.csg.tree import CsgNode
from chiaroscuro.techniques.csg import openscad
from time_limit import time_limit

hypothesis = pytest.importorskip("hypothesis", reason="fuzzing needs hypothesis (pip install hypothesis; the test extra)")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

SEEDS = {p.name: p.read_text() for p in sorted((Path(__file__).parent / "openscad_seeds").glob("*.csg"))}
FUZZ_SECONDS = float(os.environ.get("CHIAROSCURO_FUZZ_SECONDS", "0") or 0)
#: Longest one input may take (parse and tessellate); past it the input counts as a hang.
PER_INPUT_SECONDS = 10
#: Memory the long fuzz run may use; past it an input counts as a blow-up (MemoryError).
FUZZ_MEMORY = 6 << 30

#: Pieces inserted by mutations: the grammar's tokens, and the values that broke the reader before.
PIECES = [
    "(", ")", "{", "}", "[", "]", ",", ";", "=", "#", "%", "!", "*", '"', "\\", "/*", "*/", "//", "\n", "-", ".",
    "union() {", "difference() {", "intersection() {", "group() {", "render() {", "color(\"red\") {",
    "multmatrix([[1, 0, 0, 1], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) {", "multmatrix([[0, 0], [0]])",
    "cube(size = [1, 2, 3], center = true);", "sphere($fn = 24, r = 1);", "cylinder(h = 2, r1 = 1, r2 = 0);",
    "polyhedron(points = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], faces = [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]]);",
    "import(file = \"x.stl\");", "linear_extrude(height = 1) square(1);", "teapot();",
    "$fn = ", "$fa = ", "$fs = ", "r = ", "h = ", "d = ", "size = ", "center = ", "points = ", "faces = ", "m = ", "c = ",
    "file = ", "1e9", "1e999", "-1e999", "3000", "-1", "0", "0.0", "1e-300", "2", "true", "false", "undef", "nan", "inf",
    '"\\x"', '"\\u12"', '"\\U10FFFF"', '"\\x00"', '"\\q"', '"bl\\x75e"', '"' + "a" * 300 + '.stl"', "[[[[[[", "]]]]]]",
]


@st.composite
def mutated_csg(draw):
    """A seed file under up to 8 edits: delete, insert, replace, repeat a span (up to 600 times), or nest all."""
    text = SEEDS[draw(st.sampled_from(sorted(SEEDS)))]
    piece = st.one_of(st.sampled_from(PIECES), st.text(max_size=6))
    for _ in range(draw(st.integers(0, 8))):
        op = draw(st.sampled_from(["delete", "insert", "replace", "repeat", "nest"]))
        i = draw(st.integers(0, len(text)))
        j = min(len(text), i + draw(st.integers(0, 40)))
        if op == "delete":
            text = text[:i] + text[j:]
        elif op == "insert":
            text = text[:i] + draw(piece) + text[i:]
        elif op == "replace":
            text = text[:i] + draw(piece) + text[j:]
        elif op == "repeat":
            text = text[:j] + text[i:j] * draw(st.integers(1, 600)) + text[j:]
        else:
            k = draw(st.integers(1, 600))
            text = draw(st.sampled_from(["union() {", "difference() {", "color(\"red\")", "group() {"])) * k + text + "}" * k
    return text


def check_one(text, tmp_dir):
    """The property: a CSG model, or OpenScadError carrying the file name, a line and a column."""
    with time_limit(PER_INPUT_SECONDS, "one input"):
        try:
            node = openscad.parse_csg(text, "fuzz.csg", tmp_dir)
            assert isinstance(node, CsgNode) and node.triangle_count <= openscad.MAX_TRIANGLES
            node.bounds()
        except openscad.OpenScadError as exc:
            assert exc.line >= 1 and exc.column >= 1 and str(exc).startswith(f"fuzz.csg:{exc.line}:{exc.column}: ")


_COMMON = dict(deadline=None, database=None, suppress_health_check=list(HealthCheck))


def test_the_seeds_are_read():
    # The unmodified examples: models, or a located refusal of an unsupported node / a missing imported mesh.
    assert len(SEEDS) >= 10
    models = 0
    for name, text in SEEDS.items():
        try:
            models += isinstance(openscad.parse_csg(text, name), CsgNode)
        except openscad.OpenScadError as exc:
            assert "cannot be drawn by image-space CSG" in str(exc) or "import()" in str(exc), str(exc)
    assert models >= 10


@settings(max_examples=50, derandomize=True, **_COMMON)
@given(text=mutated_csg())
def test_mutated_examples_give_a_model_or_a_located_error(text, tmp_path_factory):
    check_one(text, tmp_path_factory.getbasetemp())


def test_fuzz_for_longer(tmp_path):
    """`make fuzz`: fresh random rounds until CHIAROSCURO_FUZZ_SECONDS have passed, memory capped."""
    if not FUZZ_SECONDS:
        pytest.skip("set CHIAROSCURO_FUZZ_SECONDS (make fuzz) to fuzz for longer")
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    resource.setrlimit(resource.RLIMIT_AS, (FUZZ_MEMORY, hard))
    inputs = [0]

    @settings(max_examples=500, derandomize=False, **_COMMON)
    @given(text=mutated_csg())
    def one_round(text):
        inputs[0] += 1
        check_one(text, tmp_path)

    try:
        end, rounds = time.monotonic() + FUZZ_SECONDS, 0
        while time.monotonic() < end:
            one_round()
            rounds += 1
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
    print(f"fuzzed {inputs[0]} inputs in {rounds} rounds of up to 500, {FUZZ_SECONDS:.0f} s: no crash, no hang")
