"""Surface slot "parallax" (parallax.wgsl): Material(surface=cs.Parallax(height, depth, occlusion, min_steps,
max_steps, self_shadow)) — offset limiting or parallax occlusion mapping into the carved height field, with
optional self-shadowing.  The shading normal is the material's normal map at the found uv where it has one
(tangent_frame.wgsl detail_normal), else the height field's.  Composes with every BRDF, ambient, environment
and visibility slot; the depth buffer and silhouettes stay the mesh's (no writes_depth)."""

from __future__ import annotations

from ...render.shading import MaterialSlot, Slot, SlotFill
from .detail import (HEIGHT_CEILING, HEIGHT_MAP, HEIGHT_SLOPE, MAP_SAMPLER, NORMAL_MAP, UNIFORM, ceiling_level_count,
                     detail_uniform, height_ceiling_view, height_slope_view, height_view, map_sampler, normal_map_resources,
                     normal_mapped)

#: parallax.wgsl SKIP_EMPTY: the search skips what the ceiling pyramid proves above the field (False: the
#: plain linear search, which the skipping must reproduce bit for bit: tests/surface/test_parallax_skip.py).
SKIP_EMPTY = True
#: Materials with fewer max_steps search without skipping: its three ceiling reads and their arithmetic pay for
#: themselves only from about 16 steps on lavapipe (bench plane, against the same search without them, in ×
#: plain: +0.41 at 4 steps, +0.24 at 8, +0.18 at 12, −0.07 at 16, −0.8 at 32; tools/surface_variants.py).
#: Per pipeline (max_steps), not per fragment: a per-fragment test cost the 8–32-steps-by-angle row 0.3×.
SKIP_FROM_STEPS = 16

PARALLAX_SLOT = Slot("surface", "parallax", "techniques/surface/parallax.wgsl",
                     layout=(UNIFORM, MAP_SAMPLER, NORMAL_MAP, HEIGHT_MAP, HEIGHT_CEILING, HEIGHT_SLOPE), per_vertex=True,
                     reads_view=True)


def parallax_fill(ctx, obj, parallax) -> SlotFill:
    gpu, material = ctx.gpu, obj.material
    uniform = detail_uniform(gpu, material, obj.mesh, parallax.height, parallax.depth)
    resources = ((UNIFORM[0], uniform), (MAP_SAMPLER[0], map_sampler(gpu)), (HEIGHT_MAP[0], height_view(gpu, parallax.height)),
                 (HEIGHT_SLOPE[0], height_slope_view(gpu, parallax.height)),
                 (HEIGHT_CEILING[0], height_ceiling_view(gpu, parallax.height))) + normal_map_resources(gpu, material)
    constants = (("OCCLUSION", parallax.occlusion), ("MIN_STEPS", parallax.min_steps),
                 ("MAX_STEPS", parallax.max_steps), ("SELF_SHADOW", parallax.self_shadow),
                 ("SKIP_EMPTY", SKIP_EMPTY and parallax.max_steps >= SKIP_FROM_STEPS),
                 ("CEILING_LEVELS", ceiling_level_count(parallax.height.shape))) + normal_mapped(material)
    return SlotFill(PARALLAX_SLOT, constants, resources, key=(uniform["buffer"],) + tuple(r for _, r in resources[1:]))


#: Material(surface=cs.Parallax(...)) is drawn with this (the surface record).
PARALLAX_MATERIAL_SLOT = MaterialSlot("surface", "parallax", parallax_fill)
