"""Host-shareable structs declared once: the numpy dtype and the WGSL struct text both come from one list.

As in pygfx, where a uniform layout is one Python declaration: each field is (name, WGSL type, comment);
`Struct.dtype` lays it out by WGSL's alignment rules (WGSL spec §"Alignment and Size": vec3 aligns to 16
bytes, a matCxR is C columns of vecR, an array's stride is its element size rounded up to its alignment,
a struct aligns to its widest member and its size rounds up to that), and `Struct.wgsl()` writes the struct.
`generated_include(path, *structs)` makes those structs a WGSL file the shader loader resolves like any
other (`#include "uniforms.wgsl"`), so no shader states a layout by hand and no shader text is templated.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..errors import ChiaroscuroError

#: Scalar WGSL types -> numpy type.
_SCALARS = {"f32": "<f4", "i32": "<i4", "u32": "<u4"}
_VECTOR = re.compile(r"^vec([234])<(f32|i32|u32)>$")
_MATRIX = re.compile(r"^mat([234])x([234])<f32>$")


@dataclass(frozen=True)
class Array:
    """array<element, count>: a fixed-size array of a scalar, vector, matrix or struct."""

    element: object
    count: int

    def wgsl(self) -> str:
        return f"array<{_type_name(self.element)}, {self.count}>"


@dataclass(frozen=True)
class Struct:
    """A WGSL struct: name and fields (name, type, comment); a type is a WGSL type name, an Array or a Struct."""

    name: str
    fields: tuple

    def __post_init__(self):
        object.__setattr__(self, "fields", tuple((f + ("",))[:3] for f in self.fields))
        names = [f[0] for f in self.fields]
        if len(set(names)) != len(names):
            raise ChiaroscuroError(f"struct {self.name} declares a field twice: {names}")
        for _, kind, _ in self.fields:
            _layout(kind)  # an unknown type fails here, where the struct is declared

    @property
    def dtype(self) -> np.dtype:
        return _layout(self)[2]

    @property
    def align(self) -> int:
        return _layout(self)[0]

    @property
    def size(self) -> int:
        return _layout(self)[1]

    def offsets(self) -> dict:
        return {name: self.dtype.fields[name][1] for name, _, _ in self.fields}

    def wgsl(self) -> str:
        width = max(len(f"{n}: {_type_name(k)},") for n, k, _ in self.fields)
        lines = [f"struct {self.name} {{"]
        for name, kind, comment in self.fields:
            text = f"{name}: {_type_name(kind)},"
            first, *more = comment.split("\n") if comment else [""]
            lines.append(f"    {text:<{width}}  // {first}" if first else f"    {text}")
            lines += [f"    {'':<{width}}  // {line}" for line in more]  # a comment of several lines
        return "\n".join(lines + ["};"])


def _type_name(kind) -> str:
    if isinstance(kind, Struct):
        return kind.name
    if isinstance(kind, Array):
        return kind.wgsl()
    return kind


def _round_up(align: int, n: int) -> int:
    return (n + align - 1) // align * align


def _layout(kind) -> tuple:
    """(alignment, size, numpy dtype) of a WGSL type in a host-shareable (uniform/storage) buffer."""
    if isinstance(kind, Struct):
        offset, align, names, formats, offsets = 0, 1, [], [], []
        for name, member, _ in kind.fields:
            m_align, m_size, m_dtype = _layout(member)
            offset = _round_up(m_align, offset)
            names.append(name), formats.append(m_dtype), offsets.append(offset)
            offset += m_size
            align = max(align, m_align)
        size = _round_up(align, offset)
        return align, size, np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": size})
    if isinstance(kind, Array):
        e_align, e_size, e_dtype = _layout(kind.element)
        stride = _round_up(e_align, e_size)
        if stride != e_dtype.itemsize:  # only vec3 (12 bytes, stride 16): its padding lane shows, as (count, 4)
            e_dtype = np.dtype((e_dtype.base, (stride // e_dtype.base.itemsize,)))
        return e_align, stride * kind.count, np.dtype((e_dtype, (kind.count,)))
    if kind in _SCALARS:
        return 4, 4, np.dtype(_SCALARS[kind])
    if m := _VECTOR.match(kind):
        n, scalar = int(m.group(1)), m.group(2)
        return (8 if n == 2 else 16), 4 * n, np.dtype((_SCALARS[scalar], (n,)))
    if m := _MATRIX.match(kind):
        columns, rows = int(m.group(1)), int(m.group(2))
        col_align = 8 if rows == 2 else 16
        # Column-major: `columns` column vectors, each padded to its alignment (mat3x3: 3 × 16 bytes).
        return col_align, columns * col_align, np.dtype(("<f4", (columns, col_align // 4)))
    raise ChiaroscuroError(f"unknown or unsupported WGSL type {kind!r} in a struct declaration")


#: Package path -> WGSL text of the generated includes (gpu/shaders.py reads these before files).
GENERATED: dict[str, str] = {}


def generated_include(path: str, structs: tuple, origin: str) -> str:
    """Register `structs` as the WGSL file `path` (a package path, e.g. "render/shaders/uniforms.wgsl");
    `origin` names the module that declares them, for the file's first line."""
    text = "\n\n".join([f"// Generated by gpu/layout.py from the declarations in {origin}: edit those."]
                       + [s.wgsl() for s in structs]) + "\n"
    return register_generated(path, text)


def register_generated(path: str, text: str) -> str:
    """Make `text` the WGSL include `path` (gpu/shaders.py reads registered paths before files): a file
    written from a declaration (structs here, the forward pass's vertex outputs in render/varyings.py)."""
    if GENERATED.get(path, text) != text:
        raise ChiaroscuroError(f"two different declarations of the generated WGSL include {path}")
    GENERATED[path] = text
    return text
