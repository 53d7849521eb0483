"""Spatially varying Lafortune BRDFs (issue 11; McAllister, GPU Gems 1 ch. 18; TECHNIQUES.md §10): the lobes'
albedo and parameter maps on the GPU against numpy, per pixel.

The oracle (numpy only, sharing nothing with the slot): a flat quad y = 0 (u along +x, v along −z: the
tangent frame t = +x, n = +y, b = −z), each pixel's hit point cast analytically from the camera, wi the
directional light's, wo towards the eye, and the Lafortune sum with the (Ct, Cn, Cb, n) and the albedo factor of
the texel the uv falls in.  The maps are blocks of constant texels and pixels within one texel of a block edge
(or of the repeating wrap) are left out, so bilinear filtering returns the block's value exactly.  Parameter
values are exact in float16, albedo texels 8-bit sRGB decoded with the IEC formula."""

from __future__ import annotations

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.errors import InputError
from oracles import raycast as rc

W = H = 128
MAP = 8  # texels per side of every map
FLOAT = cs.Recipe(color_format="rgba32float")
SUN = cs.DirectionalLight(direction=(0.35, -1.0, 0.55), color=(1.0, 0.9, 0.8), intensity=1.5)
#: Above the quad, looking down at 50°: the mirror directions of the sun cross the quad, so the lobes' peaks show.
CAMERA = cs.Camera.look_at((0.25, 1.5, 1.1), (0.0, 0.0, 0.0), fov_y=60.0, near=0.3, far=10.0)
DIFFUSE = (0.2, 0.3, 0.4)

#: Two lobe parameter sets, exact in float16: a blunt isotropic paint lobe and an anisotropic brushed lobe
#: (sign(Ct) ≠ sign(Cb): stretched along u).
PAINT = (-1.0, 0.75, -1.0, 12.0)
BRUSHED = (-1.0, 1.0, 0.25, 40.0)
#: The second lobe has no parameter map: its constant layer (a broad back-scattering lobe).
SECOND = cs.LafortuneLobe(0.5, 0.75, 0.5, 3.0, albedo=(0.25, 0.25, 0.25))


def srgb_decode(levels):
    c = np.asarray(levels, np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def halves_in_u(left, right, size=MAP):
    """A size×size×4 parameter map: `left` where u < 0.5, `right` where u ≥ 0.5."""
    out = np.empty((size, size, 4), np.float64)
    out[:, : size // 2] = left
    out[:, size // 2:] = right
    return out


def albedo_quadrants(size=MAP):
    """A size×size×3 uint8 sRGB albedo map: four colours, one per quadrant (split in u and in v), of levels 0
    and 255, which decode exactly (the levels between: test_albedo_levels_decode_as_srgb)."""
    colours = np.array([[[255, 255, 0], [0, 255, 255]], [[255, 255, 255], [255, 0, 255]]], np.uint8)
    rows, cols = np.meshgrid(np.arange(size) * 2 // size, np.arange(size) * 2 // size, indexing="ij")
    return colours[rows, cols]


def quad_hits_of(camera, width, height, half):
    """Per pixel: the hit point on the quad y = 0 of half-side `half` (Mesh.plane's uvs), uv, the unit ray
    direction and whether the ray hits it."""
    origins, dirs, _ = rc.camera_rays(camera, width, height)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -origins[..., 1] / dirs[..., 1]
    p = origins + np.where(np.isfinite(t), t, 0.0)[..., None] * dirs
    u, v = 0.5 + p[..., 0] / (2 * half), 0.5 - p[..., 2] / (2 * half)
    hit = np.isfinite(t) & (t > 0) & (u > 0) & (u < 1) & (v > 0) & (v < 1)
    return p, u, v, dirs, hit


def quad_hits(camera=CAMERA):
    return quad_hits_of(camera, W, H, 1.0)


def away_from_edges(u, v, size=MAP):
    """Pixels more than a texel (plus a little) from the blocks' edges at 0, ½ and 1 in u and v."""
    margin = 1.05 / size
    far = np.ones(u.shape, bool)
    for x in (u, v):
        far &= np.min([np.abs(x - e) for e in (0.0, 0.5, 1.0)], axis=0) > margin
    return far


def numpy_lafortune(wi, wo, diffuse, lobes):
    """ρd/π + Σ ρs·max(0, Ct·wi.t·wo.t + Cn·wi.n·wo.n + Cb·wi.b·wo.b)^n, times wi.n (directions …×3 in (t, n, b));
    lobes: (ρs …×3, (Ct, Cn, Cb, n) …×4) per lobe."""
    value = np.broadcast_to(np.asarray(diffuse) / np.pi, wi.shape).copy()
    for albedo, (ct, cn, cb, n) in lobes:
        base = ct * wi[..., 0] * wo[..., 0] + cn * wi[..., 1] * wo[..., 1] + cb * wi[..., 2] * wo[..., 2]
        value += albedo * np.where(base > 0, np.maximum(base, 1e-300) ** n, 0.0)[..., None]
    return value * np.maximum(wi[..., 1:2], 0.0)


def to_tangent_frame(w):
    """World directions on the quad as (t, n, b) = (x, y, −z)."""
    return np.stack([w[..., 0], w[..., 1], -w[..., 2]], axis=-1)


def texel(maps, u, v):
    """The texel of an H×W×C map the uv falls in (row 0 = v = 1)."""
    rows = np.clip(((1.0 - v) * maps.shape[0]).astype(int), 0, maps.shape[0] - 1)
    cols = np.clip((u * maps.shape[1]).astype(int), 0, maps.shape[1] - 1)
    return maps[rows, cols]


def render(brdf, renderer):
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.0, 0.0, 0.0))
    scene.add(cs.Mesh.plane((2.0, 2.0)), cs.Material(diffuse=DIFFUSE, brdf=brdf))
    scene.add_light(SUN)
    return renderer.render(scene, CAMERA, FLOAT).color[..., :3].astype(np.float64)


def expected(lobe_maps, hit_uv):
    """numpy radiance per pixel: lobe_maps = [(albedo factor map H×W×3 linear, ρs, parameter map H×W×4)]."""
    p, u, v, dirs, hit = hit_uv
    wi = np.broadcast_to(-np.asarray(SUN.direction) / np.linalg.norm(SUN.direction), dirs.shape)
    lobes = [(texel(factor, u, v) * np.asarray(albedo), np.moveaxis(texel(params, u, v), -1, 0))
             for factor, albedo, params in lobe_maps]
    radiance = np.asarray(SUN.color) * SUN.intensity
    return radiance * numpy_lafortune(to_tangent_frame(wi), to_tangent_frame(-dirs), DIFFUSE, lobes)


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def _relative(got, want):
    return np.abs(got - want) / np.maximum(np.abs(want), 1e-3)


def two_region_brdf(**changes):
    first = dict(albedo=(0.9, 0.9, 0.9), parameter_texture=halves_in_u(PAINT, BRUSHED), albedo_texture=albedo_quadrants())
    first.update(changes)
    return cs.Lafortune(lobes=(cs.LafortuneLobe(**first), SECOND))


def test_two_regions_each_match_their_own_lobe(renderer):
    """Painted (u < ½) and brushed (u ≥ ½) regions side by side, with an albedo map in quadrants and a second,
    map-less lobe: every pixel within 1e-4 relative of numpy with its own region's lobe; the same pixels
    evaluated with the other region's lobe are far off (so the regions really differ where the test looks)."""
    brdf = two_region_brdf()
    assert brdf.needs_tangent_frame  # the brushed half is anisotropic
    got = render(brdf, renderer)
    hits = quad_hits()
    keep = hits[4] & away_from_edges(hits[1], hits[2])
    factor = srgb_decode(albedo_quadrants())
    second = (np.ones((MAP, MAP, 3)), SECOND.albedo, np.broadcast_to([0.5, 0.75, 0.5, 3.0], (MAP, MAP, 4)))
    want = expected([(factor, (0.9, 0.9, 0.9), halves_in_u(PAINT, BRUSHED)), second], hits)
    swapped = expected([(factor, (0.9, 0.9, 0.9), halves_in_u(BRUSHED, PAINT)), second], hits)
    err = _relative(got[keep], want[keep])
    left, right = keep & (hits[1] < 0.5), keep & (hits[1] > 0.5)
    print(f"{keep.sum()} px ({left.sum()} painted, {right.sum()} brushed): max relative error {err.max():.2e}, "
          f"mean {err.mean():.2e}; peak radiance painted {want[left].max():.3f}, brushed {want[right].max():.3f}")
    assert left.sum() > 1000 and right.sum() > 1000
    assert err.max() <= 1e-4
    for region in (left, right):
        assert np.median(_relative(got[region], swapped[region]).max(-1)) > 0.05


def test_albedo_map_scales_only_its_lobe(renderer):
    """An albedo map on lobe 1 alone (no parameter maps: both lobes uniform): per pixel within 1e-4 of numpy, and
    a black albedo texel leaves exactly the diffuse and the other lobe."""
    black_and_white = np.zeros((MAP, MAP, 3), np.uint8)
    black_and_white[:, MAP // 2:] = 255
    lobe = cs.LafortuneLobe(*PAINT, albedo=(0.7, 0.5, 0.3), albedo_texture=black_and_white)
    brdf = cs.Lafortune(lobes=(lobe, SECOND))
    assert not brdf.needs_tangent_frame
    got = render(brdf, renderer)
    hits = quad_hits()
    keep = hits[4] & away_from_edges(hits[1], hits[2])
    constant = lambda values: np.broadcast_to(values, (MAP, MAP, 4))
    want = expected([(srgb_decode(black_and_white), lobe.albedo, constant(PAINT)),
                     (np.ones((MAP, MAP, 3)), SECOND.albedo, constant([0.5, 0.75, 0.5, 3.0]))], hits)
    err = _relative(got[keep], want[keep])
    print(f"albedo map: max relative error {err.max():.2e} over {keep.sum()} px")
    assert keep.sum() > 2000 and err.max() <= 1e-4


def test_albedo_levels_decode_as_srgb(renderer):
    """Every 8-bit level of an albedo map scales its lobe by the IEC sRGB decode of the level: a top-down
    orthographic view (wo = n everywhere) under one sun, so the lobe's value is one number; the map holds the
    256 grey levels in 2×2-texel blocks, read at the blocks' centres (bilinear filtering returns the level).
    Bound 1e-2 relative: lavapipe decodes rgba8unorm-srgb with an approximation of the IEC curve, off by up to
    0.7 % at some levels (level 20: −0.70 %, 110: +0.57 %; the Material's own diffuse texture shows the same
    figures), where a linear reading or a pure 2.2 power would be off by 10–1000 %; level 0 must give exactly
    the diffuse alone (black here)."""
    blocks = np.arange(256, dtype=np.uint8).reshape(16, 16)
    levels = np.repeat(np.repeat(blocks, 2, axis=0), 2, axis=1)
    lobe = cs.LafortuneLobe(*PAINT, albedo=(1.0, 1.0, 1.0), albedo_texture=levels)
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.0, 0.0, 0.0))
    scene.add(cs.Mesh.plane((2.0, 2.0)), cs.Material(diffuse=(0.0, 0.0, 0.0), brdf=cs.Lafortune(lobes=(lobe,))))
    scene.add_light(SUN)
    from chiaroscuro import math3d

    camera = cs.Camera(view=math3d.look_at(np.array([0.0, 3.0, 0.0]), np.zeros(3), np.array([0.0, 0.0, -1.0])),
                       orthographic=True, ortho_height=2.0, near=1.0, far=5.0)
    got = renderer.render(scene, camera, FLOAT).color[..., :3].astype(np.float64)
    _, u, v, dirs, hit = quad_hits(camera)
    wi = -np.asarray(SUN.direction) / np.linalg.norm(SUN.direction)
    lobe_value = numpy_lafortune(to_tangent_frame(wi)[None], np.array([[0.0, 1.0, 0.0]]), (0.0, 0.0, 0.0),
                                 [(np.ones(3), PAINT)])[0] * np.asarray(SUN.color) * SUN.intensity
    # Block centres: 1 texel (of 32) around the centre of each 2×2 block.
    x, y = u * 16.0, (1.0 - v) * 16.0
    central = hit & (np.abs(x - np.floor(x) - 0.5) < 0.22) & (np.abs(y - np.floor(y) - 0.5) < 0.22)
    level = blocks[np.clip(y.astype(int), 0, 15), np.clip(x.astype(int), 0, 15)]
    seen = np.unique(level[central])
    want = srgb_decode(level)[..., None] * lobe_value
    err = _relative(got[central], want[central])
    worst = level[central][np.argmax(err.max(-1))]
    print(f"sRGB albedo levels: {seen.size} of 256 seen, max relative error {err.max():.2e} (mean {err.mean():.2e}) "
          f"at level {worst}")
    assert seen.size == 256
    assert np.all(got[central & (level == 0)] == 0.0)
    assert err.max() <= 1e-2


def test_environment_lighting_reads_the_maps(renderer):
    """Under a constant environment L (no lights), seen straight down (orthographic: wo = n at every pixel), a
    pixel reflects L·∫ f(wi, n) wi.n dwi = L·(ρd + Σ_j ρs,j·∫ max(0, Cn,j·wi.n)^n_j wi.n dwi), and with wo = n
    the lobe's integral is Cn^n·2π/(n + 2) (Ct, Cb drop out): a 1-D numpy quadrature of it, per region of the
    maps, within 1e-4 relative.  ρd = 0: the diffuse part goes through the environment's irradiance map, which
    today reads 0.46 % high on a constant environment (the prefilter's figure, not the lobes')."""
    from chiaroscuro import math3d
    from chiaroscuro.techniques.environment import Environment

    steep, broad = (-1.0, 0.75, -1.0, 12.0), (-0.5, 1.0, 0.25, 40.0)
    lobe = cs.LafortuneLobe(albedo=(2.0, 1.5, 1.0), parameter_texture=halves_in_u(steep, broad))
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.0, 0.0, 0.0))
    scene.environment = Environment.constant((0.75, 0.75, 0.75))
    scene.add(cs.Mesh.plane((2.0, 2.0)), cs.Material(diffuse=(0.0, 0.0, 0.0), environment_lighting=1.0,
                                                     brdf=cs.Lafortune(lobes=(lobe,))))
    camera = cs.Camera(view=math3d.look_at(np.array([0.0, 3.0, 0.0]), np.zeros(3), np.array([0.0, 0.0, -1.0])),
                       orthographic=True, ortho_height=2.0, near=1.0, far=5.0)
    got = renderer.render(scene, camera, FLOAT).color[..., :3].astype(np.float64)
    _, u, v, _, hit = quad_hits(camera)
    keep = hit & away_from_edges(u, v)
    mu = (np.arange(200000) + 0.5) / 200000  # wi.n: dω = 2π dμ over the azimuth
    for params, region in ((steep, keep & (u < 0.5)), (broad, keep & (u > 0.5))):
        cn, n = params[1], params[3]
        integral = 2.0 * np.pi * np.mean(np.maximum(cn * mu, 0.0) ** n * mu)
        want = 0.75 * np.asarray(lobe.albedo) * integral
        err = np.abs(got[region] - want) / want
        print(f"Cn {cn}, n {n}: lobe integral {integral:.5f} (closed form {cn ** n * 2 * np.pi / (n + 2):.5f}); "
              f"max relative error {err.max():.2e} over {region.sum()} px")
        assert region.sum() > 1500 and err.max() <= 1e-4


def test_maps_load_from_image_files(tmp_path, renderer):
    """Parameter maps written as PNG files (one RGBA image; an RGB C image and a 16-bit n image) read back to the
    same values (on the 8-bit grid of the ranges: exact to float rounding), the albedo map from a PNG equals
    the array's texels, and the frame drawn from the files is the frame drawn from the arrays."""
    from PIL import Image

    params = halves_in_u(PAINT, BRUSHED)
    cs.parameter_image(params).save(tmp_path / "lobe.png")
    c_image, n_image = cs.parameter_images(params)
    c_image.save(tmp_path / "c.png")
    n_image.save(tmp_path / "n.png")
    Image.fromarray(albedo_quadrants(), "RGB").save(tmp_path / "albedo.png")
    one = cs.parameter_map_from_image(tmp_path / "lobe.png")
    two = cs.parameter_map_from_images(tmp_path / "c.png", tmp_path / "n.png")
    assert Image.open(tmp_path / "n.png").mode.startswith("I")  # 16-bit grey, as written
    for loaded in (one, two):
        assert loaded.shape == params.shape and np.abs(loaded - params).max() < 1e-5
    # Other ranges: 0.5 is exact on a (0, 1) 8-bit grid only after rounding; the step bounds the error.
    wide = cs.parameter_map_from_image(cs.parameter_image(params, c_range=(-2, 2), n_range=(0, 100)), (-2, 2), (0, 100))
    assert np.abs(wide[..., :3] - params[..., :3]).max() <= 2.0 / 255 + 1e-6
    assert np.abs(wide[..., 3] - params[..., 3]).max() <= 50.0 / 255 + 1e-6
    from_files = cs.Lafortune(lobes=(cs.LafortuneLobe(albedo=(0.9, 0.9, 0.9), parameter_texture=tmp_path / "lobe.png",
                                                      albedo_texture=tmp_path / "albedo.png"), SECOND))
    assert np.array_equal(from_files.lobes[0].albedo_texture[..., :3], albedo_quadrants())
    from_arrays = render(two_region_brdf(), renderer)
    drawn = render(from_files, renderer)
    assert np.abs(drawn - from_arrays).max() <= 1e-6 * max(1.0, from_arrays.max())


def test_maps_are_read_only_copies_shared_on_the_gpu(renderer):
    """The lobe keeps its own read-only copy (editing the caller's array changes nothing), lobes given the
    checked array share it, and two BRDFs with the same maps share one GPU upload."""
    from chiaroscuro.gpu import get_gpu
    from chiaroscuro.techniques.brdf import spatial

    params = halves_in_u(PAINT, BRUSHED)
    lobe = cs.LafortuneLobe(parameter_texture=params)
    params[:] = 0.0
    assert not lobe.parameter_texture.flags.writeable and lobe.parameter_texture[0, 0, 3] == PAINT[3]
    again = cs.LafortuneLobe(parameter_texture=lobe.parameter_texture)
    assert again.parameter_texture is lobe.parameter_texture
    gpu = get_gpu()
    a = spatial.parameter_layers(gpu, cs.Lafortune(lobes=(lobe, SECOND)))
    b = spatial.parameter_layers(gpu, cs.Lafortune(lobes=(again, SECOND)))
    assert a is b
    assert spatial.parameter_layers(gpu, cs.Lafortune(lobes=(SECOND,))) is None
    assert spatial.albedo_layers(gpu, cs.Lafortune(lobes=(lobe, SECOND))) is None


def test_tangent_frame_follows_the_maps():
    """needs_tangent_frame is decided from the data: an isotropic parameter map (Ct = Cb everywhere) does not
    need the frame; one anisotropic texel does; so does a map-less anisotropic lobe beside a map."""
    iso = halves_in_u(PAINT, (-0.5, 1.0, -0.5, 8.0))
    assert not cs.Lafortune(lobes=(cs.LafortuneLobe(parameter_texture=iso),)).needs_tangent_frame
    one = iso.copy()
    one[3, 5] = BRUSHED
    assert cs.Lafortune(lobes=(cs.LafortuneLobe(parameter_texture=one),)).needs_tangent_frame
    assert cs.Lafortune(lobes=(cs.LafortuneLobe(parameter_texture=iso), cs.LafortuneLobe(*BRUSHED))).needs_tangent_frame
    assert isinstance(cs.Material(brdf=cs.Lafortune(lobes=(cs.LafortuneLobe(parameter_texture=one),))).surface,
                      cs.VertexNormal)


# -- bad input ---------------------------------------------------------------------------------------------------
def _bad_lafortune(**first):
    return lambda: cs.Lafortune(lobes=(cs.LafortuneLobe(**first),))


BAD = {
    "parameter map of the wrong shape": (_bad_lafortune(parameter_texture=np.zeros((8, 8, 3))), "H×W×4"),
    "parameter map of one dimension": (_bad_lafortune(parameter_texture=np.zeros(16)), "H×W×4"),
    "parameter map of strings": (_bad_lafortune(parameter_texture=[["a"]]), "H×W×4"),
    "NaN in a parameter map": (_bad_lafortune(parameter_texture=np.full((4, 4, 4), np.nan)), "NaN"),
    "negative exponent": (_bad_lafortune(parameter_texture=np.broadcast_to([-1, 1, -1, -2.0], (4, 4, 4))), "exponents"),
    "albedo map of the wrong shape": (_bad_lafortune(albedo_texture=np.zeros((4, 4, 5))), "albedo_texture"),
    "NaN in an albedo map": (_bad_lafortune(albedo_texture=np.full((4, 4, 3), np.nan)), "albedo_texture"),
    "missing parameter file": (_bad_lafortune(parameter_texture="/nonexistent/lobe.png"), "no such parameter image"),
    "mismatched parameter maps": (lambda: cs.Lafortune(lobes=(cs.LafortuneLobe(parameter_texture=np.zeros((8, 8, 4))),
                                                             cs.LafortuneLobe(parameter_texture=np.zeros((4, 8, 4))))),
                                  "one size"),
    "mismatched albedo maps": (lambda: cs.Lafortune(lobes=(cs.LafortuneLobe(albedo_texture=np.zeros((8, 8, 3))),
                                                          cs.LafortuneLobe(albedo_texture=np.zeros((8, 4, 3))))),
                               "one size"),
    "per-channel lobe beside a parameter map": (
        lambda: cs.Lafortune(lobes=(cs.LafortuneLobe(parameter_texture=np.zeros((4, 4, 4))),
                                    cs.LafortuneLobe(ct=(-1.0, -0.9, -0.8)))), "per-channel"),
    "lobe table with parameter maps": (
        lambda: cs.Lafortune(lobes=(cs.LafortuneLobe(parameter_texture=np.zeros((4, 4, 4))),), environment_weights="table"),
        "analytic"),
    "C range upside down": (lambda: cs.parameter_image(np.zeros((2, 2, 4)), c_range=(1, -1)), "low < high"),
    "values outside the image's range": (lambda: cs.parameter_image(np.full((2, 2, 4), 3.0)), "wider range"),
    "n range past the limit": (lambda: cs.parameter_image(np.zeros((2, 2, 4)), n_range=(0, 1e6)), "n_range"),
    "not an image": (lambda: cs.parameter_map_from_images(np.zeros((2, 2, 3)), np.zeros((2, 2))), "path or a PIL image"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_an_input_error(case):
    make, words = BAD[case]
    with pytest.raises(InputError, match=words) as info:
        make()
    assert info.value.args[0].count(". ") == 0  # one sentence


def test_bad_image_files_are_input_errors(tmp_path):
    """An RGB image has no alpha for n; C and n images of different sizes; an unreadable file."""
    from PIL import Image

    Image.fromarray(np.zeros((4, 4, 3), np.uint8), "RGB").save(tmp_path / "rgb.png")
    Image.fromarray(np.zeros((4, 2), np.uint8), "L").save(tmp_path / "n.png")
    (tmp_path / "broken.png").write_bytes(b"not a png")
    with pytest.raises(InputError, match="alpha channel"):
        cs.parameter_map_from_image(tmp_path / "rgb.png")
    with pytest.raises(InputError, match="same size"):
        cs.parameter_map_from_images(tmp_path / "rgb.png", tmp_path / "n.png")
    with pytest.raises(InputError, match="could not read"):
        cs.LafortuneLobe(parameter_texture=tmp_path / "broken.png")


# -- the demo ----------------------------------------------------------------------------------------------------
def test_demo_maps_load_from_its_files(tmp_path):
    """The spatial-brdf demo's material read from the PNG files it writes holds the procedural maps: parameters to
    float rounding (they lie on the 8-bit grid of the ranges), colours to the 8-bit level; both regions occur and
    the brushed one is anisotropic (so the material carries the tangent frame)."""
    from chiaroscuro.techniques.brdf import spatial_scene as demo

    material = demo.spatial_material(demo.write_map_files(tmp_path))
    maps = demo.maps()
    first, second = material.brdf.lobes
    assert np.abs(first.parameter_texture - maps["lobe1_parameters"]).max() < 1e-5
    assert np.abs(second.parameter_texture - maps["lobe2_parameters"]).max() < 1e-5
    assert np.array_equal(first.albedo_texture[..., :3], np.round(maps["lobe1_albedo"] * 255).astype(np.uint8))
    assert np.array_equal(material.texture[..., :3], np.round(maps["diffuse"] * 255).astype(np.uint8))
    paint = demo.painted()
    assert 0.1 < paint.mean() < 0.5
    assert np.all(first.parameter_texture[paint] == np.float32(demo.PAINT_LOBES[0]))
    assert material.brdf.needs_tangent_frame and material.surface.tangent_frame


def test_demo_highlight_changes_across_the_paint_edge():
    """The demo's plate near the lamp's mirror point: the brushed side next to the disc's edge is brighter than the
    paint side by a clear margin (the two regions' lobes, not one blurred material)."""
    scene = cs.demo_scene("spatial-brdf")
    frame = cs.Renderer(160, 120).render(scene, scene.camera, FLOAT)
    color = frame.color[..., :3].astype(np.float64)
    assert np.all(np.isfinite(color))
    from chiaroscuro.techniques.brdf import spatial_scene as demo

    p, u, v, dirs, hit = quad_hits_of(scene.camera, 160, 120, half=1.5)
    plate = hit & (frame.aov("object_id") == 0)
    paint = texel(demo.painted()[..., None], u, v)[..., 0]
    near = plate & (np.hypot(p[..., 0] - mirror_point(scene)[0], p[..., 2] - mirror_point(scene)[2]) < 0.35)
    brushed_peak, paint_peak = color[near & ~paint].max(), color[near & paint].max()
    print(f"near the mirror point: brushed peak {brushed_peak:.3f}, paint peak {paint_peak:.3f}")
    assert (near & paint).sum() > 20 and (near & ~paint).sum() > 20
    assert brushed_peak > 1.5 * paint_peak


def mirror_point(scene):
    """Where on y = 0 the lamp's mirror reflection reaches the eye."""
    from chiaroscuro.techniques.brdf import spatial_scene as demo

    eye = np.linalg.inv(np.asarray(scene.camera.view, np.float64))[:3, 3]
    lamp = np.asarray(demo.LAMP.position)
    return (eye * lamp[1] + lamp * eye[1]) / (eye[1] + lamp[1])


def test_demo_card_check_sees_the_maps(monkeypatch):
    """The card's oracle (reference/spatial_brdf.py, numpy) accepts the demo's frame, and rejects a frame drawn with
    the parameter maps left out (the slot's uniform lobes everywhere): the check can tell."""
    from chiaroscuro.techniques.brdf import lafortune, spatial_scene as demo

    check = demo.CARDS[0].check
    scene = cs.demo_scene("spatial-brdf")
    good = check.measure(cs.Renderer(160, 120).render(scene, scene.camera), scene)
    print(good.sentence)
    assert good.ok
    monkeypatch.setitem(lafortune.OPTIONAL_PARTS, "parameters", None)
    scene = cs.demo_scene("spatial-brdf")
    bad = check.measure(cs.Renderer(160, 120).render(scene, scene.camera), scene)
    print("without the parameter maps:", bad.sentence)
    assert not bad.ok
