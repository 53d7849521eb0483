"""numpy oracles of the subsurface techniques (techniques/subsurface; TECHNIQUES.md §6), one section per part.

Each formula is written here apart from the WGSL it checks, from the chapter (Green, GPU Gems 1 ch. 16).
"""

from __future__ import annotations

import numpy as np

from . import raycast as rc
from . import shading as sh
from .shading import light_sample

# -- wrap
# Wrap lighting (TECHNIQUES.md §6a):
#   d       = max(0, N·L + w) / (1 + w)        (normalised: / (1 + w)², so ∫_sphere d dω = π)
#   scatter = smoothstep(0, sw, d) · (1 − smoothstep(sw, 2·sw, d))
#   f·cos   = kd · d + scatter · scatter_color + ks · max(N·H, 0)^shininess [N·L > 0]


def wrap_diffuse(n_dot_l, wrap, normalised=False):
    """The wrapped diffuse cosine d at N·L = `n_dot_l` (array) for wrap w."""
    c = np.asarray(n_dot_l, np.float64)
    w = float(wrap)
    return np.maximum(0.0, c + w) / ((1.0 + w) ** 2 if normalised else 1.0 + w)


def wrap_scatter(d, scatter_width):
    """The tint's weight at wrapped diffuse `d` (array): 1 at d = sw, 0 outside (0, 2·sw)."""
    sw = float(scatter_width)
    return sh.smoothstep(0.0, sw, d) * (1.0 - sh.smoothstep(sw, 2.0 * sw, d))


def wrap_sphere_integral(wrap, normalised=False):
    """∫ over the sphere of directions of wrap_diffuse(N·L) dω, in closed form: 2π ∫_{−w}^{1} (c + w)/(1 + w) dc
    = π(1 + w) (normalised: π)."""
    w = float(wrap)
    return np.pi if normalised else np.pi * (1.0 + w)


def wrap_brdf_cos(normals, to_light, to_eye, diffuse, specular, shininess, wrap):
    """N×3 light reflected per unit radiance (f·cos θi) of the wrap BRDF `wrap` (a cs.Wrap or anything with its
    fields) at unit `normals`, unit directions `to_light` and `to_eye` (N×3), kd, ks (…×3) and shininess (…)."""
    n = np.asarray(normals, np.float64)
    l = np.asarray(to_light, np.float64)
    v = np.asarray(to_eye, np.float64)
    n_dot_l = np.einsum("...i,...i->...", n, l)
    d = wrap_diffuse(n_dot_l, wrap.wrap, wrap.normalised)
    s = wrap_scatter(d, wrap.scatter_width)
    h = l + v
    h = h / np.linalg.norm(h, axis=-1, keepdims=True)
    spec = np.maximum(np.einsum("...i,...i->...", n, h), 0.0) ** np.asarray(shininess, np.float64)
    lit = (n_dot_l > 0.0)[..., None]
    return (np.asarray(diffuse, np.float64) * d[..., None] + s[..., None] * np.asarray(wrap.scatter_color, np.float64)
            + np.where(lit, np.asarray(specular, np.float64) * spec[..., None], 0.0))


def wrap_shading(positions, normals, eye, material, lights, scene_ambient, wrap, terms=None):
    """N×3 linear colour of wrap lighting (the forward composition without shadows, environment or subsurface
    slot): emissive + ambient · scene_ambient + Σ_lights radiance · wrap_brdf_cos; `terms` as in
    reference/shading.py (material_terms: per-point diffuse, specular, shininess, emissive)."""
    p = np.asarray(positions, np.float64).reshape(-1, 3)
    n = np.asarray(normals, np.float64).reshape(-1, 3)
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    v = np.asarray(eye, np.float64) - p
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    kd, ks, shininess, emissive = sh._terms(material, len(p), terms)
    color = emissive + np.asarray(material.ambient, np.float64) * np.asarray(scene_ambient, np.float64)
    for light in lights:
        l, radiance = sh.light_sample(light, p)
        color = color + radiance * wrap_brdf_cos(n, l, v, kd, ks, shininess, wrap)
    return color


# -- absorption
#: Rays towards the light restart this far past each surface they cross (and past the shaded point).
CROSSING_OFFSET = 1e-4
#: At most this many surface crossings are followed along one ray (a torus knot's tube: a handful).
MAX_CROSSINGS = 32


def sphere_thickness(radius, b):
    """The chord of a sphere of `radius` along a ray passing `b` from its centre: 2·√(R² − b²) (0 outside)."""
    b = np.asarray(b, np.float64)
    return 2.0 * np.sqrt(np.maximum(radius * radius - b * b, 0.0))


def absorbing_items(scene, indices):
    """[(trimesh, transform)] of the scene objects `indices` (the solids that absorb)."""
    return [(scene.objects[i].mesh.to_trimesh(), scene.objects[i].transform) for i in indices]


def entry_distance(items, points, light):
    """N: the distance from each point (N×3, world) back along the light's ray to where the light first enters
    the solids `items` — the farthest surface crossed on the way from the point to the light (directional:
    unbounded; point and spot lights: up to the light) —, 0 where the ray crosses none.  This is the thickness
    depth-map absorption measures (first entry to this point); for a convex solid, the path inside it."""
    points = np.asarray(points, np.float64).reshape(-1, 3)
    if type(light).__name__ == "DirectionalLight":
        d = -np.asarray(light.direction, np.float64)
        dirs = np.broadcast_to(d / np.linalg.norm(d), points.shape).copy()
        reach = np.full(len(points), np.inf)
    else:
        delta = np.asarray(light.position, np.float64) - points
        reach = np.linalg.norm(delta, axis=1)
        dirs = delta / reach[:, None]
    travelled = np.full(len(points), CROSSING_OFFSET)
    last = np.zeros(len(points))
    active = np.ones(len(points), bool)
    for _ in range(MAX_CROSSINGS):
        if not active.any():
            break
        idx = np.flatnonzero(active)
        t = rc.cast_meshes(items, points[idx] + travelled[idx, None] * dirs[idx], dirs[idx], require_embree=True)["t"]
        hit = np.isfinite(t) & (travelled[idx] + t < reach[idx])
        last[idx[hit]] = travelled[idx[hit]] + t[hit]
        travelled[idx[hit]] += t[hit] + CROSSING_OFFSET
        active[idx[~hit]] = False
    return last


def map_texel(scene, light, points, size: int):
    """N: the world size of one light-map texel (`size`² texels) at each point (N×3): an orthographic map spans at
    most the scene's diagonal; a spot map 2·tan(fov/2) per unit of distance along its axis (fov = 2·outer + 2°,
    at most 170°); a cube face 2 per unit of its major axis."""
    points = np.asarray(points, np.float64).reshape(-1, 3)
    kind = type(light).__name__
    if kind == "DirectionalLight":
        return np.full(len(points), float(np.linalg.norm(np.subtract(*scene.bounds()))) / size)
    offset = points - np.asarray(light.position, np.float64)
    if kind == "SpotLight":
        axis = offset @ np.asarray(light.direction, np.float64)
        return 2.0 * np.tan(np.radians(min(light.outer_angle + 1.0, 85.0))) * np.abs(axis) / size
    return 2.0 * np.abs(offset).max(axis=1) / size


def grazed(lights, points, normals, limit: float):
    """N bool: the points (N×3, unit normals N×3) where some light meets the surface at |N·L| < `limit`: the
    light's silhouette of the solid, where the entry depth changes by more than √(1 − limit²)/limit texels per
    texel of the map, so a texel's offset is a large thickness (TECHNIQUES §6b)."""
    points, normals = np.asarray(points, np.float64).reshape(-1, 3), np.asarray(normals, np.float64).reshape(-1, 3)
    out = np.zeros(len(points), bool)
    for light in lights:
        out |= np.abs(np.einsum("ij,ij->i", normals, light_sample(light, points)[0])) < limit
    return out


def transmitted_light(scene, points, choices, lights=None):
    """N×3 linear RGB: Σ_i radiance_i(p) · color · exp(−σ · d_i(p)) at each point (N×3, world) of an absorbing
    object, `choices` {object index: (Absorption, N bool: the points on it)}; d_i the embree entry distance
    through every absorbing object (they are the light maps' casters); color the Absorption's, or (None) the
    object's diffuse colour (untextured materials)."""
    points = np.asarray(points, np.float64).reshape(-1, 3)
    out = np.zeros((len(points), 3))
    items = absorbing_items(scene, sorted(choices))
    for i in (range(len(scene.lights)) if lights is None else lights):
        light = scene.lights[i]
        _, radiance = light_sample(light, points)
        d = entry_distance(items, points, light)
        for k, (absorption, on) in choices.items():
            t = np.exp(-np.outer(d[on], np.asarray(absorption.sigma, np.float64)))
            color = absorption.color if absorption.color is not None else scene.objects[k].material.diffuse
            out[on] += np.asarray(radiance, np.float64)[on] * np.asarray(color, np.float64) * t
    return out


# -- diffusion
def gaussian_taps(sigma: float, taps: int = 4) -> tuple:
    """The light map's blur kernel for one axis (TECHNIQUES.md §6c, diffusion.py): 2·taps + 1 samples of the
    Gaussian exp(−x²/2σ²) at x = k·h, h = max(1, ⌈3σ/taps⌉) whole texels, normalised to sum 1.
    Returns (offsets in texels, weights)."""
    h = max(1.0, float(np.ceil(3.0 * sigma / taps)))
    x = np.arange(-taps, taps + 1, dtype=np.float64) * h
    w = np.exp(-0.5 * (x / sigma) ** 2)
    return x.astype(np.int64), w / w.sum()


def dense_kernel(sigma: float, taps: int = 4) -> np.ndarray:
    """gaussian_taps as a dense 1-D correlation kernel (zeros between sparse taps), for scipy.ndimage."""
    offsets, weights = gaussian_taps(sigma, taps)
    kernel = np.zeros(2 * int(offsets[-1]) + 1)
    kernel[offsets + offsets[-1]] = weights
    return kernel


def separable_blur(image: np.ndarray, sigma: float, taps: int = 4) -> np.ndarray:
    """image (H×W×C) correlated with the kernel along x (u), then along y (v); edges repeat (mode "nearest")."""
    from scipy.ndimage import correlate1d

    k = dense_kernel(sigma, taps)
    out = correlate1d(image.astype(np.float64), k, axis=1, mode="nearest")
    return correlate1d(out, k, axis=0, mode="nearest")


def sum_of_gaussians(image: np.ndarray, sigmas, weights, taps: int = 4) -> np.ndarray:
    """d'Eon's incremental sum: G_0 = image, G_k = blur(G_{k−1}, σ_k), result Σ_k w_k ⊙ G_k (rgb weights)."""
    current, total = image.astype(np.float64), np.zeros(image.shape[:2] + (3,))
    for sigma, w in zip(sigmas, weights):
        current = separable_blur(current, sigma, taps)
        total += np.asarray(w, np.float64) * current[..., :3]
    return total


def moments(image: np.ndarray) -> tuple:
    """(mass, mean (x, y), variance (x, y)) of a non-negative 2-D image, in texels (x: columns, y: rows)."""
    y, x = np.mgrid[:image.shape[0], :image.shape[1]].astype(np.float64)
    mass = image.sum()
    mx, my = (image * x).sum() / mass, (image * y).sum() / mass
    return mass, (mx, my), ((image * (x - mx) ** 2).sum() / mass, (image * (y - my) ** 2).sum() / mass)


def profile_variance(profile) -> np.ndarray:
    """The rgb variance per axis of a sum-of-Gaussians profile ((variance, rgb weight), ...): Σ w v / Σ w."""
    v = np.array([p[0] for p in profile], np.float64)
    w = np.array([p[1] for p in profile], np.float64)
    return (w * v[:, None]).sum(axis=0) / w.sum(axis=0)


def point_irradiance(points, normals, light_position, intensity, attenuation=(1.0, 0.0, 0.0)) -> np.ndarray:
    """E = I · max(N·L, 0) / (c + l·d + q·d²) of a point light at world points with unit normals (N×3)."""
    d = np.asarray(light_position, np.float64) - np.asarray(points, np.float64)
    dist = np.linalg.norm(d, axis=-1)
    cos = np.maximum((np.asarray(normals, np.float64) * d).sum(-1) / dist, 0.0)
    c, lin, q = attenuation
    return intensity * cos / (c + lin * dist + q * dist ** 2)


def texel_surface(mesh, transform, size: int) -> tuple:
    """The surface at the light-map texel centres strictly inside a uv triangle: (mask size×size in texture rows,
    row 0 at v = 1; world points K×3 and unit world normals K×3 of the masked texels in row-major order), by
    barycentric interpolation of the mesh's render vertices."""
    r = mesh.render
    m = np.asarray(transform, np.float64)
    tris = r.indices.astype(np.int64)
    uv = r.uvs.astype(np.float64)[tris]  # T×3×2
    # Texel (row t, column j) has centre uv ((j + ½)/size, 1 − (t + ½)/size): corners in (column, row) units.
    c = np.stack([uv[..., 0] * size - 0.5, (1.0 - uv[..., 1]) * size - 0.5], -1)
    lo = np.clip(np.ceil(c.min(1)), 0, size - 1).astype(np.int64)
    hi = np.clip(np.floor(c.max(1)), -1, size - 1).astype(np.int64)
    span = np.maximum(hi - lo + 1, 0)
    count = span[:, 0] * span[:, 1]
    k = np.repeat(np.arange(len(tris)), count)
    local = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    j = lo[k, 0] + local % np.maximum(span[k, 0], 1)
    t = lo[k, 1] + local // np.maximum(span[k, 0], 1)
    e1, e2 = c[k, 1] - c[k, 0], c[k, 2] - c[k, 0]
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    dx, dy = j - c[k, 0, 0], t - c[k, 0, 1]
    safe = np.where(det == 0, 1.0, det)
    b1 = (dx * e2[:, 1] - dy * e2[:, 0]) / safe
    b2 = (e1[:, 0] * dy - e1[:, 1] * dx) / safe
    b0 = 1.0 - b1 - b2
    inside = (det != 0) & (b0 > 1e-7) & (b1 > 1e-7) & (b2 > 1e-7)
    k, t, j = k[inside], t[inside], j[inside]
    w = np.stack([b0[inside], b1[inside], b2[inside]], 1)[..., None]
    p = (w * r.positions.astype(np.float64)[tris[k]]).sum(1)
    n = (w * r.normals.astype(np.float64)[tris[k]]).sum(1) @ np.linalg.inv(m[:3, :3])  # (M⁻¹)ᵀ applied to rows
    mask = np.zeros((size, size), bool)
    mask[t, j] = True
    order = np.argsort(t * size + j, kind="stable")
    _, first = np.unique((t * size + j)[order], return_index=True)  # one triangle per texel, row-major
    pick = order[first]
    points = p[pick] @ m[:3, :3].T + m[:3, 3]
    normals = n[pick]
    return mask, points, normals / np.linalg.norm(normals, axis=1, keepdims=True)


def lambert_irradiance(points, normals, lights) -> np.ndarray:
    """E = Σ_i radiance_i · max(N·L_i, 0) at world points (K×3, rgb): what the light map holds, unshadowed."""
    from .shading import light_sample

    e = np.zeros((len(points), 3))
    for light in lights:
        to_light, radiance = light_sample(light, points)
        e += radiance * np.maximum((normals * to_light).sum(-1), 0.0)[:, None]
    return e
