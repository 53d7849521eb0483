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
file raises OpenScadError (an InputError) naming the file, line and column;
so do nesting deeper than MAX_NESTING and a model that would tessellate to
more than MAX_TRIANGLES triangles (counted before any mesh is built).
"""

from __future__ import annotations

import bisect
import gc
import math
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from ...errors import InputError
from ...scene.material import Material, srgb_to_linear
from . import tree as t

__all__ = ["parse_csg", "load_openscad", "scene_from_openscad", "OPENSCAD_SUFFIXES", "OpenScadError",
           "MAX_NESTING", "MAX_TRIANGLES"]

OPENSCAD_SUFFIXES = (".csg", ".scad")
SUPPORTED = ("multmatrix", "cube", "sphere", "cylinder", "polyhedron", "union", "difference", "intersection", "group",
             "render", "color", "import")
#: OpenSCAD nodes this reader cannot turn into solids, with what to do instead.
_UNSUPPORTED = ("hull", "minkowski", "linear_extrude", "rotate_extrude", "surface", "projection", "offset", "text",
                "circle", "square", "polygon", "resize", "roof", "fill")
_UNSUPPORTED_HINT = ("render the model to a mesh with `openscad -o model.stl --render model.scad` and load that, "
                     "or import() the mesh")

#: Deepest block nesting read.  OpenSCAD's own examples nest at most 23 levels (module_recursion.scad); the
#: CSG trees built from the file are walked recursively downstream, so the bound keeps them within Python's stack.
MAX_NESTING = 300
#: Deepest vector nesting read (matrices and polyhedron faces need 2).
MAX_VECTOR_NESTING = 32
#: Most triangles a model may tessellate to (all primitives, every instance counted): each triangle is drawn
#: several times per frame by image-space CSG, so a model past this cannot render in reasonable time or memory.
MAX_TRIANGLES = 2_000_000


class OpenScadError(InputError):
    """A malformed or unreadable OpenSCAD file; `where`, `line` and `column` locate the offending text."""

    def __init__(self, where: str, line: int, column: int, message: str):
        super().__init__(f"{where}:{line}:{column}: {message}")
        self.where, self.line, self.column = where, line, column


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
    """The tokens of `text` with their line and column (found by bisection on the line starts, so the
    scan itself stays in the regex engine)."""
    line_starts = [0] + [m.end() for m in re.finditer("\n", text)]
    out = []
    pos = 0
    for m in _TOKEN.finditer(text):
        start = m.start()
        if start != pos:
            break  # a character no token matches
        pos = m.end()
        kind = m.lastgroup
        if kind != "space" and kind != "comment":
            line = bisect.bisect_right(line_starts, start)
            out.append(_Token(kind, m.group(), line, start - line_starts[line - 1] + 1))
    line = bisect.bisect_right(line_starts, pos)
    col = pos - line_starts[line - 1] + 1
    if pos < len(text):
        if text.startswith("/*", pos):
            raise OpenScadError(where, line, col, "comment /* is never closed")
        if text[pos] == '"':
            raise OpenScadError(where, line, col, "string is never closed (a '\"' is missing)")
        raise OpenScadError(where, line, col, f"unexpected character {text[pos]!r} in OpenSCAD CSG text")
    out.append(_Token("end", "", line, col))
    return out


class _Parser:
    def __init__(self, text, where, base_dir, max_triangles=MAX_TRIANGLES):
        self.where = where
        self.base_dir = base_dir
        self.max_triangles = max_triangles
        self.triangles = 0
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
        return OpenScadError(self.where, tok.line, tok.col, message)

    def expect(self, text, context):
        tok = self.next()
        if tok.text != text or tok.kind == "string":
            found = "the end of the file" if tok.kind == "end" else repr(tok.text)
            raise self.error(tok, f"expected {text!r} {context}, found {found}")
        return tok

    # -- grammar -----------------------------------------------------------------------
    def statements(self):
        """The file's top-level nodes.  Iterative (an explicit stack of open nodes), so nesting depth costs
        no Python stack; MAX_NESTING bounds it for the recursive tree walks downstream."""
        top, stack = [], []
        while True:
            tok = self.peek()
            if not stack or stack[-1].block:  # inside a { … } list (or at the top): ';' and '}' allowed
                if tok.kind == "end":
                    if stack:
                        raise self.error(tok, "missing '}': the file ends inside a block")
                    return top
                if tok.kind == "punct" and tok.text == ";":
                    self.next()
                    continue
                if stack and tok.kind == "punct" and tok.text == "}":
                    self.next()
                    self.deliver(self.finish(stack.pop()), stack, top)
                    continue
            head = self.head(skipping=bool(stack) and stack[-1].skip)  # a frame's skip includes its ancestors'
            nxt = self.peek()
            if nxt.text == ";" and nxt.kind == "punct":
                self.next()
                self.deliver(self.finish(head), stack, top)
                continue
            if nxt.kind == "end" or nxt.text in ("}", ")", ",", "]", "="):
                found = "the end of the file" if nxt.kind == "end" else repr(nxt.text)
                raise self.error(nxt, f"expected ';' or '{{' after {head.tok.text}(…), found {found}")
            if len(stack) >= MAX_NESTING:
                raise self.error(head.tok, f"{head.tok.text}() is nested deeper than {MAX_NESTING} levels; flatten the "
                                           f"model (OpenSCAD's own examples nest 23 levels at most)")
            head.block = nxt.text == "{" and nxt.kind == "punct"
            if head.block:
                self.next()
            stack.append(head)  # a block's children follow, or (no brace) exactly one child statement

    def deliver(self, node, stack, top):
        """Hand a finished node to its parent; a parent without braces is finished by its one child."""
        while True:
            if not stack:
                if node is not _SKIP:
                    top.append(node)
                return
            parent = stack[-1]
            if node is not _SKIP:
                parent.children.append(node)
            if parent.block:
                return
            node = self.finish(stack.pop())

    def head(self, skipping):
        """Modifiers, name and arguments of a node: `#%name(args)`."""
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
        return _Open(tok, args, skipping or "%" in modifiers or "*" in modifiers)

    def finish(self, node):
        """The CSG node of a closed `_Open` (or _SKIP for a disabled one); any bad value is named by its node."""
        if node.skip:
            return _SKIP  # OpenSCAD's render leaves out % and * subtrees: not even built
        try:
            return self.build(node.tok, node.args, node.children)
        except OpenScadError:
            raise
        except InputError as exc:
            raise self.error(node.tok, f"{node.tok.text}(): {exc}") from None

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

    def value(self, depth=0):
        tok = self.next()
        if tok.kind == "number":
            return float(tok.text)
        if tok.kind == "string":
            return self.unescape(tok)
        if tok.kind == "name" and tok.text in ("true", "false", "undef"):
            return {"true": True, "false": False, "undef": None}[tok.text]
        if tok.text == "[":
            if depth >= MAX_VECTOR_NESTING:
                raise self.error(tok, f"vectors nested deeper than {MAX_VECTOR_NESTING} levels; a .csg file needs 2")
            items = []
            if self.peek().text == "]":
                self.next()
                return items
            while True:
                items.append(self.value(depth + 1))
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

    def unescape(self, tok):
        """A string literal's text with OpenSCAD's escapes (\\n \\t \\r \\" \\\\ \\xHH \\uHHHH \\UHHHHHH) applied."""
        def one(m):
            code = m.group()
            if code[1] in _SIMPLE_ESCAPES:
                return _SIMPLE_ESCAPES[code[1]]
            digits = code[2:]
            value = int(digits, 16) if digits else -1
            limit = 0x7F if code[1] == "x" else 0x10FFFF
            if value < 1 or value > limit or 0xD800 <= value <= 0xDFFF:
                raise self.error(tok, f"bad escape {code!r} in a string (OpenSCAD knows \\n \\t \\r \\\" \\\\ "
                                      f"\\x01-\\x7f \\uHHHH \\UHHHHHH); write a backslash as \\\\")
            return chr(value)
        return _ESCAPE.sub(one, tok.text[1:-1])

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
            self.spend(tok, named, 12)
            return t.Primitive(t.cube_mesh(s, bool(arg("center", 1, False))), convex=True, name="cube", source=source)
        if name == "sphere":
            r = number("r", 0)
            if r is None and arg("d") is not None:
                r = number("d") / 2
            r = 1.0 if r is None else r
            if r <= 0:
                return None
            n = fragments_of(r)
            self.spend(tok, named, t.sphere_triangle_count(n))
            return t.Primitive(t.sphere_mesh(r, n), convex=True, name="sphere", source=source)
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
            n = fragments_of(max(r1, r2))
            self.spend(tok, named, t.cylinder_triangle_count(n, cone=min(r1, r2) == 0))
            mesh = t.cylinder_mesh(h, r1, r2, n, bool(arg("center", 3, False)))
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
                self.spend(tok, named, sum(max(len(f) - 2, 0) for f in polys))
                return t.polyhedron(pts, polys, name="polyhedron", convexity=declared)._named("polyhedron", source)
            except (ValueError, TypeError, OverflowError) as exc:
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
            except (OSError, ValueError) as exc:  # a name too long for the OS, a NUL byte in it, …
                reason = getattr(exc, "strerror", None) or str(exc)
                raise self.error(tok, f"import(): cannot read {file!r} ({reason}); give the path of a mesh file") from None
            self.spend(tok, named, mesh.triangle_count)
            return t.Primitive(mesh, name=path.name, source=source)
        raise self.error(tok, f"unknown OpenSCAD node {name}() (this reader knows {', '.join(SUPPORTED)})")

    def spend(self, tok, named, triangles):
        """Count a primitive's triangles against MAX_TRIANGLES before its mesh is built (so $fn = 1e9 is refused
        at once, not after filling the memory)."""
        self.triangles += triangles
        if triangles > self.max_triangles:
            detail = ", ".join(f"{k} = {_number_text(named[k][0])}" for k in ("$fn", "$fa", "$fs") if k in named)
            raise self.error(tok, f"{tok.text}(){' with ' + detail if detail else ''} would have {triangles:,} triangles; a "
                                  f"model may have at most {self.max_triangles:,} — lower $fn (or raise $fa / $fs)")
        if self.triangles > self.max_triangles:
            raise self.error(tok, f"{tok.text}(): with it the model would have more than {self.max_triangles:,} triangles; "
                                  f"lower $fn (or raise $fa / $fs) or split the model")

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
        linear = srgb_to_linear(rgb)
        return Material(diffuse=tuple(linear), specular=(0.2, 0.2, 0.2), shininess=32)


_SKIP = object()


def _number_text(value):
    """1e9 as '1000000000', 0.5 as '0.5': how a user wrote the number."""
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e16:
        return str(int(value))
    return repr(value)
_SIMPLE_ESCAPES = {"n": "\n", "t": "\t", "r": "\r", '"': '"', "\\": "\\"}
_ESCAPE = re.compile(r"\\(?:x[0-9A-Fa-f]{2}|u[0-9A-Fa-f]{4}|U[0-9A-Fa-f]{6}|.)", re.DOTALL)


class _Open:
    """A node whose children are still being read: its name token, arguments, children so far."""

    __slots__ = ("tok", "args", "skip", "block", "children")

    def __init__(self, tok, args, skip):
        self.tok, self.args, self.skip, self.block, self.children = tok, args, skip, False, []


def parse_csg(text: str, name: str = "<csg text>", base_dir=None, *, max_triangles: int = MAX_TRIANGLES):
    """The CSG node of OpenSCAD CSG text (the top level is a union); OpenScadError (an InputError) with
    line:column on bad input, or when the model would tessellate to more than `max_triangles` triangles."""
    if not isinstance(text, str):
        raise InputError(f"parse_csg needs the text of a .csg file, got {type(text).__name__}")
    was_collecting = gc.isenabled()
    gc.disable()  # millions of small token/node objects and no cycles: the collector's rescans only cost time
    try:
        parser = _Parser(text, name, Path(base_dir) if base_dir is not None else Path.cwd(), max_triangles)
        body = parser.combine("union", parser.statements(), f"{name}:1:1")
    finally:
        if was_collecting:
            gc.enable()
    if body is None:
        raise OpenScadError(name, 1, 1, "the model holds no solid (every node is empty, 2-D or disabled); there is nothing to draw")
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
    from ...scene import DirectionalLight, PointLight, Scene
    from ...scene.framing import framing_camera

    node = load_openscad(path)
    scene = Scene(background=(0.05, 0.05, 0.08), ambient=(0.15, 0.15, 0.15), name=Path(path).name)
    z_up = math3d.rotate((1, 0, 0), -90.0)
    scene.add(node, material=Material(diffuse=(0.85, 0.7, 0.25), specular=(0.3, 0.3, 0.3), shininess=32), transform=z_up,
              name=Path(path).stem)
    # The shared framing camera (near/far following the scene, and a sentence for a model too big to frame).
    scene.camera = framing_camera(scene, fov_y=40.0, direction=(0.55, 0.45, 1.0))
    lo, hi = scene.bounds()
    centre, radius = (lo + hi) / 2, max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)
    scene.add_light(DirectionalLight(direction=(-0.5, -1.0, -0.6), intensity=0.9))
    scene.add_light(PointLight(position=tuple(centre + (scene.camera.eye - centre) * 1.5 + np.array([0, radius, 0])), intensity=0.4))
    return scene
