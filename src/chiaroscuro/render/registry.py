"""The technique registry: each technique folder hands the core one `Technique` record.

A record is plain data: the technique's options classes, its stage providers
`(recipe, scene) -> [Stage]`, its shading slots, its CLI names, gallery cards,
bench rows and figures, demo scenes, debug views and an optional frame driver.
`chiaroscuro.techniques.RECORDS` names every record once; the renderer, the
CLI, the gallery, the bench and the demo-scene lookup read them from here.
The types a record holds are defined here (or, for demo scenes, in
scene/demos.py), so a technique never imports gallery, bench, cli or viewer.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Callable, NamedTuple

from ..errors import InputError
from ..reference import checks
from ..scene.demos import CORE_DEMOS, Demo


class CliName(NamedTuple):
    """A name for the CLI's `-t` and the gallery: what it does, and the Recipe changes it makes (field -> value;
    a value may be an options object, e.g. {"shadows": ShadowMap(size=1024)})."""

    description: str
    changes: dict


class BenchRow(NamedTuple):
    """One row of `chiaroscuro bench`: a demo scene rendered with the recipe of these CLI names."""

    scene: str
    techniques: tuple


@dataclass(frozen=True)
class Card:
    """A gallery card: a demo scene rendered with CLI names, shown as its colour image or a debug view."""

    name: str
    title: str
    scene: str
    techniques: tuple = ("blinn-phong",)
    description: str = ""
    view: str = "color"  # "color" or a debug view: "normal", "depth", "object_id", or a record's debug_views
    #: The oracle the card's own frame is measured against (chiaroscuro.reference.checks), or None.
    check: object = None

    def command(self, width: int, height: int) -> str:
        """The `chiaroscuro render` command line that writes this card's image."""
        words = ["chiaroscuro", "render", self.scene, *(w for t in self.techniques for w in ("-t", t)),
                 "--size", f"{width}x{height}"]
        if self.view != "color":
            words += ["--view", self.view]
        return " ".join(words + ["-o", f"{self.name}.png"])


@dataclass(frozen=True)
class FrameDriver:
    """A frame made of several sub-frames (the accumulation buffer): `selects(recipe)` says whether the recipe asks
    for it; `run(renderer, plan, camera, encoder) -> FrameContext` encodes the frame with
    `renderer.encode_frame(plan, camera, encoder)` (once per sub-frame, or once into a recording it replays per
    sub-frame when every stage is Stage.camera_only), and returns the context of the frame's own camera."""

    name: str
    selects: Callable
    run: Callable


def _frozen_mapping(value) -> MappingProxyType:
    return MappingProxyType(dict(value))


@dataclass(frozen=True)
class Technique:
    """One technique folder's contribution to the core, as plain data (see the module docstring)."""

    name: str
    #: Options classes (render.recipe.Options subclasses): Recipe(shadows=ShadowMap(size=1024)).
    options: tuple = ()
    #: Stage providers, provider(recipe, scene) -> list[Stage], called for every frame (keep them cheap).
    stages: tuple = ()
    #: What this technique brings to the forward fragment (render/shading.py): its slot files (`Slot`: a
    #: kind's WGSL functions and bindings) and the binders of a material's own choices (`MaterialSlot`:
    #: Material.brdf = cs.Toon(...) -> the toon slot's fill).
    slots: tuple = ()
    #: CLI names: name -> CliName(description, recipe changes).
    cli_names: Mapping = field(default_factory=dict)
    cards: tuple = ()
    bench_rows: tuple = ()
    #: Bench figures that are not frames (bake speed, ...): fn() -> {"name", "value", "unit"}.
    bench_figures: tuple = ()
    demos: tuple = ()
    #: Debug views for cards and `render --view`: name -> fn(frame) -> H×W×3 floats in [0, 1].
    debug_views: Mapping = field(default_factory=dict)
    frame_driver: FrameDriver | None = None

    def __post_init__(self):
        object.__setattr__(self, "cli_names", _frozen_mapping({k: CliName(*v) for k, v in self.cli_names.items()}))
        object.__setattr__(self, "debug_views", _frozen_mapping(self.debug_views))
        for name in ("options", "stages", "slots", "cards", "bench_rows", "bench_figures", "demos"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        object.__setattr__(self, "bench_rows", tuple(BenchRow(s, tuple(t)) for s, t in self.bench_rows))
        problems = self.problems()
        if problems:
            raise InputError(f"technique record {self.name!r}: {problems[0]}; fix the record")

    def problems(self) -> list[str]:
        """What is malformed in this record alone (empty when well-formed)."""
        found = []
        if not (isinstance(self.name, str) and self.name):
            found.append("its name must be a non-empty string")
        found += [f"options {o!r} is not an Options class (render.recipe)" for o in self.options
                  if not (isinstance(o, type) and hasattr(o, "FLAT") and hasattr(o, "recipe_changes"))]
        found += [f"stage provider {p!r} is not callable" for p in self.stages if not callable(p)]
        from .shading import MaterialSlot, Slot

        found += [f"slot {s!r} is not a render.shading Slot or MaterialSlot" for s in self.slots
                  if not isinstance(s, (Slot, MaterialSlot))]
        found += [f"bench figure {f!r} is not callable" for f in self.bench_figures if not callable(f)]
        found += [f"card {c!r} is not a Card" for c in self.cards if not isinstance(c, Card)]
        found += [f"demo {d!r} is not a scene.demos.Demo" for d in self.demos if not isinstance(d, Demo)]
        found += [f"debug view {v!r} is not callable" for v, fn in self.debug_views.items() if not callable(fn)]
        found += [f"CLI name {n!r} has no description or changes that are not a dict" for n, (d, c) in self.cli_names.items()
                  if not (isinstance(d, str) and d and isinstance(c, dict))]
        if self.frame_driver is not None and not isinstance(self.frame_driver, FrameDriver):
            found.append(f"frame driver {self.frame_driver!r} is not a FrameDriver")
        return found


def _direct_vs_hdr(scene_name: str) -> dict:
    """The core's bench figure: a direct 8-bit frame against HDR + present (render/display.py)."""
    from .display import direct_vs_hdr  # display imports the recipe, which imports this module

    return direct_vs_hdr(scene_name)


#: The renderer's own record: the built-in shading models, the core's gallery cards, bench rows and demo scenes.
CORE = Technique(
    "core",
    cli_names={
        "blinn-phong": ("forward per-pixel Blinn-Phong shading, up to 16 lights", {"shading": "blinn-phong"}),
        "unlit": ("albedo only: diffuse colour × texture + emissive, no lights", {"shading": "unlit"}),
    },
    cards=(
        Card("blinn-phong", "Forward Blinn-Phong", "demo", ("blinn-phong",),
             "Per-pixel Blinn-Phong with a directional, a point and a spot light; diffuse texture on the ground.",
             check=checks.BLINN_PHONG),
        Card("unlit", "Albedo (unlit)", "demo", ("unlit",), "Diffuse colour × texture + emissive, no lighting.", check=checks.UNLIT),
        Card("aov-normal", "AOV: world normals", "demo", ("blinn-phong",), "Frame.aov('normal') mapped to RGB = (n + 1) / 2.",
             "normal", check=checks.NORMALS),
        Card("aov-depth", "AOV: eye-space depth", "demo", ("blinn-phong",),
             "Frame.depth, near = white, far = black, background dark blue.", "depth", check=checks.GEOMETRY),
        Card("aov-object-id", "AOV: object id", "demo", ("blinn-phong",), "Frame.aov('object_id'), one hue per object.",
             "object_id", check=checks.GEOMETRY),
    ),
    bench_rows=(("peer", ("blinn-phong",)), ("demo", ("blinn-phong",)), ("demo", ("unlit",))),
    bench_figures=(functools.partial(_direct_vs_hdr, "peer"), functools.partial(_direct_vs_hdr, "demo")),
    demos=CORE_DEMOS,
)

_RECORDS: list = [CORE]


def _clashes(record: Technique, others) -> list[str]:
    """Names `record` would take that `others` already have."""
    found = []
    for other in others:
        if other.name == record.name:
            found.append(f"the technique name {record.name!r}")
        for what, mine, theirs in (
            ("CLI name", record.cli_names, other.cli_names), ("card", [c.name for c in record.cards], [c.name for c in other.cards]),
            ("demo scene", [d.name for d in record.demos], [d.name for d in other.demos]),
            ("debug view", record.debug_views, other.debug_views),
            ("options class name", [o.__name__ for o in record.options], [o.__name__ for o in other.options]),
        ):
            found += [f"the {what} {n!r} (also {other.name!r}'s)" for n in mine if n in set(theirs)]
    return found


def register(record: Technique) -> Technique:
    """Add a record (chiaroscuro.techniques registers RECORDS); a name another record already has is refused."""
    if not isinstance(record, Technique):
        raise InputError(f"register needs a chiaroscuro Technique record, got {type(record).__name__}")
    if record in _RECORDS:
        return record
    clashes = _clashes(record, _RECORDS)
    if clashes:
        raise InputError(f"technique {record.name!r} cannot be registered: {clashes[0]} is taken; rename it")
    _RECORDS.append(record)
    return record


def unregister(record: Technique) -> None:
    if record in _RECORDS and record is not CORE:
        _RECORDS.remove(record)


@contextmanager
def registered(record: Technique):
    """`record` registered for the body of a `with` (tests, experiments), removed afterwards."""
    register(record)
    try:
        yield record
    finally:
        unregister(record)


def records() -> tuple:
    return tuple(_RECORDS)


# -- what the core reads ---------------------------------------------------------------------------------------
def cli_names() -> dict:
    return {name: entry for r in _RECORDS for name, entry in r.cli_names.items()}


def stage_providers() -> list:
    return [p for r in _RECORDS for p in r.stages]


def options_classes() -> list:
    return [o for r in _RECORDS for o in r.options]


def cards() -> list:
    return [c for r in _RECORDS for c in r.cards]


def bench_rows() -> list:
    return [row for r in _RECORDS for row in r.bench_rows]


def bench_figures() -> list:
    return [f for r in _RECORDS for f in r.bench_figures]


def debug_views() -> dict:
    return {name: fn for r in _RECORDS for name, fn in r.debug_views.items()}


def demos() -> dict:
    return {d.name: d for r in _RECORDS for d in r.demos}


def material_slot(kind: str, name: str):
    """The MaterialSlot a record brings for a material's choice `name` of slot `kind` (None: no record does)."""
    from .shading import MaterialSlot

    for r in _RECORDS:
        for s in r.slots:
            if isinstance(s, MaterialSlot) and s.kind == kind and s.name == name:
                return s
    return None


def slots() -> list:
    """Every Slot the records bring (their WGSL files), for the tests that compile each one."""
    from .shading import Slot

    return [s for r in _RECORDS for s in r.slots if isinstance(s, Slot)]


def frame_driver(recipe) -> FrameDriver | None:
    """The driver the recipe selects (None: one ordinary frame); two that both select it are an error."""
    chosen = [r.frame_driver for r in _RECORDS if r.frame_driver is not None and r.frame_driver.selects(recipe)]
    if len(chosen) > 1:
        raise InputError(f"the recipe asks for two frame drivers, {chosen[0].name} and {chosen[1].name}; choose one of them")
    return chosen[0] if chosen else None


def demo_scene_names() -> list[str]:
    return sorted(demos())


def demo_description(name: str) -> str:
    return demos()[name].description


def demo_scene(name: str):
    """A fresh built-in scene by name (see demo_scene_names())."""
    found = demos().get(name) if isinstance(name, str) else None
    if found is None:
        raise InputError(f"unknown scene {name!r}; built-in scenes: {', '.join(demo_scene_names())}")
    scene = found.build()
    scene.name = name
    return scene


class _Live:
    """A read-only view whose contents are `read()` now (so records registered later show up)."""

    def __init__(self, read: Callable):
        self._read = read

    def __getitem__(self, key):
        return self._read()[key]

    def __len__(self):
        return len(self._read())

    def __repr__(self):
        return repr(self._read())


class Listing(_Live, Sequence):
    """A read-only, always current list of what the records hold (bench.BENCH_ROWS, gallery.CARDS, ...)."""


class Table(_Live, Mapping):
    """A read-only, always current mapping of what the records hold (TECHNIQUES, gallery.DEBUG_VIEWS)."""

    def __iter__(self):
        return iter(self._read())
