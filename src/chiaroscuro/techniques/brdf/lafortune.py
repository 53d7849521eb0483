"""BRDF slot "lafortune" (lafortune.wgsl; scene/lafortune.py's Lafortune and LafortuneLobe).

A material chooses it (`Material(brdf=cs.Lafortune.preset("clay"))`, or lobes of its own); being a BRDF it
composes with every surface (normal maps perturb the frame's n), ambient, environment and shadow slot.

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

import numpy as np

from ...gpu.flags import SS
from ...gpu.layout import Array, Struct, generated_include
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


def lobe_record(brdf: Lafortune) -> np.ndarray:
    """The LafortuneLobes uniform's numpy record of a Lafortune BRDF."""
    rec = np.zeros((), LOBES.dtype)
    for j, lobe in enumerate(brdf.lobes):
        rec["lobes"][j]["ct"][:3] = lobe.ct
        rec["lobes"][j]["cn"][:3] = lobe.cn
        rec["lobes"][j]["cb"][:3] = lobe.cb
        rec["lobes"][j]["exponent"][:3] = lobe.n
        rec["lobes"][j]["albedo"][:3] = lobe.albedo
    return rec


def lobe_uniform(gpu, brdf: Lafortune) -> dict:
    """The uniform of a Lafortune BRDF, cached per device by its values."""
    return gpu.uniform(lobe_record(brdf).tobytes(), "lafortune lobes")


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


def lafortune_fill(gpu, brdf: Lafortune, environment_lit: bool = True) -> SlotFill:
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
                 ("LAFORTUNE_TABLE", int(build["table"] is not None)), ("LAFORTUNE_TEXTURES", textures))
    return SlotFill(LAFORTUNE_SLOT, constants, resources, key=(uniform["buffer"],) + tuple(r for _, r in resources[1:]))


#: Material(brdf=cs.Lafortune(...)) is drawn with this (the brdf record).
LAFORTUNE_MATERIAL_SLOT = MaterialSlot("brdf", "lafortune", lambda ctx, obj, brdf: lafortune_fill(
    ctx.gpu, brdf, environment_lit=obj.material.environment_lighting > 0))
