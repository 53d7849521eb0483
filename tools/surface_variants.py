"""Where a surface-detail slot's cost goes: shader variants of the slot, each with one piece taken out (a read
replaced by arithmetic, the frame rebuild, the moved position, the early stop...), timed against plain
Blinn-Phong on the bench plane (techniques/surface/scenes.py) with their frames interleaved on one Renderer
(variant order reversed every round), so a shared machine's load hits all of them alike.

A variant is the slot's WGSL with text replaced (registered as generated includes under a folder of its own,
so the package's files are untouched) and optionally module attributes swapped while its frames are drawn
(another texture format, another sampler).  Variants change the image: they measure cost, not correctness.
Per variant: median GPU ms, the median of per-round ratios to plain with p25-p75, the CPU-time ratio, and the
largest 8-bit difference from the set's first detail variant.  Usage:
    python tools/surface_variants.py offset|occlusion|distance|normal|frame|sampler [--frames 10]"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import statistics
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np

from chiaroscuro.gpu.layout import GENERATED
from chiaroscuro.render.comparison import quartiles
from chiaroscuro.render.renderer import Renderer
from chiaroscuro.techniques.surface import distance_map, maps, parallax, scenes
from chiaroscuro.scene.material import Parallax

SURFACE = Path(scenes.__file__).parent
#: The generated includes the surface files read (gpu/layout.py), copied into each variant's folder.
GENERATED_INCLUDES = ("surface_detail.wgsl", "distance_march.wgsl")


class Variant(NamedTuple):
    label: str
    plane: object  # a bench scene name (scenes.BENCHED) or Material fields for the plane's material
    slot: tuple = ()  # (module, attribute) of the Slot the variant replaces
    edits: dict = {}  # WGSL file name -> ((old text, new text), ...)
    swaps: tuple = ()  # (module, attribute, value) while the variant's frames are drawn
    fields: dict = {}  # Slot fields changed (writes_depth)


def plane_of(plane) -> object:
    if isinstance(plane, str):
        return scenes.bench_plane(plane)
    scene = scenes.bench_plane("plain")
    scene.objects[0].material = dataclasses.replace(scene.objects[0].material, **plane)
    return scene


def variant_slot(v: Variant):
    """The variant's Slot: the original's WGSL, every surface file with the variant's edits, in a folder of its own."""
    module, attribute = v.slot
    base = dataclasses.replace(getattr(module, attribute), **v.fields)
    if not v.edits:
        return base
    folder = f"techniques/surface/variant_{v.label}"
    for path in sorted(SURFACE.glob("*.wgsl")) + [SURFACE / name for name in GENERATED_INCLUDES]:
        text = GENERATED.get(f"techniques/surface/{path.name}") or path.read_text(encoding="utf-8")
        for old, new in v.edits.get(path.name, ()):
            if old not in text:
                raise SystemExit(f"variant {v.label}: {path.name} no longer holds {old!r}: update the variant")
            text = text.replace(old, new)
        GENERATED[f"{folder}/{path.name}"] = text
    return dataclasses.replace(base, wgsl=f"{folder}/{Path(base.wgsl).name}")


@contextlib.contextmanager
def swapped(swaps):
    saved = [(m, a, getattr(m, a)) for m, a, _ in swaps]
    for m, a, value in swaps:
        setattr(m, a, value)
    try:
        yield
    finally:
        for m, a, value in saved:
            setattr(m, a, value)


def run(variants, frames: int, warmup: int = 3, size=(1024, 768)):
    renderer = Renderer(*size)
    runs = [(v, plane_of(v.plane), ((*v.slot, variant_slot(v)),) if v.slot else ()) for v in variants]
    samples = {v.label: [] for v, *_ in runs}
    images = {}
    for k in range(warmup + frames):
        for v, scene, slot in runs if k % 2 == 0 else runs[::-1]:
            with swapped(slot + v.swaps):
                c0 = time.process_time()
                frame = renderer.render(scene, scene.camera)
                images[v.label] = frame.image_array()
                cpu = (time.process_time() - c0) * 1e3
            if k >= warmup:
                samples[v.label].append((frame.timings["gpu_ms"], cpu))
    plain, first = variants[0].label, variants[min(1, len(variants) - 1)].label
    print(f"{'variant':<30} {'GPU ms':>8} {'× plain':>8} {'p25':>6} {'p75':>6} {'CPU ×':>6} {'max Δ8bit':>9}")
    for v in variants:
        gpu = quartiles([a[0] / b[0] for a, b in zip(samples[v.label], samples[plain])])
        cpu = quartiles([a[1] / b[1] for a, b in zip(samples[v.label], samples[plain])])[0]
        diff = int(np.abs(images[v.label].astype(int) - images[first].astype(int)).max())
        print(f"{v.label:<30} {statistics.median(s[0] for s in samples[v.label]):>8.2f} {gpu[0]:>8.3f} {gpu[1]:>6.3f} "
              f"{gpu[2]:>6.3f} {cpu:>6.3f} {diff:>9}", flush=True)


# --------------------------------------------------------------------------- the pieces taken out

HEIGHT_READ = "return textureSampleLevel(height_map, detail_sampler, texture_uv(uv), 0.0).r;"
SLOPE_READ = "return textureSampleLevel(height_slope, detail_sampler, texture_uv(uv), 0.0).rg * detail.texel.zw;"
#: Reads replaced by arithmetic of the same uv (so what depends on them is still computed).
NO_HEIGHT_READ = (HEIGHT_READ, "return 0.5 + 0.01 * uv.x;")
NO_SLOPE_READ = (SLOPE_READ, "return vec2<f32>(0.01 * uv.x, 0.0);")
FRAME_REBUILD = """    let n = normalize(in.normal);
    let t = normalize(sv.tangent.xyz - n * dot(n, sv.tangent.xyz));
    let b = select(-1.0, 1.0, sv.tangent.w >= 0.0) * cross(n, t);
    return TangentFrame(t, b, n, length(sv.tangent.xyz), in.normal, sv.tangent);"""
NO_FRAME_REBUILD = (FRAME_REBUILD, "    return TangentFrame(sv.tangent.xyz, cross(in.normal, sv.tangent.xyz), in.normal, 1.0, in.normal, sv.tangent);")
NO_HEIGHT_NORMAL = ("return height_normal(f, uv, detail.scale.y, true);", "return f.n + 0.0 * uv.x;")
NO_MOVED_POSITION = ("let position = in.world + f.scale * from_tangent(f, vec3<f32>(shift, -c * detail.scale.y));",
                     "let position = in.world + 0.0 * shift.x;")
NO_VIEW_IN_TANGENT_SPACE = ("let v = to_tangent(f, toward_eye(in.world));", "let v = vec3<f32>(0.1, 0.2, 0.9);")
NO_SKIP = ("if (SKIP_EMPTY) {", "if (false) {")
#: The ceiling reads and their arithmetic done, their result dropped (a runtime test the compiler cannot fold).
SKIP_NOTHING = ("        return count;\n    }\n    return 0u;", "        return select(count, 0u, detail.texel.z > 0.0);\n    }\n    return 0u;")
ITERATIONS = "for (var i = 0u; i < ITERATIONS; i++) {"
NO_MARCH = (ITERATIONS, "for (var i = 0u; i < 0u; i++) {")
DISTANCE_READ = """    let s = clamp(q.z, 0.0, march.slices.y);
    let k = min(floor(s), march.slices.y - 1.0);
    let pair = textureSampleLevel(distance_pairs, detail_sampler, q.xy, i32(k), 0.0).rg;
    return max(mix(pair.r, pair.g, s - k) - abs(q.z - s) * march.slices.z, 0.0);"""
#: The read alone: one layer, one channel, no clamp, floor, lerp or bound.
BARE_DISTANCE_READ = (DISTANCE_READ, "    return textureSampleLevel(distance_pairs, detail_sampler, q.xy, 3, 0.0).r;")
EARLY_STOP = (ITERATIONS + "\n        q += step * distance_at(q);",
              ITERATIONS + "\n        let d = distance_at(q);\n        if (d < 1.0e-3) {\n            break;\n        }\n        q += step * d;")
#: Four steps per pass of the loop (then the remaining ITERATIONS % 4 one at a time): the same steps, in order.
UNROLLED_BY_4 = (ITERATIONS + "\n        q += step * distance_at(q);\n    }",
                 "for (var i = 0u; i < ITERATIONS / 4u; i++) {\n" + "        q += step * distance_at(q);\n" * 4 + "    }\n"
                 "    for (var i = 0u; i < ITERATIONS % 4u; i++) {\n        q += step * distance_at(q);\n    }")
NORMAL_READ = "return textureSampleLevel(normal_map, detail_sampler, texture_uv(uv), 0.0).xyz * 2.0 - 1.0;"
NO_NORMAL_READ = (NORMAL_READ, "return vec3<f32>(0.01 * uv.x, 0.0, 1.0);")

FRAME, PX, DM = "tangent_frame.wgsl", "parallax.wgsl", "distance_map.wgsl"
PARALLAX = (parallax, "PARALLAX_SLOT")
DISTANCE = (distance_map, "DISTANCE_MAP_SLOT")


def _parallax(**fields) -> dict:
    height, _ = scenes._fields()
    return dict(surface=Parallax(height, scenes.DETAIL_DEPTH, **fields))


def offset_set():
    off = _parallax(occlusion=False)
    no_reads = (NO_HEIGHT_READ, NO_SLOPE_READ)
    return [Variant("plain", "plain"), Variant("offset limiting", off, PARALLAX),
            Variant("- height reads", off, PARALLAX, {FRAME: (NO_HEIGHT_READ,)}),
            Variant("- slope read", off, PARALLAX, {FRAME: (NO_SLOPE_READ,)}),
            Variant("- all reads", off, PARALLAX, {FRAME: no_reads}),
            Variant("- reads, frame rebuild", off, PARALLAX, {FRAME: no_reads + (NO_FRAME_REBUILD,)}),
            Variant("- reads, moved position", off, PARALLAX, {FRAME: no_reads, PX: (NO_MOVED_POSITION,)}),
            Variant("- reads, height normal", off, PARALLAX, {FRAME: no_reads + (NO_HEIGHT_NORMAL,)}),
            Variant("- reads, view to tangent", off, PARALLAX, {FRAME: no_reads, PX: (NO_VIEW_IN_TANGENT_SPACE,)}),
            Variant("- all of those", off, PARALLAX, {FRAME: no_reads + (NO_FRAME_REBUILD, NO_HEIGHT_NORMAL),
                                                      PX: (NO_MOVED_POSITION, NO_VIEW_IN_TANGENT_SPACE)}),
            Variant("vertex-frame (no map)", "vertex-frame")]


def occlusion_set():
    four = _parallax(occlusion=True, min_steps=4, max_steps=4)
    return [Variant("plain", "plain"), Variant("POM 32", "parallax", PARALLAX),
            Variant("POM 32 - skipping", "parallax", PARALLAX, {PX: (NO_SKIP,)}),
            Variant("POM 32, skips nothing", "parallax", PARALLAX, {PX: (SKIP_NOTHING,)}),
            Variant("POM 4", four, PARALLAX),
            Variant("POM 4, skipping forced", four, PARALLAX, swaps=((parallax, "SKIP_FROM_STEPS", 1),)),
            Variant("offset limiting", _parallax(occlusion=False), PARALLAX)]


def distance_set():
    return [Variant("plain", "plain"), Variant("distance map 16", "distance-map", DISTANCE),
            Variant("+ early stop", "distance-map", DISTANCE, {DM: (EARLY_STOP,)}),
            Variant("unrolled by 4", "distance-map", DISTANCE, {DM: (UNROLLED_BY_4,)}),
            Variant("- depth written", "distance-map", DISTANCE, fields=dict(writes_depth=False)),
            Variant("- discard", "distance-map", DISTANCE, {DM: (("discard;", ""),)}),
            Variant("- clamp/floor/lerp per step", "distance-map", DISTANCE, {DM: (BARE_DISTANCE_READ,)}),
            Variant("0 steps", "distance-map", DISTANCE, {DM: (NO_MARCH,)}),
            Variant("0 steps - slope read", "distance-map", DISTANCE, {DM: (NO_MARCH,), FRAME: (NO_SLOPE_READ,)})]


#: The mapped or bumped normal through the normalised frame (frame_normal's form for slots that read t and b:
#: the code before the interpolated-frame form, two more square roots and divisions).
MAP_THROUGH_UNIT_FRAME = {"normal_map.wgsl": (("mapped_normal(f, in.uv, false)", "mapped_normal(f, in.uv, true)"),)}
BUMP_THROUGH_UNIT_FRAME = {"bump_map.wgsl": (("height_normal(f, in.uv, detail.scale.y, false)", "height_normal(f, in.uv, detail.scale.y, true)"),)}
NO_FINAL_NORMALISE = ("return normalize(v.x * t + by * cross(n, t)", "return (v.x * t + by * cross(n, t)")
#: Two-channel maps, z = sqrt(1 − x² − y²) (half the channels to filter).
XY_DECODE = "\n    return vec3<f32>(xy, sqrt(max(1.0 - dot(xy, xy), 0.0)));"
XY_READ = (NORMAL_READ, "let xy = textureSampleLevel(normal_map, detail_sampler, texture_uv(uv), 0.0).xy * 2.0 - 1.0;" + XY_DECODE)
XY_READ_SNORM = (NORMAL_READ, "let xy = textureSampleLevel(normal_map, detail_sampler, texture_uv(uv), 0.0).xy;" + XY_DECODE)


def _two_channel_views(fmt):
    """detail.normal_map_view swapped for a two-channel copy of the material's map (rg8unorm: its x, y bytes;
    rg8snorm: 2·rgb − 1 rounded to 127ths)."""
    from chiaroscuro.techniques.surface import detail

    def texels(n):
        if fmt == "rg8unorm":
            return np.ascontiguousarray(n[..., :2])
        return np.clip(np.round((n[..., :2] * (2.0 / 255.0) - 1.0) * 127.0), -127, 127).astype(np.int8)
    return ((detail, "normal_map_view", lambda gpu, material: detail._view(gpu, material.normal_map, fmt, "normal map " + fmt, texels)),)


MAPPED = "    let n = mapped_normal(f, in.uv, false);"


def _normal_from(expr: str) -> dict:
    """The normal map slot's normal replaced by `expr` (keeping alive what it reads: varyings, the map)."""
    return {"normal_map.wgsl": ((MAPPED, f"    let n = toward_viewer({expr}, true);"),)}


def normal_set():
    nm = (maps, "NORMAL_MAP_SLOT")
    return [Variant("plain", "plain"), Variant("normal map", "normal-map", nm),
            Variant("floor: vertex normal only", "normal-map", nm, _normal_from("in.normal")),
            Variant("floor: + uv varying", "normal-map", nm, _normal_from("in.normal + 1e-6 * vec3<f32>(in.uv, 0.0)")),
            Variant("floor: + uv, tangent", "normal-map", nm,
                    _normal_from("in.normal + 1e-6 * (vec3<f32>(in.uv, 0.0) + sv.tangent.xyz * sv.tangent.w)")),
            Variant("floor: + uv, the read", "normal-map", nm, _normal_from("in.normal + 1e-6 * normal_map_texel(in.uv)")),
            Variant("through the unit frame", "normal-map", nm, MAP_THROUGH_UNIT_FRAME),
            Variant("- final normalise", "normal-map", nm, {FRAME: (NO_FINAL_NORMALISE,)}),
            Variant("rgba8, xy read, z rebuilt", "normal-map", nm, {FRAME: (XY_READ,)}),
            Variant("rg8unorm, z rebuilt", "normal-map", nm, {FRAME: (XY_READ,)}, swaps=_two_channel_views("rg8unorm")),
            Variant("rg8snorm, z rebuilt", "normal-map", nm, {FRAME: (XY_READ_SNORM,)}, swaps=_two_channel_views("rg8snorm")),
            Variant("- its read", "normal-map", nm, {FRAME: (NO_NORMAL_READ,)}),
            Variant("vertex-frame (no map)", "vertex-frame")]


def frame_set():
    """The interpolated-frame form against the normalised frame's, twice over, for the normal and the bump map."""
    nm, bump = (maps, "NORMAL_MAP_SLOT"), (maps, "BUMP_MAP_SLOT")
    out = [Variant("plain", "plain")]
    for again in ("", " (again)"):
        out += [Variant("normal map" + again, "normal-map", nm), Variant("nm, unit frame" + again, "normal-map", nm, MAP_THROUGH_UNIT_FRAME),
                Variant("bump map" + again, "bump-map", bump), Variant("bump, unit frame" + again, "bump-map", bump, BUMP_THROUGH_UNIT_FRAME)]
    return out


def _sampler_swaps(**desc):
    """Every surface module's map_sampler replaced by one with `desc` changed."""
    from chiaroscuro.gpu.pipelines import sampler
    base = dict(mag_filter="linear", min_filter="linear", mipmap_filter="linear", address_mode_u="repeat", address_mode_v="repeat")
    return tuple((m, "map_sampler", lambda gpu: sampler(gpu, **{**base, **desc})) for m in (maps, parallax, distance_map))


def sampler_set():
    """The maps' sampler with mipmap_filter "nearest", and with its level clamped to 0..0 (the maps have one level)."""
    out = [Variant("plain", "plain")]
    for label, plane, slot in (("normal map", "normal-map", (maps, "NORMAL_MAP_SLOT")), ("bump map", "bump-map", (maps, "BUMP_MAP_SLOT")),
                               ("POM 32", "parallax", PARALLAX), ("POM by angle", "parallax-by-angle", PARALLAX),
                               ("distance map", "distance-map", DISTANCE)):
        out += [Variant(label, plane, slot), Variant(f"{label}, mip nearest", plane, slot, swaps=_sampler_swaps(mipmap_filter="nearest")),
                Variant(f"{label}, lod 0..0", plane, slot, swaps=_sampler_swaps(mipmap_filter="nearest", lod_min_clamp=0.0, lod_max_clamp=0.0))]
    return out


SETS = {"offset": offset_set, "occlusion": occlusion_set, "distance": distance_set, "normal": normal_set, "frame": frame_set,
        "sampler": sampler_set}


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("set", choices=sorted(SETS))
    p.add_argument("--frames", type=int, default=10)
    a = p.parse_args()
    run(SETS[a.set](), a.frames)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
