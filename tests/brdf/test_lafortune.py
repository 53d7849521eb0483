"""The Lafortune BRDF slot on the GPU against the numpy oracle (chiaroscuro.reference.brdf), issue 11's oracles.

Each pixel's wi and wo come from the analytic geometry: the pixel-centre ray (reference/raycast) hits the plane
(ray–plane) or the icosphere's triangle (float64 on the triangle embree picks, its radial vertex normals
interpolated barycentrically as a rasteriser does); the tangent frame of a plane is its mesh's (t = +u = +x,
b = +v = −z) under the object's rotation.  Never the GPU's AOVs.  The scene has no ambient, emission,
environment or shadow, so the float colour is Σ E·f(wi, wo)·cos θi exactly.

Tolerance: 1e-5 relative, widened only where fp32 cannot hold it: a lobe's value max(0, b)^n is as sensitive to
its inputs as n·Σ|C_k·wi_k·wo_k|/b (relative per relative), so directions good to a few fp32 ulps give
the n ≈ 200 peaks of brushed metal errors of a few 1e-5; there the bound is the fp32 propagation
(`_direction_bound`, 16 ulps in each of wi and wo), stated per pixel; the test prints how many values needed it.
Beside it, absolute: the value of each lobe at most 2·NEGLIGIBLE (2^-28 sr^-1) in every channel, which the shader
leaves out (`_gpu_bound`; test_lafortune_negligible_lobes.py pins that cut).
Measured errors print with ``pytest -s``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.reference import brdf as rb
from chiaroscuro.reference import raycast as rc
from chiaroscuro.reference import shading as sh

W, H = 64, 48
FOV = 50.0
UP = (0.0, 1.0, 0.0)
FLOAT = cs.Recipe(color_format="rgba32float")
E = 1.7  # the light's irradiance (colour × intensity) on a surface facing it
PLANE = (8.0, 8.0)
REL = 1e-5
#: 16 fp32 ulps (2^-20): how far the GPU's directions may be off (its interpolated position is good to a few
#: ulps of the plane's corner coordinates, |4|, not of the shorter eye–point distance it is divided by).
DIRECTION_ULPS = 2.0 ** -20
#: fp32's smallest normal number: a lobe value below it (b^n with b ≪ 1) is flushed to 0 on the GPU.
FP32_TINY = 2.0 ** -126
#: The documented lobe value (a BRDF value, sr^-1) the shader may leave out (techniques/brdf/lafortune.py
#: NEGLIGIBLE_LOBE, issue 11): a lobe at most this in every channel.
NEGLIGIBLE = 2.0 ** -28


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def _unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _about_normal(degrees):
    """4×4 rotation about +y (the plane's normal), written out here."""
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    m = np.eye(4)
    m[:3, :3] = [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
    return m


def _scene(brdf, light, diffuse=None):
    scene = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    scene.add_light(light)
    return scene, cs.Material(brdf=brdf, diffuse=diffuse, ambient=(0, 0, 0))


def _light_to(direction):
    """A directional light shining from `direction` (towards the light) with irradiance E."""
    return cs.DirectionalLight(direction=tuple(-_unit(direction)), intensity=E)


def plane_hits(eye, target, transform, width=W, height=H, fov=FOV):
    """The oracle's view of the plane placed by `transform` (kept at y = 0 facing +y): (frame rows t, n, b,
    hit points H×W×3, wo H×W×3 in the frame, the compared pixels: hits off the silhouette band)."""
    o, d, _ = rc.perspective_rays(eye, target, UP, fov, width, height)
    t_axis, b_axis = transform[:3, :3] @ (PLANE[0] / 2, 0.0, 0.0), transform[:3, :3] @ (0.0, 0.0, -PLANE[1] / 2)
    half = (np.linalg.norm(t_axis), np.linalg.norm(b_axis))
    t_axis, b_axis = t_axis / half[0], b_axis / half[1]  # the mesh's +u and +v directions in the world
    t = rc.ray_plane(o, d, (0, 0, 0), (0, 1, 0), axes=(t_axis, b_axis), half_extents=half)
    hit = np.isfinite(t)
    tnb = np.stack([t_axis, (0.0, 1.0, 0.0), b_axis])
    points = o + np.where(hit, t, 0.0)[..., None] * d
    return tnb, points, rb.to_frame(tnb, -d), hit & ~rc.silhouette_band(hit, 1)


def _render(renderer, scene, eye, target, fov=FOV):
    cam = cs.Camera.look_at(eye, target, UP, fov_y=fov, near=0.05, far=50.0)
    return renderer.render(scene, cam, FLOAT).color[..., :3].astype(np.float64)


def render_plane(renderer, brdf, to_light, eye, target, rotation=0.0, transform=None):
    """(GPU colour H×W×3, wi, wo, compared pixels) of the plane rotated about its normal (or placed by a
    `transform` that keeps it at y = 0 facing +y), lit from `to_light`."""
    scene, material = _scene(brdf, _light_to(to_light))
    transform = _about_normal(rotation) if transform is None else transform
    scene.add(cs.Mesh.plane(PLANE), material=material, transform=transform)
    gpu = _render(renderer, scene, eye, target)
    tnb, _, wo, mask = plane_hits(eye, target, transform)
    wi = np.broadcast_to(rb.to_frame(tnb, _unit(to_light)), wo.shape)
    return gpu, wi, wo, mask


def _oracle(brdf, wi, wo, diffuse=None):
    diffuse = brdf.diffuse if diffuse is None else diffuse
    return E * rb.lafortune(wi, wo, diffuse, rb.lobes_of(brdf)) * np.maximum(wi[..., 1:2], 0.0)


def _gpu_bound(brdf, wi, wo):
    """Per pixel and channel, |Δ(E·f·cos θi)| the GPU may be off: _direction_bound, plus the value of each lobe
    the shader may leave out, at most 2·NEGLIGIBLE in every channel (2×: its fp32 base near the cut)."""
    bound = _direction_bound(brdf, wi, wo)
    for lobe in rb.lobes_of(brdf):
        value = rb.lafortune(wi, wo, np.zeros(3), [lobe])
        bound += np.where(np.all(value <= 2.0 * NEGLIGIBLE, axis=-1, keepdims=True), value, 0.0)
    return E * bound * np.maximum(wi[..., 1:2], 0.0)


def _direction_bound(brdf, wi, wo):
    """Per pixel and channel, |Δf| that DIRECTION_ULPS of error in each of wi and wo can cause: per lobe
    ρs·n·b^(n−1)·Σ_k |C_k·wi_k·wo_k|·2·DIRECTION_ULPS (the base's error is relative to the size of its terms,
    not to the base, which cancels where the lobe falls off)."""
    bound = np.zeros(np.broadcast_shapes(wi.shape, wo.shape))
    for ct, cn, cb, n, albedo in rb.lobes_of(brdf):
        for c in range(3):
            terms = np.stack([ct[c] * wi[..., 0] * wo[..., 0], cn[c] * wi[..., 1] * wo[..., 1],
                              cb[c] * wi[..., 2] * wo[..., 2]])
            base = terms.sum(0)
            size = np.abs(terms).sum(0)
            slope = np.where(base > 0, n[c] * np.exp((n[c] - 1) * np.log(np.maximum(base, 1e-300))), 0.0)
            bound[..., c] += albedo[c] * slope * size * 2.0 * DIRECTION_ULPS
    return bound


def _compare(name, gpu, oracle, mask, bound=None, least=0.3):
    """Assert every compared pixel within REL relative, or within the fp32 bound where that is larger (where the
    oracle is below fp32's range, every lobe clamped or underflowing and no diffuse, the GPU must give 0)."""
    g, o = gpu[mask], oracle[mask]
    error = np.abs(g - o)
    allowed = np.maximum(REL * o, FP32_TINY) if bound is None else np.maximum(np.maximum(REL * o, bound[mask]), FP32_TINY)
    rel = error[o > 0] / o[o > 0]
    strict = allowed <= REL * o
    print(f"\n[{name}] {int(mask.sum())} px, oracle {o.min():.3g}..{o.max():.3g}; rel p50={np.median(rel):.2e} "
          f"p99={np.quantile(rel, 0.99):.2e} max={rel.max():.2e}; "
          f"worst |Δ|/allowed={np.max(error / allowed):.2f}; "
          f"fp32-bound values={int(np.sum(~strict))} of {o.size}, rel where 1e-5 applies: max "
          f"{np.max(error[strict] / o[strict], initial=0):.2e}")
    assert mask.sum() > least * mask.size
    assert np.all(error <= allowed), f"{name}: worst rel {rel.max():.2e}"


# Per preset: a light and an eye that see its lobes (the mirror for forward lobes, the light's side for the
# retro-reflective ones, the t–n plane for the anisotropic lobe whose Cb > 0 kills the b–n plane).
MIRROR = ((0.0, 1.0, 1.0), (0.0, 2.0, -2.6))
VIEWS = {name: MIRROR for name in cs.LAFORTUNE_PRESETS}
VIEWS["back-reflection"] = ((0.0, 1.0, 1.0), (0.0, 2.4, 2.2))
# off-specular: its lobe |C⊙wi|^n is bright only towards grazing light (θi = 70°), peaking near 78°.
VIEWS["off-specular"] = ((0.0, 1.0, 2.75), (0.0, 0.55, -2.2))
VIEWS["anisotropic"] = ((1.0, 1.0, 0.0), (-2.2, 2.0, 0.0))


@pytest.mark.parametrize("name", list(cs.LAFORTUNE_PRESETS))
def test_plane_matches_numpy(renderer, name):
    brdf = cs.Lafortune.preset(name)
    to_light, eye = VIEWS[name]
    gpu, wi, wo, mask = render_plane(renderer, brdf, to_light, eye, (0.0, 0.0, 0.0))
    oracle = _oracle(brdf, wi, wo)
    lobes = oracle - E * np.asarray(brdf.diffuse) / math.pi * np.maximum(wi[..., 1:2], 0.0)
    # The view really sees the lobes (not just the diffuse term): they vary by > 10 % of the value.
    assert np.ptp(lobes[mask]) > 0.1 * np.max(oracle[mask]), name
    _compare(name, gpu, oracle, mask, _gpu_bound(brdf, wi, wo))


@pytest.mark.parametrize("name", ["clay", "anisotropic", "back-reflection"])
def test_plane_under_a_point_light_matches_numpy(renderer, name):
    """A point light near the plane (with distance attenuation): wi, and the irradiance, change per pixel."""
    brdf = cs.Lafortune.preset(name)
    light = cs.PointLight(position=(-1.2, 1.1, 0.4), intensity=3.0, color=(1.0, 0.9, 0.8), attenuation=(0.5, 0.2, 0.3))
    scene, material = _scene(brdf, light)
    placed = _about_normal(25.0)
    scene.add(cs.Mesh.plane(PLANE), material=material, transform=placed)
    eye = (1.6, 1.4, 0.9) if name != "back-reflection" else (-1.6, 1.9, 0.9)
    gpu = _render(renderer, scene, eye, (0.0, 0.0, 0.0))
    tnb, points, wo, mask = plane_hits(eye, (0.0, 0.0, 0.0), placed)
    to_light, radiance = sh.light_sample(light, points.reshape(-1, 3))
    wi = rb.to_frame(tnb, to_light.reshape(H, W, 3))
    radiance = radiance.reshape(H, W, 3)
    oracle = radiance * rb.lafortune(wi, wo, brdf.diffuse, rb.lobes_of(brdf)) * np.maximum(wi[..., 1:2], 0.0)
    assert np.ptp(oracle[mask]) > 0.2 * oracle[mask].max()
    _compare(f"{name} under a point light", gpu, oracle, mask, _gpu_bound(brdf, wi, wo) * radiance / E)


def test_explicit_diffuse_wins_over_the_fit(renderer):
    brdf = cs.Lafortune.preset("clay")
    scene, material = _scene(brdf, _light_to((0.3, 1.0, 0.2)), diffuse=(0.9, 0.1, 0.5))
    assert np.allclose(material.diffuse, (0.9, 0.1, 0.5))
    scene.add(cs.Mesh.plane(PLANE), material=material)
    eye = (0.0, 2.0, 2.6)
    gpu = _render(renderer, scene, eye, (0.0, 0.0, 0.0))
    tnb, _, wo, mask = plane_hits(eye, (0.0, 0.0, 0.0), np.eye(4))
    wi = np.broadcast_to(rb.to_frame(tnb, _unit((0.3, 1.0, 0.2))), wo.shape)
    _compare("clay, diffuse (0.9, 0.1, 0.5)", gpu, _oracle(brdf, wi, wo, diffuse=(0.9, 0.1, 0.5)), mask)


@pytest.mark.parametrize("rotation", [0.0, 30.0, 90.0])
def test_anisotropic_lobe_follows_the_mesh_tangent_frame(renderer, rotation):
    """Rotating the plane about its normal turns the lobe with it: each rotation matches the oracle in the
    rotated frame, and the pictures differ (for the isotropic preset they do not: test_isotropic...)."""
    brdf = cs.Lafortune.preset("anisotropic")
    to_light, eye = VIEWS["anisotropic"]
    gpu, wi, wo, mask = render_plane(renderer, brdf, to_light, eye, (0.0, 0.0, 0.0), rotation=rotation)
    _compare(f"anisotropic rotated {rotation:g}°", gpu, _oracle(brdf, wi, wo), mask, _gpu_bound(brdf, wi, wo))
    if rotation:
        still, *_ = render_plane(renderer, brdf, to_light, eye, (0.0, 0.0, 0.0))
        assert np.max(np.abs(gpu - still)[mask]) > 0.2 * np.max(still[mask])


def test_anisotropic_lobe_on_a_mirrored_stretched_plane(renderer):
    """A mirrored, non-uniformly scaled, rotated plane: t still lies along the placed +u (C is diagonal, so the
    lobe sees the axes of t and b, not their signs)."""
    brdf = cs.Lafortune.preset("anisotropic")
    to_light, eye = VIEWS["anisotropic"]
    placed = _about_normal(20.0) @ np.diag([-1.3, 1.0, 0.7, 1.0])
    gpu, wi, wo, mask = render_plane(renderer, brdf, to_light, eye, (0.0, 0.0, 0.0), transform=placed)
    oracle = _oracle(brdf, wi, wo)
    assert np.ptp(oracle[mask]) > 0.1  # the lobe is in view
    _compare("anisotropic, mirrored and stretched", gpu, oracle, mask, _gpu_bound(brdf, wi, wo))


def test_isotropic_lobe_ignores_the_frame(renderer):
    brdf = cs.Lafortune.preset("isotropic")
    to_light, eye = VIEWS["isotropic"]
    still, _, _, mask = render_plane(renderer, brdf, to_light, eye, (0.0, 0.0, 0.0))
    turned, _, _, turned_mask = render_plane(renderer, brdf, to_light, eye, (0.0, 0.0, 0.0), rotation=37.0)
    mask &= turned_mask  # where both the plane and the turned plane are seen
    rel = np.abs(turned - still)[mask] / still[mask]
    print(f"\n[isotropic rotated 37°] max rel change {rel.max():.2e}")
    assert rel.max() <= REL


@pytest.mark.parametrize("name", ["blue-paint", "clay", "brushed-metal", "isotropic", "phong-lobe"])
def test_sphere_matches_numpy(renderer, name):
    """Curved geometry: every pixel its own normal (isotropic lobes: any frame about it)."""
    brdf = cs.Lafortune.preset(name)
    mesh = cs.Mesh.icosphere(3, 1.0)
    scene, material = _scene(brdf, _light_to((0.4, 1.0, 0.7)))
    scene.add(mesh, material=material)
    eye = (0.0, 0.5, 3.2)
    gpu = _render(renderer, scene, eye, (0.0, 0.0, 0.0))
    o, d, _ = rc.perspective_rays(eye, (0, 0, 0), UP, FOV, W, H)
    radial = _unit(np.asarray(mesh.vertices, np.float64))  # Mesh.icosphere's documented smooth radial normals
    normal = rc.interpolate_at_hits(mesh.vertices, mesh.faces, np.eye(4), o.reshape(-1, 3), d.reshape(-1, 3),
                                    radial).reshape(H, W, 3)
    hit = np.all(np.isfinite(normal), axis=-1)
    normal = _unit(np.where(hit[..., None], normal, UP))
    # Each pixel's own frame about its normal (the lobes are isotropic, so its tangent is immaterial).
    helper = np.where(np.abs(normal[..., :1]) < 0.9, (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    tangent = _unit(helper - normal * np.sum(helper * normal, -1, keepdims=True))
    tnb = np.stack([tangent, normal, np.cross(normal, tangent)], axis=-2)
    wi = rb.to_frame(tnb, np.broadcast_to(_unit((0.4, 1.0, 0.7)), d.shape))
    wo = rb.to_frame(tnb, -d)
    # Lit, facing the eye well (N·V > 0.3: interpolated normals on grazing facets), off the silhouette.
    mask = hit & ~rc.silhouette_band(hit, 1) & (wo[..., 1] > 0.3) & (wi[..., 1] > 0.05)
    oracle = _oracle(brdf, wi, wo)
    assert np.ptp(oracle[mask]) > 0.2 * oracle[mask].max()
    _compare(f"sphere {name}", gpu, oracle, mask, _gpu_bound(brdf, wi, wo), least=0.2)


# --------------------------------------------------------------------------- Helmholtz reciprocity

RECIPROCITY_PAIRS = 6


def _ortho_render(renderer, brdf, to_light, to_eye, rotation):
    """(GPU colour 16×16×3, the plane's mask) of the plane seen along −to_eye by an orthographic camera."""
    scene, material = _scene(brdf, _light_to(to_light))
    scene.add(cs.Mesh.plane(PLANE), material=material, transform=_about_normal(rotation))
    to_eye = _unit(to_eye)
    helper = (0.0, 1.0, 0.0) if abs(to_eye[1]) < 0.99 else (1.0, 0.0, 0.0)
    cam = cs.Camera.look_at(tuple(5.0 * to_eye), (0.0, 0.0, 0.0), helper, near=0.05, far=50.0,
                            orthographic=True, ortho_height=1.0)
    return renderer.render(scene, cam, FLOAT).color[..., :3].astype(np.float64)


@pytest.mark.parametrize("name", ["clay", "primer", "felt", "anisotropic", "off-specular", "back-reflection"])
def test_reciprocity_swapping_light_and_eye(name):
    """f(l, v) from a render lit from l, seen from v equals f(v, l) from the render with the two swapped
    (E·f·cos θi / (E·cos θi), the cosines analytic), at random direction pairs and plane rotations."""
    renderer = cs.Renderer(16, 16)
    brdf = cs.Lafortune.preset(name)
    rng = np.random.default_rng(11)
    worst = 0.0
    for k in range(RECIPROCITY_PAIRS):
        a, b = _unit(rng.normal(size=3)), _unit(rng.normal(size=3))
        a[1], b[1] = 0.25 + abs(a[1]), 0.25 + abs(b[1])
        a, b = _unit(a), _unit(b)
        if k == 0:  # one near-mirror pair, where the peaks are
            b = _unit(a * (-1.0, 1.0, -1.0) + 0.05 * rng.normal(size=3))
        rotation = float(rng.uniform(0, 360))
        forward = _ortho_render(renderer, brdf, a, b, rotation) / (E * a[1])
        swapped = _ortho_render(renderer, brdf, b, a, rotation) / (E * b[1])
        # The orthographic view 1 high sits inside the 8×8 plane: every pixel is the plane, all alike.
        assert np.all(np.ptp(forward, (0, 1)) <= 1e-6 * forward.max()) and np.all(np.ptp(swapped, (0, 1)) <= 1e-6 * swapped.max())
        f_ab, f_ba = forward.mean((0, 1)), swapped.mean((0, 1))
        assert np.all(f_ab > 0)
        worst = max(worst, float(np.max(np.abs(f_ab - f_ba) / f_ab)))
    print(f"\n[reciprocity {name}] {RECIPROCITY_PAIRS} pairs, max rel |f(l,v) − f(v,l)| = {worst:.2e}")
    assert worst <= REL


# --------------------------------------------------------------------------- the lecture's lobe orientations

ARC_W, ARC_H = 801, 3
#: The arc's row sweeps wo from −80° to +80° off the normal (the camera looks straight down at the plane).
ARC_FOV_Y = math.degrees(2 * math.atan(math.tan(math.radians(80.0)) * ARC_H / ARC_W))


def _arc(renderer, brdf, theta_light, rotation=0.0, azimuth=0.0):
    """One wide, flat render whose middle row sweeps wo over the plane of incidence: returns (θ of wo
    signed towards the mirror side, GPU value / cos θi along that row).  Light at θi on the −x side, the camera
    straight above the plane looking down, so the row's rays meet the plane at every angle of that arc."""
    th = math.radians(theta_light)
    az = math.radians(azimuth)
    to_light = np.array([-math.sin(th) * math.cos(az), math.cos(th), -math.sin(th) * math.sin(az)])
    scene, material = _scene(brdf, _light_to(to_light))
    scene.add(cs.Mesh.plane((400.0, 400.0)), material=material, transform=_about_normal(rotation))
    eye, target = (0.0, 1.0, 0.0), (0.0, 0.0, 0.0)
    cam_up = (math.sin(az), 0.0, -math.cos(az))  # the image's x runs along the plane of incidence
    cam = cs.Camera.look_at(eye, target, cam_up, fov_y=ARC_FOV_Y, near=0.01, far=1000.0)
    gpu = renderer.render(scene, cam, FLOAT).color[..., :3].astype(np.float64)
    o, d, _ = rc.perspective_rays(eye, target, cam_up, ARC_FOV_Y, ARC_W, ARC_H)
    row = ARC_H // 2
    wo = -d[row]
    along = np.array([math.cos(az), 0.0, math.sin(az)])
    theta = np.degrees(np.arctan2(wo @ along, wo[:, 1]))  # > 0: the mirror side (away from the light)
    return theta, gpu[row].mean(-1) / (E * to_light[1]), to_light


@pytest.fixture(scope="module")
def arc_renderer():
    return cs.Renderer(ARC_W, ARC_H)


def _peak(theta, value):
    k = int(np.argmax(value))
    assert 0 < k < len(value) - 1, "the maximum lies at the edge of the swept arc"
    return float(theta[k]), float(max(abs(theta[k + 1] - theta[k]), abs(theta[k] - theta[k - 1])))


def test_phong_lobe_peaks_at_the_mirror_direction(arc_renderer):
    theta, value, _ = _arc(arc_renderer, cs.Lafortune.preset("phong-lobe"), 35.0)
    peak, step = _peak(theta, value)
    print(f"\n[phong-lobe] light at 35°: peak at {peak:.2f}° (pixel step {step:.2f}°)")
    assert abs(peak - 35.0) <= step


def test_off_specular_peak_lies_nearer_the_tangent(arc_renderer):
    """Cn = 0.6 < |Ct| = 1: the peak along the lobe axis C⊙wi, at tan θ = tan θi / 0.6 (59.0° for θi = 45°)."""
    theta, value, _ = _arc(arc_renderer, cs.Lafortune.preset("off-specular"), 45.0)
    peak, step = _peak(theta, value)
    expected = math.degrees(math.atan(math.tan(math.radians(45.0)) / 0.6))
    print(f"\n[off-specular] light at 45°: peak at {peak:.2f}° (lobe axis {expected:.2f}°, pixel step {step:.2f}°)")
    assert peak > 45.0 + 5 * step
    assert abs(peak - expected) <= step


def test_isotropic_preset_peak_lies_nearer_the_normal(arc_renderer):
    """The other way round: |Ct| = 0.8 < Cn = 1 puts the peak at tan θ = 0.8·tan θi (38.7° for θi = 45°)."""
    theta, value, _ = _arc(arc_renderer, cs.Lafortune.preset("isotropic"), 45.0)
    peak, step = _peak(theta, value)
    expected = math.degrees(math.atan(0.8 * math.tan(math.radians(45.0))))
    print(f"\n[isotropic] light at 45°: peak at {peak:.2f}° (lobe axis {expected:.2f}°, pixel step {step:.2f}°)")
    assert peak < 45.0 - 5 * step
    assert abs(peak - expected) <= step


def test_back_reflection_peaks_towards_the_light(arc_renderer):
    theta, value, _ = _arc(arc_renderer, cs.Lafortune.preset("back-reflection"), 40.0)
    peak, step = _peak(theta, value)
    print(f"\n[back-reflection] light at 40°: peak at {peak:.2f}° (pixel step {step:.2f}°)")
    assert abs(peak + 40.0) <= step


@pytest.mark.parametrize("azimuth", [0.0, 90.0])
def test_isotropic_and_anisotropic_lobes_under_a_turned_frame(arc_renderer, azimuth):
    """The plane of incidence along t (azimuth 0) and along b (90): the isotropic lobe's arc is the same for
    both frames; the anisotropic one (Ct = −1, Cb = +0.3) keeps its mirror peak along t and loses it along b."""
    iso_still = _arc(arc_renderer, cs.Lafortune.preset("isotropic"), 40.0, azimuth=azimuth)[1]
    iso_turned = _arc(arc_renderer, cs.Lafortune.preset("isotropic"), 40.0, rotation=90.0, azimuth=azimuth)[1]
    assert np.max(np.abs(iso_turned - iso_still) / iso_still) <= REL
    brdf = cs.Lafortune.preset("anisotropic")
    theta, along_t, _ = _arc(arc_renderer, brdf, 40.0, azimuth=0.0)
    _, along_b, _ = _arc(arc_renderer, brdf, 40.0, azimuth=90.0)
    peak, step = _peak(theta, along_t)
    print(f"\n[anisotropic] along t: peak {peak:.2f}° value {along_t.max():.3g}; along b max {along_b.max():.3g}")
    assert abs(peak - 40.0) <= step
    diffuse_only = np.asarray(brdf.diffuse).mean() / math.pi
    assert along_t.max() > 10 * diffuse_only and along_b.max() < 1.01 * diffuse_only


@pytest.fixture
def fresh_constant_lobes(renderer):
    """The device's choice of constant lobe sets as a new device has it (one Gpu per process: earlier tests'
    lobe sets would otherwise count against CONSTANT_LOBE_SETS)."""
    for name in ("lafortune_constant_lobes", "lafortune_lobe_set_frames"):
        renderer.gpu._caches.pop(name, None)
    yield renderer.gpu
    for name in ("lafortune_constant_lobes", "lafortune_lobe_set_frames"):
        renderer.gpu._caches.pop(name, None)


def _constants(gpu, brdf, frame=None):
    from chiaroscuro.techniques.brdf.lafortune import lafortune_fill
    return dict(lafortune_fill(gpu, brdf, environment_lit=False, frame=frame).constants)


def test_published_fits_take_the_fast_paths(fresh_constant_lobes):
    """The fast paths are chosen where their values are the same (the presets' oracles above check the values):
    the lobes as pipeline constants from a lobe set's second frame; isotropic lobes skip the tangent frame,
    ρs = 1 skips its product; a frame-dependent lobe or an albedo map keeps them."""
    gpu = fresh_constant_lobes

    def constants(brdf):
        _constants(gpu, brdf)
        return _constants(gpu, brdf)

    paint = cs.Lafortune.preset("blue-paint")
    assert _constants(gpu, paint)["LAFORTUNE_CONSTANT_LOBES"] == 0  # its first frame: the uniform's pipeline
    fit = _constants(gpu, paint)
    assert fit["LAFORTUNE_CONSTANT_LOBES"] == 1
    assert fit["LAFORTUNE_ISOTROPIC"] == 1 and fit["LAFORTUNE_UNIT_ALBEDO"] == 1 and fit["LAFORTUNE_GREY"] == 0
    # The lobes' values are pipeline constants: the float32 values of the fit.
    assert fit["LAFORTUNE_2_N_B"] == float(np.float32(paint.lobes[2].n[2])) and fit["LAFORTUNE_0_CN_G"] == float(np.float32(paint.lobes[0].cn[1]))
    brushed = constants(cs.Lafortune.preset("anisotropic"))
    assert brushed["LAFORTUNE_ISOTROPIC"] == 0 and brushed["LAFORTUNE_UNIT_ALBEDO"] == 0
    mapped = constants(cs.Lafortune(lobes=(cs.LafortuneLobe(albedo_texture=np.ones((4, 4, 3))),)))
    assert mapped["LAFORTUNE_ISOTROPIC"] == 1 and mapped["LAFORTUNE_UNIT_ALBEDO"] == 0


@pytest.mark.parametrize("name", ["blue-paint", "anisotropic"])
def test_lobes_past_the_constant_pipelines_read_the_uniform(renderer, monkeypatch, name):
    """Past a device's first CONSTANT_LOBE_SETS lobe sets the lobes come from the uniform (one shared pipeline):
    the same values against numpy (a lobe set of its own, so no earlier draw gave it constants)."""
    from chiaroscuro.techniques.brdf import lafortune as slot

    monkeypatch.setattr(slot, "CONSTANT_LOBE_SETS", 0)
    preset = cs.Lafortune.preset(name)
    lobes = tuple(dataclasses.replace(lobe, n=lobe.n * 1.01) for lobe in preset.lobes)
    brdf = cs.Lafortune(lobes=lobes, diffuse=preset.diffuse)
    assert dict(slot.lafortune_fill(renderer.gpu, brdf, environment_lit=False).constants)["LAFORTUNE_CONSTANT_LOBES"] == 0
    to_light, eye = VIEWS[name]
    gpu, wi, wo, mask = render_plane(renderer, brdf, to_light, eye, (0.0, 0.0, 0.0))
    _compare(f"{name} from the uniform", gpu, _oracle(brdf, wi, wo), mask, _gpu_bound(brdf, wi, wo))


def test_a_lobe_set_drawn_in_one_frame_only_gets_no_pipeline_of_its_own(fresh_constant_lobes):
    """A sweep of lobe values (each set drawn in one frame) never compiles a constant pipeline per set; fills
    within one frame (several passes) count once."""
    gpu = fresh_constant_lobes

    class Frame:  # a stand-in for a frame's context (weakly referenced)
        pass

    frame = Frame()
    for k in range(10):
        brdf = cs.Lafortune(lobes=(cs.LafortuneLobe(n=3.0 + k),))
        assert _constants(gpu, brdf, frame=frame)["LAFORTUNE_CONSTANT_LOBES"] == 0
        assert _constants(gpu, brdf, frame=frame)["LAFORTUNE_CONSTANT_LOBES"] == 0
    still = cs.Lafortune(lobes=(cs.LafortuneLobe(n=40.0),))
    assert [_constants(gpu, still, frame=f)["LAFORTUNE_CONSTANT_LOBES"] for f in (frame, Frame(), Frame())] == [0, 1, 1]


def test_the_constant_lobe_cap_holds_when_raised(fresh_constant_lobes, monkeypatch):
    """Review finding: the cap was enforced through an LruCache of 64 entries, so a cap above 64 never held
    (150 of 150 sets got constants with the cap at 100)."""
    from chiaroscuro.techniques.brdf import lafortune as slot

    monkeypatch.setattr(slot, "CONSTANT_LOBE_SETS", 100)
    gpu = fresh_constant_lobes
    brdfs = [cs.Lafortune(lobes=(cs.LafortuneLobe(n=1.0 + 0.5 * k),)) for k in range(150)]
    given = [_constants(gpu, b) and _constants(gpu, b)["LAFORTUNE_CONSTANT_LOBES"] for b in brdfs]
    assert sum(given) == 100 and given[:100] == [1] * 100


def test_frames_do_not_rescan_a_parameter_map(monkeypatch):
    """Review finding: every frame's fill asked LafortuneLobe.isotropic, which compares two channels of the whole
    parameter map (8 ms per frame and lobe for a 2048² map); it is computed once per lobe."""
    p = np.zeros((64, 64, 4), np.float32)
    p[..., 0] = p[..., 2] = -1.0
    p[..., 1] = 1.0
    p[..., 3] = 20.0
    scans = []
    real_all = np.all

    def counting_all(a, *args, **kwargs):
        if getattr(a, "shape", ())[:2] == (64, 64):
            scans.append(1)
        return real_all(a, *args, **kwargs)

    brdf = cs.Lafortune(lobes=(cs.LafortuneLobe(parameter_texture=p),), environment_weights="analytic")
    scene = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    scene.add_light(cs.DirectionalLight(direction=(0, -1, 0.5)))
    scene.add(cs.Mesh.plane((4, 4)), material=cs.Material(brdf=brdf, ambient=(0, 0, 0)))
    renderer = cs.Renderer(16, 16)
    camera = cs.Camera.look_at((0, 2, 2), (0, 0, 0), (0, 1, 0))
    renderer.render(scene, camera).color
    from chiaroscuro.scene import lafortune as model
    monkeypatch.setattr(model.np, "all", counting_all)
    for _ in range(4):
        renderer.render(scene, camera).color
    assert scans == [], f"{len(scans)} scans of the parameter map in 4 frames"


def test_a_lobe_keeps_its_own_copy_of_the_callers_array():
    """Review finding: a lobe kept the caller's float64 array (or a view of it), made it read-only, and a later
    write through the caller's array changed a lobe whose record and constants were already cached."""
    row = np.array([[20.0, 20.0, 20.0]])
    lobe = cs.LafortuneLobe(n=row[0])
    row[0] = 5.0  # the caller's array stays the caller's: writable, and the lobe does not see the write
    assert np.all(lobe.n == 20.0)


def test_cube_normalised_isotropic_lobes_keep_their_accuracy():
    """Review finding: the isotropic shortcut wi.t·wo.t + wi.b·wo.b = wi·wo − wi.n·wo.n holds for a unit n only;
    VertexNormal(normalise="cube") hands over a filtered normal a little off unit length, and brushed metal
    (n ≈ 180) doubled its error against normalize() (p99 1.3 % → 2.6 %)."""
    renderer = cs.Renderer(160, 160)

    def render(surface):
        scene = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
        scene.add_light(cs.DirectionalLight(direction=(0.2, -0.3, -1)))
        scene.add(cs.Mesh.icosphere(4, 1.0), material=cs.Material(brdf=cs.Lafortune.preset("brushed-metal"), ambient=(0, 0, 0),
                                                                 surface=surface))
        camera = cs.Camera.look_at((0, 0, 4), (0, 0, 0), (0, 1, 0), fov_y=30)
        return renderer.render(scene, camera, FLOAT).color[..., :3].astype(np.float64)

    exact, cube = render(cs.VertexNormal()), render(cs.VertexNormal(normalise="cube"))
    lit = exact > 1e-3
    rel = np.abs(cube - exact)[lit] / exact[lit]
    assert np.quantile(rel, 0.99) < 0.02 and rel.max() < 0.05, (np.quantile(rel, 0.99), rel.max())


@pytest.mark.parametrize("name", ["blue-paint", "anisotropic"])
def test_a_lobe_sets_second_frame_draws_with_its_constants(renderer, fresh_constant_lobes, name):
    """The first frame of a lobe set reads the uniform, the second (a new frame context, often at the freed
    address of the first) gets the set's constant pipeline; both against numpy, and the same within 1e-6."""
    brdf = cs.Lafortune.preset(name)
    key = __import__("chiaroscuro.techniques.brdf.lafortune", fromlist=["x"]).lobe_record_bytes(brdf)
    to_light, eye = VIEWS[name]
    frames = []
    for _ in range(2):
        gpu, wi, wo, mask = render_plane(renderer, brdf, to_light, eye, (0.0, 0.0, 0.0))
        _compare(f"{name}, frame {len(frames) + 1}", gpu, _oracle(brdf, wi, wo), mask, _gpu_bound(brdf, wi, wo))
        frames.append(gpu)
        chosen = renderer.gpu.cache("lafortune_constant_lobes").get("chosen", {})
        assert (key in chosen) == (len(frames) == 2)
    np.testing.assert_allclose(frames[1], frames[0], rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("count", [2, 5, 16])
def test_plane_under_many_lights_matches_numpy(renderer, count):
    """Lights past the fourth (render/forward.wgsl writes the first four out and loops over the rest, up to
    MAX_LIGHTS) each add their lobes: the sum over `count` directional lights from all round the plane, of
    which some see each lobe and some none (the lobe loop's every mix of skipped lobes), against numpy."""
    brdf = cs.Lafortune.preset("blue-paint")
    directions = [(math.cos(2.4 * k), 0.35 + 0.6 * (k % 3) / 2, math.sin(2.4 * k)) for k in range(count)]
    scene, material = _scene(brdf, _light_to(directions[0]))
    for d in directions[1:]:
        scene.add_light(_light_to(d))
    scene.add(cs.Mesh.plane(PLANE), material=material)
    eye = MIRROR[1]
    gpu = _render(renderer, scene, eye, (0.0, 0.0, 0.0))
    tnb, _, wo, mask = plane_hits(eye, (0.0, 0.0, 0.0), np.eye(4))
    oracle, bound, lit = np.zeros_like(gpu), np.zeros_like(gpu), []
    for d in directions:
        wi = np.broadcast_to(rb.to_frame(tnb, _unit(d)), wo.shape)
        oracle += _oracle(brdf, wi, wo)
        bound += _gpu_bound(brdf, wi, wo)
        lit.append([np.any(np.stack([ct[c] * wi[..., 0] * wo[..., 0] + cn[c] * wi[..., 1] * wo[..., 1] + cb[c] * wi[..., 2] * wo[..., 2]
                                     for c in range(3)]) > 0, axis=0)[mask] for ct, cn, cb, _, _ in rb.lobes_of(brdf)])
    lit = np.array(lit)  # light, lobe, pixel: the lobe's base is positive in some channel
    assert np.all(lit.any(axis=(0, 2))) and not np.all(lit.all(axis=(0, 2)))  # each lobe seen, and skipped somewhere
    _compare(f"blue-paint under {count} lights", gpu, oracle, mask, bound)
