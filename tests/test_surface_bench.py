"""The surface bench (techniques/surface/scenes.py): a row for every surface slot, on the same plane as the plain
row, and a normal map that is the bump map's height field's own normal (so the two rows shade alike)."""

from __future__ import annotations

import numpy as np

from chiaroscuro.render import registry
from chiaroscuro.render.shading import MaterialSlot
from chiaroscuro.techniques.surface import scenes


def test_every_surface_slot_has_its_bench_row_after_plain():
    slots = {s.name for r in registry.records() for s in r.slots if isinstance(s, MaterialSlot) and s.kind == "surface"}
    assert {"normal-map", "bump-map"} <= slots
    rows = [row.scene for row in registry.bench_rows() if row.scene.startswith("surface-bench-")]
    assert set(scenes.VARIANTS.values()) <= slots  # a variant row runs a real slot with other settings
    named = slots | set(scenes.VARIANTS)
    assert rows[0] == scenes.scene_name("plain") and set(rows[1:]) == {scenes.scene_name(s) for s in named}
    assert len(scenes.COMPARISONS) == len(named) and set(scenes.COMPARISONS) <= set(scenes.BENCH_FIGURES)
    planes = [registry.demo_scene(name) for name in rows]
    for plane in planes[1:]:  # the same mesh, camera and lights: only the surface choice differs
        assert np.array_equal(plane.objects[0].mesh.vertices, planes[0].objects[0].mesh.vertices)
        assert np.array_equal(plane.camera.view, planes[0].camera.view) and plane.lights == planes[0].lights
        assert plane.objects[0].material.surface != planes[0].objects[0].material.surface


def test_the_bench_normal_map_is_the_height_fields_normal():
    """Decoded, the normal map is normalize(−depth·∂h/∂u, −depth·∂h/∂v, uv_scale) of the sum of sines, its
    derivatives taken analytically: its central differences one texel apart (the bump slot's too) are within 6e-3
    of them, the error of the finest sine (27 cycles over 256 texels)."""
    texels = scenes.HEIGHT_TEXELS
    c = (np.arange(texels) + 0.5) / texels
    u, v = np.meshgrid(c, 1.0 - c)
    phase = [2 * np.pi * (ku * u + kv * v) + p for ku, kv, _, p in scenes.SINES]
    raw = sum(a * np.sin(x) for (_, _, a, _), x in zip(scenes.SINES, phase))
    span = raw.max() - raw.min()
    h_u = sum(a * 2 * np.pi * ku * np.cos(x) for (ku, _, a, _), x in zip(scenes.SINES, phase)) / span
    h_v = sum(a * 2 * np.pi * kv * np.cos(x) for (_, kv, a, _), x in zip(scenes.SINES, phase)) / span
    want = np.stack([-scenes.DETAIL_DEPTH * h_u, -scenes.DETAIL_DEPTH * h_v, np.full_like(h_u, scenes.PLANE_SIZE)], -1)
    want /= np.linalg.norm(want, axis=-1, keepdims=True)
    h = scenes.height_field()
    np.testing.assert_allclose(h, (raw - raw.min()) / span, atol=1e-6)
    got = scenes.normal_map_of(h, scenes.DETAIL_DEPTH, scenes.PLANE_SIZE) * 2 - 1
    tilt = np.degrees(np.arccos(want[..., 2])).max()
    assert tilt > 5 and np.abs(got - want).max() < 6e-3
