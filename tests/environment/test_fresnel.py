"""Fresnel weighting of environment reflection and refraction (Material.fresnel: "schlick" or "exact")
against the dielectric physics, per pixel and channel (TECHNIQUES.md §7).

The probe reads F straight off the frame: reflectivity 1, a black environment and white emission give
colour = keep · 1 + w_r · 0 = 1 − F.  The incidence angle per pixel comes from the camera's pixel rays and
the analytic surface (unit sphere, plane y = 0), never from the GPU.  The numpy oracle
(chiaroscuro.reference.fresnel) is itself checked against facts of the optics: F(0) = F0, Brewster's angle,
F + T = 1 with T from the transmission amplitudes, Stokes reciprocity, Fresnel's sine/tangent forms."""

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.reference import fresnel as rf
from chiaroscuro.techniques.environment.cubemap import Environment

SIZE = 128
F32 = cs.Recipe(color_format="rgba32float")
DISPERSION = (1.33, 1.5, 1.8)  # three different per-channel iors: each channel its own Fresnel curve
TOL = 1e-4
PROBE = dict(diffuse=(0, 0, 0), ambient=(0, 0, 0), emissive=(1, 1, 1), reflectivity=1.0, ior=DISPERSION)
OTHER = {"exact": "schlick", "schlick": "exact"}


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(SIZE, SIZE)


@pytest.fixture(scope="module")
def black():
    return Environment.constant((0.0, 0.0, 0.0))


@pytest.fixture(scope="module")
def fine_sphere():
    # 327 680 faces: the interpolated normal is within 0.003° of the sphere's, which F(θ) needs at 1e-4
    return cs.Mesh.icosphere(7, 1.0)


def _render(renderer, mesh, material, env, camera):
    scene = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    scene.environment = env
    scene.add(mesh, material=material)
    frame = renderer.render(scene, camera, F32)
    return frame.color[..., :3].astype(np.float64), frame.aov("object_id") >= 0


def _sphere_view():
    """The unit sphere seen from z = 4: per pixel whether the ray hits it, cos θi = N·V (the analytic N)."""
    camera = cs.Camera.look_at((0.0, 0.0, 4.0), (0, 0, 0), fov_y=40.0, near=0.5, far=50.0)
    o, d = camera.pixel_rays(SIZE, SIZE)
    b = np.sum(o * d, -1)
    disc = b * b - (np.sum(o * o, -1) - 1.0)
    p = o + (-b - np.sqrt(np.maximum(disc, 0.0)))[..., None] * d
    n = p / np.linalg.norm(p, axis=-1, keepdims=True)
    return camera, disc > 0, -np.sum(n * d, -1)


def _plane_view(eye, target, up, fov_y):
    """The plane y = 0 seen from `eye`: per pixel whether the ray reaches it, cos θi = |d_y| (its normal ±y)."""
    camera = cs.Camera.look_at(eye, target, up, fov_y=fov_y, near=0.05, far=1000.0)
    _, d = camera.pixel_rays(SIZE, SIZE)
    return camera, d[..., 1] * np.sign(-eye[1]) > 1e-4, np.abs(d[..., 1])


def _theta_deg(cos_i):
    return np.degrees(np.arccos(np.clip(cos_i, -1.0, 1.0)))


def _compare(name, model, gpu, mask, cos_i, front):
    """|GPU (1 − F) − numpy (1 − F)| over `mask`, per channel; also how far the other model is."""
    want = 1.0 - rf.reflectance(model, cos_i[mask], DISPERSION, np.full(mask.sum(), front))
    other = 1.0 - rf.reflectance(OTHER[model], cos_i[mask], DISPERSION, np.full(mask.sum(), front))
    err = np.abs(gpu[mask] - want)
    apart = np.abs(other - want).max()
    theta = _theta_deg(cos_i[mask])
    worst = np.unravel_index(np.argmax(err), err.shape)
    print(f"\n[{name} {model}] {int(mask.sum())} px, θi {theta.min():.1f}°…{theta.max():.1f}°: |ΔF| max {err.max():.2e} "
          f"(at θi = {theta[worst[0]]:.2f}°, channel {'rgb'[worst[1]]}), median {np.median(err):.1e}; "
          f"{OTHER[model]} is up to {apart:.4f} away")
    return err, apart


@pytest.mark.parametrize("model", ["exact", "schlick"])
def test_fresnel_on_sphere_matches_formula(renderer, black, fine_sphere, model):
    """F per pixel and channel on a sphere seen from outside (air → glass), θi up to 72.5° (cos θi ≥ 0.3): there
    the mesh's normal error (≤ 0.003°) moves F by < 1e-4; grazing angles are the plane test's."""
    camera, hit, cos_i = _sphere_view()
    gpu, covered = _render(renderer, fine_sphere, cs.Material(fresnel=model, **PROBE), black, camera)
    mask = hit & covered & (cos_i >= 0.3)
    err, apart = _compare("sphere", model, gpu, mask, cos_i, True)
    assert mask.sum() > 5000
    assert apart > 10 * TOL  # the two models really differ on the compared pixels
    assert err.max() <= TOL
    assert np.all(gpu[~covered] == 0.0)


@pytest.mark.parametrize("model", ["exact", "schlick"])
def test_fresnel_at_grazing_angles_on_plane(renderer, black, model):
    """A plane seen almost edge-on (its normal exact at every pixel): θi from 64° to 88°, where F rises
    steeply to 1 and Schlick departs most from the exact curve."""
    camera, hit, cos_i = _plane_view((0.0, 1.0, 0.0), (0.0, 0.0, -10.0), (0, 1, 0), 40.0)
    plane = cs.Mesh.plane((1500.0, 1500.0))
    gpu, covered = _render(renderer, plane, cs.Material(fresnel=model, **PROBE), black, camera)
    mask = hit & covered & (_theta_deg(cos_i) <= 88.0)
    err, apart = _compare("grazing plane", model, gpu, mask, cos_i, True)
    assert mask.sum() > 3000 and _theta_deg(cos_i[mask]).max() > 87.0
    assert apart > 100 * TOL
    assert err.max() <= TOL


def test_total_internal_reflection_from_inside(renderer, black):
    """Looking up from inside glass (a two-sided plane's back face: ior → air): Snell's window.  Beyond each
    channel's critical angle asin(1/ior) (48.75°, 41.81°, 33.75°) F = 1 exactly; inside it the exact formula.
    Pixels within 0.1° of a critical angle are left out: there dF/dθ is unbounded and the GPU's f32 view
    direction alone moves F by more than 1e-4."""
    camera, hit, cos_i = _plane_view((0.0, -1.0, 0.0), (0.0, 0.0, 0.0), (0, 0, -1), 110.0)
    plane = cs.Mesh.plane((40.0, 40.0))
    material = cs.Material(fresnel="exact", two_sided=True, **PROBE)
    gpu, covered = _render(renderer, plane, material, black, camera)
    theta = _theta_deg(cos_i)
    critical = np.degrees(np.arcsin(1.0 / np.asarray(DISPERSION)))
    seen = hit & covered
    beyond = theta[..., None] > critical
    near = np.abs(theta[..., None] - critical) < 0.1
    want = 1.0 - rf.reflectance("exact", cos_i[seen], DISPERSION, np.zeros(seen.sum(), bool))
    err = np.abs(gpu[seen] - want)
    compared = ~near[seen]
    print(f"\ninside glass: {int(seen.sum())} px, θi up to {theta[seen].max():.1f}°; TIR px per channel "
          f"{beyond[seen].sum(0)}; |ΔF| max {err[compared].max():.2e} ({int((~compared).sum())} channel values "
          f"within 0.1° of a critical angle left out)")
    for c in range(3):
        assert beyond[seen][:, c].sum() > 500 and (~beyond[seen][:, c]).sum() > 500
        assert np.all(gpu[seen][beyond[seen][:, c], c] == 0.0)  # 1 − F = 0: total reflection
    assert err[compared].max() <= TOL
    # Schlick knows no total internal reflection: it stays below 1 beyond the critical angle.
    schlick, _ = _render(renderer, plane, cs.Material(fresnel="schlick", two_sided=True, **PROBE), black, camera)
    assert schlick[seen][beyond[seen][:, 1], 1].max() > 0.05


@pytest.mark.parametrize("model", ["exact", "schlick"])
def test_reflection_and_transmission_weights_sum_to_one(renderer, fine_sphere, model):
    """transmission 1 under a constant environment L: colour = keep · E + (w_r + w_t) · L with E the emission;
    colour = L at every pixel means w_r + w_t = 1 and keep = 0 — from outside and from inside (where TIR
    makes w_r = 1, w_t = 0)."""
    level = 0.25
    env = Environment.constant((level, level, level))
    material = cs.Material(diffuse=(0, 0, 0), ambient=(0, 0, 0), emissive=(4, 4, 4), transmission=1.0, ior=DISPERSION,
                           fresnel=model, two_sided=True)
    camera, hit, _ = _sphere_view()
    outside, covered = _render(renderer, fine_sphere, material, env, camera)
    camera, _, _ = _plane_view((0.0, -1.0, 0.0), (0.0, 0.0, 0.0), (0, 0, -1), 110.0)
    inside, below = _render(renderer, cs.Mesh.plane((40.0, 40.0)), material, env, camera)
    worst = [float(np.abs(outside[covered] - level).max()), float(np.abs(inside[below] - level).max())]
    print(f"\n[{model}] |colour − L| max: outside {worst[0]:.1e} on {int(covered.sum())} px, inside {worst[1]:.1e} "
          f"on {int(below.sum())} px (a lost weight of δ would show as 3.75·δ)")
    assert covered.sum() > 5000 and below.sum() > 10000
    assert max(worst) <= 1e-6


# ------------------------------------------------------------------ the numpy oracle and Schlick's error

def test_schlick_departs_from_exact_by_at_most_0036_near_85_degrees():
    """Air → 1.5: Schlick is too low up to 74.5° (most, 0.0196, near 62°), too high beyond (most, 0.0357, near 85°)."""
    degrees = np.linspace(0.0, 90.0, 90001)
    cos_i = np.cos(np.radians(degrees))
    gap = rf.schlick(cos_i, 1.0, 1.5) - rf.dielectric(cos_i, 1.0, 1.5)
    high, low = int(np.argmax(gap)), int(np.argmin(gap))
    crossing = degrees[1000:-1000][np.flatnonzero(np.diff(np.sign(gap[1000:-1000])))]
    print(f"\nSchlick − exact, air → 1.5: {gap[high]:+.5f} at {degrees[high]:.2f}°, {gap[low]:+.5f} at {degrees[low]:.2f}°, "
          f"equal at {crossing}°; below 30° within {np.abs(gap[degrees <= 30]).max():.4f}")
    assert np.abs(gap).max() <= 0.036 and gap[high] > 0.035 and 84.5 < degrees[high] < 85.5
    assert -0.02 < gap[low] < -0.019 and 61.5 < degrees[low] < 63.0
    assert len(crossing) == 1 and 74.0 < crossing[0] < 75.0
    assert np.abs(gap[degrees <= 30]).max() < 0.0015


def test_exact_oracle_obeys_the_optics():
    n = 1.5
    theta_i = np.radians(np.linspace(0.5, 89.5, 500))
    theta_t = np.arcsin(np.sin(theta_i) / n)
    # Fresnel's own sine and tangent forms, another derivation than the cosine form in the oracle
    r_s, r_p = rf.amplitudes(np.cos(theta_i), 1.0, n)
    assert np.allclose(r_s, -np.sin(theta_i - theta_t) / np.sin(theta_i + theta_t), atol=1e-12)
    assert np.allclose(r_p, np.tan(theta_i - theta_t) / np.tan(theta_i + theta_t), atol=1e-12)
    # normal incidence ((n − 1)/(n + 1))² = 0.04, grazing 1, Brewster's angle atan(n): the p wave is not reflected
    assert rf.dielectric(1.0, 1.0, n) == pytest.approx(0.04, abs=1e-12)
    assert rf.dielectric(0.0, 1.0, n) == pytest.approx(1.0, abs=1e-12)
    assert rf.amplitudes(np.cos(np.arctan(n)), 1.0, n)[1] == pytest.approx(0.0, abs=1e-12)
    # energy: the transmitted power, from the transmission amplitudes, is what reflection leaves, both ways
    cos_inside = np.cos(np.radians(np.linspace(0.0, 41.0, 200)))
    for c, n1, n2 in ((np.cos(theta_i), 1.0, n), (cos_inside, n, 1.0)):
        assert np.allclose(rf.dielectric(c, n1, n2) + rf.transmittance(c, n1, n2), 1.0, atol=1e-12)
    # Stokes reciprocity: the same F going in at θi and coming out at θt
    assert np.allclose(rf.dielectric(np.cos(theta_i), 1.0, n), rf.dielectric(np.cos(theta_t), n, 1.0), atol=1e-12)
    # total internal reflection glass → air beyond asin(1/1.5) = 41.81°, and F → 1 continuously there
    critical = np.degrees(np.arcsin(1.0 / n))
    assert critical == pytest.approx(41.81, abs=0.005)
    beyond = np.cos(np.radians(np.linspace(critical + 1e-6, 90.0, 100)))
    assert np.all(rf.dielectric(beyond, n, 1.0) == 1.0) and np.all(rf.transmittance(beyond, n, 1.0) == 0.0)
    assert rf.dielectric(np.cos(np.radians(critical - 1e-4)), n, 1.0) > 0.95


# ------------------------------------------------------------------ bad values

@pytest.mark.parametrize("value", ["yes", "Exact", "fresnel", 1, 2.0, None, ("exact",), np.array([1.0])])
def test_bad_fresnel_values_refused(value):
    with pytest.raises(cs.InputError, match=r"fresnel must be True or False, 'schlick' or 'exact', got"):
        cs.Material(fresnel=value)


def test_fresnel_values_stored():
    assert cs.Material(fresnel=True).fresnel == "schlick"
    assert cs.Material(fresnel=np.True_).fresnel == "schlick"
    assert cs.Material(fresnel="exact").fresnel == "exact"
    assert cs.Material(fresnel=False).fresnel is False and cs.Material().fresnel is False
