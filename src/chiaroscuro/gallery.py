"""The HTML gallery: one card per technique (image, passes, GPU ms per frame).

The cards are the technique records' (render/registry.py; Card is defined
there); `build_gallery(dir)` renders every card and writes `index.html` beside the PNGs.  A card with a
`check` (chiaroscuro.reference.checks) shows the oracle it is checked
against and the agreement measured on its own frame when the gallery was
built; every card shows the `chiaroscuro render` command that reproduces it.
"""

from __future__ import annotations

import html
import statistics
from pathlib import Path

import numpy as np
from PIL import Image

from .reference import checks
from .errors import InputError, OutputError
from .files import check_output_folder
from .render import Renderer, recipe_from_techniques, registry
from .render.registry import Card, demo_scene


#: Every record's gallery cards, in registration order (render/registry.py), always current.
CARDS = registry.Listing(registry.cards)
#: Debug views the records add: name -> fn(frame) -> H×W×3 floats in [0, 1].
DEBUG_VIEWS = registry.Table(registry.debug_views)


def view_names() -> tuple:
    """The pictures a card (or `chiaroscuro render --view`) can show: the colour image or a debug view."""
    return ("color", "normal", "depth", "object_id", *DEBUG_VIEWS)


def debug_image(frame, view: str) -> np.ndarray:
    """An 8-bit RGB picture of a debug view."""
    if view == "normal":
        n = frame.aov("normal")
        img = np.where(np.isnan(n), 0.1, (n + 1) / 2)
    elif view == "depth":
        d = frame.depth
        finite = np.isfinite(d)
        lo, hi = (np.percentile(d[finite], [1, 99]) if finite.any() else (0, 1))
        t = np.clip((d - lo) / max(hi - lo, 1e-9), 0, 1)
        img = np.where(finite[..., None], (1 - t)[..., None].repeat(3, -1), np.array([0.05, 0.05, 0.2]))
    elif view == "object_id":
        ids = frame.aov("object_id")
        hue = (ids * 0.618034) % 1.0
        rgb = np.stack([np.abs(hue * 6 - 3) - 1, 2 - np.abs(hue * 6 - 2), 2 - np.abs(hue * 6 - 4)], -1)
        img = np.where((ids >= 0)[..., None], np.clip(rgb, 0, 1) * 0.8 + 0.2, 0.0)
    elif view in DEBUG_VIEWS:
        img = DEBUG_VIEWS[view](frame)
    else:
        raise InputError(f"unknown view {view!r}; choose one of {', '.join(view_names())}")
    return (np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8)


def card_image(frame, card: Card) -> np.ndarray:
    """The card's 8-bit RGB picture: the frame's image or its debug view."""
    return frame.image_array()[..., :3] if card.view == "color" else debug_image(frame, card.view)


def _check_html(card: Card, measure) -> str:
    if card.check is None:
        return "<p class=check>No oracle is measured on this frame; the test suite checks this technique on its own scenes.</p>"
    mark = "✓" if measure.ok else "✗"
    return (f'<p class="check {"ok" if measure.ok else "bad"}">{mark} <b>{html.escape(measure.figure)}</b> — '
            f"checked against {html.escape(card.check.oracle)}: {html.escape(measure.sentence)}</p>")


def build_gallery(out_dir, width=640, height=480, frames=5, progress=print, cards=None) -> Path:
    """Render every card (or the named `cards`) into `out_dir`, check each against its oracle, write index.html."""
    out = check_output_folder(out_dir, "gallery's output folder")
    renderer = Renderer(width, height)  # a bad size fails before the folder is made
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the gallery's output folder {out}: {(exc.strerror or str(exc)).lower()}") from None
    chosen = [c for c in CARDS if cards is None or c.name in cards]
    entries = []
    scenes: dict = {}
    for card in chosen:
        scene = scenes.get(card.scene) or scenes.setdefault(card.scene, demo_scene(card.scene))
        recipe = recipe_from_techniques(card.techniques)
        gpu_ms = []
        for _ in range(frames):
            frame = renderer.render(scene, scene.camera, recipe)
            gpu_ms.append(frame.timings["gpu_ms"])
        Image.fromarray(card_image(frame, card)).save(out / f"{card.name}.png")
        measure = card.check.measure(frame, scene) if card.check is not None else None
        entries.append((card, frame.passes, statistics.median(gpu_ms), scene.triangle_count, measure))
        if progress:
            progress(f"  card {card.name}" + (f": {measure.figure} against the oracle" if measure else ""))
    rows = []
    for card, passes, ms, tris, measure in entries:
        name = html.escape(card.name)
        rows.append(
            f'<div class="card" id="{name}"><a href="{name}.png" title="full size ({width}×{height})">'
            f'<img src="{name}.png" alt="{html.escape(card.title)}"></a>'
            f"<h2>{html.escape(card.title)}</h2><p>{html.escape(card.description)}</p>{_check_html(card, measure)}"
            f"<p class=meta>scene <b>{html.escape(card.scene)}</b> ({tris:,} triangles) · passes: {html.escape(', '.join(passes))} · "
            f"GPU {ms:.2f} ms per frame at {width}×{height}</p>"
            f"<pre>{html.escape(card.command(width, height))}</pre></div>"
        )
    adapter = html.escape(renderer.gpu.adapter.summary)
    (out / "index.html").write_text(
        "<!doctype html><meta charset=utf-8><title>chiaroscuro gallery</title>"
        "<style>body{font-family:sans-serif;background:#111;color:#ddd;margin:2em}"
        ".card{display:inline-block;vertical-align:top;width:340px;margin:10px;background:#1c1c22;padding:10px;border-radius:6px}"
        "img{width:100%}h2{font-size:1.05em;margin:.4em 0}.meta{font-size:.8em;color:#999}code{color:#fc8}"
        ".check{font-size:.8em}.ok b{color:#8d8}.bad b{color:#f88}"
        "pre{font-size:.72em;color:#fc8;white-space:pre-wrap;word-break:break-all;margin:.4em 0 0}</style>"
        f"<h1>chiaroscuro gallery</h1><p>Rendered on {adapter}. Click an image for full size; each card's command reproduces it.</p>"
        + "\n".join(rows),
        encoding="utf-8",
    )
    return out / "index.html"
