"""OpenSCAD models: the flattened CSG format (`.csg`) and, through the
`openscad` program, `.scad` files.

`openscad -o model.csg model.scad` writes the model's CSG tree with every
module, loop and variable evaluated: nested calls such as

    multmatrix([[1, 0, 0, 2], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) {
        difference() {
            cube(size = [2, 2, 2], center = true);
            sphere($fn = 0, $fa = 12, $fs = 2, r = 1.3);
        }
    }

Read here: multmatrix, cube, sphere, cylinder, polyhedron, union,
difference, intersection, group, render, color, import (a mesh file) and
the modifiers `#` `!` (drawn), `%` `*` (left out, as OpenSCAD's render
does).  Curved solids are tessellated exactly as OpenSCAD does from
`$fn`, `$fa`, `$fs` (tree.fragments).  Colours become each primitive's
material (innermost colour wins, sRGB converted to linear).  A malformed
file raises InputError naming the file, line and column.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from ...errors import InputError
from ...scene.material import Material
from . import tree as t

__all__ = ["parse_csg", "load_openscad", "scene_from_openscad", "OPENSCAD_SUFFIXES"]

OPENSCAD_SUFFIXES = (".csg", ".scad")
SUPPORTED = ("multmatrix", "cube", "sphere", "cylinder", "polyhedron", "union", "difference", "intersection", "group",
             "render", "color", "import")
#: OpenSCAD nodes this reader cannot turn into solids, with what to do instead.
_UNSUPPORTED = ("hull", "minkowski", "linear_extrude", "rotate_extrude", "surface", "projection", "offset", "text",
                "circle", "square", "polygon", "resize", "roof", "fill")
_UNSUPPORTED_HINT = ("render the model to a mesh with `openscad -o model.stl --render model.scad` and load that, "
                     "or import() the mesh")

_TOKEN = re.compile(r"""
    (?P<space>[ \t\r\n]+)
  | (?P<comment>//[^\n]*|/\*.*?\*/)
  | (?P<number>[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)
  | (?P<name>\$?[A-Za-z_][A-Za-z0-9_]*)
  | (?P<string>"(?:[^"\\]|\\.)*")
  | (?P<punct>[()\[\]{},;=#%!*])
""", re.VERBOSE | re.DOTALL)


class _Token:
    __slots__ = ("kind", "text", "line", "col")

    def __init__(self, kind, text, line, col):
        self.kind, self.text, self.line, self.col = kind, text, line, col


def _tokens(text: str, where: str):
    out = []
    pos, line, col = 0, 1, 1
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:
            if text.startswith("/*", pos):
                raise InputError(f"{where}:{line}:{col}: comment /* is never closed")
            raise InputError(f"{where}:{line}:{col}: unexpected character {text[pos]!r} in OpenSCAD CSG text")
        kind = m.lastgroup
        chunk = m.group()
        if kind not in ("space", "comment"):
            out.append(_Token(kind, chunk, line, col))
        newlines = chunk.count("\n")
        if newlines:
            line += newlines
            col = len(chunk) - chunk.rfind("\n")
        else:
            col += len(chunk)
        pos = m.end()
    out.append(_Token("end", "", line, col))
    return out


class _Parser:
    def __init__(self, text, where, base_dir):
        self.where = where
        self.base_dir = base_dir
        self.toks = _tokens(text, where)
        self.i = 0

    # -- tokens ------------------------------------------------------------------------
    def peek(self):
        return self.toks[self.i]

    def next(self):
        tok = self.toks[self.i]
        self.i += 1
        return tok

    def error(self, tok, message):
        return InputError(f"{self.where}:{tok.line}:{tok.col}: {message}")

    def expect(self, text, context):
        tok = self.next()
        if tok.text != text or tok.kind == "string":
            found = "the end of the file" if tok.kind == "end" else repr(tok.text)
            raise self.error(tok, f"expected {text!r} {context}, found {found}")
        return tok

    # -- grammar -----------------------------------------------------------------------
    def statements(self, closing=None):
        out = []
        while True:
            tok = self.peek()
            if tok.kind == "end":
                if closing is not None:
                    raise self.error(tok, f"missing {closing!r}: the file ends inside a block")
                return out
            if closing is not None and tok.text == closing:
                self.next()
                return out
            if tok.text == ";":
                self.next()
                continue
            node = self.statement()
            if node is not _SKIP:
                out.append(node)

    def statement(self):
        modifiers = set()
        while self.peek().kind == "punct" and self.peek().text in "#%!*":
            modifiers.add(self.next().text)
        tok = self.next()
        if tok.kind != "name":
            found = "the end of the file" if tok.kind == "end" else repr(tok.text)
            raise self.error(tok, f"expected an OpenSCAD node name (cube, sphere, difference, …), found {found}")
        if tok.text in _UNSUPPORTED:
            raise self.error(tok, f"OpenSCAD's {tok.text}() cannot be drawn by image-space CSG; {_UNSUPPORTED_HINT}")
        self.expect("(", f"after {tok.text}")
        args = self.arguments(tok.text)
        children = None
        nxt = self.peek()
        if nxt.text == ";":
            self.next()
            children = []
        elif nxt.text == "{":
            self.next()
            children = self.statements("}")
        elif nxt.kind == "end" or nxt.text in ("}", ")", ",", "]"):
            found = "the end of the file" if nxt.kind == "end" else repr(nxt.text)
            raise self.error(nxt, f"expected ';' or '{{' after {tok.text}(…), found {found}")
        else:
            children = [self.statement()]
            children = [c for c in children if c is not _SKIP]
        if "%" in modifiers or "*" in modifiers:
            return _SKIP
        return self.build(tok, args, children)

    def arguments(self, name):
        positional, named = [], {}
        if self.peek().text == ")":
            self.next()
            return positional, named
        while True:
            tok = self.peek()
            if tok.kind == "name" and self.toks[self.i + 1].text == "=":
                self.next()
                self.next()
                named[tok.text] = (self.value(), tok)
            else:
                positional.append((self.value(), tok))
            sep = self.next()
            if sep.text == ")":
                return positional, named
            if sep.text != ",":
                found = "the end of the file" if sep.kind == "end" else repr(sep.text)
                raise self.error(sep, f"expected ',' or ')' in the arguments of {name}(), found {found}")

    def value(self):
        tok = self.next()
        if tok.kind == "number":
            return float(tok.text)
        if tok.kind == "string":
            return bytes(tok.text[1:-1], "utf-8").decode("unicode_escape")
        if tok.kind == "name" and tok.text in ("true", "false", "undef"):
            return {"true": True, "false": False, "undef": None}[tok.text]
        if tok.text == "[":
            items = []
            if self.peek().text == "]":
                self.next()
                return items
            while True:
                items.append(self.value())
                sep = self.next()
                if sep.text == "]":
                    return items
                if sep.text != ",":
                    found = "the end of the file" if sep.kind == "end" else repr(sep.text)
                    raise self.error(sep, f"expected ',' or ']' in a vector, found {found}")
        if tok.text == "-" or tok.text == "+":
            raise self.error(tok, "expected a number")
        found = "the end of the file" if tok.kind == "end" else repr(tok.text)
        raise self.error(tok, f"expected a value (number, string, true/false or [vector]), found {found}")

    # -- nodes -------------------------------------------------------------------------
    def build(self, tok, args, children):
        name = tok.text
        source = f"{self.where}:{tok.line}:{tok.col}"
        positional, named = args

        def arg(key, index=None, default=None):
            if key in named:
                return named[key][0]
            if index is not None and index < len(positional):
                return positional[index][0]
            return default

        def number(key, index=None, default=None):
            v = arg(key, index, default)
            if v is None:
                return None
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                where = named.get(key, (None, tok))[1]
                raise self.error(where, f"{name}(): {key} must be a number, got {v!r}")
            return float(v)

        def fragments_of(r):
            return t.fragments(r, number("$fn", None, 0.0), number("$fa", None, 12.0), number("$fs", None, 2.0))

        if name == "cube":
            size = arg("size", 0, 1.0)
            try:
                s = np.broadcast_to(np.asarray(size, np.float64), (3,))
            except (ValueError, TypeError):
                raise self.error(tok, f"cube(): size must be a number or [x, y, z], got {size!r}") from None
            if np.any(s <= 0):
                return None  # OpenSCAD draws nothing for an empty cube
            return t.Primitive(t.cube_mesh(s, bool(arg("center", 1, False))), convex=True, name="cube", source=source)
        if name == "sphere":
            r = number("r", 0)
            if r is None and arg("d") is not None:
                r = number("d") / 2
            r = 1.0 if r is None else r
            if r <= 0:
                return None
            return t.Primitive(t.sphere_mesh(r, fragments_of(r)), convex=True, name="sphere", source=source)
        if name == "cylinder":
            h = number("h", 0, 1.0)
            r = number("r", None)
            d = number("d", None)
            base = r if r is not None else (d / 2 if d is not None else 1.0)
            r1 = number("r1", 1)
            r2 = number("r2", 2)
            if r1 is None:
                r1 = number("d1") / 2 if arg("d1") is not None else base
            if r2 is None:
                r2 = number("d2") / 2 if arg("d2") is not None else base
            if h <= 0 or r1 < 0 or r2 < 0 or (r1 == 0 and r2 == 0):
                return None
            mesh = t.cylinder_mesh(h, r1, r2, fragments_of(max(r1, r2)), bool(arg("center", 3, False)))
            return t.Primitive(mesh, convex=True, name="cylinder", source=source)
        if name == "polyhedron":
            points = arg("points", 0)
            faces = arg("faces", 1)
            if faces is None:
                faces = arg("triangles")
            if not isinstance(points, list) or not isinstance(faces, list):
                raise self.error(tok, "polyhedron() needs points = [[x, y, z], …] and faces = [[i, j, k, …], …]")
            convexity = arg("convexity", 2)
            declared = int(convexity) if isinstance(convexity, (int, float)) and not isinstance(convexity, bool) and convexity >= 1 else None
            try:
                pts = np.asarray(points, np.float64)
                polys = [[int(i) for i in f] for f in faces]
                return t.polyhedron(pts, polys, name="polyhedron", convexity=declared)._named("polyhedron", source)
            except (InputError, ValueError, TypeError) as exc:
                raise self.error(tok, f"polyhedron(): {exc}") from None
        if name == "multmatrix":
            m = arg("m", 0)
            try:
                mat = np.asarray(m, np.float64)
                if mat.shape == (3, 4):
                    mat = np.vstack([mat, [0, 0, 0, 1]])
                mat = t._matrix(mat, "multmatrix's matrix")
            except InputError as exc:
                raise self.error(tok, f"multmatrix(): {exc}") from None
            except (ValueError, TypeError):
                raise self.error(tok, "multmatrix(): m must be a 4x4 matrix [[…], […], […], […]]") from None
            body = self.combine("union", children, source)
            return None if body is None else body.transformed(mat)
        if name == "color":
            c = arg("c", 0)
            alpha = arg("alpha", 1)
            material = self.material(tok, c, alpha)
            body = self.combine("union", children, source)
            if body is None or material is None:
                return body
            return body.with_material(material)
        if name in ("union", "group", "render"):
            return self.combine("union", children, source)
        if name in ("difference", "intersection"):
            return self.combine(name, children, source)
        if name == "import":
            file = arg("file", 0)
            if not isinstance(file, str) or not file:
                raise self.error(tok, "import() needs file = \"mesh.stl\"")
            path = Path(file)
            if not path.is_absolute():
                path = self.base_dir / path
            from ...scene.loaders import load_mesh

            try:
                mesh = load_mesh(path)
                return t.Primitive(mesh, name=path.name, source=source)
            except InputError as exc:
                raise self.error(tok, f"import(): {exc}") from None
        raise self.error(tok, f"unknown OpenSCAD node {name}() (this reader knows {', '.join(SUPPORTED)})")

    def combine(self, op, children, source):
        kids = list(children)
        if op == "union":
            kids = [k for k in kids if k is not None]
            if not kids:
                return None
            return kids[0] if len(kids) == 1 else t.Union(*kids, source=source)
        if op == "intersection":
            if not kids or any(k is None for k in kids):
                return None
            return kids[0] if len(kids) == 1 else t.Intersection(*kids, source=source)
        if not kids or kids[0] is None:
            return None
        rest = [k for k in kids[1:] if k is not None]
        return kids[0] if not rest else t.Difference(kids[0], *rest, source=source)

    def material(self, tok, c, alpha):
        if c is None:
            return None
        if isinstance(c, str):
            from PIL import ImageColor

            try:
                rgb = np.array(ImageColor.getrgb(c)[:3], np.float64) / 255.0
            except ValueError:
                raise self.error(tok, f"color(): unknown colour name {c!r}") from None
        elif isinstance(c, list) and len(c) in (3, 4) and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in c):
            rgb = np.clip(np.array(c[:3], np.float64), 0, 1)
        else:
            raise self.error(tok, f"color(): c must be [r, g, b], [r, g, b, a] or a colour name, got {c!r}")
        linear = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
        return Material(diffuse=tuple(linear), specular=(0.2, 0.2, 0.2), shininess=32)


_SKIP = object()


def parse_csg(text: str, name: str = "<csg text>", base_dir=None):
    """The CSG node of OpenSCAD CSG text (the top level is a union); InputError with line:column on bad input."""
    if not isinstance(text, str):
        raise InputError(f"parse_csg needs the text of a .csg file, got {type(text).__name__}")
    parser = _Parser(text, name, Path(base_dir) if base_dir is not None else Path.cwd())
    body = parser.combine("union", parser.statements(), f"{name}:1:1")
    if body is None:
        raise InputError(f"{name} holds no solid (every node is empty, 2-D or disabled); there is nothing to draw")
    return body


def load_openscad(path):
    """A CSG node from a .csg file, or from a .scad file through the `openscad` program."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"no such file: {path}")
    suffix = path.suffix.lower()
    if suffix == ".csg":
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            raise InputError(f"{path} is not a text file; an OpenSCAD .csg file is plain text") from None
        return parse_csg(text, path.name, path.parent)
    if suffix != ".scad":
        raise InputError(f"OpenSCAD models end in .csg or .scad, got {path.name!r}")
    exe = shutil.which("openscad")
    if exe is None:
        raise InputError(
            f"reading {path.name} needs the openscad program, which is not installed (e.g. `apt-get install openscad`); "
            f"or export the tree elsewhere with `openscad -o {path.stem}.csg {path.name}` and render the .csg")
    with tempfile.TemporaryDirectory(prefix="chiaroscuro-scad-") as tmp:
        out = Path(tmp) / f"{path.stem}.csg"
        try:
            run = subprocess.run([exe, "-o", str(out), str(path.resolve())], capture_output=True, text=True, timeout=300,
                                 env={**os.environ, "DISPLAY": os.environ.get("DISPLAY", "")})
        except subprocess.TimeoutExpired:
            raise InputError(f"openscad took more than 5 minutes to export {path.name}") from None
        if run.returncode != 0 or not out.is_file():
            detail = (run.stderr or run.stdout).strip().splitlines()
            reason = next((line for line in detail if "ERROR" in line), detail[-1] if detail else f"exit status {run.returncode}")
            raise InputError(f"openscad could not export {path.name}: {reason}")
        return parse_csg(out.read_text(encoding="utf-8"), path.name, path.parent)


def scene_from_openscad(path):
    """A scene around an OpenSCAD model: z-up turned to y-up, two lights, a camera framing it."""
    from ... import math3d
    from ...scene import Camera, DirectionalLight, PointLight, Scene

    node = load_openscad(path)
    scene = Scene(background=(0.05, 0.05, 0.08), ambient=(0.15, 0.15, 0.15), name=Path(path).name)
    z_up = math3d.rotate((1, 0, 0), -90.0)
    scene.add(node, material=Material(diffuse=(0.85, 0.7, 0.25), specular=(0.3, 0.3, 0.3), shininess=32), transform=z_up,
              name=Path(path).stem)
    lo, hi = scene.bounds()
    centre, radius = (lo + hi) / 2, max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)
    fov = 40.0
    dist = radius / math.sin(math.radians(fov / 2)) * 1.05
    direction = np.array([0.55, 0.45, 1.0]) / np.linalg.norm([0.55, 0.45, 1.0])
    scene.add_light(DirectionalLight(direction=(-0.5, -1.0, -0.6), intensity=0.9))
    scene.add_light(PointLight(position=tuple(centre + direction * dist * 1.5 + np.array([0, radius, 0])), intensity=0.4))
    scene.camera = Camera.look_at(tuple(centre + direction * dist), tuple(centre), (0, 1, 0), fov_y=fov,
                                  near=max(dist - radius * 1.5, dist * 1e-3), far=None)
    return scene
