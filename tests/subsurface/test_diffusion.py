"""Texture-space diffusion (techniques/subsurface/diffusion.py; TECHNIQUES.md §6c; issue 12).

Oracles, numpy (reference/subsurface.py's diffusion section, scipy.ndimage) against float32 maps read back:
- the blur chain vs scipy.ndimage.correlate1d with the same kernel (< 1e-5), separable ≡ the 2-D correlation with
  the outer-product kernel (< 1e-6), the sum of Gaussians vs numpy's incremental sum;
- a delta of irradiance spreads into the configured Gaussian: mass, mean and variance within 2 % (one Gaussian,
  and the skin profile's red channel, whose variance is Σ w_k v_k);
- energy: Σ texels before = after within 0.5 % on a patch with a guard band (it is exact to float rounding);
- a plane lit by a point light: the light map vs I·cos θ / d² at each texel's world point;
- a uniformly lit plane with diffusion shades exactly as albedo · E (diffusion of a constant is the constant);
- the frame-wide choice (-t diffusion) and the cache (redrawn only when the scene changes);
- bad input: no uvs, overlapping uvs, uvs outside [0, 1]², bad parameters, -t diffusion with nothing to take it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.ndimage import correlate, correlate1d

import chiaroscuro as cs
from chiaroscuro import math3d
from chiaroscuro.cli import main
from chiaroscuro.errors import InputError
from chiaroscuro.gpu import get_gpu
from chiaroscuro.reference import subsurface as ref
from chiaroscuro.techniques.subsurface import diffusion as tsd

N = 64


@pytest.fixture(scope="module")
def gpu():
    return get_gpu()


@pytest.fixture(params=["blended", "in the shader"])
def sum_path(request, monkeypatch, gpu):
    """The profile's sum both ways: blended into one target (devices with float32-blendable, this one) and added in
    the shader to the sum so far (the others)."""
    if request.param == "blended" and not tsd.blended_sum(gpu):
        pytest.skip("this device does not blend float32 targets")
    monkeypatch.setattr(tsd, "blended_sum", lambda gpu: request.param == "blended")
    return request.param


def _one(sigma_texels):
    """A single-pass profile: (σ world units, white weight) with one world unit per texel."""
    return ((float(sigma_texels), (1.0, 1.0, 1.0)),)


# -- the blur against scipy ------------------------------------------------------------------------------------
@pytest.mark.parametrize("sigma", [0.7, 1.2, 3.0, 7.5])
def test_blur_matches_correlate1d(gpu, sigma):
    """The full-resolution blur (coarse=False: σ 3 and 7.5 would otherwise go to coarser levels, tested below)."""
    rng = np.random.default_rng(1)
    image = rng.random((N, N, 3)).astype(np.float32)
    got = tsd.blur_texels(gpu, image, _one(sigma), coarse=False)[..., :3]
    k = ref.dense_kernel(sigma)
    want = correlate1d(correlate1d(image.astype(np.float64), k, axis=1, mode="nearest"), k, axis=0, mode="nearest")
    assert np.abs(got - want).max() < 1e-5


@pytest.mark.parametrize("sigma", [0.19, 0.3, 0.49])
def test_narrow_blur_leaves_out_only_negligible_taps(gpu, sigma):
    """Narrow Gaussians (d'Eon's first two at 1024² are 0.19 and 0.49 texels) stop at the first tap whose weight is
    below 2⁻²⁵ of the centre's: against all 9 taps (scipy), on texels spanning six decades, the result moves by
    less than 2⁻²³ of the largest texel beside float32 rounding."""
    rng = np.random.default_rng(6)
    image = (10.0 ** rng.uniform(-3, 3, (N, N, 3))).astype(np.float32)
    got = tsd.blur_texels(gpu, image, _one(sigma))[..., :3]
    k = ref.dense_kernel(sigma)
    want = correlate1d(correlate1d(image.astype(np.float64), k, axis=1, mode="nearest"), k, axis=0, mode="nearest")
    assert np.all(np.abs(got - want) <= 2e-6 * want + 2.0 ** -23 * image.max())


def test_separable_equals_2d(gpu):
    rng = np.random.default_rng(2)
    image = rng.random((N, N, 3)).astype(np.float32)
    got = tsd.blur_texels(gpu, image, _one(1.2))[..., :3]
    k = ref.dense_kernel(1.2)
    want = np.stack([correlate(image[..., c].astype(np.float64), np.outer(k, k), mode="nearest") for c in range(3)], -1)
    assert np.abs(got - want).max() < 1e-6


def test_sum_of_gaussians_matches_numpy(gpu, sum_path):
    rng = np.random.default_rng(3)
    image = rng.random((N, N, 3)).astype(np.float32)
    profile = ((1.0, (0.5, 0.2, 0.1)), (4.0, (0.3, 0.3, 0.0)), (9.0, (0.2, 0.5, 0.9)))
    passes = cs.TextureSpaceDiffusion(profile=profile, scale=1.0).passes()
    got = tsd.blur_texels(gpu, image, passes, coarse=False)[..., :3]  # the third (σ 3) would go to level 1
    want = ref.sum_of_gaussians(image, [s for s, _ in passes], [w for _, w in passes])
    assert np.abs(got - want).max() < 1e-5


@pytest.mark.parametrize("right", [1.0, 0.8])
def test_a_narrow_pair_is_blurred_directly_from_the_irradiance(gpu, sum_path, right):
    """The first two Gaussians (σ 0.3 and 0.7 texels: taps one texel apart everywhere) blurred as a pair, each
    directly from the map by its whole σ, the third (σ 1.5 whole) incrementally from the second: against scipy's
    correlate1d, w1·G(0.3)∗E + w2·G(0.7)∗E + w3·G(√(1.5² − 0.7²))∗G(0.7)∗E; `right`: the stretch of the right half
    (σ 0.375, 0.875 and 1.875 texels there)."""
    rng = np.random.default_rng(7)
    image = rng.random((N, N, 3)).astype(np.float32)
    profile = ((0.09, (0.5, 0.2, 0.1)), (0.49, (0.3, 0.3, 0.4)), (2.25, (0.2, 0.5, 0.5)))
    passes = cs.TextureSpaceDiffusion(profile=profile, scale=1.0).passes()
    stretch = np.ones((N, N, 2), np.float32)
    stretch[:, N // 2:] = right
    assert tsd.direct_pair(tsd.blur_plan(passes, 1.0), right)
    got = tsd.blur_texels(gpu, image, passes, stretch=stretch)[..., :3]
    for scale, cols in ((1.0, slice(0, N // 2 - 8)), (right, slice(N // 2 + 8, N))):
        e = image.astype(np.float64)
        second = ref.separable_blur(e, 0.7 / scale)
        want = (np.array(profile[0][1]) * ref.separable_blur(e, 0.3 / scale)[..., :3]
                + np.array(profile[1][1]) * second[..., :3]
                + np.array(profile[2][1]) * ref.separable_blur(second, math.sqrt(2.25 - 0.49) / scale)[..., :3])
        assert np.abs(got[:, cols] - want[:, cols]).max() < 1e-5


def test_a_pair_that_ends_its_level_adds_the_coarser_sum(gpu, sum_path):
    """A pair as level 0's only Gaussians, a third (σ 5) on level 1: the pair's pass along v adds level 1's sum.
    One Gaussian per channel: green and blue (the pair) against scipy's correlate1d away from the delta's reach of
    the red one, red (level 1) a delta spread to variance 25 within 2 %, every channel's mass kept."""
    profile = ((0.09, (0.0, 1.0, 0.0)), (0.49, (0.0, 0.0, 1.0)), (25.0, (1.0, 0.0, 0.0)))
    passes = cs.TextureSpaceDiffusion(profile=profile, scale=1.0).passes()
    plan = tsd.blur_plan(passes, 1.0)
    assert [lv for lv, *_ in plan] == [0, 0, 1] and tsd.direct_pair(plan, 1.0)
    got = tsd.blur_texels(gpu, _delta(), passes).astype(np.float64)
    e = _delta().astype(np.float64)
    for c, sigma in ((1, 0.3), (2, 0.7)):
        assert np.abs(got[..., c] - ref.separable_blur(e, sigma)[..., c]).max() < 1e-6
    for c in range(3):
        assert abs(ref.moments(got[..., c])[0] - 1.0) < 1e-4
    _, _, var = ref.moments(got[..., 0])
    assert abs(var[0] / 25 - 1) < 0.02 and abs(var[1] / 25 - 1) < 0.02


def test_no_pair_where_the_second_gaussian_needs_spaced_taps():
    """The pair needs taps one texel apart for both Gaussians in every texel: σ 1.4 whole (> 4/3 texels), or a
    narrowest texel that makes σ 0.9 world units 1.5 texels wide, or an unknown narrowest texel, is no pair."""
    plan = lambda second: tsd.blur_plan(cs.TextureSpaceDiffusion(profile=((0.09, (1, 1, 1)), (second, (1, 1, 1))),
                                                                 scale=1.0).passes(), 1.0)
    assert tsd.direct_pair(plan(1.7), 1.0)
    assert not tsd.direct_pair(plan(1.96), 1.0)
    assert not tsd.direct_pair(plan(0.81), 0.6)
    assert not tsd.direct_pair(plan(0.81), 0.0)


# -- a delta spreads into the profile ---------------------------------------------------------------------------
def _delta(n=128):
    image = np.zeros((n, n, 3), np.float32)
    image[n // 2, n // 2] = 1.0
    return image


def _levels(passes, per_texel=1.0):
    return [level for level, *_ in tsd.blur_plan(passes, per_texel)]


@pytest.mark.parametrize("variance, level, coarse", [(9.0, 0, False), (9.0, 1, True), (36.0, 2, True), (56.25, 2, True)])
@pytest.mark.parametrize("at", [(64, 64), (65, 63), (66, 67), (63, 61)])
def test_delta_spreads_into_the_configured_gaussian(gpu, variance, level, coarse, at):
    """σ 3 texels at full resolution (taps 3 texels apart) and on level 1, σ 6 and 7.5 on level 2; the delta on
    every texel phase of the 4× level (a 2×2 box downsampling would move a delta on an even texel by ½ texel)."""
    passes = cs.TextureSpaceDiffusion(profile=((variance, (1, 1, 1)),), scale=1.0).passes()
    assert _levels(passes) == [level] or not coarse
    image = np.zeros((128, 128, 3), np.float32)
    image[at] = 1.0
    got = tsd.blur_texels(gpu, image, passes, coarse=coarse)
    mass, mean, var = ref.moments(got[..., 0].astype(np.float64))
    assert abs(mass - 1.0) < 0.02
    assert max(abs(mean[0] - at[1]), abs(mean[1] - at[0])) < 0.02 * math.sqrt(variance)
    assert abs(var[0] / variance - 1) < 0.02 and abs(var[1] / variance - 1) < 0.02


@pytest.mark.parametrize("scale, levels", [(2.2, [0, 0, 0, 0, 1, 1]), (3.0, [0, 0, 0, 0, 1, 2])])
def test_delta_spreads_into_the_skin_profile_red_channel(gpu, sum_path, scale, levels):
    """scale: texels per mm (2.2: the widest Gaussian σ = 6 texels); the wide Gaussians on coarser levels."""
    choice = cs.TextureSpaceDiffusion(profile="skin", scale=scale)
    assert _levels(choice.passes()) == levels
    got = tsd.blur_texels(gpu, _delta(), choice.passes())
    want = ref.profile_variance(tsd.SKIN_PROFILE)[0] * scale ** 2
    mass, _, var = ref.moments(got[..., 0].astype(np.float64))
    assert abs(mass - 1.0) < 0.02  # d'Eon's red weights sum to 1
    assert abs(var[0] / want - 1) < 0.02 and abs(var[1] / want - 1) < 0.02


@pytest.mark.parametrize("wide, levels", [(25.0, [0, 1]), (64.0, [0, 2])])
def test_blur_conserves_energy_on_a_guarded_patch(gpu, sum_path, wide, levels):
    rng = np.random.default_rng(4)
    image = np.zeros((128, 128, 3), np.float32)
    image[32:96, 32:96] = rng.random((64, 64, 3))  # a 32-texel guard band: more than the widest kernel's reach
    choice = cs.TextureSpaceDiffusion(profile=((4.0, (0.5, 0.5, 0.5)), (wide, (0.5, 0.5, 0.5))), scale=1.0)
    assert _levels(choice.passes()) == levels
    got = tsd.blur_texels(gpu, image, choice.passes())[..., :3]
    before, after = image.sum(axis=(0, 1)).astype(np.float64), got.sum(axis=(0, 1))
    assert np.all(np.abs(after / before - 1) < 1e-4)  # TECHNIQUES.md §6c (the issue asks 0.5 %)


def test_coarse_levels_follow_the_stretch_map(gpu):
    """The stretch map downsampled with the chain: σ 3 world units on level 1 is 3 texels wide where a texel is 1
    world unit and 6 where it is ½ (columns 64 on), each delta's variance within 2 %."""
    n = 128
    stretch = np.ones((n, n, 2), np.float32)
    stretch[:, n // 2:] = 0.5
    image = np.zeros((n, n, 3), np.float32)
    image[64, 32] = image[64, 96] = 1.0
    assert _levels(_one(3.0)) == [1]
    got = tsd.blur_texels(gpu, image, _one(3.0), stretch=stretch)[..., 0].astype(np.float64)
    for cols, texels, x in ((slice(0, 64), 3.0, 32), (slice(64, 128), 6.0, 32)):
        mass, mean, var = ref.moments(got[:, cols])
        assert abs(mass - 1.0) < 0.02 and abs(mean[0] - x) < 0.02 * texels and abs(mean[1] - 64) < 0.02 * texels
        assert abs(var[0] / texels ** 2 - 1) < 0.02 and abs(var[1] / texels ** 2 - 1) < 0.02


def test_coarse_levels_keep_a_chart_border_bright(gpu, sum_path):
    """A constant disk (covered, a = 1) in an empty map: blurred on levels 0–2 it stays the constant up to its
    border (the downsampling and upsampling normalise over covered texels), and the texels outside stay 0."""
    n = 128
    y, x = np.mgrid[:n, :n]
    disk = (x - 61.5) ** 2 + (y - 66.5) ** 2 < 40 ** 2
    image = np.zeros((n, n, 4), np.float32)
    image[disk] = (0.25, 0.5, 1.0, 1.0)
    choice = cs.TextureSpaceDiffusion(profile="skin", scale=3.0)
    assert max(_levels(choice.passes())) == 2
    got = tsd.blur_texels(gpu, image, choice.passes())[..., :3]
    assert np.abs(got[disk] / np.array([0.25, 0.5, 1.0]) - 1).max() < 1e-5
    assert np.all(got[~disk] == 0.0)


def test_the_blur_plan_moves_only_wide_gaussians():
    """d'Eon's profile on the head at 1024² (0.0042 world units per texel, 1 cm per profile unit... 0.01): σ 0.19,
    0.52, 1.03 and 1.79 texels stay at full resolution, 3.4 goes to level 1 and 6.5 to level 2, each the first on
    its level: blurred from the irradiance downsampled there by its whole σ, less the resampling's variance
    (2 · tent_variance in that level's texels²); a Gaussian whose whole variance in the widest texel is smaller
    than the resampling would add stays on the level before."""
    choice = cs.TextureSpaceDiffusion(profile="skin", scale=0.01)
    assert _levels(choice.passes(), 0.0042) == [0, 0, 0, 0, 1, 2]
    plan = tsd.blur_plan(choice.passes(), 0.0042)
    assert [p[3] for p in plan] == [0.0, 0.0, 0.0, 0.0, 2 * 0.75 / 4, 2 * 3.75 / 16]
    assert [p[1] for p in plan[4:]] == pytest.approx([math.sqrt(v) * 0.01 for v, _ in tsd.SKIN_PROFILE[4:]], rel=1e-12)
    close = ((8.0, (0.5,) * 3), (9.0, (0.5,) * 3))  # σ 2.83 then 3: the second's whole variance 9 ≥ 1.5 texels²
    assert _levels(cs.TextureSpaceDiffusion(profile=close, scale=1.0).passes()) == [0, 1]
    # texels up to 2.5× the mean: σ 3 is 1.2 texels there, 1.44 texels² < 1.5 / 1.02
    assert [lv for lv, *_ in tsd.blur_plan(cs.TextureSpaceDiffusion(profile=close, scale=1.0).passes(), 1.0,
                                           widest=2.5)] == [0, 0]
    assert _levels(cs.TextureSpaceDiffusion(profile="skin", scale=3.0).passes(), 1.0) == [0, 0, 0, 0, 1, 2]


def test_stretch_map_scales_the_blur_per_texel(gpu):
    """Left half 1 world unit per texel, right half 0.5: a σ of 1.2 world units is 1.2 and 2.4 texels wide."""
    rng = np.random.default_rng(5)
    image = rng.random((N, N, 3)).astype(np.float32)
    stretch = np.ones((N, N, 2), np.float32)
    stretch[:, N // 2:] = 0.5
    got = tsd.blur_texels(gpu, image, _one(1.2), stretch=stretch)[..., :3]
    for sigma, cols in ((1.2, slice(8, 24)), (2.4, slice(40, 56))):
        k = ref.dense_kernel(sigma)
        # Along u each texel uses its own σ; along v the same σ holds down the whole column.
        want = correlate1d(correlate1d(image.astype(np.float64), k, axis=1, mode="nearest"), k, axis=0, mode="nearest")
        assert np.abs(got[:, cols] - want[:, cols]).max() < 1e-5


# -- the light map of a scene -----------------------------------------------------------------------------------
def _plane_scene(light, choice, size=(2.0, 2.0), albedo=(0.8, 0.6, 0.4), specular=(0.0, 0.0, 0.0)):
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.0, 0.0, 0.0))
    scene.add(cs.Mesh.plane(size, (4, 4), name="patch"),
              material=cs.Material(diffuse=albedo, specular=specular, subsurface=choice))
    scene.add_light(light)
    return scene


def _camera():
    return cs.Camera.look_at((0.0, 3.0, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0), fov_y=30.0, near=0.1, far=20.0)


def test_lit_plane_light_map_is_the_analytic_irradiance():
    light = cs.PointLight(position=(0.4, 0.8, -0.3), color=(1.0, 1.0, 1.0), intensity=2.0, attenuation=(1.0, 0.0, 1.0))
    choice = cs.TextureSpaceDiffusion(size=N, profile=((1e-6, (1, 1, 1)),), gutter=0)
    frame = cs.Renderer(32, 32).render(_plane_scene(light, choice), _camera(), cs.Recipe(color_format="rgba32float"))
    got = frame.aov("diffusion_irradiance0")
    # Texel (row t, column j) holds uv ((j + ½)/N, 1 − (t + ½)/N); Mesh.plane puts uv at x = (u − ½)·2, z = (½ − v)·2.
    j, t = np.meshgrid(np.arange(N) + 0.5, np.arange(N) + 0.5)
    u, v = j / N, 1.0 - t / N
    points = np.stack([(u - 0.5) * 2.0, np.zeros_like(u), (0.5 - v) * 2.0], -1).reshape(-1, 3)
    normals = np.tile((0.0, 1.0, 0.0), (len(points), 1))
    want = ref.point_irradiance(points, normals, light.position, 2.0, (1.0, 0.0, 1.0)).reshape(N, N)
    assert np.all(got[..., 3] == 1.0)  # every texel inside the chart
    assert np.abs(got[..., 0] - want).max() < 1e-4 * want.max()


def test_uniformly_lit_plane_shades_as_albedo_times_irradiance():
    """Diffusion of a constant is the constant: every pixel = albedo · I · cos θ (no specular, no ambient)."""
    cos_theta = 0.6
    light = cs.DirectionalLight(direction=(-0.8, -cos_theta, 0.0), color=(1.0, 1.0, 1.0), intensity=1.5)
    choice = cs.TextureSpaceDiffusion(size=128, profile="skin", scale=0.05)
    frame = cs.Renderer(48, 48).render(_plane_scene(light, choice, size=(4.0, 4.0)), _camera(),
                                       cs.Recipe(color_format="rgba32float"))
    want = np.array([0.8, 0.6, 0.4]) * 1.5 * cos_theta
    inside = frame.aov("object_id") == 0
    assert inside.mean() > 0.9
    assert np.abs(frame.color[..., :3][inside] - want).max() < 2e-4


def test_diffusion_spreads_a_spot_of_light_but_keeps_its_energy():
    """A narrow spot on the plane: diffusion lowers its peak, raises its surroundings, and (a guard band of
    unlit plane around it) keeps the light map's total irradiance."""
    light = cs.SpotLight(position=(0.0, 1.0, 0.0), direction=(0.0, -1.0, 0.0), color=(1, 1, 1), intensity=1.0,
                         inner_angle=4.0, outer_angle=8.0)
    choice = cs.TextureSpaceDiffusion(size=N, profile=((0.0025, (1, 1, 1)),), scale=1.0, gutter=0)
    frame = cs.Renderer(32, 32).render(_plane_scene(light, choice), _camera(), cs.Recipe(color_format="rgba32float"))
    raw, diffused = frame.aov("diffusion_irradiance0")[..., 0], frame.aov("diffusion_light_map0")[..., 0]
    assert diffused.max() < 0.9 * raw.max()
    assert abs(diffused.sum() / raw.sum() - 1) < 0.005


def test_frame_wide_diffusion_and_the_cache():
    light = cs.DirectionalLight(direction=(0.0, -1.0, 0.0), color=(1, 1, 1), intensity=1.0)
    scene = _plane_scene(light, None)
    renderer = cs.Renderer(32, 32)
    recipe = cs.Recipe(cs.TextureSpaceDiffusion(size=32), color_format="rgba32float")
    first = renderer.render(scene, _camera(), recipe)
    assert "diffusion light map 0" in first.passes
    again = renderer.render(scene, _camera(), recipe)
    assert not any(p.startswith("diffusion") for p in again.passes)  # nothing changed: the light map is kept
    scene.ambient = scene.ambient  # a new scene version
    assert "diffusion light map 0" in renderer.render(scene, _camera(), recipe).passes
    uncached = cs.Recipe(cs.TextureSpaceDiffusion(size=32, cache=False), color_format="rgba32float")
    for _ in range(2):
        assert "diffusion light map 0" in renderer.render(scene, _camera(), uncached).passes
    assert np.abs(first.color[..., :3] - np.array([0.8, 0.6, 0.4])).max() < 2e-4


# -- bad input ----------------------------------------------------------------------------------------------------
def _triangles(uvs):
    vertices = [(0, 0, 0), (1, 0, 0), (0, 0, -1), (1, 0, -1), (2, 0, 0), (2, 0, -1)]
    faces = [(0, 1, 2), (1, 3, 2), (1, 4, 3), (4, 5, 3)]
    return cs.Mesh(vertices, faces, uvs=uvs, name="strip")


def test_mesh_without_uvs_is_refused():
    bare = cs.Mesh([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2)], name="bare")
    with pytest.raises(InputError, match="no texture coordinates"):
        cs.Scene().add(bare, material=cs.Material(subsurface=cs.TextureSpaceDiffusion()))


def test_overlapping_uvs_are_refused():
    # The second quad's uvs land on the first's.
    uvs = [(0, 0), (0.5, 0), (0, 0.5), (0.5, 0.5), (0.0, 0.0), (0.0, 0.5)]
    with pytest.raises(InputError, match="overlapping uvs"):
        cs.Scene().add(_triangles(uvs), material=cs.Material(subsurface=cs.TextureSpaceDiffusion()))


def test_uvs_outside_the_unit_square_are_refused():
    with pytest.raises(InputError, match="outside the unit square"):
        cs.Scene().add(_triangles([(0, 0), (1, 0), (0, 1), (1, 1), (2, 0), (2, 1)]),
                       material=cs.Material(subsurface=cs.TextureSpaceDiffusion()))


def test_a_seamless_layout_is_accepted():
    uvs = [(0, 0), (0.5, 0), (0, 0.5), (0.5, 0.5), (1.0, 0.0), (1.0, 0.5)]
    assert tsd.uv_layout_problem(_triangles(uvs)) is None
    for mesh in (cs.Mesh.plane((1, 1), (8, 8)), cs.Mesh.uv_sphere(1.0)):
        assert tsd.uv_layout_problem(mesh) is None


@pytest.mark.parametrize("changes, word", [
    ({"size": 8}, "size"), ({"size": 64.5}, "size"), ({"size": True}, "size"),
    ({"profile": "bone"}, "profile"), ({"profile": ((-1.0, (1, 1, 1)),)}, "profile"),
    ({"profile": ((1.0, (1, 1)),)}, "profile"), ({"profile": ((1.0, (0, 0, 0)),)}, "profile"),
    ({"profile": [(1.0, (1, 1, 1))] * 9}, "profile"), ({"profile": 3}, "profile"),
    ({"scale": 0}, "scale"), ({"scale": float("nan")}, "scale"), ({"scale": "1"}, "scale"),
    ({"stretch": "yes"}, "stretch"), ({"gutter": -1}, "gutter"), ({"gutter": 65}, "gutter"), ({"cache": 2}, "cache"),
])
def test_bad_parameters_are_one_sentence(changes, word):
    with pytest.raises(InputError, match=f"TextureSpaceDiffusion.{word}") as e:
        cs.TextureSpaceDiffusion(**changes)
    assert str(e.value).count(". ") == 0 and "\n" not in str(e.value)


def test_cli_diffusion_on_a_mesh_without_uvs_exits_2(tmp_path, capsys):
    path = tmp_path / "bare.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    out = tmp_path / "out.png"
    assert main(["render", str(path), "-t", "diffusion", "--size", "16x16", "-o", str(out)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("chiaroscuro: ") and "texture-space diffusion" in lines[0]
    assert "Traceback" not in captured.err and not out.exists()


def test_gutter_dilates_the_chart_by_its_texels():
    """A chart covering the middle half of the map, uniformly lit: the texels within `gutter` texels (Euclidean)
    of it take its value (coverage 1), the texels beyond stay empty."""
    plane = cs.Mesh.plane((2.0, 2.0), (2, 2)).render
    mesh = cs.Mesh(plane.positions, plane.indices, plane.normals, plane.uvs * 0.5 + 0.25, name="inset")
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.0, 0.0, 0.0))
    scene.add(mesh, material=cs.Material(diffuse=(1, 1, 1), subsurface=cs.TextureSpaceDiffusion(
        size=N, profile=((1e-6, (1, 1, 1)),), gutter=3)))
    scene.add_light(cs.DirectionalLight(direction=(0.0, -1.0, 0.0), color=(1, 1, 1), intensity=1.0))
    got = cs.Renderer(16, 16).render(scene, _camera(), cs.Recipe(color_format="rgba32float")).aov("diffusion_irradiance0")
    # Distance of each texel centre from the chart's texels (rows and columns N/4 … 3N/4 − 1), in texels.
    lo, hi = N // 4, 3 * N // 4 - 1
    index = np.arange(N)
    gap = np.maximum(0, np.maximum(lo - index, index - hi))
    distance = np.hypot(gap[:, None], gap[None, :])
    inside = distance <= 3.0
    assert inside.sum() > (N // 2) ** 2 + 4 * (N // 2) * 2  # the chart and at least two rings
    assert np.all(got[inside, 3] == 1.0) and np.abs(got[inside, 0] - 1.0).max() < 1e-6
    assert np.all(got[~inside, 3] == 0.0) and np.all(got[~inside, 0] == 0.0)


def test_shadow_maps_shadow_the_light_map():
    """A unit box 1 above the plane, the sun straight down, shadow maps: the light map is dark under the box's
    footprint (|x|, |z| < ½, written out here) and lit elsewhere; the screen-space shadows do not reach it."""
    light = cs.DirectionalLight(direction=(0.0, -1.0, 0.0), color=(1, 1, 1), intensity=1.0)
    scene = _plane_scene(light, cs.TextureSpaceDiffusion(size=N, profile=((1e-6, (1, 1, 1)),), gutter=0))
    scene.add(cs.Mesh.box((1.0, 1.0, 1.0), name="caster"), material=cs.Material(diffuse=(1, 1, 1)),
              transform=cs.math3d.translate((0.0, 1.5, 0.0)))
    got = cs.Renderer(32, 32).render(scene, _camera(), cs.Recipe(shadows="map", color_format="rgba32float")) \
        .aov("diffusion_irradiance0")[..., 0]
    j, t = np.meshgrid(np.arange(N) + 0.5, np.arange(N) + 0.5)
    x, z = (j / N - 0.5) * 2.0, (0.5 - (1.0 - t / N)) * 2.0
    margin = 3 * 2.0 / N  # PCF and the map's texels blur the shadow's edge
    shadowed = (np.abs(x) < 0.5 - margin) & (np.abs(z) < 0.5 - margin)
    lit = (np.abs(x) > 0.5 + margin) | (np.abs(z) > 0.5 + margin)
    assert shadowed.sum() > 100 and got[shadowed].max() < 0.02
    assert np.abs(got[lit] - 1.0).max() < 1e-4


# -- the card check -----------------------------------------------------------------------------------------------
def _sphere_scene(intensity):
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.0, 0.0, 0.0))
    scene.add(cs.Mesh.uv_sphere(1.0, name="ball"), material=cs.Material(
        diffuse=(0.8, 0.5, 0.4), subsurface=cs.TextureSpaceDiffusion(size=128, scale=0.05)))
    scene.add_light(cs.PointLight(position=(2.0, 2.0, 3.0), color=(1.0, 0.9, 0.8), intensity=intensity))
    return scene


def test_card_check_passes_the_light_map_and_fails_another_lights():
    from chiaroscuro.reference import checks

    scene = _sphere_scene(6.0)
    camera = cs.Camera.look_at((0.0, 0.0, 4.0), (0.0, 0.0, 0.0), fov_y=40.0)
    frame = cs.Renderer(48, 48).render(scene, camera)
    good = checks.DIFFUSION.measure(frame, scene)
    assert good.ok and good.figure == "100.00 %"
    assert not checks.DIFFUSION.measure(frame, _sphere_scene(6.3)).ok  # the oracle sees 5 % more light


def test_light_map_debug_view_is_the_frame_size():
    scene = _sphere_scene(6.0)
    camera = cs.Camera.look_at((0.0, 0.0, 4.0), (0.0, 0.0, 0.0), fov_y=40.0)
    frame = cs.Renderer(40, 30).render(scene, camera)
    view = tsd.PART["debug_views"]["diffusion-light-map"](frame)
    assert view.shape == (30, 40, 3) and 0.0 <= view.min() and view.max() <= 1.0
    plain = cs.Renderer(40, 30).render(_plane_scene(cs.DirectionalLight(), None), _camera())
    with pytest.raises(InputError, match="no texture-space diffusion light map"):
        tsd.PART["debug_views"]["diffusion-light-map"](plain)


def test_light_map_follows_a_shadow_map_redrawn_for_a_new_bias():
    """Review finding: a shadow map redrawn for a new slope bias keeps its texture, so the light map's key (scene,
    choice, fills) did not change and the diffused light kept the old shadow (0.05 off a fresh renderer)."""
    from chiaroscuro import math3d

    def scene():
        s = cs.Scene(background=(0, 0, 0), ambient=(0.0, 0.0, 0.0))
        s.add(cs.Mesh.uv_sphere(1.0, 32, 16), material=cs.Material(diffuse=(0.8, 0.6, 0.5), specular=(0, 0, 0)))
        s.add(cs.Mesh.box((0.5, 3, 0.5)), material=cs.Material(diffuse=(0.3, 0.3, 0.3)), transform=math3d.translate((1.6, 0, 0.8)))
        s.add_light(cs.DirectionalLight(direction=(-1, 0, -0.5), intensity=1.0))
        s.camera = cs.Camera.look_at(eye=(3, 0.5, 3), target=(0, 0, 0), fov_y=45, near=0.1, far=30)
        return s

    tsd = cs.TextureSpaceDiffusion(size=128, scale=0.05, gutter=4)
    base = dict(color_format="rgba32float", shadows="map", shadow_map_size=64)
    r, s = cs.Renderer(64, 64), scene()
    r.render(s, s.camera, cs.Recipe(tsd, **base))
    got = r.render(s, s.camera, cs.Recipe(tsd, **base, shadow_slope_bias=8.0)).color[..., :3]
    fresh = scene()
    want = cs.Renderer(64, 64).render(fresh, fresh.camera, cs.Recipe(tsd, **base, shadow_slope_bias=8.0)).color[..., :3]
    assert float(np.abs(got - want).max()) < 1e-5


def test_a_removed_objects_light_map_is_freed():
    """Review finding: light maps were kept per object id for ever (9 size² rgba32float textures each, 144 MiB
    at 1024²): six add/remove cycles held six maps of dead objects."""
    import gc

    from chiaroscuro.techniques.subsurface import diffusion as tsd

    s = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
    s.add_light(cs.DirectionalLight(direction=(0, 0, 1), intensity=1.0))
    cam = cs.Camera.look_at(eye=(0, 0, 4), target=(0, 0, 0), fov_y=45, near=0.1, far=30)
    r = cs.Renderer(32, 32)
    mesh = cs.Mesh.uv_sphere(1.0, 16, 8)
    for _ in range(3):
        o = s.add(mesh, material=cs.Material(subsurface=cs.TextureSpaceDiffusion(size=64)))
        r.render(s, cam, cs.Recipe())
        s.remove(o)
        del o
        gc.collect()
        r.render(s, cam, cs.Recipe())
    held = [m for d in tsd._STATE.values() for m in d.values() if m.owner() is None]
    assert held == []


@pytest.mark.parametrize("fields", [dict(scale=1e40), dict(profile=[(1e300, (1.0, 1.0, 1.0))])])
def test_a_blur_too_wide_for_float32_is_refused(fields):
    """Review finding: scale=1e40 passed the checks (positive, finite in float64) and drew an all-NaN light map."""
    with pytest.raises(cs.InputError, match="widest Gaussian"):
        cs.TextureSpaceDiffusion(**fields)


def test_card_check_fails_a_blur_that_loses_light():
    """Review finding: the card check measured only the undiffused irradiance, so a blur chain that lost half the
    light (here a profile whose weights sum to ½) passed it."""
    from chiaroscuro.reference import checks

    scene = _sphere_scene(6.0)
    half = cs.TextureSpaceDiffusion(size=128, scale=0.05, profile=[(1.0, (0.5, 0.5, 0.5))])
    scene.objects[0].material = cs.Material(diffuse=(0.8, 0.5, 0.4), subsurface=half)
    camera = cs.Camera.look_at((0.0, 0.0, 4.0), (0.0, 0.0, 0.0), fov_y=40.0)
    frame = cs.Renderer(48, 48).render(scene, camera)
    assert not checks.DIFFUSION.measure(frame, scene).ok


def test_texel_rectangles_cover_exactly_the_mask():
    """The gutter and blur passes draw only these rectangles: their union must be the mask, each texel once."""
    rng = np.random.default_rng(7)
    for shape, fill in (((40, 50), 0.5), ((64, 64), 0.97), ((33, 17), 0.05), ((8, 8), 0.0)):
        mask = rng.random(shape) < fill
        painted = np.zeros(shape, np.int64)
        for x0, y0, x1, y1 in tsd.texel_rectangles(mask):
            painted[y0:y1, x0:x1] += 1
        assert np.array_equal(painted, mask.astype(np.int64))
    # A plane's one chart and its gutter: a handful of rectangles, not one per row.
    plane = cs.Mesh.plane((2.0, 2.0), (2, 2)).render
    inset = cs.Mesh(plane.positions, plane.indices, plane.normals, plane.uvs * 0.5 + 0.25, name="inset")
    gutter, blurred = tsd.map_regions(inset, 64, 3)
    assert len(blurred) <= 2 * 6 + 1 and len(gutter) <= 4 * 6 + 2


def test_a_light_map_reused_for_a_new_gutter_matches_a_fresh_one():
    """The blurs write only the charts and their gutter, the rest of each map kept at 0: a light map drawn with a
    wide gutter, then a narrow one, must not keep the wide gutter's texels (they would read as covered)."""
    plane = cs.Mesh.plane((2.0, 2.0), (2, 2)).render
    inset = cs.Mesh(plane.positions, plane.indices, plane.normals, plane.uvs * 0.5 + 0.25, name="inset")

    def material(gutter):  # σ 1.5 world units = 24 texels: the taps reach well past either gutter
        return cs.Material(diffuse=(1, 1, 1), subsurface=cs.TextureSpaceDiffusion(
            size=N, profile=((2.25, (1, 1, 1)),), scale=1.0, gutter=gutter))

    def scene(gutter):
        s = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.0, 0.0, 0.0))
        s.add(inset, material=material(gutter))
        s.add_light(cs.SpotLight(position=(0.3, 1.0, 0.0), direction=(0.0, -1.0, 0.0), color=(1, 1, 1), intensity=1.0,
                                 inner_angle=20.0, outer_angle=40.0))
        return s

    recipe = cs.Recipe(color_format="rgba32float")
    renderer, s = cs.Renderer(32, 32), scene(12)
    renderer.render(s, _camera(), recipe)
    s.objects[0].material = material(1)
    got = renderer.render(s, _camera(), recipe)
    want = cs.Renderer(32, 32).render(scene(1), _camera(), recipe)
    assert np.array_equal(got.aov("diffusion_light_map0"), want.aov("diffusion_light_map0"))
    assert np.array_equal(got.color, want.color)


@pytest.mark.parametrize("change", ["light moved", "object scaled", "profile widened"])
def test_a_kept_stretch_map_matches_a_fresh_one(change):
    """The stretch map (and its coarser levels) is drawn only for a new mesh, transform or choice: a light map
    redrawn after the light moved, the object was scaled (texels of half the world size: the blurs twice as wide in
    texels) or its profile widened (a Gaussian on a level whose stretch was not drawn before) matches one drawn
    afresh."""
    plane = cs.Mesh.plane((2.0, 2.0), (2, 2))

    def choice(widest):
        return cs.TextureSpaceDiffusion(size=N, profile=((0.001, (0.5,) * 3), (widest, (0.5,) * 3)), scale=1.0, cache=False)

    def scene(position=(0.3, 1.0, 0.2), transform=np.eye(4), widest=0.02):
        s = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.0, 0.0, 0.0))
        s.add(plane, material=cs.Material(diffuse=(1, 1, 1), subsurface=choice(widest)), transform=transform)
        s.add_light(cs.SpotLight(position=position, direction=(0.0, -1.0, 0.0), color=(1, 1, 1), intensity=1.0,
                                 inner_angle=10.0, outer_angle=30.0))
        return s

    recipe = cs.Recipe(color_format="rgba32float")
    renderer, s = cs.Renderer(32, 32), scene()
    renderer.render(s, _camera(), recipe)
    after = {"light moved": dict(position=(-0.2, 1.0, 0.1)), "object scaled": dict(transform=np.diag([0.5, 1, 0.5, 1])),
             "profile widened": dict(widest=0.1)}[change]
    fresh = scene(**after)
    if change == "light moved":
        s.set_light(0, fresh.lights[0])
    elif change == "object scaled":
        s.objects[0].transform = after["transform"]
    else:
        s.objects[0].material = fresh.objects[0].material
    per_texel = 2.0 / N * (0.5 if change == "object scaled" else 1.0)
    levels = [level for level, *_ in tsd.blur_plan(fresh.objects[0].material.subsurface.passes(), per_texel)]
    assert levels[-1] == (1 if change == "light moved" else 2)  # before: level 1 (σ 4.5 texels)
    got = renderer.render(s, _camera(), recipe)
    want = cs.Renderer(32, 32).render(fresh, _camera(), recipe)
    a, b = got.aov("diffusion_light_map0"), want.aov("diffusion_light_map0")
    assert np.abs(a - b).max() <= 1e-6 * np.abs(b).max()


# -- review findings on the coarse levels (each failed before its fix) ---------------------------------------------
@pytest.mark.parametrize("variances", [(9.0, 9.5, 10.0), (36.0, 37.0, 38.0)])
def test_narrow_increments_on_a_coarse_level_keep_their_variance(gpu, variances):
    """A Gaussian adding little variance after a wide one stays on the coarse level, where its σ is a fraction of a
    texel: the sampled kernel there must still have σ² (the plain r^(k²) kernel was up to 7.4 % short)."""
    profile = tuple((v, w) for v, w in zip(variances, ((1, 0, 0), (0, 1, 0), (0, 0, 1))))  # one channel each
    passes = cs.TextureSpaceDiffusion(profile=profile, scale=1.0).passes()
    assert min(_levels(passes)) >= 1
    got = tsd.blur_texels(gpu, _delta(), passes).astype(np.float64)
    for c, v in enumerate(variances):
        _, _, var = ref.moments(got[..., c])
        assert abs(var[0] / v - 1) < 0.02 and abs(var[1] / v - 1) < 0.02, (c, var, v)


def test_coarse_level_where_texels_are_wider_than_the_plans_figure(gpu):
    """With a stretch map, a texel 3× the mean must still get its own σ, not the resampling's variance."""
    n = 128
    stretch = np.ones((n, n, 2), np.float32)
    stretch[:, n // 2:] = 3.0
    image = np.zeros((n, n, 3), np.float32)
    image[64, 32] = image[64, 96] = 1.0
    got = tsd.blur_texels(gpu, image, ((6.0, (1.0, 1.0, 1.0)),), stretch=stretch)[..., 0].astype(np.float64)
    for cols, texels in ((slice(0, 64), 6.0), (slice(64, 128), 2.0)):
        mass, _, var = ref.moments(got[:, cols])
        assert abs(mass - 1.0) < 0.02
        assert abs(var[0] / texels ** 2 - 1) < 0.05 and abs(var[1] / texels ** 2 - 1) < 0.05, (texels, var)


def test_a_zero_stretch_gives_no_nan_on_coarse_levels(gpu):
    n = 64
    image = np.random.default_rng(0).random((n, n, 3)).astype(np.float32)
    stretch = np.ones((n, n, 2), np.float32)
    stretch[16:48, 16:48] = 0.0
    assert np.isfinite(tsd.blur_texels(gpu, image, ((6.0, (1, 1, 1)),), stretch=stretch, coarse=False)).all()
    assert np.isfinite(tsd.blur_texels(gpu, image, ((6.0, (1, 1, 1)),), stretch=stretch)).all()


def _two_charts():
    """Two square charts: A's texels 2.7× the mesh's mean figure, B's finer."""
    a = [(-1, 0, 1), (1, 0, 1), (1, 0, -1), (-1, 0, -1)]
    b = [(1.2, 0, 0.1), (1.4, 0, 0.1), (1.4, 0, -0.1), (1.2, 0, -0.1)]
    ua = [(0.02, 0.02), (0.27, 0.02), (0.27, 0.27), (0.02, 0.27)]
    ub = [(0.35, 0.35), (0.98, 0.35), (0.98, 0.98), (0.35, 0.98)]
    return cs.Mesh(np.array(a + b, float), [(0, 1, 2), (0, 2, 3), (4, 5, 6), (4, 6, 7)], uvs=np.array(ua + ub, float))


def test_a_light_map_on_texels_wider_than_the_mean_spreads_as_configured(monkeypatch):
    n = 128
    mesh = _two_charts()
    sigma = 6.5 * tsd.texel_world_size(mesh, n)
    assert _levels(((sigma, (1, 1, 1)),), tsd.texel_world_size(mesh, n)) == [2]
    want = (sigma / (2.0 / (0.25 * n))) ** 2

    def spread():
        s = cs.Scene(background=(0, 0, 0), ambient=(0, 0, 0))
        choice = cs.TextureSpaceDiffusion(size=n, profile=((sigma ** 2, (1, 1, 1)),), scale=1.0)
        s.add(mesh, material=cs.Material(diffuse=(1, 1, 1), specular=(0, 0, 0), subsurface=choice))
        s.add_light(cs.SpotLight(position=(0.0, 1.0, 0.0), direction=(0.0, -1.0, 0.0), color=(1, 1, 1),
                                 intensity=1.0, inner_angle=2.0, outer_angle=4.0))
        f = cs.Renderer(16, 16).render(s, _camera(), cs.Recipe(color_format="rgba32float"))
        box = (slice(n - 35, n - 2), slice(2, 35))  # chart A (texture rows)
        raw = ref.moments(f.aov("diffusion_irradiance0")[..., 0][box].astype(np.float64))[2]
        diffused = ref.moments(f.aov("diffusion_light_map0")[..., 0][box].astype(np.float64))[2]
        return np.asarray(diffused) - np.asarray(raw)

    monkeypatch.setattr(tsd, "COARSE_FROM", 1e30)
    assert np.all(np.abs(spread() / want - 1) < 0.05)  # the full-resolution chain
    monkeypatch.undo()
    got = spread()
    assert np.all(np.abs(got / want - 1) < 0.05), (got, want)


def test_the_plan_steps_down_only_as_far_as_the_widest_texel_allows():
    """The skin profile on texels up to 2.79× the mean (the head at 1024²), the widest Gaussian 6.5 mean texels
    wide: it goes to level 2 by the mean texel, but in the widest texel its variance (5.4 texels²) is below level 2's
    resampling (2 · 3.75), so it goes to level 1 (1.5); the one before (3.37 mean texels, 1.46 texels² in the widest
    less 2 % short of 1.5) stays at full resolution."""
    passes = cs.TextureSpaceDiffusion().passes()
    per_texel = math.sqrt(tsd.SKIN_PROFILE[-1][0]) * 0.01 / 6.5  # the last Gaussian: 6.5 mean texels
    assert _levels(passes, per_texel)[-2:] == [1, 2]
    levels = [level for level, *_ in tsd.blur_plan(passes, per_texel, widest=2.79 * per_texel)]
    assert levels[-2:] == [0, 1]


# -- the taps each pass reads (taps_read: a loop of constant length) ------------------------------------------------
_TAPS_READ = tsd.taps_read


def _with_taps(monkeypatch, taps):
    """taps_read replaced: `taps(σ, narrowest, bound)` taps each side for a pass whose bound is `bound`."""
    monkeypatch.setattr(tsd, "taps_read", lambda sigma, narrowest: taps(sigma, narrowest, _TAPS_READ(sigma, narrowest)))


@pytest.mark.parametrize("sigma, bound", [(0.15, 1), (0.3, 3)])
def test_a_pass_reads_every_tap_that_weighs(gpu, monkeypatch, sigma, bound):
    """Texels 0.5–1 world units wide (σ 0.15–0.3 or 0.3–0.6 texels), on texels spanning six decades: reading the
    taps the narrowest texel's σ bounds gives the same bits as reading all TAPS, and one tap fewer does not."""
    rng = np.random.default_rng(4)
    image = (10.0 ** rng.uniform(-3, 3, (N, N, 3))).astype(np.float32)
    stretch = rng.uniform(0.5, 1.0, (N, N, 2)).astype(np.float32)
    assert tsd.taps_read(sigma, float(stretch.min())) == bound < tsd.TAPS
    got = tsd.blur_texels(gpu, image, _one(sigma), stretch=stretch)
    _with_taps(monkeypatch, lambda s, n, b: tsd.TAPS)
    every = tsd.blur_texels(gpu, image, _one(sigma), stretch=stretch)
    _with_taps(monkeypatch, lambda s, n, b: b - 1)
    fewer = tsd.blur_texels(gpu, image, _one(sigma), stretch=stretch)
    assert np.array_equal(got, every)
    assert not np.array_equal(fewer, every)


def test_the_head_light_map_reads_every_tap_that_weighs(monkeypatch):
    """The head's stretch map drawn on the GPU: its narrowest texel is the triangles' (numpy), so reading the taps
    bounded by it gives the light map reading all TAPS gives, bit for bit (one tap fewer does not)."""
    def light_map():
        scene = cs.demo_scene("head-opaque")
        frame = cs.Renderer(32, 24).render(scene, scene.camera, cs.Recipe(cs.TextureSpaceDiffusion(cache=False)))
        return frame.aov("diffusion_light_map0")

    reads = []
    _with_taps(monkeypatch, lambda s, n, b: reads.append(b) or b)
    got = light_map()
    assert reads == [1, 4, 4, 4]  # d'Eon's first Gaussian reads one tap each side, not four (the last two: level 1)
    _with_taps(monkeypatch, lambda s, n, b: tsd.TAPS)
    every = light_map()
    _with_taps(monkeypatch, lambda s, n, b: max(b - 1, 0))
    fewer = light_map()
    assert np.array_equal(got, every)
    assert not np.array_equal(fewer, every)


def test_the_floor_copies_every_blur_and_keeps_the_rest(gpu, sum_path):
    """blurs_as_copies (the bench's floor): a delta stays a delta, scaled by the sum of the profile's weights (each
    blur pass a copy, the sums as before); outside it the blurs spread it."""
    passes = cs.TextureSpaceDiffusion(profile="skin", scale=1.0).passes()
    with tsd.blurs_as_copies():
        copied = tsd.blur_texels(gpu, _delta(64), passes, coarse=False)[..., :3]
    want = _delta(64) * np.sum([w for _, w in passes], axis=0, dtype=np.float32)
    assert np.array_equal(copied, want)
    blurred = tsd.blur_texels(gpu, _delta(64), passes, coarse=False)[..., :3]
    assert (blurred[..., 0] > 0).sum() > 100


# Review finds on the constant tap count and the bench floor (each failed before its fix).
def _head_light_map_taps(monkeypatch, transform, taps=None, reads=None):
    """head-opaque's light map with its object's transform changed, counting (or overriding) taps_read."""
    original = tsd.taps_read

    def counted(sigma, narrowest):
        n = (original if taps is None else taps)(sigma, narrowest)
        if reads is not None:
            reads.append(n)
        return n
    monkeypatch.setattr(tsd, "taps_read", counted)
    scene = cs.demo_scene("head-opaque")
    obj = scene.objects[0]
    obj.transform = transform(np.asarray(obj.transform))
    frame = cs.Renderer(32, 24).render(scene, scene.camera, cs.Recipe(cs.TextureSpaceDiffusion(cache=False)))
    return frame.aov("diffusion_light_map0")


@pytest.mark.parametrize("w", [2.0, 0.5])
def test_a_homogeneous_transform_reads_every_tap_that_weighs(monkeypatch, w):
    """transform · diag(w, w, w, w) places the same points (forward_vertex divides by world.w): the taps read must
    give the light map that reading every tap gives."""
    homogeneous = lambda m: m @ np.diag([w, w, w, w])
    got = _head_light_map_taps(monkeypatch, homogeneous)
    every = _head_light_map_taps(monkeypatch, homogeneous, taps=lambda s, n: tsd.TAPS)
    assert np.array_equal(got, every), f"max |Δ| {np.abs(got - every).max():.3g}"


def test_far_from_the_origin_reads_every_tap_that_weighs(monkeypatch):
    """The head 3·10⁴ units from the origin: the stretch map's float32 dpdx of world positions is quantised to
    ulp(3·10⁴) = 2⁻⁹, narrower than the triangles' float64 figure; the taps read must still be all that weigh."""
    far = lambda m: math3d.translate((3e4, 3e4, 3e4)) @ m
    got = _head_light_map_taps(monkeypatch, far)
    every = _head_light_map_taps(monkeypatch, far, taps=lambda s, n: tsd.TAPS)
    assert np.array_equal(got, every), f"max |Δ| {np.abs(got - every).max():.3g}"


def test_the_bench_floor_is_not_kept_as_a_light_map():
    """blurs_as_copies with cache=True: the next normal frame blurs again (equal to a fresh renderer's), and a
    floor frame after a normal one does not reuse the blurred map."""
    recipe = cs.Recipe(cs.TextureSpaceDiffusion(cache=True))
    scene = cs.demo_scene("head-opaque")
    renderer = cs.Renderer(32, 24)
    normal = renderer.render(scene, scene.camera, recipe).aov("diffusion_light_map0")
    with tsd.blurs_as_copies():
        floor = renderer.render(scene, scene.camera, recipe).aov("diffusion_light_map0")
    after = renderer.render(scene, scene.camera, recipe).aov("diffusion_light_map0")
    fresh_scene = cs.demo_scene("head-opaque")
    fresh = cs.Renderer(32, 24).render(fresh_scene, fresh_scene.camera, recipe).aov("diffusion_light_map0")
    assert not np.array_equal(floor, normal)
    assert np.array_equal(after, fresh) and np.array_equal(normal, fresh)
