"""Where a surface-detail slot's cost goes: shader variants of the slot, each with one piece taken out (a read
replaced by arithmetic, the frame rebuild, the moved position, the early stop...), timed against plain
Blinn-Phong on the bench plane (techniques/surface/scenes.py) with their frames interleaved on one Renderer
(variant order reversed every round), so a shared machine's load hits all of them alike.

A variant is the slot's WGSL with text replaced (registered as generated includes under a folder of its own,
so the package's files are untouched) and optionally module attributes swapped while its frames are drawn
(another texture format, another sampler).  Variants change the image: they measure cost, not correctness.
Per variant: median GPU ms, the median of per-round ratios to plain with p25-p75, the CPU-time ratio, and the
largest 8-bit difference from the set's first detail variant.  Usage:
    python tools/surface_variants.py SET [--frames 10]
SET: offset, occlusion, distance, coarse, normal, frame, sampler (the pieces of each slot); reads, normal-read (the
maps' read forms); ceiling, skip, skip-tests, sample0[-others], four-per-pass[-others, -by-angle], one-per-pass[-others],
unrolled, before (the POM search's rewrites; before: the search as it was before 2026-12-18); march-counter,
t-rsqrt (tried on the distance map and the normal and bump maps' frame)."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import statistics
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np

from chiaroscuro.bake.distance_map import distance_volume
from chiaroscuro.gpu.cache import by_identity
from chiaroscuro.gpu.flags import SS, TU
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
SKIP_NOTHING = ("        return count;\n    }\n    return 0;", "        return select(count, 0, detail.texel.z > 0.0);\n    }\n    return 0;")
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


#: Every height read as an unfiltered load of the texel holding uv, wrapped as the sampler wraps (lead 2 of
#: issue 10: a coarse search by nearest reads): its cost, not a result.
NEAREST_HEIGHT_LOAD = (HEIGHT_READ, "return textureLoad(height_map, min(vec2<i32>(fract(texture_uv(uv)) * detail.texel.zw), "
                                    "vec2<i32>(detail.texel.zw) - 1), 0).r;")


def occlusion_set():
    four = _parallax(occlusion=True, min_steps=4, max_steps=4)
    return [Variant("plain", "plain"), Variant("POM 32", "parallax", PARALLAX),
            Variant("POM 32 - skipping", "parallax", PARALLAX, {PX: (NO_SKIP,)}),
            Variant("POM 32, skips nothing", "parallax", PARALLAX, {PX: (SKIP_NOTHING,)}),
            Variant("POM 32, heights by nearest load", "parallax", PARALLAX, {FRAME: (NEAREST_HEIGHT_LOAD,)}),
            Variant("POM 4", four, PARALLAX),
            Variant("POM 4, skipping forced", four, PARALLAX, swaps=((parallax, "SKIP_FROM_STEPS", 1),)),
            Variant("offset limiting", _parallax(occlusion=False), PARALLAX)]


#: The read of the bare-read variant as an unfiltered load of the same layer, with no index arithmetic but a mask
#: (the bench map is 256²): what one texel fetch costs lavapipe.
BARE_DISTANCE_LOAD = (DISTANCE_READ, "    return textureLoad(distance_pairs, vec2<i32>(q.xy * detail.texel.zw) & "
                                     "(vec2<i32>(detail.texel.zw) - 1), 3, 0).r;")
#: The step's arithmetic with no read at all (a distance that depends on q, so the loop stays).
NO_DISTANCE_READ = (DISTANCE_READ, "    return 0.02 + 0.001 * q.x;")
#: The read as an unfiltered load of the voxel holding q, wrapped as the sampler wraps, less a bound (the
#: form a coarse step over the same texture would take): the index arithmetic costs what the filter saves.
WRAPPED_DISTANCE_LOAD = (DISTANCE_READ, """    let s = clamp(q.z, 0.0, march.slices.y);
    let k = min(floor(s), march.slices.y - 1.0);
    let cell = min(vec2<i32>(fract(q.xy) * detail.texel.zw), vec2<i32>(detail.texel.zw) - 1);
    let pair = textureLoad(distance_pairs, cell, i32(k), 0).rg;
    return max(min(pair.r, pair.g) - abs(q.z - s) * march.slices.z - 0.9, 0.0);""")


#: The read over pairs with a slice added at either end (_padded_pairs): the outer slice centres' bound is the
#: lerp itself, so no clamp, min, bound or max per step.
PADDED_DISTANCE_READ = (DISTANCE_READ, """    let k = floor(q.z);
    let pair = textureSampleLevel(distance_pairs, detail_sampler, q.xy, i32(k) + 1, 0.0).rg;
    return mix(pair.r, pair.g, q.z - k);""")


def _padded_pairs():
    """distance_map.slice_pairs with a slice below the lowest (its values less a slice's thickness) and one above
    the highest (the same): lerping towards them takes off the distance beyond the outer centres, as
    distance_at's bound does (bench plane only: its uv scale is scenes.PLANE_SIZE)."""
    choice = scenes._surfaces()["distance-map"]["surface"]
    thickness = choice.depth * choice.height.shape[1] / scenes.PLANE_SIZE / choice.slices
    base = distance_map.slice_pairs

    def pairs(texels):
        v = texels.astype(np.float32)
        return base(np.concatenate([v[:1] - thickness, v, v[-1:] - thickness]).astype(np.float16))
    return ((distance_map, "slice_pairs", pairs),)


def distance_set():
    return [Variant("plain", "plain"), Variant("distance map 16", "distance-map", DISTANCE),
            Variant("+ early stop", "distance-map", DISTANCE, {DM: (EARLY_STOP,)}),
            Variant("unrolled by 4", "distance-map", DISTANCE, {DM: (UNROLLED_BY_4,)}),
            Variant("- depth written", "distance-map", DISTANCE, fields=dict(writes_depth=False)),
            Variant("- discard", "distance-map", DISTANCE, {DM: (("discard;", ""),)}),
            Variant("- clamp/floor/lerp per step", "distance-map", DISTANCE, {DM: (BARE_DISTANCE_READ,)}),
            Variant("padded pairs: no clamp, bound, max", "distance-map", DISTANCE, {DM: (PADDED_DISTANCE_READ,)}, swaps=_padded_pairs()),
            Variant("bare read as a bare load", "distance-map", DISTANCE, {DM: (BARE_DISTANCE_LOAD,)}),
            Variant("load at the wrapped voxel", "distance-map", DISTANCE, {DM: (WRAPPED_DISTANCE_LOAD,)}),
            Variant("no read, the step's arithmetic", "distance-map", DISTANCE, {DM: (NO_DISTANCE_READ,)}),
            Variant("0 steps", "distance-map", DISTANCE, {DM: (NO_MARCH,)}),
            Variant("0 steps - slope read", "distance-map", DISTANCE, {DM: (NO_MARCH,), FRAME: (NO_SLOPE_READ,)})]


# --------------------------------------------------------------------------- coarse steps by a bounds volume

#: The coarse steps' WGSL: the first COARSE_STEPS step by one unfiltered load of the bounds volume (coarse_bounds)
#: at the cell holding q, clamped to the volume (its outer ring is 0), the rest by the filtered read.
COARSE_DECLARATIONS = ("override ITERATIONS: u32 = 16u;", """override ITERATIONS: u32 = 16u;
override COARSE_STEPS: u32 = 0u;
override BOUND_MARGIN: f32 = 1.0;
@group(3) @binding(5) var distance_bounds: texture_3d<f32>;""")
COARSE_LOOP = (ITERATIONS + "\n        q += step * distance_at(q);\n    }", """let last = vec3<i32>(textureDimensions(distance_bounds)) - 1;
    let scale = vec3<f32>(detail.texel.zw, 1.0);
    let base = vec3<f32>(vec2<f32>(BOUND_MARGIN - 0.5) - floor(q.xy) * detail.texel.zw, 1.0);
    for (var i = 0u; i < COARSE_STEPS; i++) {
        q += step * textureLoad(distance_bounds, clamp(vec3<i32>(q * scale + base), vec3<i32>(0), last), 0).r;
    }
    for (var i = COARSE_STEPS; i < ITERATIONS; i++) {
        q += step * distance_at(q);
    }""")


#: COARSE_LOOP with the coarse steps only for rays within 60° of the normal (cos θ ≥ 0.5 in the volume's metric):
#: all ITERATIONS filtered beyond, where sphere tracing converges slowest and the bounds' lag shows.
COARSE_BY_ANGLE = ("for (var i = 0u; i < COARSE_STEPS; i++) {", "let coarse = select(0u, COARSE_STEPS, dir.z <= -0.5);\n"
                   "    for (var i = 0u; i < coarse; i++) {")
COARSE_BY_ANGLE_FINE = ("for (var i = COARSE_STEPS; i < ITERATIONS; i++) {", "for (var i = coarse; i < ITERATIONS; i++) {")


def coarse_bounds(texels: np.ndarray, thickness: float, margin: int) -> np.ndarray:
    """(slices + 1, H + 2·margin, W + 2·margin) float32 lower bounds of distance_map.wgsl distance_at for
    distance_map.volume_texels' (slices, H, W, 1): layer k + 1, row j + margin, column i + margin hold the least
    of the 8 voxels at slices k, k + 1, rows j, j + 1, columns i, i + 1 (wrapping; the trilinear read between
    them is their convex blend); layer 0 (below the lowest centre) 0, the top layer the top slice's 2×2 least
    less half a slice; repeated out to the margin, the outer ring 0."""
    v = texels[..., 0].astype(np.float32)
    v = np.minimum(np.minimum(v, np.roll(v, -1, axis=1)), np.roll(np.minimum(v, np.roll(v, -1, axis=1)), -1, axis=2))
    layers = np.zeros((v.shape[0] + 1,) + v.shape[1:], np.float32)
    layers[1:-1] = np.minimum(v[:-1], v[1:])
    layers[-1] = np.maximum(v[-1] - np.float32(0.5 * thickness), 0.0)
    cells = np.pad(layers, ((0, 0), (margin, margin), (margin, margin)), mode="wrap")
    cells[:, [0, -1], :] = 0.0
    cells[:, :, [0, -1]] = 0.0
    return cells


def _coarse_swaps(coarse: int):
    """The distance map's fill given the bounds volume (binding 5) and the constants of `coarse` coarse steps.
    Bench plane only: its uv scale is scenes.PLANE_SIZE."""
    base_resources, base_constants = distance_map.normal_map_resources, distance_map.normal_mapped
    choice = scenes._surfaces()["distance-map"]["surface"]
    depth = choice.depth * choice.height.shape[1] / scenes.PLANE_SIZE
    margin = int(np.ceil(5.7 * depth)) + 1  # rays to 80° off the normal stay inside it

    def bounds(gpu):
        return by_identity(gpu.cache("surface_maps"), (choice.height,), "coarse bounds", lambda: gpu.texture(coarse_bounds(
            distance_map.volume_texels(distance_volume(choice.height, depth, choice.slices)), depth / choice.slices, margin)[..., None],
            "r32float", "distance bounds"))

    return ((distance_map, "normal_map_resources", lambda gpu, material: base_resources(gpu, material) + ((5, bounds(gpu)),)),
            (distance_map, "normal_mapped", lambda material: base_constants(material) + (("COARSE_STEPS", coarse), ("BOUND_MARGIN", float(margin)))))


def coarse_set():
    """Lead 1 of issue 10: the first steps by an unfiltered load of a bounds volume (never past the surface the
    filtered steps converge to), the last ones filtered; ITERATIONS in all."""
    layout = dict(layout=distance_map.DISTANCE_MAP_SLOT.layout + ((5, SS.FRAGMENT, "unfilterable-texture", "3d"),))
    out = [Variant("plain", "plain"), Variant("distance map 16", "distance-map", DISTANCE)]
    for coarse in (8, 10, 12, 16):
        out.append(Variant(f"{coarse} coarse + {16 - coarse} filtered", "distance-map", DISTANCE, {DM: (COARSE_DECLARATIONS, COARSE_LOOP)},
                           swaps=_coarse_swaps(coarse), fields=layout))
    out.append(Variant("10 + 6, all filtered past 60°", "distance-map", DISTANCE,
                       {DM: (COARSE_DECLARATIONS, COARSE_LOOP, COARSE_BY_ANGLE, COARSE_BY_ANGLE_FINE)}, swaps=_coarse_swaps(10), fields=layout))
    return out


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


#: The normal map read with the LOD from derivatives (textureSample) in place of level 0.
IMPLICIT_LOD_READ = (NORMAL_READ, "return textureSample(normal_map, detail_sampler, texture_uv(uv)).xyz * 2.0 - 1.0;")


def _mip_chain(texels: np.ndarray) -> list:
    """A map's levels down to 1 texel along its shorter side, each the mean of 2×2 texels of the one above."""
    levels = [texels.astype(np.float32)]
    while min(levels[-1].shape[:2]) > 1:
        a = levels[-1][: levels[-1].shape[0] // 2 * 2, : levels[-1].shape[1] // 2 * 2]
        levels.append(0.25 * (a[0::2, 0::2] + a[1::2, 0::2] + a[0::2, 1::2] + a[1::2, 1::2]))
    return [np.ascontiguousarray(np.round(level).astype(np.uint8)) for level in levels]


def _mipmapped_maps():
    """The normal map slot given a mipmapped copy of the material's map (rgba8unorm, box-filtered levels)."""
    def view(gpu, material):
        def build():
            levels = _mip_chain(material.normal_map)
            tex = gpu.device.create_texture(label="normal map, mipmapped", size=(levels[0].shape[1], levels[0].shape[0], 1),
                                            format="rgba8unorm", mip_level_count=len(levels), usage=TU.TEXTURE_BINDING | TU.COPY_DST)
            for i, level in enumerate(levels):
                gpu.queue.write_texture({"texture": tex, "mip_level": i}, level.tobytes(),
                                        {"bytes_per_row": level.shape[1] * 4, "rows_per_image": level.shape[0]}, (level.shape[1], level.shape[0], 1))
            return tex.create_view()
        return ((2, by_identity(gpu.cache("surface_maps"), (material.normal_map,), "mipmapped normal map", build)),)
    return ((maps, "normal_map_resources", view),)


MAPPED = "    let n = mapped_normal(f, in.uv, false);"


def _normal_from(expr: str) -> dict:
    """The normal map slot's normal replaced by `expr` (keeping alive what it reads: varyings, the map)."""
    return {"normal_map.wgsl": ((MAPPED, f"    let n = toward_viewer({expr}, true);"),)}


def _float32_normal_map():
    """The normal map slot given an rgba32float copy of the material's map (its bytes / 255: the same texels)."""
    def view(gpu, material):
        return ((2, by_identity(gpu.cache("surface_maps"), (material.normal_map,), "normal map 32", lambda: gpu.texture(
            (material.normal_map.astype(np.float32) / np.float32(255.0)), "rgba32float", "normal map 32"))),)
    return ((maps, "normal_map_resources", view),)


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
            Variant("1 level, textureSample", "normal-map", nm, {FRAME: (IMPLICIT_LOD_READ,)}),
            Variant("mipmapped, level 0", "normal-map", nm, swaps=_mipmapped_maps()),
            Variant("mipmapped, textureSample", "normal-map", nm, {FRAME: (IMPLICIT_LOD_READ,)}, swaps=_mipmapped_maps()),
            Variant("rgba32float map", "normal-map", nm, swaps=_float32_normal_map()),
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


# --------------------------------------------------------------------------- the reads' forms (issue 10, 2026-12-18)

#: The height as textureGather of the four texels + bilinear weights of our own: gathered at the centre of the
#: 2×2 footprint the weights belong to (half a texel from any texel edge, so the GPU's coordinate rounding
#: cannot pick another footprint), wrapping by the sampler.
GATHERED_HEIGHT = (HEIGHT_READ, """let x = texture_uv(uv) * detail.texel.zw - 0.5;
    let i = floor(x);
    let f = x - i;
    let g = textureGather(0, height_map, detail_sampler, (i + 1.0) / detail.texel.zw);
    return mix(mix(g.w, g.z, f.x), mix(g.x, g.y, f.x), f.y);""")


def _float32_views(module_attributes):
    """(module, attribute) view functions of detail.py swapped for float32 copies of the same float16 texels
    (r16float → r32float, rg16float → rg32float; filterable: the device has float32-filterable)."""
    from chiaroscuro.techniques.surface import detail
    out = []
    for module, attribute in module_attributes:
        # Keyed by label, not format: the ceiling atlas is an r32float of the same array.
        if attribute == "height_view":
            f = lambda gpu, h: by_identity(gpu.cache("surface_maps"), (h,), "height field 32", lambda: gpu.texture(
                h.astype(np.float16).astype(np.float32)[..., None], "r32float", "height field 32"))
        else:
            f = lambda gpu, h: by_identity(gpu.cache("surface_maps"), (h,), "height slope 32", lambda: gpu.texture(
                detail.height_slope_texels(h).astype(np.float32), "rg32float", "height slope 32"))
        out.append((module, attribute, f))
    return tuple(out)


def _float32_pairs():
    """distance_map's per-draw volume as rg32float slice pairs (the float16 values, widened)."""
    base = distance_map._per_draw

    def per_draw(gpu, choice, mesh):
        cache = gpu.cache("surface_maps")
        key = ("distance-map-32", id(choice), id(mesh))
        if key not in cache:
            _, march = base(gpu, choice, mesh)
            pairs = distance_map.slice_pairs(distance_map.volume_texels(distance_map.material_volume(choice, mesh))).astype(np.float32)
            cache[key] = (gpu.texture_layers(pairs, "rg32float", label="distance volume 32"), march)
        return cache[key]
    return ((distance_map, "_per_draw", per_draw),)


CEILING_READ = "textureLoad(height_ceiling, ceiling_origin(level, size) + min(texel, cells - 1), 0).r"
#: The ceiling's texel load replaced by arithmetic of its coordinates (with SKIP_NOTHING: its cost alone).
NO_CEILING_READ = (CEILING_READ, "(0.5 + 1e-6 * f32(dot(ceiling_origin(level, size) + min(texel, cells - 1), vec2<i32>(1))))")


#: empty_samples' test without the short-circuit (count = 0 returns 0 either way: i + count − 1 = i − 1 ≥ 0).
SELECTED_TEST = ("""    if (count > 0u && gap_of(ceiling, f32(i + count - 1u) * dc) > 0.0) {
        return count;
    }
    return 0u;""", "    return select(0u, count, gap_of(ceiling, f32(i + count - 1u) * dc) > 0.0);")
SKIP_LOOP = """        for (var k = 0; k < SKIP_TESTS; k++) {
            if (top - k >= 0) {
                i += max(empty_samples(uv, step, i, dc, n, per_span, top - k), 1u) - 1u;
            }
        }"""
#: The three ceiling tests written out, each read on every lane (as the masked if did), its skip selected.
UNROLLED_SKIP = (SKIP_LOOP, "".join(f"""
        i += select(0u, max(empty_samples(uv, step, i, dc, n, per_span, max(top - {k}, 0)), 1u) - 1u, top >= {k});""" for k in range(3)))


def ceiling_set():
    """What the skipping's ceiling tests cost: all of them, less their loads, with their results dropped."""
    return [Variant("plain", "plain"), Variant("POM 32", "parallax", PARALLAX),
            Variant("POM 32 - skipping", "parallax", PARALLAX, {PX: (NO_SKIP,)}),
            Variant("POM 32, skips nothing", "parallax", PARALLAX, {PX: (SKIP_NOTHING,)}),
            Variant("skips nothing, no ceiling load", "parallax", PARALLAX, {PX: (SKIP_NOTHING, NO_CEILING_READ)})]


SEARCH_LOOP = """    while (i <= last) {
        let c = vec4<f32>(f32(i), f32(i + 1u), f32(i + 2u), f32(i + 3u)) * dc;
        let gap = vec4<f32>(gap_at(uv, step, c.x), gap_at(uv, step, c.y), gap_at(uv, step, c.z), gap_at(uv, step, c.w));
        if (any(gap <= vec4<f32>(0.0))) {
            if (gap.x <= 0.0) {
                return chord_crossing(i, last, c.x, dc, gap_before, gap.x);
            }
            if (gap.y <= 0.0) {
                return chord_crossing(i + 1u, last, c.y, dc, gap.x, gap.y);
            }
            if (gap.z <= 0.0) {
                return chord_crossing(i + 2u, last, c.z, dc, gap.y, gap.z);
            }
            return chord_crossing(i + 3u, last, c.w, dc, gap.z, gap.w);
        }
        gap_before = gap.w;
        i += 4u;
    }
    return 1.0;  // no crossing by sample `last` (the floor, as the plain search)"""
#: The pass that finds a crossing only breaks; the crossing's chord (one division) is computed once after the
#: loop from the pass's gaps: the same expression with the same operands, so the same bits.
SEARCH_THEN_CHORD = (SEARCH_LOOP, """    var c = vec4<f32>(0.0);
    var gap = vec4<f32>(1.0);  // no crossing: the floor, where no pass runs
    while (i <= last) {
        c = vec4<f32>(f32(i), f32(i + 1u), f32(i + 2u), f32(i + 3u)) * dc;
        gap = vec4<f32>(gap_at(uv, step, c.x), gap_at(uv, step, c.y), gap_at(uv, step, c.z), gap_at(uv, step, c.w));
        if (any(gap <= vec4<f32>(0.0))) {
            break;
        }
        gap_before = gap.w;
        i += 4u;
    }
    let hit = gap <= vec4<f32>(0.0);
    // The pass's first crossing: sample i + m, with the gaps either side of it.
    let m = select(select(select(3u, 2u, hit.z), 1u, hit.y), 0u, hit.x);
    let before = select(select(select(gap.z, gap.y, hit.z), gap.x, hit.y), gap_before, hit.x);
    let after = select(select(select(gap.w, gap.z, hit.z), gap.y, hit.y), gap.x, hit.x);
    let cm = select(select(select(c.w, c.z, hit.z), c.y, hit.y), c.x, hit.x);
    return select(1.0, chord_crossing(i + m, last, cm, dc, before, after), any(hit));""")


#: parallax.wgsl's step counters as they were, u32 (AVX2 has no unsigned compare or u32 <-> f32 conversion, so
#: lavapipe emulates them; the search's counters are i32 since 2026-12-18): the rewrites measured before that
#: apply over it.
U32_COUNTERS = (
    ('fn march_steps(cos_theta: f32) -> i32 {\n    return max(1, i32(round(', 'fn march_steps(cos_theta: f32) -> u32 {\n    return max(1u, u32(round('),
    ('fn chord_crossing(j: i32, last: i32,', 'fn chord_crossing(j: u32, last: u32,'),
    ('i: i32, dc: f32, n: i32, per_span: f32, level: i32) -> i32 {', 'i: u32, dc: f32, n: u32, per_span: f32, level: i32) -> u32 {'),
    ('let count = min(i32(max(min(reach, room), 0.0)), n + 1 - i);', 'let count = min(u32(max(min(reach, room), 0.0)), n + 1u - i);'),
    ('if (count > 0 && gap_of(ceiling, f32(i + count - 1) * dc) > 0.0) {', 'if (count > 0u && gap_of(ceiling, f32(i + count - 1u) * dc) > 0.0) {'),
    ('    return 0;\n}', '    return 0u;\n}'),
    ('let last = (n + 3) & ~3;  // 4·ceil(n / 4)', 'let last = 4u * ((n + 3u) / 4u);'),
    ('var i = 1;  // the first sample', 'var i = 1u;  // the first sample'),
    ('i += max(empty_samples(uv, step, i, dc, n, per_span, top - k), 1) - 1;', 'i += max(empty_samples(uv, step, i, dc, n, per_span, top - k), 1u) - 1u;'),
    ('let c = (f32(i) + vec4<f32>(0.0, 1.0, 2.0, 3.0)) * dc;', 'let c = vec4<f32>(f32(i), f32(i + 1u), f32(i + 2u), f32(i + 3u)) * dc;'),
    ('chord_crossing(i + 1,', 'chord_crossing(i + 1u,'),
    ('chord_crossing(i + 2,', 'chord_crossing(i + 2u,'),
    ('chord_crossing(i + 3,', 'chord_crossing(i + 3u,'),
    ('        i += 4;', '        i += 4u;'),
    ('for (var i = 1; i < n; i++) {', 'for (var i = 1u; i < n; i++) {'),
)

TOP_BY_LOG2 = ("        let top = clamp(i32(ceil(log2(f32(n) / per_span))), 0, CEILING_LEVELS - 1);",
               "        let whole = f32(n) * max(max(abs(step.x) * detail.texel.z, abs(step.y) * detail.texel.w) * dc, 1.0e-6);\n"
               "        let top = min(i32(whole > 1.0) + i32(whole > 2.0) + i32(whole > 4.0), CEILING_LEVELS - 1);")


#: UNROLLED_SKIP and SELECTED_TEST over the i32 counters.
UNROLLED_SKIP_I32 = ("""        for (var k = 0; k < SKIP_TESTS; k++) {
            if (top - k >= 0) {
                i += max(empty_samples(uv, step, i, dc, n, per_span, top - k), 1) - 1;
            }
        }""", "".join(f"""
        i += select(0, max(empty_samples(uv, step, i, dc, n, per_span, max(top - {k}, 0)), 1) - 1, top >= {k});""" for k in range(3)))
SELECTED_TEST_I32 = ("""    if (count > 0 && gap_of(ceiling, f32(i + count - 1) * dc) > 0.0) {
        return count;
    }
    return 0;""", "    return select(0, count, gap_of(ceiling, f32(i + count - 1) * dc) > 0.0);")


FOUR_PASS_I32 = """        let c = (f32(i) + vec4<f32>(0.0, 1.0, 2.0, 3.0)) * dc;
        let gap = vec4<f32>(gap_at(uv, step, c.x), gap_at(uv, step, c.y), gap_at(uv, step, c.z), gap_at(uv, step, c.w));
        if (any(gap <= vec4<f32>(0.0))) {
            if (gap.x <= 0.0) {
                return select(chord_crossing(i, last, c.x, dc, gap_before, gap.x), 0.0, i == 0);
            }
            if (gap.y <= 0.0) {
                return chord_crossing(i + 1, last, c.y, dc, gap.x, gap.y);
            }
            if (gap.z <= 0.0) {
                return chord_crossing(i + 2, last, c.z, dc, gap.y, gap.z);
            }
            return chord_crossing(i + 3, last, c.w, dc, gap.z, gap.w);
        }
        gap_before = gap.w;
        i += 4;"""
TWO_PASS_I32 = """        let c = (f32(i) + vec2<f32>(0.0, 1.0)) * dc;
        let gap = vec2<f32>(gap_at(uv, step, c.x), gap_at(uv, step, c.y));
        if (any(gap <= vec2<f32>(0.0))) {
            if (gap.x <= 0.0) {
                return select(chord_crossing(i, last, c.x, dc, gap_before, gap.x), 0.0, i == 0);
            }
            return chord_crossing(i + 1, last, c.y, dc, gap.x, gap.y);
        }
        gap_before = gap.y;
        i += 2;"""
#: One sample per pass (the one-at-a-time loop itself).
ONE_PER_PASS = (TWO_PASS_I32, """        let c = f32(i) * dc;
        let gap = gap_at(uv, step, c);
        if (gap <= 0.0) {
            return select(chord_crossing(i, last, c, dc, gap_before, gap), 0.0, i == 0);
        }
        gap_before = gap;
        i += 1;""")
#: Four samples per pass of the search, as it was before 2026-12-18 (the same crossings, the same pictures).
FOUR_PER_PASS = (TWO_PASS_I32, FOUR_PASS_I32)
#: Sample 0 read apart before the passes for a skipping search too, as before 2026-12-18.
SAMPLE_0_APART = (("""    // Sample 0 is the mesh's own uv: a crossing there is the mesh itself (carve 0, no chord). The plain search
    // reads it apart, before its passes from sample 1; a skipping one reads it in its first pass, so a lane its
    // ceilings moved on never reads it (bench plane, against reading it apart: POM 32 a median 0.06× plain
    // cheaper, 8–32 by angle 0.05–0.11; without skipping, 4 steps 0.02–0.03 dearer).
    var gap_before = 1.0;  // the gap at the sample before the next pass: read where a crossing can use it
    var i = 0;  // the first sample of the next pass
    if (!SKIP_EMPTY) {
        gap_before = gap_at(uv, step, 0.0);
        if (gap_before <= 0.0) {
            return 0.0;
        }
        i = 1;
    }
""", """    var gap_before = gap_at(uv, step, 0.0);
    if (gap_before <= 0.0) {
        return 0.0;
    }
    var i = 1;  // the first sample of the next pass
"""), ('return select(chord_crossing(i, last, c.x, dc, gap_before, gap.x), 0.0, i == 0);', 'return chord_crossing(i, last, c.x, dc, gap_before, gap.x);'))
#: The search as it was before 2026-12-18: sample 0 apart, four samples per pass, u32 counters.
BEFORE_2026_12_18 = (FOUR_PER_PASS,) + SAMPLE_0_APART + U32_COUNTERS


def planes_pair_set(edits):
    """POM 4 and 12 (no skipping) and Tatarchuk's 8-32 by angle against one rewrite, twice over."""
    out = [Variant("plain", "plain")]
    for again in ("", " (again)"):
        for label, plane in (("POM 4", _parallax(occlusion=True, min_steps=4, max_steps=4)),
                             ("POM 12", _parallax(occlusion=True, min_steps=12, max_steps=12)), ("POM 8-32", "parallax-by-angle")):
            out += [Variant(label + again, plane, PARALLAX), Variant(label + ", rewrite" + again, plane, PARALLAX, {PX: edits})]
    return out


def skip_tests_set():
    """POM 32 with 2, 3 (as it is) and 4 ceiling tests before the search, twice over."""
    out = [Variant("plain", "plain")]
    for again in ("", " (again)"):
        out += [Variant("POM 32, 3 tests" + again, "parallax", PARALLAX)] + [
            Variant(f"{k} tests" + again, "parallax", PARALLAX, {PX: (("const SKIP_TESTS: i32 = 3;", f"const SKIP_TESTS: i32 = {k};"),)}) for k in (2, 4)]
    return out


def pair_set(edits, plane="parallax", label="POM 32"):
    """POM 32 (or another bench plane) against one rewrite of it, three times over."""
    out = [Variant("plain", "plain")]
    for again in ("", " (again)", " (3rd)"):
        out += [Variant(label + again, plane, PARALLAX), Variant("rewrite" + again, plane, PARALLAX, {PX: edits})]
    return out


#: |t′| as |t′|²·inverseSqrt(|t′|²) (lavapipe: a reciprocal-square-root estimate refined, against a full sqrt).
T_LENGTH_BY_RSQRT = ("(v.z * sqrt(dot(t, t))) * n", "(v.z * (dot(t, t) * inverseSqrt(dot(t, t)))) * n")


def frame_pair_set(edits):
    """The normal and the bump map against one rewrite of their frame, twice over."""
    nm, bump = (maps, "NORMAL_MAP_SLOT"), (maps, "BUMP_MAP_SLOT")
    out = [Variant("plain", "plain")]
    for again in ("", " (again)"):
        out += [Variant("normal map" + again, "normal-map", nm), Variant("nm, rewrite" + again, "normal-map", nm, {FRAME: edits}),
                Variant("bump map" + again, "bump-map", bump), Variant("bump, rewrite" + again, "bump-map", bump, {FRAME: edits})]
    return out


def skip_set():
    """The POM search's rewrites (the same pictures), twice over: the u32 counters it had, and over those the
    ceiling tests unrolled with their test a select, and the crossing's chord computed once after the loop."""
    out = [Variant("plain", "plain")]
    for again in ("", " (again)"):
        out += [Variant("POM 32" + again, "parallax", PARALLAX),
                Variant("four per pass, u32" + again, "parallax", PARALLAX, {PX: BEFORE_2026_12_18}),
                Variant("4/pass, u32, unrolled, select" + again, "parallax", PARALLAX, {PX: BEFORE_2026_12_18 + (UNROLLED_SKIP, SELECTED_TEST)}),
                Variant("4/pass, u32, one chord" + again, "parallax", PARALLAX, {PX: BEFORE_2026_12_18 + (SEARCH_THEN_CHORD,)}),
                Variant("top level by comparisons" + again, "parallax", PARALLAX, {PX: (TOP_BY_LOG2,)}),
                Variant("sample 0 apart" + again, "parallax", PARALLAX, {PX: SAMPLE_0_APART})]
    return out


def normal_read_set():
    """The normal map's read as it is (rgba8unorm), from an rgba32float copy, and xy only with z rebuilt, twice over."""
    nm = (maps, "NORMAL_MAP_SLOT")
    out = [Variant("plain", "plain")]
    for again in ("", " (again)"):
        out += [Variant("normal map" + again, "normal-map", nm), Variant("rgba32float map" + again, "normal-map", nm, swaps=_float32_normal_map()),
                Variant("rgba8, xy read, z rebuilt" + again, "normal-map", nm, {FRAME: (XY_READ,)})]
    return out


#: The march's loop counter i32 (the POM search's saving: lavapipe emulates unsigned compares on AVX2).
I32_MARCH = (ITERATIONS, "for (var i = 0; i < i32(ITERATIONS); i++) {")


def march_counter_set():
    out = [Variant("plain", "plain")]
    for again in ("", " (again)"):
        out += [Variant("distance map 16" + again, "distance-map", DISTANCE),
                Variant("i32 counter" + again, "distance-map", DISTANCE, {DM: (I32_MARCH,)})]
    return out


def reads_set():
    """Each map's read in the forms the 2026-12-18 microbenchmark priced: gathered heights, float32 copies."""
    px_h, px_s = _float32_views(((parallax, "height_view"),)), _float32_views(((parallax, "height_slope_view"),))
    dm_s = _float32_views(((distance_map, "height_slope_view"),))
    bump_s = _float32_views(((maps, "height_slope_view"),))
    bump = (maps, "BUMP_MAP_SLOT")
    return [Variant("plain", "plain"), Variant("POM 32", "parallax", PARALLAX),
            Variant("POM 32, r16f gathered", "parallax", PARALLAX, {FRAME: (GATHERED_HEIGHT,)}),
            Variant("POM 32, r32f heights", "parallax", PARALLAX, swaps=px_h),
            Variant("POM 32, r32f gathered", "parallax", PARALLAX, {FRAME: (GATHERED_HEIGHT,)}, swaps=px_h),
            Variant("POM 32, rg32f slope", "parallax", PARALLAX, swaps=px_s),
            Variant("distance map 16", "distance-map", DISTANCE),
            Variant("dm, rg32f pairs", "distance-map", DISTANCE, swaps=_float32_pairs()),
            Variant("dm, rg32f slope", "distance-map", DISTANCE, swaps=dm_s),
            Variant("bump map", "bump-map", bump),
            Variant("bump, rg32f slope", "bump-map", bump, swaps=bump_s)]


SETS = {"offset": offset_set, "occlusion": occlusion_set, "distance": distance_set, "coarse": coarse_set, "normal": normal_set,
        "frame": frame_set, "sampler": sampler_set, "reads": reads_set, "ceiling": ceiling_set, "skip": skip_set,
        "normal-read": normal_read_set, "march-counter": march_counter_set, "sample0": lambda: pair_set(SAMPLE_0_APART),
        "sample0-others": lambda: planes_pair_set(SAMPLE_0_APART),
        "t-rsqrt": lambda: frame_pair_set((T_LENGTH_BY_RSQRT,)), "unrolled": lambda: pair_set((UNROLLED_SKIP_I32, SELECTED_TEST_I32)),
        "four-per-pass": lambda: pair_set((FOUR_PER_PASS,)), "four-per-pass-others": lambda: planes_pair_set((FOUR_PER_PASS,)),
        "four-per-pass-by-angle": lambda: pair_set((FOUR_PER_PASS,), "parallax-by-angle", "POM 8-32"),
        "before": lambda: pair_set(BEFORE_2026_12_18), "skip-tests": skip_tests_set,
        "one-per-pass": lambda: pair_set((ONE_PER_PASS,)), "one-per-pass-others": lambda: planes_pair_set((ONE_PER_PASS,))}


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("set", choices=sorted(SETS))
    p.add_argument("--frames", type=int, default=10)
    a = p.parse_args()
    run(SETS[a.set](), a.frames)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
