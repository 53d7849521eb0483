"""GPU prefiltering of environment maps (techniques/environment/prefilter.py) against numpy oracles of its own.

P_n(r) = ∫ L(w) (n + 1)/(2π) max(r·w, 0)^n dw, computed here by a dense Gauss–Legendre (θ) × midpoint (φ)
product rule about r over the analytic sky function itself (not its cube map, not the prefilter's rule)."""

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.gpu.device import get_gpu
from chiaroscuro.techniques.environment import prefilter
from chiaroscuro.techniques.environment.cubemap import Environment, face_directions

EXPONENTS = (256.0, 64.0, 16.0, 4.0, 1.0, 0.0)
SUN = np.array([0.4, 0.5, -0.768]) / np.linalg.norm([0.4, 0.5, -0.768])


def sky(d):
    """A smooth sky (brighter above, darker below, a tint along x) with a soft sun (cos^64, peak 6)."""
    d = np.asarray(d, np.float64)
    x, y = d[..., 0:1], d[..., 1:2]
    base = (0.45 + 0.25 * np.tanh(4 * y)) * np.array([0.6, 0.8, 1.0]) + 0.1 * x * np.array([1.0, 0.9, 0.8])
    return base + np.array([6.0, 5.0, 3.5]) * np.maximum(d @ SUN, 0.0)[..., None] ** 64


def lobe_integral(fn, r, n, theta_nodes=96, phi_nodes=192):
    """(n + 1)/(2π) ∫ fn(w) max(r·w, 0)^n dw about the unit r; for large n θ stops where cos^n < 1e-12.
    On `sky` 96 × 192 nodes agree with 256 × 512 to 1e-12 for every n of the tests."""
    r = np.asarray(r, np.float64) / np.linalg.norm(r)
    helper = np.array([1.0, 0, 0]) if abs(r[0]) < 0.9 else np.array([0, 1.0, 0])
    a = np.cross(helper, r)
    a /= np.linalg.norm(a)
    b = np.cross(r, a)
    top = np.pi / 2 if n < 8 else min(np.pi / 2, np.arccos(np.exp(np.log(1e-12) / n)))
    x, w = np.polynomial.legendre.leggauss(theta_nodes)
    theta, dtheta = (x + 1) / 2 * top, w * top / 2
    phi = (np.arange(phi_nodes) + 0.5) / phi_nodes * 2 * np.pi
    T, P = np.meshgrid(theta, phi, indexing="ij")
    omega = (np.cos(T)[..., None] * r + (np.sin(T) * np.cos(P))[..., None] * a + (np.sin(T) * np.sin(P))[..., None] * b)
    weight = (n + 1) / (2 * np.pi) * np.cos(T) ** n * np.sin(T) * dtheta[:, None] * (2 * np.pi / phi_nodes)
    return np.einsum("ij,ijc->c", weight, fn(omega))


#: Where the levels are probed: the sun, a cube corner, an edge near the horizon, face centres, straight down.
PROBES = np.array([SUN, [1, 1, 1], [1, 0.02, 1], [0, 0, 1], [0.3, 0.05, 0.95], [0, -1, 0], [-0.7, 0.4, 0.2],
                   SUN + [0.05, -0.08, 0.0]], np.float64)


@pytest.fixture(scope="module")
def sky_environment():
    return Environment.from_function(lambda d: sky(d).astype(np.float32), 128, name="test sky")


@pytest.mark.parametrize("size", [32, 128, 256])
def test_levels_match_quadrature(sky_environment, size):
    """Every level, at texels nearest the probes, within 1 % of the lobe integral of the sky function."""
    levels = sky_environment.prefiltered(size=size)
    assert [lv.shape for lv in levels] == [(6, size >> k, size >> k, 3) for k in range(6)]
    worst = []
    for k, n in enumerate(EXPONENTS):
        dirs = face_directions(size >> k).reshape(-1, 3)
        errors = []
        for probe in PROBES:
            i = np.argmax(dirs @ (probe / np.linalg.norm(probe)))
            want = lobe_integral(sky, dirs[i], n)
            errors.append(np.abs(levels[k].reshape(-1, 3)[i] / want - 1).max())
        worst.append(max(errors))
    print(f"prefilter {size}² of a 128² sky: max relative error per n "
          + ", ".join(f"{n:g}: {100 * e:.2f} %" for n, e in zip(EXPONENTS, worst)))
    assert max(worst) <= 0.01


@pytest.mark.parametrize("source_size, fmt", [(16, "rgba16float"), (12, "rgba32float")])
def test_constant_stays_constant(source_size, fmt):
    """Every texel of every level, whatever the source's size (12: mips 12, 6, 3, 1) or format."""
    levels = Environment.constant((0.7, 0.5, 0.3), source_size, format=fmt).prefiltered(size=32)
    worst = max(np.abs(lv / np.array([0.7, 0.5, 0.3]) - 1).max() for lv in levels)
    print(f"constant {source_size}² {fmt} environment: max relative deviation over every texel of every level {worst:.2e}")
    assert worst < 1e-3  # rgba16float's rounding


def test_radiance_beyond_half_float_stays_finite():
    faces = np.full((6, 16, 16, 3), 0.5, np.float32)
    faces[4, 8, 8] = 1e6  # a sun brighter than rgba16float holds: clamped to 65504 on upload
    levels = Environment(faces, format="rgba32float").prefiltered(size=32)
    assert all(np.all(np.isfinite(lv)) for lv in levels)
    assert levels[5].max() > 0.5  # the clamped sun still shows in the widest lobe


@pytest.mark.parametrize("source_size", [128, 96])
def test_linear_environment_funk_hecke(source_size):
    """L(w) = w (the direction encoding: each channel linear in w) gives P_n(r) = (n + 1)/(n + 2) r; a 96²
    source has odd mip sizes (… 6, 3, 1)."""
    levels = Environment.direction_encoding(source_size).prefiltered(size=64)
    worst = []
    for k, n in enumerate(EXPONENTS):
        r = face_directions(64 >> k)
        worst.append(np.abs(levels[k] - r * (n + 1) / (n + 2)).max())
    print("linear environment: max |P_n − (n+1)/(n+2) r| per n " + ", ".join(f"{n:g}: {e:.4f}" for n, e in zip(EXPONENTS, worst)))
    assert max(worst) < 0.005


def test_narrow_lobe_of_a_sharp_sun_has_no_rings():
    """A sun sharper than the lobes: along a line of texels through it P_n has a single hump (no ring of the
    quadrature shows as a second maximum)."""
    sun = np.array([0.0, 0.0, 1.0])
    env = Environment.from_function(lambda d: 0.1 + 40.0 * np.maximum(d @ sun, 0)[..., None] ** 2000 * np.ones(3), 256)
    levels = env.prefiltered(size=128)
    for k in range(4):
        m = 128 >> k
        row = levels[k][4, m // 2, :, 0]  # face +Z, the row through the sun
        rising = np.diff(row[: m // 2])
        falling = np.diff(row[m // 2:])
        assert np.all(rising >= -1e-3 * row.max()) and np.all(falling <= 1e-3 * row.max()), (k, row)


@pytest.mark.parametrize("size", [16, 100, 4096, 128.0, "128", True, None])
def test_bad_prefilter_sizes(size):
    with pytest.raises(cs.InputError, match="prefilter_size must be a power of two from 32 to 2048"):
        Environment.constant((1, 1, 1), 4, prefilter_size=size)
    if size is not None:
        with pytest.raises(cs.InputError, match="prefilter_size"):
            Environment.constant((1, 1, 1), 4).prefiltered(size=size)


def test_cached_per_environment_device_and_size(monkeypatch):
    env = Environment.constant((0.2, 0.4, 0.6), 8, prefilter_size=32)
    builds = []
    real = prefilter.PrefilteredCube.__init__

    def counting(self, *args, **kwargs):
        builds.append(args[2] if len(args) > 2 else kwargs.get("size"))
        real(self, *args, **kwargs)

    monkeypatch.setattr(prefilter.PrefilteredCube, "__init__", counting)
    gpu = get_gpu()
    first = prefilter.prefiltered_cube(gpu, env)
    assert prefilter.prefiltered_cube(gpu, env) is first
    env.prefiltered()
    assert builds == [32]
    assert prefilter.prefiltered_cube(gpu, env, 64) is not first and builds == [32, 64]
    other = Environment.constant((0.2, 0.4, 0.6), 8, prefilter_size=32)
    prefilter.prefiltered_cube(gpu, other)
    assert builds == [32, 64, 32]
    scene = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    scene.environment = env
    scene.add(cs.Mesh.icosphere(1, 1.0), material=cs.Material(environment_lighting=1.0))
    renderer = cs.Renderer(16, 16)
    camera = cs.Camera.look_at((0, 0, 4), (0, 0, 0), fov_y=40.0, near=0.5, far=50.0)
    renderer.render(scene, camera)
    renderer.render(scene, camera)
    assert builds == [32, 64, 32]  # the renderer reuses the cube built above


def test_progress_bar_advances(capsys):
    env = Environment.constant((1, 1, 1), 8)
    env.prefiltered(size=32, progress=True)
    err = capsys.readouterr().err
    print(err.strip().splitlines()[-1] if err.strip() else "")
    assert "prefiltering constant (32²)" in err and "100%" in err
    env.prefiltered(size=64, progress=False)
    assert "prefiltering" not in capsys.readouterr().err


def _sphere_normals(camera, size):
    o, d = camera.pixel_rays(size, size)
    b = np.sum(o * d, -1)
    disc = b * b - (np.sum(o * o, -1) - 1.0)
    t = -b - np.sqrt(np.maximum(disc, 0))
    n = o + t[..., None] * d
    return disc > 0, d, n / np.linalg.norm(n, axis=-1, keepdims=True)


def test_blinn_phong_sphere_lit_by_the_sky(sky_environment):
    """Blinn-Phong, environment_lighting 1: colour = kd · P_1(N) + ks · P_16(R) (environment_radiance reads
    levels 4 and 2), against the quadrature at analytic sphere hits."""
    size = 96
    kd, ks = np.array([0.5, 0.4, 0.3]), np.array([0.4, 0.4, 0.4])
    scene = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    scene.environment = sky_environment
    scene.add(cs.Mesh.icosphere(5, 1.0), material=cs.Material(diffuse=tuple(kd), specular=tuple(ks), shininess=16,
                                                              environment_lighting=1.0))
    camera = cs.Camera.look_at((1.5, 1.0, 3.5), (0, 0, 0), fov_y=40.0, near=0.5, far=50.0)
    frame = cs.Renderer(size, size).render(scene, camera, cs.Recipe(color_format="rgba32float"))
    hit, d, n = _sphere_normals(camera, size)
    inside = hit & (frame.aov("object_id") >= 0) & (-np.sum(d * n, -1) > 0.35)
    idx = np.flatnonzero(inside)[::37]
    errors = []
    for i in idx:
        normal, ray = n.reshape(-1, 3)[i], d.reshape(-1, 3)[i]
        mirror = ray - 2 * np.dot(ray, normal) * normal
        want = kd * lobe_integral(sky, normal, 1.0) + ks * lobe_integral(sky, mirror, 16.0)
        errors.append(np.abs(frame.color[..., :3].reshape(-1, 3)[i] / want - 1).max())
    print(f"Blinn-Phong sphere under the sky: {len(idx)} px, max relative error {100 * max(errors):.2f} %, "
          f"median {100 * np.median(errors):.2f} %")
    assert len(idx) > 40 and max(errors) < 0.02


def test_bench_figure_reports_wall_and_cpu():
    figure = prefilter.bench_prefilter(32, repeats=1)
    print(figure["name"])
    assert "32²×6" in figure["name"] and "process CPU" in figure["name"] and figure["value"] > 0 and figure["unit"] == "s"
