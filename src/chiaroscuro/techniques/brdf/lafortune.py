"""BRDF slot "lafortune" (lafortune.wgsl; scene/lafortune.py's Lafortune and LafortuneLobe).

A material chooses it (`Material(brdf=cs.Lafortune.preset("clay"))`, or lobes of its own); being a BRDF it
composes with every surface (normal maps perturb the frame's n), ambient, environment and shadow slot.

A lobe is evaluated only where its value can exceed NEGLIGIBLE_LOBE (its base above lobe_thresholds's t in some
channel): the blue-paint fit's 3 lobes measured 1.35–1.37× → 1.26–1.31× a Blinn-Phong frame's GPU time on lavapipe.

The lobes' values are pipeline constants (lobe_constants; lafortune.wgsl's constant_lobe), one pipeline per
distinct set of lobe values: lavapipe folds them into the code, and a blue-paint frame measured 13–15 % dearer
reading them from the uniform.  Each such pipeline costs a compile (0.1–0.6 s on lavapipe), so a lobe set gets
one only from its second frame (a sweep of lobe values, each drawn once, never compiles one) and only a device's
first CONSTANT_LOBE_SETS such sets; the others share the uniform's pipeline.

Group-3 bindings (the BRDF range, 8–15):
    8   LafortuneLobes uniform (this file's struct), one per distinct set of lobe values
    9   linear sampler, clamped: the lobe table
    10  the lobe table, a cube array (one cube per lobe: W(wo), rgb) — a 1×1 stand-in unless
        environment_weights="table" (lobe_table.py builds it)
    11  linear sampler, repeating: the spatial maps tile
    12  the lobes' albedo textures, a 2-D array (layer j: lobe j's ρs factor, rgb) — 1×1 stand-in without
    13  the lobes' parameter textures, a 2-D array (layer j: Ct, Cn, Cb, n) — 1×1 stand-in without
"""

from __future__ import annotations

import weakref

import numpy as np

from ...gpu.flags import SS
from ...gpu.layout import Array, Struct, generated_include, register_generated
from ...gpu.pipelines import sampler
from ...render.cube_tables import table_sampler
from ...render.shading import MaterialSlot, Slot, SlotFill
from ...scene.lafortune import MAX_LOBES, Lafortune

LOBE = Struct("LafortuneLobe", (
    ("ct", "vec4<f32>", "rgb = Ct per channel"),
    ("cn", "vec4<f32>", "rgb = Cn per channel"),
    ("cb", "vec4<f32>", "rgb = Cb per channel"),
    ("exponent", "vec4<f32>", "rgb = n per channel"),
    ("albedo", "vec4<f32>", "rgb = ρs"),
    ("threshold", "vec4<f32>", "rgb = the base at or below which the lobe is negligible (lobe_thresholds)"),
))
LOBES = Struct("LafortuneLobes", (("lobes", Array(LOBE, MAX_LOBES), "the first LAFORTUNE_LOBES are the material's"),))
generated_include("techniques/brdf/lafortune_lobes.wgsl", (LOBE, LOBES), __name__)

UNIFORM = (8, SS.FRAGMENT, "uniform", False)
TABLE_SAMPLER = (9, SS.FRAGMENT, "sampler", "filtering")
TABLE = (10, SS.FRAGMENT, "cube-array-texture", None)
TEXTURE_SAMPLER = (11, SS.FRAGMENT, "sampler", "filtering")
ALBEDO_TEXTURES = (12, SS.FRAGMENT, "array-texture", None)
PARAMETER_TEXTURES = (13, SS.FRAGMENT, "array-texture", None)

LAFORTUNE_SLOT = Slot("brdf", "lafortune", "techniques/brdf/lafortune.wgsl",
                      layout=(UNIFORM, TABLE_SAMPLER, TABLE, TEXTURE_SAMPLER, ALBEDO_TEXTURES, PARAMETER_TEXTURES))

#: A lobe's fields as lafortune.wgsl's Lobe holds them (rgb each), one f32 override per lobe, field and channel.
LOBE_FIELDS = ("ct", "cn", "cb", "n", "albedo", "threshold")

#: The lobe value (a BRDF value, sr^-1, per channel) the shader may leave out: lafortune.wgsl skips a lobe whose
#: ρs·max(0, x)^n is at most this in every channel (unmapped lobes; the maps' path sums every lobe).  2^-28 ≈
#: 3.7e-9, absolute (ρd is per fragment: textures, vertex colours): 4.5e-7 of the darkest non-zero fitted ρd/π
#: (felt, 0.0082) per lobe (brushed metal's ρd is 0: there the bound is absolute only), at most 3 × 3.7e-9 =
#: 1.1e-8 of the irradiance per light in all (an 8-bit sRGB step near black is 3e-4 of white).
NEGLIGIBLE_LOBE = 2.0 ** -28
#: A threshold no finite base exceeds: the channel's lobe value is at most NEGLIGIBLE_LOBE for every base it can
#: reach (|x| ≤ max(|Ct|, |Cn|, |Cb|): Σ|wi_k·wo_k| ≤ 1; the fits fold ρs into C, so |C| > 1 is common).
NEVER = float(np.finfo(np.float32).max)


def lobe_thresholds(lobe, negligible: float = NEGLIGIBLE_LOBE) -> np.ndarray:
    """Per channel, the largest float32 t with ρs·t^n ≤ `negligible`: the lobe's value at any base x ≤ t is
    negligible (x ≤ 0: exactly 0).  t = (ε/ρs)^(1/n) in float64, rounded down to float32 so the shader's x > t
    never drops more; n = 0 (a constant ρs where x > 0): 0; NEVER where even the largest reachable base
    max|C| gives a negligible value (ρs·max|C|^n ≤ ε, which also keeps t finite: t < max|C| otherwise)."""
    out = np.zeros(3, np.float32)
    for c in range(3):
        albedo, n = float(lobe.albedo[c]), float(lobe.n[c])
        peak = max(abs(float(lobe.ct[c])), abs(float(lobe.cn[c])), abs(float(lobe.cb[c])))  # |base| <= peak
        if albedo == 0.0 or (albedo <= negligible if n == 0.0 else albedo * peak ** n <= negligible):
            out[c] = NEVER
        elif n > 0.0:
            t = np.float32((negligible / albedo) ** (1.0 / n))
            while t > 0.0 and albedo * float(t) ** n > negligible:
                t = np.nextafter(t, np.float32(0.0))
            out[c] = t
    return out


def lobe_fields(lobe) -> dict:
    """LOBE_FIELDS of a LafortuneLobe: its own (ct, cn, cb, n, albedo) and its thresholds, rgb each."""
    fields = {f: np.asarray(getattr(lobe, f), np.float64) for f in LOBE_FIELDS[:-1]}
    fields["threshold"] = lobe_thresholds(lobe)
    return fields


def lobe_constant(j: int, field: str, channel: int) -> str:
    """The override constant holding channel `channel` of lobe `j`'s `field`, e.g. LAFORTUNE_0_CT_R."""
    return f"LAFORTUNE_{j}_{field.upper()}_{'RGB'[channel]}"


def _constant_lobes_wgsl() -> str:
    """The overrides of every lobe slot and constant_lobe(j), the Lobe they make."""
    def lobe(j):
        return "Lobe(" + ", ".join("vec3<f32>(" + ", ".join(lobe_constant(j, f, c) for c in range(3)) + ")" for f in LOBE_FIELDS) + ")"
    lines = ["// Generated by techniques/brdf/lafortune.py: the material's lobes as pipeline constants (lobe_constants)."]
    lines += [f"override {lobe_constant(j, f, c)}: f32 = 0.0;" for j in range(MAX_LOBES) for f in LOBE_FIELDS for c in range(3)]
    lines += ["", "fn constant_lobe(j: u32) -> Lobe {"]
    lines += [f"    if (j == {j}u) {{\n        return {lobe(j)};\n    }}" for j in range(MAX_LOBES - 1)]
    lines += [f"    return {lobe(MAX_LOBES - 1)};", "}"]
    return "\n".join(lines) + "\n"


register_generated("techniques/brdf/lafortune_constants.wgsl", _constant_lobes_wgsl())


#: How many distinct lobe sets a device draws with their values as pipeline constants (a pipeline each).
CONSTANT_LOBE_SETS = 64
#: A lobe set gets its constants once drawn in this many frames: a sweep (each set drawn once) never pays a
#: compile per set, a still or interactive scene does from its second frame on.
PROMOTE_AFTER_FRAMES = 2


def lobe_constants(gpu, brdf: Lafortune, frame=None) -> tuple:
    """The overrides of `brdf`'s lobes: LAFORTUNE_CONSTANT_LOBES and their float32 values (the uniform's) for a
    lobe set drawn in PROMOTE_AFTER_FRAMES frames (`frame`: the frame's context, None = a frame of its own),
    among the device's first CONSTANT_LOBE_SETS such sets; else LAFORTUNE_CONSTANT_LOBES = 0 (the uniform)."""
    cache = gpu.cache("lafortune_constant_lobes")
    chosen = cache.get("chosen")
    if chosen is None:
        chosen = cache["chosen"] = {}  # a plain dict: the cap is CONSTANT_LOBE_SETS, never an LRU's eviction
    key = lobe_record_bytes(brdf)
    if key not in chosen and len(chosen) < CONSTANT_LOBE_SETS:
        seen = gpu.cache("lafortune_lobe_set_frames")  # key -> (frames drawn in, a weak reference to the last)
        frames, last = seen.get(key, (0, None))
        # A weak reference, not id(): the next frame's context often takes the freed address of the last one.
        try:
            ref = None if frame is None else weakref.ref(frame)
        except TypeError:  # a context outside a frame (shading.SlotContext: the AOV pass) is a frame of its own
            ref = None
        frames += not (ref is not None and last is not None and last() is frame)
        seen[key] = (frames, ref)
        if frames >= PROMOTE_AFTER_FRAMES:
            chosen[key] = (("LAFORTUNE_CONSTANT_LOBES", 1),) + tuple(
                (lobe_constant(j, f, c), float(np.float32(value[c])))
                for j, lobe in enumerate(brdf.lobes) for f, value in lobe_fields(lobe).items() for c in range(3))
    return chosen.get(key, (("LAFORTUNE_CONSTANT_LOBES", 0),))


def lobe_record(brdf: Lafortune) -> np.ndarray:
    """The LafortuneLobes uniform's numpy record of a Lafortune BRDF."""
    rec = np.zeros((), LOBES.dtype)
    for j, lobe in enumerate(brdf.lobes):
        for field, value in lobe_fields(lobe).items():
            rec["lobes"][j]["exponent" if field == "n" else field][:3] = value
    return rec


#: Lafortune -> its record's bytes: the draws' cache key, built once per BRDF (a record takes ~80 µs of numpy and
#: every object's fill needs it every frame; a Lafortune is immutable).
_RECORD_BYTES = weakref.WeakKeyDictionary()


def lobe_record_bytes(brdf: Lafortune) -> bytes:
    data = _RECORD_BYTES.get(brdf)
    if data is None:
        data = _RECORD_BYTES[brdf] = lobe_record(brdf).tobytes()
    return data


def lobe_uniform(gpu, brdf: Lafortune) -> dict:
    """The uniform of a Lafortune BRDF, cached per device by its values."""
    return gpu.uniform(lobe_record_bytes(brdf), "lafortune lobes")


def stand_ins(gpu) -> dict:
    """1×1 stand-ins for the table and the spatial maps a material does not have (never read: the override
    constants leave them out)."""
    cache = gpu.cache("lafortune_stand_ins")
    if not cache:
        one = np.ones((1, 1, 1, 4), np.float16)
        cache["table"] = gpu.texture_layers(np.repeat(one, 6, axis=0), "rgba16float", "cube-array", "no lobe table")
        cache["layers"] = gpu.texture_layers(one, "rgba16float", "2d-array", "no lobe maps")
    return cache


def texture_sampler(gpu):
    return sampler(gpu, mag_filter="linear", min_filter="linear", mipmap_filter="linear",
                   address_mode_u="repeat", address_mode_v="repeat")


#: Who builds the resources of the optional parts (lobe_table.py: the lobe table; spatial.py: the lobes' maps):
#: fn(gpu, brdf) -> a view, or None when the BRDF has none.  Set by those modules at import.
OPTIONAL_PARTS = {"table": None, "albedo": None, "parameters": None}


def lafortune_fill(gpu, brdf: Lafortune, environment_lit: bool = True, frame=None) -> SlotFill:
    """The BRDF slot filled with `brdf`: its lobes, its table (environment_weights "table", or "auto" where a
    table holds the lobes; built only for a material lit by the environment: the weights weigh nothing else)
    and its maps."""
    spare = stand_ins(gpu)
    wanted = {"table": environment_lit, "albedo": True, "parameters": True}
    build = {k: (fn(gpu, brdf) if fn is not None and wanted[k] else None) for k, fn in OPTIONAL_PARTS.items()}
    if brdf.environment_weights == "table" and environment_lit and build["table"] is None:
        raise RuntimeError("the Lafortune lobe table is not available (techniques/brdf/lobe_table.py not loaded)")
    textures = (2 if build["albedo"] is not None else 0) | (4 if build["parameters"] is not None else 0)
    uniform = lobe_uniform(gpu, brdf)
    resources = ((UNIFORM[0], uniform), (TABLE_SAMPLER[0], table_sampler(gpu)),
                 (TABLE[0], build["table"] or spare["table"]), (TEXTURE_SAMPLER[0], texture_sampler(gpu)),
                 (ALBEDO_TEXTURES[0], build["albedo"] or spare["layers"]),
                 (PARAMETER_TEXTURES[0], build["parameters"] or spare["layers"]))
    grey = all(lobe.grey for lobe in brdf.lobes) or bool(textures & 4)
    unit_albedo = not (textures & 2) and all(np.all(np.asarray(lobe.albedo) == 1.0) for lobe in brdf.lobes)
    constants = (("LAFORTUNE_LOBES", len(brdf.lobes)), ("LAFORTUNE_GREY", int(grey)), ("LAFORTUNE_ISOTROPIC", int(not brdf.needs_tangent_frame)),
                 ("LAFORTUNE_UNIT_ALBEDO", int(unit_albedo)),
                 ("LAFORTUNE_TABLE", int(build["table"] is not None)), ("LAFORTUNE_TEXTURES", textures)) + lobe_constants(gpu, brdf, frame)
    return SlotFill(LAFORTUNE_SLOT, constants, resources, key=(uniform["buffer"],) + tuple(r for _, r in resources[1:]))


#: Material(brdf=cs.Lafortune(...)) is drawn with this (the brdf record).
LAFORTUNE_MATERIAL_SLOT = MaterialSlot("brdf", "lafortune", lambda ctx, obj, brdf: lafortune_fill(
    ctx.gpu, brdf, environment_lit=obj.material.environment_lighting > 0, frame=ctx))
