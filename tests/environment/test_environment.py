"""Environment maps (techniques/environment) against numpy oracles.

Direction-encoding cube map (every texel stores its own unit direction): the colour a pixel reads back is
the lookup vector itself, compared with numpy reflect()/refract() at analytic surface normals."""

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro import math3d
from chiaroscuro.render import recipe_from_techniques
from chiaroscuro.techniques.environment import cubemap
from chiaroscuro.techniques.environment.cubemap import Environment

SIZE = 96
ENV_N = 64
TEXEL_DEG = 90.0 / ENV_N  # angular size of one environment texel at a face centre: 1.41°
F32 = cs.Recipe(color_format="rgba32float")


def _camera(eye=(0.0, 0.0, 4.0), target=(0, 0, 0)):
    return cs.Camera.look_at(eye, target, fov_y=40.0, near=0.5, far=50.0)


def _sphere_scene(material, env, subdivisions=5):
    scene = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    scene.environment = env
    scene.add(cs.Mesh.icosphere(subdivisions, 1.0), material=material)
    return scene


def _sphere_hits(camera):
    """Analytic ray-sphere (unit, origin) hits: mask, ray directions, normals."""
    o, d = camera.pixel_rays(SIZE, SIZE)
    b = np.sum(o * d, -1)
    disc = b * b - (np.sum(o * o, -1) - 1.0)
    hit = disc > 0
    t = -b - np.sqrt(np.maximum(disc, 0))
    n = o + t[..., None] * d
    return hit, d, n / np.linalg.norm(n, axis=-1, keepdims=True)


def _angles_deg(a, b):
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(a * b, -1), -1, 1)))


def _refract(d, n, eta):
    """numpy refract(I, N, eta) (GLSL/WGSL definition); zero vector on total internal reflection."""
    c = np.sum(d * n, -1, keepdims=True)
    k = 1.0 - eta * eta * (1.0 - c * c)
    t = eta * d - (eta * c + np.sqrt(np.maximum(k, 0))) * n
    return np.where(k < 0, 0.0, t), (k < 0)[..., 0]


def _reflect(d, n):
    return d - 2 * np.sum(d * n, -1, keepdims=True) * n


def _interior(frame, hit, d, n):
    """Pixels the mesh covers and the analytic sphere too, away from the silhouette (mesh ≠ sphere there)."""
    covered = frame.aov("object_id") >= 0
    return covered & hit & (-np.sum(d * n, -1) > 0.35)


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(SIZE, SIZE)


def test_face_convention_and_solid_angles():
    d = cubemap.face_directions(8)
    f, s, t = cubemap.direction_to_face(d)
    assert np.all(f == np.arange(6)[:, None, None])
    c = (np.arange(8) + 0.5) / 8 * 2 - 1
    assert np.allclose(s, c[None, None, :]) and np.allclose(t, c[None, :, None])
    total = cubemap.texel_solid_angles(32).sum()
    print(f"sum of texel solid angles at 32²: {total:.5f} (4π = {4 * np.pi:.5f})")
    assert abs(total - 4 * np.pi) < 2e-3 * 4 * np.pi


def test_skybox_reads_camera_rays(renderer):
    scene = cs.Scene(background=(0, 0, 0))
    scene.environment = Environment.direction_encoding(ENV_N)
    cam = _camera(target=(1.0, 0.5, 0.0))
    frame = renderer.render(scene, cam, F32)
    _, d = cam.pixel_rays(SIZE, SIZE)
    err = _angles_deg(frame.color[..., :3], d)
    print(f"skybox: max {err.max():.3f}°, median {np.median(err):.3f}° vs camera rays (one texel {TEXEL_DEG:.2f}°)")
    assert "skybox" in frame.passes
    assert err.max() < TEXEL_DEG


def test_mirror_sphere_reflect(renderer):
    cam = _camera()
    scene = _sphere_scene(cs.Material(diffuse=(0, 0, 0), reflectivity=1.0), Environment.direction_encoding(ENV_N))
    frame = renderer.render(scene, cam, F32)
    hit, d, n = _sphere_hits(cam)
    m = _interior(frame, hit, d, n)
    err = _angles_deg(frame.color[..., :3][m], _reflect(d, n)[m])
    print(f"mirror: {m.sum()} px, reflect() max {err.max():.3f}°, median {np.median(err):.3f}° (one texel {TEXEL_DEG:.2f}°)")
    assert m.sum() > 1500
    assert err.max() < TEXEL_DEG and np.median(err) < 0.3


def test_glass_sphere_refract(renderer):
    cam = _camera()
    scene = _sphere_scene(cs.Material(diffuse=(0, 0, 0), transmission=1.0, ior=1.5), Environment.direction_encoding(ENV_N))
    frame = renderer.render(scene, cam, F32)
    hit, d, n = _sphere_hits(cam)
    m = _interior(frame, hit, d, n)
    t, _ = _refract(d, n, 1 / 1.5)
    err = _angles_deg(frame.color[..., :3][m], t[m])
    print(f"refraction ior 1.5: max {err.max():.3f}°, median {np.median(err):.3f}°")
    assert err.max() < TEXEL_DEG and np.median(err) < 0.3


def test_total_internal_reflection_from_inside():
    """A two-sided plane seen from below is a glass→air surface (back face, η = ior): steep rays refract,
    rays beyond the critical angle asin(1/1.5) = 41.8° are mirrored (refract() = 0 → reflect())."""
    r = cs.Renderer(SIZE, SIZE)
    scene = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    scene.environment = Environment.direction_encoding(ENV_N)
    scene.add(cs.Mesh.plane((40, 40)), material=cs.Material(diffuse=(0, 0, 0), transmission=1.0, ior=1.5, two_sided=True))
    cam = cs.Camera.look_at((0.0, -1.0, 0.0), (0.0, 0.0, -1.4), fov_y=70.0, near=0.1, far=100.0)
    frame = r.render(scene, cam, F32)
    o, d = cam.pixel_rays(SIZE, SIZE)
    covered = (frame.aov("object_id") >= 0) & (d[..., 1] > 1e-3)
    n = np.broadcast_to(np.array([0.0, -1.0, 0.0]), d.shape)  # the normal turned towards the viewer
    t, tir = _refract(d, n, 1.5)
    expected = np.where(tir[..., None], _reflect(d, n), t)
    err = _angles_deg(frame.color[..., :3][covered], expected[covered])
    cos_i = np.abs(d[..., 1])
    near_critical = np.abs(np.degrees(np.arccos(cos_i)) - np.degrees(np.arcsin(1 / 1.5))) < 1.0
    ok = covered & ~near_critical
    err = _angles_deg(frame.color[..., :3][ok], expected[ok])
    print(f"inside glass: {tir[ok].sum()} TIR px, {(~tir[ok]).sum()} refracted px; max {err.max():.3f}°, median {np.median(err):.3f}°")
    assert tir[ok].sum() > 300 and (~tir[ok]).sum() > 300
    assert err.max() < TEXEL_DEG


def test_dispersion_three_iors(renderer):
    """Channel c of the direction encoding is component c of the direction refracted with ior c."""
    iors = (1.3, 1.5, 1.8)
    cam = _camera()
    scene = _sphere_scene(cs.Material(diffuse=(0, 0, 0), transmission=1.0, ior=iors), Environment.direction_encoding(ENV_N))
    frame = renderer.render(scene, cam, F32)
    hit, d, n = _sphere_hits(cam)
    m = _interior(frame, hit, d, n)
    dirs = [_refract(d, n, 1 / k)[0] for k in iors]
    got = frame.color[..., :3][m]
    worst = []
    for c in range(3):
        expected = dirs[c][m][:, c]
        worst.append(np.abs(got[:, c] - expected).max())
    spread = _angles_deg(dirs[0][m], dirs[2][m])
    print(f"dispersion {iors}: max |component error| per channel {np.round(worst, 4)}; r–b angle median {np.median(spread):.2f}°")
    assert max(worst) < np.radians(TEXEL_DEG)
    assert np.median(spread) > 5.0  # three genuinely different directions


def test_white_furnace(renderer):
    """L ≡ 1: a diffuse surface's radiance is albedo × (1/π)∫cos = albedo; the glossy lobe is normalised: ks."""
    albedo = np.array([0.6, 0.5, 0.4])
    cam = _camera()
    env = Environment.constant((1.0, 1.0, 1.0), 16)
    scene = _sphere_scene(cs.Material(diffuse=tuple(albedo), specular=(0.25, 0.25, 0.25), shininess=64,
                                      environment_lighting=1.0), env, 3)
    frame = renderer.render(scene, cam, F32)
    m = frame.aov("object_id") >= 0
    rel = np.abs(frame.color[..., :3][m] / (albedo + 0.25) - 1)
    p1 = env.prefiltered()[4]
    print(f"white furnace: max relative error {rel.max():.4f}; GPU-prefiltered P_1 of L=1: {p1.min():.5f}…{p1.max():.5f}")
    assert rel.max() < 0.01


def _sky_irradiance_quadrature(normals, steps=400):
    """(1/π)∫ max(0, ω_y) max(0, n·ω) dω on a θ, φ midpoint grid (independent of the cube)."""
    th = (np.arange(steps) + 0.5) / steps * np.pi
    ph = (np.arange(2 * steps) + 0.5) / (2 * steps) * 2 * np.pi
    T, P = np.meshgrid(th, ph, indexing="ij")
    w = np.sin(T) * (np.pi / steps) * (np.pi / steps)
    om = np.stack([np.sin(T) * np.cos(P), np.cos(T), np.sin(T) * np.sin(P)], -1).reshape(-1, 3)
    L = np.maximum(om[:, 1], 0) * w.reshape(-1)
    return np.array([np.sum(L * np.maximum(om @ nn, 0)) for nn in normals]) / np.pi


def test_irradiance_of_analytic_sky(renderer):
    env = Environment.from_function(lambda d: np.repeat(np.maximum(d[..., 1:2], 0.0), 3, -1), 32)
    p1 = env.prefiltered()[4]  # level 4: n = 1, the irradiance / π
    probe = cubemap.face_directions(p1.shape[1]).reshape(-1, 3)
    exact = _sky_irradiance_quadrature(probe)
    cpu_err = np.abs(p1.reshape(-1, 3)[:, 0] - exact).max()
    cam = _camera(eye=(0.0, 2.5, 3.0))
    frame = renderer.render(_sphere_scene(cs.Material(diffuse=(1, 1, 1), environment_lighting=1.0), env, 4), cam, F32)
    hit, d, n = _sphere_hits(cam)
    m = _interior(frame, hit, d, n)
    idx = np.flatnonzero(m)[::7]
    want = _sky_irradiance_quadrature(n.reshape(-1, 3)[idx], 200)
    got = frame.color[..., 0].reshape(-1)[idx]
    gpu_err = np.abs(got - want).max()
    print(f"sky L=max(0,y): prefiltered level 4 (read back) max abs error {cpu_err:.4f}, GPU render max abs error {gpu_err:.4f} "
          f"over {len(idx)} px (irradiance range 0…{exact.max():.3f})")
    assert cpu_err < 0.01 * exact.max()
    assert gpu_err < 0.02 * exact.max()


def test_glossy_lookup_on_gpu(renderer):
    """Specular-only, shininess 64 (an exact prefiltered level): colour = R·65/66 of the direction encoding."""
    cam = _camera()
    scene = _sphere_scene(cs.Material(diffuse=(0, 0, 0), specular=(1, 1, 1), shininess=64, environment_lighting=1.0),
                          Environment.direction_encoding(ENV_N))
    frame = renderer.render(scene, cam, F32)
    hit, d, n = _sphere_hits(cam)
    m = _interior(frame, hit, d, n)
    want = _reflect(d, n)[m] * 65 / 66
    err = np.linalg.norm(frame.color[..., :3][m] - want, axis=-1)
    print(f"glossy h=64 on the GPU: max |colour − R·65/66| {err.max():.4f}, median {np.median(err):.4f}")
    assert err.max() < 0.03


def test_shadows_still_multiply_direct_light(renderer):
    """An environment-variant frame shades a shadowed scene's direct light exactly like the plain forward pass."""
    from chiaroscuro.techniques.shadows import scenes  # noqa: F401

    def build(env):
        scene = cs.Scene(background=(0, 0, 0), ambient=(0.05, 0.05, 0.05))
        scene.environment = env
        scene.add(cs.Mesh.plane((8, 8)), material=cs.Material(diffuse=(0.8, 0.8, 0.8)))
        scene.add(cs.Mesh.box((1.5, 1.5, 1.5)), material=cs.Material(diffuse=(0.7, 0.3, 0.3)), transform=math3d.translate((0, 1.0, 0)))
        scene.add_light(cs.DirectionalLight(direction=(-0.5, -1.0, -0.3), intensity=1.0))
        return scene

    cam = _camera(eye=(0.0, 5.0, 5.0))
    for technique in ("map", "volumes"):
        recipe = F32.with_(shadows=technique)
        plain = renderer.render(build(None), cam, recipe).color[..., :3].copy()
        frame = renderer.render(build(Environment.constant((0.3, 0.3, 0.3), 4)), cam, recipe)
        drawn = frame.aov("object_id") >= 0
        diff = np.abs(frame.color[..., :3] - plain).max(-1)[drawn]
        shadowed = (frame.aov("visibility", light=0) < 0.5) & drawn
        off = np.mean(diff > 1e-3)
        print(f"shadows={technique}: {shadowed.sum()} shadowed px; |env − plain| on objects: max {diff.max():.2e}, "
              f"{100 * off:.2f} % of pixels above 1e-3 (shadow-map PCF edges: lookup pass vs inside shading)")
        assert shadowed.sum() > 200
        assert off < 0.005 and diff.max() < 0.05
        unlit = renderer.render(build(Environment.constant((0.3, 0.3, 0.3), 4)), cam, recipe.with_(shadows=None))
        assert np.abs(unlit.color[..., :3] - frame.color[..., :3])[shadowed].max() > 0.2  # the shadow is really there


def test_bad_inputs():
    with pytest.raises(cs.InputError, match="6×N×N×3"):
        Environment(np.zeros((5, 4, 4, 3)))
    with pytest.raises(cs.InputError, match="finite"):
        Environment(np.full((6, 4, 4, 3), np.nan))
    with pytest.raises(cs.InputError, match="format"):
        Environment(np.zeros((6, 4, 4, 3)), format="rgba8unorm")
    with pytest.raises(cs.InputError, match="callable"):
        Environment.from_function("sky")
    with pytest.raises(cs.InputError, match="2:1"):
        Environment.from_equirect(np.zeros((8, 8, 3), np.float32))
    with pytest.raises(cs.InputError, match="six images"):
        Environment.from_images([np.zeros((4, 4, 3), np.float32)] * 5)
    with pytest.raises(cs.InputError, match="face size"):
        Environment.direction_encoding(0)
    with pytest.raises(cs.InputError, match="reflectivity"):
        cs.Material(reflectivity=-0.5)
    with pytest.raises(cs.InputError, match="at most 1"):
        cs.Material(reflectivity=0.7, transmission=0.6)
    with pytest.raises(cs.InputError, match="ior"):
        cs.Material(ior=(1.5, 1.6))
    with pytest.raises(cs.InputError, match="ior"):
        cs.Material(ior=-1.0)
    with pytest.raises(cs.InputError, match="environment must be True or False"):
        cs.Recipe(environment="yes")
    with pytest.raises(cs.InputError, match="dynamic_environment"):
        cs.Material(dynamic_environment="yes")
    lonely = cs.Scene()
    lonely.add(cs.Mesh.icosphere(1), material=cs.Material(reflectivity=1.0, dynamic_environment=True))
    with pytest.raises(cs.InputError, match="needs scene.environment"):
        cs.Renderer(16, 16).render(lonely, _camera())
    scene = cs.Scene()
    scene.environment = "sky.hdr"
    with pytest.raises(cs.InputError, match="scene.environment"):
        cs.Renderer(16, 16).render(scene, _camera())


def test_builders_agree():
    """Equirect and six-image builders reproduce a procedural sky (nearest-texel lookups)."""
    fn = lambda d: np.stack([d[..., 0] * 0 + 0.5 + 0.5 * d[..., 1], np.abs(d[..., 0]), d[..., 2] * 0 + 0.2], -1)  # noqa: E731
    ref = Environment.from_function(fn, 16)
    six = Environment.from_images(list(ref.faces))
    assert np.array_equal(six.faces, ref.faces)
    h = 256
    v, u = (np.arange(h) + 0.5) / h, (np.arange(2 * h) + 0.5) / (2 * h)
    V, U = np.meshgrid(v, u, indexing="ij")
    th, ph = V * np.pi, U * 2 * np.pi
    dirs = np.stack([np.sin(th) * np.sin(ph), np.cos(th), -np.sin(th) * np.cos(ph)], -1)
    eq = Environment.from_equirect(fn(dirs).astype(np.float32), 16)
    err = np.abs(eq.faces - ref.faces).max()
    print(f"equirect -> cube vs procedural: max error {err:.4f}")
    assert err < 0.02


def test_no_environment_recipe_and_cache(renderer):
    """recipe environment=False: the flat background and plain Blinn-Phong; convolutions are cached on the Environment."""
    env = Environment.direction_encoding(16)
    scene = _sphere_scene(cs.Material(diffuse=(0.2, 0.4, 0.6), reflectivity=1.0), env, 2)
    scene.background = (0.25, 0.5, 0.75)
    frame = renderer.render(scene, _camera(), recipe_from_techniques(["blinn-phong", "no-environment"]))
    assert "skybox" not in frame.passes
    corner = frame.color[0, 0, :3]
    assert np.allclose(corner, (0.25, 0.5, 0.75), atol=2e-3)
    from chiaroscuro.techniques.environment.prefilter import prefiltered_cube

    assert prefiltered_cube(renderer.gpu, env) is prefiltered_cube(renderer.gpu, env)


def _ray_box(o, d, lo, hi):
    inv = 1.0 / np.where(d == 0, 1e-12, d)
    t0, t1 = (lo - o) * inv, (hi - o) * inv
    tn, tf = np.minimum(t0, t1).max(-1), np.maximum(t0, t1).min(-1)
    return (tf >= np.maximum(tn, 0))


def test_dynamic_cube_map(renderer):
    """A dynamic mirror sphere sees an emissive box beside it and the direction-encoding sky behind: the lookup
    along R is the box where a ray from the sphere's centre along R hits it (box shrunk 10 %), else R itself
    (box grown 10 %), the cube map's own definition."""
    scene = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    scene.environment = Environment.direction_encoding(ENV_N)
    scene.add(cs.Mesh.icosphere(5, 1.0), material=cs.Material(diffuse=(0, 0, 0), reflectivity=1.0, dynamic_environment=True))
    scene.add(cs.Mesh.box((1.5, 1.5, 1.5)), material=cs.Material(diffuse=(0, 0, 0), emissive=(5.0, 0.0, 0.0)),
              transform=math3d.translate((0.6, 1.7, 2.0)))
    cam = _camera()
    frame = renderer.render(scene, cam, F32)
    assert [p for p in frame.passes if p.startswith("dynamic cube")] == [f"dynamic cube {f}" for f in ("+x", "-x", "+y", "-y", "+z", "-z")]
    hit, d, n = _sphere_hits(cam)
    m = _interior(frame, hit, d, n) & (frame.aov("object_id") == 0)
    r = _reflect(d, n)
    centre = np.array([0.6, 1.7, 2.0])
    inner = _ray_box(np.zeros(3), r, centre - 0.675, centre + 0.675) & m
    outer = ~_ray_box(np.zeros(3), r, centre - 0.825, centre + 0.825) & m
    c = frame.color[..., :3]
    box_err = np.abs(c[inner] - (5.0, 0.0, 0.0)).max()
    sky_err = _angles_deg(c[outer], r[outer])
    print(f"dynamic cube: {inner.sum()} px see the box (max error {box_err:.4f}), {outer.sum()} px the sky "
          f"(max {sky_err.max():.3f}°, median {np.median(sky_err):.3f}°; cube texel {90 / 128:.2f}°)")
    assert inner.sum() > 100 and outer.sum() > 1000
    assert box_err < 0.02 and sky_err.max() < TEXEL_DEG
