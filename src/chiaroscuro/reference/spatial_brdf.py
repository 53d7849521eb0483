"""numpy oracle of spatially varying Lafortune materials (scene/lobe_maps.py) at ray hits, for the spatial-BRDF
gallery card: the documented formula, written here apart from the slot's WGSL.

    colour = ρd·A + Σ_lights radiance · (ρd/π + Σ_j ρs,j(uv)·max(0, C_j(uv)·(wi ⊙ wo))^n_j(uv)) · max(wi.n, 0)

in the tangent frame [t, n, b] of the mesh's interpolated vertex normal and tangent (t re-orthogonalised
against n, b = n × t times the tangent's handedness); ρd the diffuse × its sRGB texture, A the scene's
ambient × the material's ambient; each map bilinear with repeat wrap, as stored: albedo factors decoded from
8-bit sRGB, parameters rounded to half floats (the documented storage, scene/lobe_maps.py).  Lights carry no
shadows here (the card's scene has no shadow technique).
"""

from __future__ import annotations

import numpy as np

from ..scene.lafortune import Lafortune
from . import checks
from . import raycast as rc
from . import shading as sh


def lobes_at(brdf: Lafortune, uv) -> list:
    """Per lobe, (ρs N×3, Ct, Cn, Cb, n each N×3) at N×2 uvs: the maps where the lobe has them."""
    out = []
    for lobe in brdf.lobes:
        albedo = np.broadcast_to(np.asarray(lobe.albedo, np.float64), (len(uv), 3))
        if lobe.albedo_texture is not None:
            albedo = albedo * sh.sample_bilinear_repeat(lobe.albedo_texture, uv)
        if lobe.parameter_texture is not None:
            q = sh.bilinear_repeat(lobe.parameter_texture.astype(np.float16).astype(np.float64), uv)
            params = [np.repeat(q[:, k:k + 1], 3, axis=1) for k in range(4)]
        else:
            params = [np.broadcast_to(np.asarray(getattr(lobe, k), np.float64), (len(uv), 3)) for k in ("ct", "cn", "cb", "n")]
        out.append((albedo, *params))
    return out


def shade(points, normals, tangents, uvs, eye, material, lights, scene_ambient) -> np.ndarray:
    """N×3 linear colour of a Lafortune material (its maps included) at world points seen from `eye`."""
    t, n, b = checks.lafortune_frame(sh._unit(normals), tangents)
    local = lambda w: np.stack([np.einsum("ij,ij->i", w, a) for a in (t, n, b)], axis=-1)
    wo = local(sh._unit(np.asarray(eye, np.float64) - points))
    rho_d = np.broadcast_to(np.asarray(material.diffuse, np.float64), points.shape)
    if material.texture is not None:
        rho_d = rho_d * sh.sample_bilinear_repeat(material.texture, uvs)
    color = np.broadcast_to(np.asarray(material.emissive) + np.asarray(material.ambient) * np.asarray(scene_ambient),
                            points.shape).copy()
    lobes = lobes_at(material.brdf, uvs)
    for light in lights:
        to_light, radiance = sh.light_sample(light, points)
        wi = local(to_light)
        f = rho_d / np.pi
        for albedo, ct, cn, cb, exponent in lobes:
            base = ct * (wi[:, 0] * wo[:, 0])[:, None] + cn * (wi[:, 1] * wo[:, 1])[:, None] + cb * (wi[:, 2] * wo[:, 2])[:, None]
            f = f + albedo * np.where(base > 0, np.maximum(base, 1e-300) ** exponent, 0.0)
        color += radiance * f * np.maximum(wi[:, 1:2], 0.0)
    return color


def _measure(frame, scene) -> checks.Measure:
    origins, dirs, _ = rc.camera_rays(frame.camera, frame.width, frame.height)
    hit = rc.cast_meshes(checks._render_items(scene), origins, dirs, require_embree=True)
    ids = hit["object"]
    normals, uvs, tangents = (checks._interpolate(scene, hit, a) for a in ("normals", "uvs", "tangents"))
    ref = np.zeros(ids.shape + (3,))
    compared = np.zeros(ids.shape, bool)
    for k, o in enumerate(scene.objects):
        sel = ids == k
        if not sel.any() or not isinstance(o.material.brdf, Lafortune):
            continue
        ref[sel] = shade(hit["point"][sel], normals[sel], tangents[sel], uvs[sel], origins[sel], o.material,
                         scene.lights, scene.ambient)
        compared |= sel
    gpu8 = frame.image_array()[..., :3].astype(np.int64)
    err = np.abs(gpu8 - np.round(sh.linear_to_srgb(ref) * 255.0).astype(np.int64)).max(-1)
    # Minified maps are compared too: they have one level, which the GPU filters bilinearly as this lookup does.
    keep = compared & ~rc.silhouette_band(ids, 1)
    good = err <= checks.COLOR_TOL_8BIT
    pct = checks._pct(good, keep)
    mean = float(err[keep].mean()) if keep.any() else 0.0
    return checks.Measure(f"{pct:.2f} %", f"8-bit colour within {checks.COLOR_TOL_8BIT}/255 of numpy spatially varying "
                          f"Lafortune at embree hits on {pct:.2f} % of {int(keep.sum()):,} pixels (mean {mean:.2f}/255; "
                          "left out: the 1-px silhouette band)",
                          pct >= 99.0)


SPATIAL_LAFORTUNE = checks.Check("numpy spatially varying Lafortune (the documented formula, maps bilinear) at embree hits",
                                 _measure)
