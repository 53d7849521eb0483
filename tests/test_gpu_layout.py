"""One declaration per struct: its numpy layout follows WGSL's alignment rules, and naga agrees.

Two references that share no code with gpu/layout.py: offsets worked out by hand from the WGSL spec's
alignment table (vec3 aligns to 16, a matCxR is C columns of vecR, an array's stride is its element size
rounded up to its alignment, a struct's size rounds up to its alignment), and the GPU itself: a compute
shader compiled by naga reads every scalar of a struct that numpy filled, so a wrong offset reads a
wrong value.
"""

import re

import numpy as np
import pytest

from chiaroscuro.errors import ChiaroscuroError
from chiaroscuro.gpu import get_gpu
from chiaroscuro.gpu.flags import BU
from chiaroscuro.gpu.layout import GENERATED, Array, Struct, generated_include
from chiaroscuro.gpu.shaders import load_wgsl
from chiaroscuro.render import uniforms
from chiaroscuro.techniques.shadows import planar, shadow_map

from compute_probe import dispatch_once

MIXED = Struct("Mixed", (("a", "f32"), ("b", "vec3<f32>"), ("c", "f32"), ("d", "vec2<f32>")))
MATRIX_THEN_SCALAR = Struct("MatrixThenScalar", (("m", "mat4x4<f32>"), ("x", "u32")))
VEC3_ARRAY = Struct("Vec3Array", (("s", "f32"), ("arr", Array("vec3<f32>", 3)), ("t", "i32")))
NESTED = Struct("Nested", (("m3", "mat3x3<f32>"), ("v", "vec2<f32>"), ("inner", MIXED), ("k", "i32"),
                           ("m2", "mat2x2<f32>")))
SCALAR_ARRAY = Struct("ScalarArray", (("x", "vec2<f32>"), ("ys", Array("f32", 5)), ("z", "vec2<u32>")))

#: (struct, {field: offset}, size, alignment), from the WGSL spec's rules by hand.
BY_HAND = [
    (MIXED, {"a": 0, "b": 16, "c": 28, "d": 32}, 48, 16),  # c packs into b's last 4 bytes; 40 rounds to 48
    (MATRIX_THEN_SCALAR, {"m": 0, "x": 64}, 80, 16),
    (VEC3_ARRAY, {"s": 0, "arr": 16, "t": 64}, 80, 16),  # vec3 elements at a stride of 16
    (NESTED, {"m3": 0, "v": 48, "inner": 64, "k": 112, "m2": 120}, 144, 16),  # mat3x3: 3 × 16; mat2x2 aligns to 8
    (SCALAR_ARRAY, {"x": 0, "ys": 8, "z": 32}, 40, 8),  # f32 array stride 4; z aligns to 8
]


@pytest.mark.parametrize("struct, offsets, size, align", BY_HAND, ids=[s.name for s, *_ in BY_HAND])
def test_offsets_follow_wgsl_alignment_rules(struct, offsets, size, align):
    assert struct.offsets() == offsets
    assert struct.size == struct.dtype.itemsize == size
    assert struct.align == align


def test_shared_uniform_layouts_keep_their_sizes():
    assert uniforms.FRAME_DTYPE.itemsize == 1200 and uniforms.OBJECT_DTYPE.itemsize == 208
    assert shadow_map.LOOKUP_DTYPE.itemsize == shadow_map.RECORD_STRIDE  # one uniform-offset step per light
    assert planar.RECORD_DTYPE.itemsize <= planar.RECORD_STRIDE


def test_generated_wgsl_is_what_the_shaders_include():
    text = load_wgsl("render/shaders/common.wgsl")
    for struct in (uniforms.LIGHT, uniforms.FRAME, uniforms.OBJECT):
        assert struct.wgsl() in text
    assert "lights: array<Light, 16>," in uniforms.FRAME.wgsl()
    assert shadow_map.MAP_LOOKUP.wgsl() in load_wgsl(shadow_map.SHADER)
    assert planar.PLANAR_SHADOW.wgsl() in load_wgsl(planar.SHADER)


def test_bad_declarations_are_refused():
    with pytest.raises(ChiaroscuroError, match="unknown or unsupported WGSL type"):
        Struct("Bad", (("x", "vec5<f32>"),))
    with pytest.raises(ChiaroscuroError, match="declares a field twice"):
        Struct("Twice", (("x", "f32"), ("x", "u32")))
    generated_include("tests/probe_layout.wgsl", (MIXED,), __name__)
    try:
        generated_include("tests/probe_layout.wgsl", (MIXED,), __name__)  # the same text again is fine
        with pytest.raises(ChiaroscuroError, match="two different declarations"):
            generated_include("tests/probe_layout.wgsl", (MIXED, MATRIX_THEN_SCALAR), __name__)
    finally:
        del GENERATED["tests/probe_layout.wgsl"]


# -- the GPU's view: naga lays the struct out, the shader reads each scalar back -------------------------------
_VECTOR = re.compile(r"^vec([234])<(f32|i32|u32)>$")
_MATRIX = re.compile(r"^mat([234])x([234])<f32>$")


def _leaves(kind, expr, index):
    """(WGSL expression, scalar type, numpy index path) of every scalar inside a value of type `kind`."""
    if isinstance(kind, Struct):
        for name, member, _ in kind.fields:
            yield from _leaves(member, f"{expr}.{name}", index + (name,))
    elif isinstance(kind, Array):
        for i in range(kind.count):
            yield from _leaves(kind.element, f"{expr}[{i}]", index + (i,))
    elif m := _VECTOR.match(kind):
        for j in range(int(m.group(1))):
            yield f"{expr}[{j}]", m.group(2), index + (j,)
    elif m := _MATRIX.match(kind):
        for c in range(int(m.group(1))):
            for r in range(int(m.group(2))):
                yield f"{expr}[{c}][{r}]", "f32", index + (c, r)
    else:
        yield expr, kind, index


def _store(record, index, value):
    """record[index...] = value, through numpy's named fields and sub-array axes."""
    *path, last = index
    target = record
    for step in path:
        target = target[step]
    target[last] = value


@pytest.mark.parametrize("struct", [s for s, *_ in BY_HAND] + [
    uniforms.FRAME, uniforms.OBJECT, shadow_map.MAP_LOOKUP, planar.PLANAR_SHADOW], ids=lambda s: s.name)
def test_naga_reads_every_scalar_where_numpy_put_it(struct):
    gpu = get_gpu()
    leaves = list(_leaves(struct, "data", ()))
    record = np.zeros((), struct.dtype)
    expected = np.zeros(len(leaves), np.uint32)
    for k, (_, scalar, index) in enumerate(leaves):
        value = {"f32": np.float32(k + 1), "i32": np.int32(-(k + 1)), "u32": np.uint32(k + 1)}[scalar]
        _store(record, index, value)
        expected[k] = np.array(value).view(np.uint32)
    nested = [s.wgsl() for s in (uniforms.LIGHT, MIXED) if s is not struct]
    body = "\n".join(f"    out[{k}] = {expr if scalar == 'u32' else f'bitcast<u32>({expr})'};"
                     for k, (expr, scalar, _) in enumerate(leaves))
    code = "\n".join(nested + [struct.wgsl(),
                               "@group(0) @binding(0) var<storage, read> data: " + struct.name + ";",
                               "@group(0) @binding(1) var<storage, read_write> out: array<u32>;",
                               "@compute @workgroup_size(1) fn main() {", body, "}"])
    source = gpu.buffer(record.tobytes(), BU.STORAGE)
    out = gpu.buffer(usage=BU.STORAGE | BU.COPY_SRC, size=4 * len(leaves))
    dispatch_once(gpu, code, [source, out])  # naga compiles the generated struct text here
    got = np.frombuffer(gpu.queue.read_buffer(out), np.uint32)
    np.testing.assert_array_equal(got, expected)
