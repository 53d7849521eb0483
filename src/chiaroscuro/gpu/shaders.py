"""WGSL files from package data, with `#include "file.wgsl"`.

A shader is named by its package path, e.g. ``"render/forward.wgsl"``.
Includes resolve relative to the including file first, then to the shared
folder ``render/shaders/``.  Each file is included once per module (a
second ``#include`` of the same file is dropped), so shared structs can be
pulled in by several includes.  Switches are WGSL ``override`` constants,
given per pipeline, never string templates.  Struct layouts shared with numpy come
from generated includes (gpu/layout.py): a path registered there is read like a file.
"""

from __future__ import annotations

import re
from functools import lru_cache
from importlib import resources
from pathlib import PurePosixPath

from ..errors import ChiaroscuroError
from .layout import GENERATED

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.MULTILINE)
_SHARED = PurePosixPath("render/shaders")


def _read(path: PurePosixPath) -> str | None:
    if str(path) in GENERATED:
        return GENERATED[str(path)]
    node = resources.files("chiaroscuro").joinpath(*path.parts)
    return node.read_text(encoding="utf-8") if node.is_file() else None


def _resolve(path: PurePosixPath, seen: set, stack: tuple) -> str:
    if path in stack:
        raise ChiaroscuroError(f"WGSL include cycle: {' -> '.join(map(str, stack + (path,)))}")
    text = _read(path)
    if text is None:
        raise ChiaroscuroError(f"WGSL file not found in the package: {path}")
    seen.add(path)

    def replace(match: re.Match) -> str:
        name = match.group(1)
        for candidate in (path.parent / name, _SHARED / name):
            if _read(candidate) is not None:
                if candidate in seen:
                    return f"// (already included: {candidate})"
                return f"// begin {candidate}\n{_resolve(candidate, seen, stack + (path,))}\n// end {candidate}"
        raise ChiaroscuroError(f"{path}: cannot find included WGSL file {name!r}")

    return _INCLUDE.sub(replace, text)


@lru_cache(maxsize=None)
def load_wgsl(name) -> str:
    """The full source of a package WGSL file with its includes expanded; or, for a tuple of files, one
    module of them all (an assembled shader: the forward pass and its slot files, render/shading.py),
    each shared include appearing once."""
    if isinstance(name, str):
        return _resolve(PurePosixPath(name), set(), ())
    seen: set = set()
    return "\n".join(_resolve(PurePosixPath(part), seen, ()) for part in name if PurePosixPath(part) not in seen)


def shader_module(gpu, name):
    """A compiled shader module (cached per device) of a file or of an assembled tuple of files."""
    cache = gpu.cache("shader_modules")
    module = cache.get(name)
    if module is None:
        module = gpu.device.create_shader_module(label=name if isinstance(name, str) else "+".join(name), code=load_wgsl(name))
        cache[name] = module
    return module
