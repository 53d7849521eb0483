"""The HTML gallery: one card per technique (image, passes, GPU ms per frame).

Chapters register their cards with `register_card`; `build_gallery(dir)`
renders every card and writes `index.html` beside the PNGs.
"""

from __future__ import annotations

import html
import statistics
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image

from .render import Recipe, Renderer, recipe_from_techniques
from .scene import demo_scene


@dataclass(frozen=True)
class Card:
    name: str
    title: str
    scene: str
    techniques: tuple = ("blinn-phong",)
    description: str = ""
    view: str = "color"  # "color" or a debug view: "normal", "depth", "object_id"


CARDS: list[Card] = []
#: Debug views chapters add: name -> fn(frame) -> H×W×3 floats in [0, 1].
DEBUG_VIEWS: dict = {}


def register_card(card: Card) -> Card:
    CARDS.append(card)
    return card


register_card(Card("blinn-phong", "Forward Blinn-Phong", "demo", ("blinn-phong",),
                   "Per-pixel Blinn-Phong with a directional, a point and a spot light; diffuse texture on the ground."))
register_card(Card("unlit", "Albedo (unlit)", "demo", ("unlit",), "Diffuse colour × texture + emissive, no lighting."))
register_card(Card("aov-normal", "AOV: world normals", "demo", ("blinn-phong",), "Frame.aov('normal') mapped to RGB = (n + 1) / 2.", "normal"))
register_card(Card("aov-depth", "AOV: eye-space depth", "demo", ("blinn-phong",), "Frame.depth, near = white, far = black, background dark blue.", "depth"))
register_card(Card("aov-object-id", "AOV: object id", "demo", ("blinn-phong",), "Frame.aov('object_id'), one hue per object.", "object_id"))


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
        raise ValueError(view)
    return (np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8)


def build_gallery(out_dir, width=640, height=480, frames=5, progress=print) -> Path:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    renderer = Renderer(width, height)
    entries = []
    scenes: dict = {}
    for card in CARDS:
        scene = scenes.get(card.scene) or scenes.setdefault(card.scene, demo_scene(card.scene))
        recipe = recipe_from_techniques(card.techniques)
        gpu_ms = []
        for _ in range(frames):
            frame = renderer.render(scene, scene.camera, recipe)
            gpu_ms.append(frame.timings["gpu_ms"])
        if card.view == "color":
            Image.fromarray(frame.image_array()[..., :3]).save(out / f"{card.name}.png")
        else:
            Image.fromarray(debug_image(frame, card.view)).save(out / f"{card.name}.png")
        entries.append((card, frame.passes, statistics.median(gpu_ms), scene.triangle_count))
        if progress:
            progress(f"  card {card.name}")
    rows = []
    for card, passes, ms, tris in entries:
        rows.append(
            f'<div class="card"><img src="{html.escape(card.name)}.png" width="{width // 2}">'
            f"<h2>{html.escape(card.title)}</h2><p>{html.escape(card.description)}</p>"
            f"<p class=meta>scene <b>{html.escape(card.scene)}</b> ({tris:,} triangles) · "
            f"technique <code>{html.escape('+'.join(card.techniques))}</code> · passes: {html.escape(', '.join(passes))} · "
            f"GPU {ms:.2f} ms per frame at {width}×{height}</p></div>"
        )
    adapter = html.escape(renderer.gpu.adapter.summary)
    (out / "index.html").write_text(
        "<!doctype html><meta charset=utf-8><title>chiaroscuro gallery</title>"
        "<style>body{font-family:sans-serif;background:#111;color:#ddd;margin:2em}"
        ".card{display:inline-block;vertical-align:top;width:340px;margin:10px;background:#1c1c22;padding:10px;border-radius:6px}"
        "img{width:100%}h2{font-size:1.05em;margin:.4em 0}.meta{font-size:.8em;color:#999}code{color:#fc8}</style>"
        f"<h1>chiaroscuro gallery</h1><p>Rendered on {adapter}.</p>" + "\n".join(rows),
        encoding="utf-8",
    )
    return out / "index.html"
