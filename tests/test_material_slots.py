"""The material's slot features (issue 9 item 1) against numpy oracles: per-term textures, per-material BRDFs
(Blinn-Phong beside Toon in one frame, custom ramps, the highlight threshold, the frame-wide toon style) and
Fresnel-weighted environment reflection and refraction.

Oracle geometry, as in test_render_oracles.py: each pixel's ray hits the analytic plane / ellipsoid / sphere
(tests/oracles/raycast.py), so positions, normals and uvs never come from the GPU.  The formulas are written
out here (numpy), the texels read back with this file's own bilinear lookup: sRGB-decoded for the colour
terms (diffuse, specular, emissive), linear for the shininess (red × shininess).  Compared: covered pixels
outside the 1-px silhouette band with N·V > 0.3 (tessellation |ΔN| < 7e-4 there, see test_render_oracles.py).
"""

from __future__ import annotations

import numpy as np
import pytest

import chiaroscuro as cs
from oracles import raycast as rc
from oracles import plane_ellipsoid as pe
from oracles import shading as sh

W, H = 128, 96
FOV = 50.0
EYE, TARGET, UP = (0.0, 2.2, 4.2), (0.0, 0.6, 0.0), (0.0, 1.0, 0.0)
ELLIPSOID = np.array([[1.1, 0, 0, 0.2], [0, 0.8, 0, 1.0], [0, 0, 0.9, 0], [0, 0, 0, 1.0]])
PLANE = 4.0
AMBIENT = (0.08, 0.07, 0.06)
FLOAT = cs.Recipe(color_format="rgba32float")
#: Linear float colour, every compared pixel (as the Blinn-Phong oracle tests).
TOL = 2.0 / 255.0
SPHERE_MAT = cs.Material(diffuse=(0.8, 0.35, 0.2), specular=(0.6, 0.6, 0.6), shininess=32.0, emissive=(0.02, 0.0, 0.03))
#: A sun, and a point light the eye sees mirrored in the plane (a broad highlight there, for the specular terms).
LIGHTS = (cs.DirectionalLight(direction=(-0.4, -1.0, -0.6), color=(1.0, 0.95, 0.9), intensity=0.8),
          cs.PointLight(position=(-2.1, 1.1, -0.3), color=(1.0, 1.0, 1.0), intensity=1.5, attenuation=(1.0, 0.0, 0.15)))


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def _camera():
    return cs.Camera.look_at(EYE, TARGET, UP, fov_y=FOV, near=0.1, far=50.0)


def _scene(plane_material, sphere_material, lights=LIGHTS):
    return pe.scene(plane_material, sphere_material, ELLIPSOID, lights, AMBIENT, PLANE)


def _hits():
    """The oracle's geometry: (positions, unit normals, plane uvs, object ids, compare mask), all H×W."""
    d, p, n, ids, uv = pe.hits(EYE, TARGET, UP, FOV, W, H, ELLIPSOID, PLANE)
    return p, n, uv, ids, pe.compared(d, n, ids)


def _decode(texels):
    """uint8 sRGB texels -> linear floats (IEC 61966-2-1, written out here)."""
    c = np.asarray(texels, np.float64)[..., :3] / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _bilinear(values, uv):
    """Bilinear, repeat-wrapped lookup of H×W×C texel values at N×2 mesh uvs (v = 0 the image's bottom row)."""
    h, w = values.shape[:2]
    x = uv[:, 0] * w - 0.5
    y = (1.0 - uv[:, 1]) * h - 0.5
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    xa, ya = x0.astype(int) % w, y0.astype(int) % h
    xb, yb = (xa + 1) % w, (ya + 1) % h
    top = values[ya, xa] * (1 - fx) + values[ya, xb] * fx
    bottom = values[yb, xa] * (1 - fx) + values[yb, xb] * fx
    return top * (1 - fy) + bottom * fy


def _blinn_phong(p, n, kd, ka, ks, h, ke, lights=LIGHTS, eye=EYE):
    """ke + ka·ambient + Σ radiance·(kd·max(N·L, 0) + ks·max(N·H, 0)^h)·[N·L > 0], every parameter per point."""
    v = np.asarray(eye) - p
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    color = ke + ka * np.asarray(AMBIENT)
    for light in lights:
        l, radiance = sh.light_sample(light, p)  # direction and attenuated radiance (reference/shading.py)
        n_dot_l = np.einsum("ij,ij->i", n, l)
        half = (l + v) / np.linalg.norm(l + v, axis=-1, keepdims=True)
        spec = np.maximum(np.einsum("ij,ij->i", n, half), 0.0) ** h
        term = kd * np.maximum(n_dot_l, 0.0)[:, None] + ks * spec[:, None]
        color = color + np.where((n_dot_l > 0)[:, None], radiance * term, 0.0)
    return color


def _report(name, gpu, oracle, mask):
    diff = np.abs(gpu - oracle)[mask]
    print(f"\n[{name}] compared {int(mask.sum())} px; |Δ| mean={diff.mean():.2e} max={diff.max():.2e} "
          f"(= {diff.max() * 255:.2f}/255); oracle range {oracle[mask].min():.3f}..{oracle[mask].max():.3f}")
    assert mask.sum() > 0.3 * W * H
    return diff.max()


# --------------------------------------------------------------------------- per-term textures

N_TEX = 8  # 8×8 texels on the 4×4 plane: every texel covers ≥ ~8 px, so the sampler magnifies level 0


def _texels(seed):
    """An 8×8 RGBA8 texture: a checker in red, a gradient along u in green, along v in blue (catches flips)."""
    i, j = np.meshgrid(np.arange(N_TEX), np.arange(N_TEX), indexing="ij")
    t = np.zeros((N_TEX, N_TEX, 4), np.uint8)
    t[..., 0] = np.where((i + j + seed) % 2 == 0, 230, 70)
    t[..., 1] = (50 + (25 - 3 * seed) * j).astype(np.uint8)
    t[..., 2] = (50 + (20 + 3 * seed) * i).astype(np.uint8)
    t[..., 3] = 255
    return t


def _shininess_texels():
    """Red = a smooth ramp 0.35..1 over the plane (× shininess 16: exponents 5.6..16); green/blue ignored."""
    i, j = np.meshgrid(np.arange(N_TEX), np.arange(N_TEX), indexing="ij")
    t = np.full((N_TEX, N_TEX, 4), 255, np.uint8)
    t[..., 0] = (90 + 165 * (i + j) / (2 * N_TEX - 2)).astype(np.uint8)
    t[..., 1] = 0  # a green or blue read instead of red would make the exponents 0 or 16 everywhere
    t[..., 2] = 255
    return t


TERMS = {
    "texture": _texels(0),
    "specular_texture": _texels(1),
    "shininess_texture": _shininess_texels(),
    "emissive_texture": _texels(2),
}
PLANE_BASE = dict(diffuse=(0.9, 0.85, 0.8), ambient=(0.3, 0.3, 0.3), specular=(0.8, 0.7, 0.9), shininess=16.0,
                  emissive=(0.25, 0.2, 0.3))


def _plane_oracle(terms, p, n, uv):
    """The plane's parameters at each point: each term × its texel value where the material has its texture."""
    count = len(p)
    kd = np.broadcast_to(np.asarray(PLANE_BASE["diffuse"]), (count, 3))
    ks = np.broadcast_to(np.asarray(PLANE_BASE["specular"]), (count, 3))
    ke = np.broadcast_to(np.asarray(PLANE_BASE["emissive"]), (count, 3))
    h = np.full(count, PLANE_BASE["shininess"])
    if "texture" in terms:
        kd = kd * _bilinear(_decode(TERMS["texture"]), uv)
    if "specular_texture" in terms:
        ks = ks * _bilinear(_decode(TERMS["specular_texture"]), uv)
    if "shininess_texture" in terms:
        h = h * _bilinear(TERMS["shininess_texture"][..., :1] / 255.0, uv)[:, 0]  # linear: no sRGB decode
    if "emissive_texture" in terms:
        ke = ke * _bilinear(_decode(TERMS["emissive_texture"]), uv)
    return _blinn_phong(p, n, kd, np.asarray(PLANE_BASE["ambient"]), ks, h, ke)


def _sphere_oracle(p, n):
    m = SPHERE_MAT
    return _blinn_phong(p, n, np.asarray(m.diffuse), np.asarray(m.ambient), np.asarray(m.specular), m.shininess,
                        np.asarray(m.emissive))


@pytest.mark.parametrize("terms", [("texture",), ("specular_texture",), ("shininess_texture",), ("emissive_texture",),
                                   tuple(TERMS)], ids=["diffuse", "specular", "shininess", "emissive", "all"])
def test_per_term_textures_match_numpy_blinn_phong(renderer, terms):
    plane = cs.Material(**PLANE_BASE, **{t: TERMS[t] for t in terms})
    gpu = renderer.render(_scene(plane, SPHERE_MAT), _camera(), FLOAT).color[..., :3].astype(np.float64)
    p, n, uv, ids, mask = _hits()
    oracle = np.zeros((H, W, 3))
    on_plane, on_sphere = ids == 0, ids == 1
    oracle[on_plane] = _plane_oracle(terms, p[on_plane], n[on_plane], uv[on_plane])
    oracle[on_sphere] = _sphere_oracle(p[on_sphere], n[on_sphere])
    # The texture really changes the picture: the untextured plane differs from the oracle by far more than TOL.
    untextured = np.zeros((H, W, 3))
    untextured[on_plane] = _plane_oracle((), p[on_plane], n[on_plane], uv[on_plane])
    effect = np.abs(untextured - oracle)[mask & on_plane].max()
    worst = _report(f"per-term {'+'.join(terms)}", gpu, oracle, mask)
    print(f"  the texture changes the plane by up to {effect:.3f}")
    assert effect > 10 * TOL
    assert worst <= TOL


@pytest.mark.parametrize("field", list(TERMS))
def test_per_term_texture_bad_inputs(field):
    with pytest.raises(cs.InputError, match=f"^a material's {field}: a texture must be an H×W×3 or H×W×4"):
        cs.Material(**{field: np.zeros((4, 4, 2))})
    with pytest.raises(cs.InputError, match="H×W×3 or H×W×4"):
        cs.Material(**{field: np.zeros(16)})
    bad = np.full((4, 4, 3), 0.5)
    bad[1, 2, 0] = np.nan
    with pytest.raises(cs.InputError, match="NaN"):
        cs.Material(**{field: bad})
    with pytest.raises(cs.InputError, match="numbers"):
        cs.Material(**{field: np.full((4, 4, 3), "a")})
    with pytest.raises(cs.InputError, match="no such texture file"):
        cs.Material(**{field: "no/such/specular.png"})


# --------------------------------------------------------------------------- per-material BRDFs


def _toon(p, n, material, ramp, highlight, lights=LIGHTS):
    """(colour, near-threshold) of the documented toon BRDF with a ramp of N texels (N×3, or N for grey):
    ke + ka·ambient + Σ radiance·(kd·ramp[min(floor(N·L · N), N − 1)] + ks·[(N·H)^h > highlight])·[N·L > 0].
    Near a threshold: N·L within 0.01 of a texel boundary (or of 0), or (N·H)^h within 0.05 of the highlight."""
    ramp = np.asarray(ramp, np.float64)
    ramp = np.repeat(ramp[:, None], 3, 1) if ramp.ndim == 1 else ramp
    count = len(ramp)
    v = np.asarray(EYE) - p
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    color = np.asarray(material.emissive) + np.asarray(material.ambient) * np.asarray(AMBIENT) + np.zeros_like(p)
    near = np.zeros(len(p), bool)
    for light in lights:
        l, radiance = sh.light_sample(light, p)
        n_dot_l = np.einsum("ij,ij->i", n, l)
        half = (l + v) / np.linalg.norm(l + v, axis=-1, keepdims=True)
        spec = np.maximum(np.einsum("ij,ij->i", n, half), 0.0) ** material.shininess
        x = np.maximum(n_dot_l, 0.0) * count
        texel = ramp[np.minimum(np.floor(x), count - 1).astype(int)]
        term = np.asarray(material.diffuse) * texel + np.asarray(material.specular) * (spec > highlight)[:, None]
        color += np.where((n_dot_l > 0)[:, None], radiance * term, 0.0)
        near |= np.abs(x - np.round(x)) < 0.01 * count
        near |= (np.abs(spec - highlight) < 0.05) & bool(np.any(np.asarray(material.specular) > 0))
    return color, near


def _bands(count):
    """The default ramp of Toon(bands=B): texel k = k/(B − 1)."""
    return np.arange(count) / (count - 1)


PLANE_PLAIN = cs.Material(**PLANE_BASE)
#: A warm-to-cold five-texel colour ramp (not monotone per channel: a lookup by the wrong texel shows).
RAMP = np.array([[0.10, 0.05, 0.30], [0.45, 0.20, 0.25], [0.30, 0.60, 0.20], [0.95, 0.70, 0.35], [1.00, 1.00, 0.90]])


def _render_and_compare(renderer, name, plane_material, sphere_material, plane_shade, sphere_shade, recipe=FLOAT):
    """Render the plane + ellipsoid; compare each object with its own oracle ((colour, near) from p, n, uv)."""
    gpu = renderer.render(_scene(plane_material, sphere_material), _camera(), recipe).color[..., :3].astype(np.float64)
    p, n, uv, ids, mask = _hits()
    oracle = np.zeros((H, W, 3))
    near = np.zeros((H, W), bool)
    for k, shade in ((0, plane_shade), (1, sphere_shade)):
        sel = ids == k
        oracle[sel], near[sel] = shade(p[sel], n[sel], uv[sel])
    mask &= ~near
    print(f"\n[{name}] left out {int((near & (ids >= 0)).sum())} px near a toon threshold")
    worst = _report(name, gpu, oracle, mask)
    assert worst <= TOL
    return gpu, oracle, mask, ids


def _blinn_phong_of(material):
    def shade(p, n, uv):
        m = material
        color = _blinn_phong(p, n, np.asarray(m.diffuse), np.asarray(m.ambient), np.asarray(m.specular), m.shininess,
                             np.asarray(m.emissive))
        return color, np.zeros(len(p), bool)
    return shade


def _toon_of(material, ramp, highlight=0.5):
    return lambda p, n, uv: _toon(p, n, material, ramp, highlight)


def _misses(renderer, gpu, mask, ids, k, shade):
    """How far another model's oracle is from the rendered object k (at most, over its compared pixels)."""
    p, n, uv, _, _ = _hits()
    sel = mask & (ids == k)
    return np.abs(shade(p[sel], n[sel], uv[sel])[0] - gpu[sel]).max()


def test_blinn_phong_and_toon_materials_in_one_frame(renderer):
    sphere = cs.Material(diffuse=(0.8, 0.35, 0.2), specular=(0.6, 0.6, 0.6), shininess=32.0, emissive=(0.02, 0.0, 0.03),
                         brdf=cs.Toon(bands=4))
    gpu, oracle, mask, ids = _render_and_compare(renderer, "blinn-phong plane + toon(4) ellipsoid", PLANE_PLAIN, sphere,
                                                 _blinn_phong_of(PLANE_PLAIN), _toon_of(sphere, _bands(4)))
    # Each object's model is the one that matches: the other model misses it by far more than TOL.
    assert _misses(renderer, gpu, mask, ids, 1, _blinn_phong_of(sphere)) > 0.1
    assert _misses(renderer, gpu, mask, ids, 0, _toon_of(PLANE_PLAIN, _bands(4))) > 0.1


@pytest.mark.parametrize("ramp", [RAMP, np.array([0.0, 0.15, 0.2, 0.7, 0.75, 1.0])], ids=["rgb5", "grey6"])
def test_custom_ramp_is_a_nearest_lookup(renderer, ramp):
    sphere = cs.Material(diffuse=(0.9, 0.9, 0.9), specular=(0.0, 0.0, 0.0), brdf=cs.Toon(ramp=ramp))
    plane = cs.Material(diffuse=(0.7, 0.7, 0.7), brdf=cs.Toon(ramp=ramp))
    gpu, oracle, mask, ids = _render_and_compare(renderer, f"toon ramp {ramp.shape}", plane, sphere,
                                                 _toon_of(plane, ramp), _toon_of(sphere, ramp))
    # The lookup is nearest: a linearly filtered ramp (resampled to 4096 texels, texel centres (k + ½)/N) misses.
    grey = ramp.ndim == 1
    rgb = np.repeat(ramp[:, None], 3, 1) if grey else ramp
    centres, fine = (np.arange(len(rgb)) + 0.5) / len(rgb), (np.arange(4096) + 0.5) / 4096
    filtered = np.stack([np.interp(fine, centres, rgb[:, c]) for c in range(3)], -1)
    assert _misses(renderer, gpu, mask, ids, 1, _toon_of(sphere, filtered)) > 0.05


@pytest.mark.parametrize("highlight", [0.2, 0.8])
def test_toon_highlight_threshold(renderer, highlight):
    sphere = cs.Material(diffuse=(0.3, 0.4, 0.8), specular=(0.7, 0.7, 0.7), shininess=6.0,
                         brdf=cs.Toon(bands=3, highlight=highlight))
    gpu, oracle, mask, ids = _render_and_compare(renderer, f"toon highlight {highlight}", PLANE_PLAIN, sphere,
                                                 _blinn_phong_of(PLANE_PLAIN), _toon_of(sphere, _bands(3), highlight))
    p, n, uv, _, _ = _hits()
    other = _toon(p[ids == 1], n[ids == 1], sphere, _bands(3), 1.0 - highlight)[0]
    changed = np.zeros((H, W), bool)
    changed[ids == 1] = np.abs(other - oracle[ids == 1]).max(-1) > 0.1
    print(f"  highlight {highlight} vs {1 - highlight:.1f}: {int((changed & mask).sum())} compared px differ")
    assert (changed & mask).sum() > 30  # the threshold really moves the highlight's edge inside the compared pixels


def test_frame_wide_toon_keeps_a_materials_own_ramp(renderer):
    """Recipe(shading="toon") turns the Blinn-Phong plane into toon_bands flat bands (highlight 0.5), while the
    ellipsoid keeps its own Toon(ramp=...) (toon.py's documented rule)."""
    sphere = cs.Material(diffuse=(0.9, 0.9, 0.9), specular=(0.5, 0.5, 0.5), shininess=20.0, brdf=cs.Toon(ramp=RAMP, highlight=0.3))
    recipe = FLOAT.with_(shading="toon", toon_bands=3)
    gpu, oracle, mask, ids = _render_and_compare(renderer, "frame-wide toon(3) + own ramp", PLANE_PLAIN, sphere,
                                                 _toon_of(PLANE_PLAIN, _bands(3)), _toon_of(sphere, RAMP, 0.3), recipe)
    assert _misses(renderer, gpu, mask, ids, 0, _blinn_phong_of(PLANE_PLAIN)) > 0.1  # the style did reach the plane
    assert _misses(renderer, gpu, mask, ids, 1, _toon_of(sphere, _bands(3), 0.3)) > 0.1  # and the ramp stayed the sphere's


def test_bad_toon_inputs():
    for bands in (1, 257, 2.5, True, "4", None):
        with pytest.raises(cs.InputError, match="bands must be a whole number from 2 to 256"):
            cs.Toon(bands=bands)
    for ramp in ([], [0.2, 1.2], [0.5, np.nan], [[0.1, 0.2], [0.3, 0.4]], np.zeros((2, 2, 3)), "red", [-0.1, 0.5],
                 np.zeros((4097,))):
        with pytest.raises(cs.InputError, match="toon ramp must be 1 to 4096 values in"):
            cs.Toon(ramp=ramp)
    for highlight in (-0.1, 1.5, np.nan, "high", None, True):
        with pytest.raises(cs.InputError, match="highlight threshold must be in"):
            cs.Toon(highlight=highlight)
    for brdf in ("toon", cs.Toon, 3):
        with pytest.raises(cs.InputError, match="brdf must be chiaroscuro.BlinnPhong"):
            cs.Material(brdf=brdf)


# --------------------------------------------------------------------------- Fresnel under an environment

ENV_EYE = (0.0, 0.0, 4.0)
ENV_SIZE = 96
ENV_LIGHTS = (cs.DirectionalLight(direction=(-0.3, -0.5, -1.0), color=(1.0, 1.0, 1.0), intensity=0.7),)


def _sky(d):
    """A smooth coloured sky (linear in the direction): the cube map's bilinear lookup reproduces it closely."""
    return np.stack([0.6 + 0.4 * d[..., 0], 0.5 + 0.45 * d[..., 1], 0.55 - 0.4 * d[..., 2]], -1)


def _refract(d, n, eta):
    """WGSL refract(I, N, eta); the sphere is seen from outside, so there is no total internal reflection."""
    c = np.einsum("ij,ij->i", d, n)
    k = 1.0 - eta * eta * (1.0 - c * c)
    assert np.all(k >= 0)
    return eta * d - (eta * c + np.sqrt(k))[:, None] * n


def _fresnel_oracle(material, d, p, n, fresnel):
    """keep·(Blinn-Phong) + w_r·sky(R) + w_t·sky(T) per channel, Schlick F = F0 + (1 − F0)(1 − N·V)^5 with
    F0 = ((ior − 1)/(ior + 1))²: w_r = (r + t)·F, w_t = t·(1 − F) (without Fresnel w_r = r, w_t = t);
    keep = 1 − w_r − w_t; T refracted with 1/ior per channel."""
    r, t = material.reflectivity, material.transmission
    iors = np.broadcast_to(np.asarray(material.ior, np.float64), (3,))
    cos_v = np.einsum("ij,ij->i", n, -d)[:, None]
    f0 = ((iors - 1.0) / (iors + 1.0)) ** 2
    f = f0 + (1.0 - f0) * (1.0 - cos_v) ** 5
    w_r, w_t = ((r + t) * f, t * (1.0 - f)) if fresnel else (np.full((len(d), 3), r), np.full((len(d), 3), t))
    mirror = d - 2.0 * np.einsum("ij,ij->i", d, n)[:, None] * n
    seen_t = np.stack([_sky(_refract(d, n, 1.0 / iors[c]))[:, c] for c in range(3)], -1)
    m = material
    local = _blinn_phong(p, n, np.asarray(m.diffuse), np.asarray(m.ambient), np.asarray(m.specular), m.shininess,
                         np.asarray(m.emissive), ENV_LIGHTS, ENV_EYE)
    return (1.0 - w_r - w_t) * local + w_r * _sky(mirror) + w_t * seen_t


FRESNEL_MATERIALS = {
    "glass": dict(reflectivity=0.2, transmission=0.7, ior=1.5),
    "mirror": dict(reflectivity=0.8, transmission=0.0, ior=2.4),
    "dispersion": dict(reflectivity=0.05, transmission=0.9, ior=(1.3, 1.5, 1.8)),
}


@pytest.fixture(scope="module")
def sky():
    from chiaroscuro.techniques.environment.cubemap import Environment

    return Environment.from_function(_sky, 128)


@pytest.mark.parametrize("fresnel", [True, False], ids=["fresnel", "constant-weights"])
@pytest.mark.parametrize("kind", list(FRESNEL_MATERIALS))
def test_fresnel_weights_match_schlick(sky, kind, fresnel):
    material = cs.Material(diffuse=(0.5, 0.3, 0.2), specular=(0.4, 0.4, 0.4), shininess=24.0, fresnel=fresnel,
                           **FRESNEL_MATERIALS[kind])
    scene = cs.Scene(background=(0, 0, 0), ambient=AMBIENT)
    scene.environment = sky
    scene.add(cs.Mesh.icosphere(5, 1.0), material=material)
    for light in ENV_LIGHTS:
        scene.add_light(light)
    camera = cs.Camera.look_at(ENV_EYE, (0, 0, 0), UP, fov_y=40.0, near=0.5, far=50.0)
    frame = cs.Renderer(ENV_SIZE, ENV_SIZE).render(scene, camera, FLOAT)
    gpu = frame.color[..., :3].astype(np.float64)

    o, d, _ = rc.perspective_rays(ENV_EYE, (0, 0, 0), UP, 40.0, ENV_SIZE, ENV_SIZE)
    t = rc.ray_sphere(o, d, (0, 0, 0), 1.0)
    hit = np.isfinite(t)
    p = o + np.where(hit, t, 0)[..., None] * d
    n = p / np.linalg.norm(p, axis=-1, keepdims=True)
    ids = np.where(hit, 0, -1)
    mask = hit & ~rc.silhouette_band(ids, width=1) & (np.einsum("...i,...i", n, -d) > 0.3)
    oracle = np.zeros_like(gpu)
    oracle[hit] = _fresnel_oracle(material, d[hit], p[hit], n[hit], fresnel)
    other = np.zeros_like(gpu)
    other[hit] = _fresnel_oracle(material, d[hit], p[hit], n[hit], not fresnel)
    diff = np.abs(gpu - oracle)[mask]
    apart = np.abs(other - oracle)[mask].max()
    print(f"\n[{kind} fresnel={fresnel}] compared {int(mask.sum())} px; |Δ| mean={diff.mean():.2e} max={diff.max():.2e} "
          f"(= {diff.max() * 255:.2f}/255); the other weighting is up to {apart:.3f} away")
    assert mask.sum() > 2000
    assert apart > 10 * TOL  # Fresnel on/off really changes the compared pixels
    assert diff.max() <= TOL


def test_bad_fresnel_inputs():
    for value in ("yes", 1, None):
        with pytest.raises(cs.InputError, match="fresnel must be True or False"):
            cs.Material(fresnel=value)


# --------------------------------------------------------------------------- per-term textures from files

QUAD_OBJ = ("mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
            "usemtl panel\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n")
EMISSIVE_TEXEL = (200, 100, 50)


def _write_quad(folder, mtl_lines):
    """quad.obj (a unit square facing +z, uvs 0..1) with quad.mtl; four 2×2 PNGs of distinct solid colours."""
    from PIL import Image

    colours = {"kd.png": (90, 160, 220), "ks.png": (255, 128, 64), "ns.png": (128, 10, 240), "ke.png": EMISSIVE_TEXEL}
    for name, rgb in colours.items():
        Image.fromarray(np.full((2, 2, 3), rgb, np.uint8)).save(folder / name)
    (folder / "quad.obj").write_text(QUAD_OBJ)
    (folder / "quad.mtl").write_text("newmtl panel\n" + "".join(line + "\n" for line in mtl_lines))
    return folder / "quad.obj", colours


def _glow_only(scene, size=32):
    """The frame of the loaded quad with no lights and no ambient: emissive × its texture alone."""
    scene.lights.clear()
    scene.ambient = (0.0, 0.0, 0.0)
    cam = cs.Camera.look_at((0.5, 0.5, 2.0), (0.5, 0.5, 0.0), UP, fov_y=20.0, near=0.5, far=5.0)
    return cs.Renderer(size, size).render(scene, cam, FLOAT).color[..., :3]


def test_obj_mtl_per_term_maps_are_loaded(tmp_path):
    path, colours = _write_quad(tmp_path, ["Kd 0.8 0.8 0.8", "Ks 0.5 0.25 1.0", "Ns 40", "Ke 2.0 1.0 0.5", "map_Kd kd.png",
                                           "map_Ks ks.png", "map_Ns -bm 1 ns.png", "map_Ke ke.png"])
    (obj,) = cs.load_scene(path).objects
    m = obj.material
    for field, name in (("texture", "kd.png"), ("specular_texture", "ks.png"), ("shininess_texture", "ns.png"),
                        ("emissive_texture", "ke.png")):
        assert getattr(m, field) is not None, field
        assert np.array_equal(getattr(m, field)[..., :3], np.full((2, 2, 3), colours[name], np.uint8)), field
    assert np.allclose(m.specular, (0.5, 0.25, 1.0), atol=1 / 255) and m.shininess == 40.0
    assert m.emissive == (2.0, 1.0, 0.5)
    # End to end: unlit by lights, the quad glows Ke × the decoded texel of map_Ke.
    glow = _glow_only(cs.load_scene(path))[16, 16]
    expect = np.array([2.0, 1.0, 0.5]) * _decode(np.array(EMISSIVE_TEXEL))
    print(f"\n[map_Ke] centre {np.round(glow, 4)} vs Ke × sRGB-decoded texel {np.round(expect, 4)}")
    assert np.abs(glow - expect).max() < TOL


def test_obj_map_ke_without_ke_glows_at_full_strength(tmp_path):
    path, _ = _write_quad(tmp_path, ["Kd 0.8 0.8 0.8", "map_Ke ke.png"])
    scene = cs.load_scene(path)
    assert scene.objects[0].material.emissive == (1.0, 1.0, 1.0)
    assert np.abs(_glow_only(scene)[16, 16] - _decode(np.array(EMISSIVE_TEXEL))).max() < TOL


def test_obj_missing_per_term_map_is_a_warning(tmp_path):
    from chiaroscuro.scene.loaders import MissingAssetWarning

    path, _ = _write_quad(tmp_path, ["Kd 0.8 0.8 0.8", "map_Ks gone_specular.png", "map_Ke ke.png"])
    with pytest.warns(MissingAssetWarning, match="gone_specular.png"):
        scene = cs.load_scene(path)
    m = scene.objects[0].material
    assert m.specular_texture is None and m.emissive_texture is not None


def test_obj_broken_per_term_map_is_one_sentence(tmp_path, capsys):
    from chiaroscuro.cli import main

    path, _ = _write_quad(tmp_path, ["Kd 0.8 0.8 0.8", "map_Ns ns_broken.png"])
    (tmp_path / "ns_broken.png").write_bytes(b"\x89PNG\r\n\x1a\n not really a png")
    with pytest.raises(cs.InputError, match="could not read texture 'ns_broken.png'"):
        cs.load_scene(path)
    out = tmp_path / "out.png"
    rc = main(["render", str(path), "--size", "16x16", "-o", str(out)])
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert rc == 2 and len(lines) == 1 and "ns_broken.png" in lines[0] and "Traceback" not in captured.err
    assert not out.exists()


def test_gltf_emissive_factor_and_texture_are_loaded(tmp_path):
    import trimesh
    from PIL import Image

    quad = trimesh.Trimesh(vertices=[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], faces=[[0, 1, 2], [0, 2, 3]], process=False)
    texels = np.full((2, 2, 3), EMISSIVE_TEXEL, np.uint8)
    quad.visual = trimesh.visual.TextureVisuals(uv=[[0, 0], [1, 0], [1, 1], [0, 1]], material=trimesh.visual.material.PBRMaterial(
        baseColorFactor=[255, 255, 255, 255], emissiveFactor=[1.0, 0.5, 0.25], emissiveTexture=Image.fromarray(texels)))
    path = tmp_path / "glow.glb"
    quad.export(path)
    scene = cs.load_scene(path)
    m = scene.objects[0].material
    assert m.emissive == (1.0, 0.5, 0.25)
    assert np.array_equal(m.emissive_texture[..., :3], texels)
    glow = _glow_only(scene)[16, 16]
    expect = np.array([1.0, 0.5, 0.25]) * _decode(np.array(EMISSIVE_TEXEL))
    print(f"\n[glTF emissive] centre {np.round(glow, 4)} vs emissiveFactor × sRGB-decoded texel {np.round(expect, 4)}")
    assert np.abs(glow - expect).max() < TOL


# --------------------------------------------------------------------------- the "materials" gallery card's check


def test_materials_check_passes_the_demo_and_fails_plain_materials():
    """reference/checks.MATERIALS (the card's oracle) passes the "materials" demo and rejects the same scene
    rendered with every material plain Blinn-Phong without per-term textures (positive control)."""
    from dataclasses import replace

    from chiaroscuro.reference import checks

    scene = cs.demo_scene("materials")
    renderer = cs.Renderer(W, H)
    right = checks.MATERIALS.measure(renderer.render(scene, scene.camera), scene)
    plain = cs.demo_scene("materials")
    for o in plain.objects:
        o.material = replace(o.material, brdf=cs.BlinnPhong(), specular_texture=None, shininess_texture=None, emissive_texture=None)
    wrong = checks.MATERIALS.measure(renderer.render(plain, plain.camera), scene)
    print(f"\n[materials card] demo: {right.sentence}\n  plain materials: {wrong.figure}")
    assert right.ok and not wrong.ok
