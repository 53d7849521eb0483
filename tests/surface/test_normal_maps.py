"""Normal maps and bump maps (issue 10; TECHNIQUES.md §16) against the real geometry and exact normals.

The oracle (tests/surface/displaced_plane.py, numpy only): a sum-of-sines height field h(u, v) on a 2 × 2 uv
chart, the surface P + a·h·N it describes (a dense mesh with its exact normals, or the exact normal at any
uv), and each pixel's uv found by casting the camera's ray at the flat plane.  The maps under test are baked
from the same analytic h: a tangent-space normal map (8-bit, n = 2·rgb − 1), an object-space one, a height
field for BumpMap.  Compared: the normal AOV (angle statistics over the covered pixels outside a 2-px band
at the chart's edge, where pixels straddle the silhouette) and the float colour."""

from __future__ import annotations

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.errors import InputError
from chiaroscuro.techniques.environment import Environment
from oracles import raycast as rc

from . import displaced_plane as dp

W = H = 128
FLOAT = cs.Recipe(color_format="rgba32float")
MATERIAL = dict(diffuse=(0.7, 0.6, 0.5), specular=(0.4, 0.4, 0.4), shininess=20.0)
SUN = cs.DirectionalLight(direction=(-0.5, -1.0, -0.3), color=(1.0, 1.0, 1.0), intensity=1.0)
#: An oblique perspective view of the chart (bumps seen at 30–60° off the normal).
OBLIQUE = cs.Camera.look_at((0.4, 2.2, 2.4), (0.0, 0.0, 0.0), fov_y=50.0, near=0.5, far=20.0)
#: One 8-bit step of a normal map component: 2/255 in n.
STEP = 2.0 / 255.0


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def _scene(mesh, material, transform=None):
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=(0.05, 0.05, 0.05))
    scene.add(mesh, material, transform=transform)
    scene.add_light(SUN)
    return scene


def _compared(hit, frame):
    """Pixels the chart covers in the oracle and the frame, outside the 2-px band at its edge."""
    covered = hit & (frame.aov("object_id") >= 0)
    return covered & ~rc.silhouette_band(hit, 2)


def _stats(angles):
    return float(angles.mean()), float(np.percentile(angles, 99)), float(angles.max())


def _blinn_phong_slope():
    """How far the colour can move per radian the normal turns (the Blinn-Phong terms' Lipschitz bound):
    |Δ(kd·N·L)| ≤ kd·|ΔN|, |Δ(ks·(N·H)^s)| ≤ ks·s·|ΔN|, per channel, times the light's radiance."""
    return SUN.intensity * (np.asarray(MATERIAL["diffuse"]) + np.asarray(MATERIAL["specular"]) * MATERIAL["shininess"])


# -- the normal map vs the real geometry ---------------------------------------------------------------------------
def test_tangent_normal_map_matches_the_displaced_mesh(renderer):
    """A flat chart with the baked tangent-space map vs the 200×200-cell mesh raised by a·h, seen straight down
    through an orthographic camera (a pixel sees the same uv on both): normal AOV mean < 1°, p99 < 3° (§16);
    both against the exact normal.  Colour: every pixel's difference is explained by the normals' difference
    (within the Blinn-Phong slope × the angle between them + 2e-3 for the view vector, which differs by the
    0.15 raise seen from 5 units away), and the mean difference is under 1/255."""
    camera = dp.top_down_camera()
    flat = renderer.render(_scene(dp.chart_mesh(), cs.Material(**MATERIAL, normal_map=dp.tangent_normal_map())), camera, FLOAT)
    real = renderer.render(_scene(dp.chart_mesh(200, amplitude=dp.AMPLITUDE), cs.Material(**MATERIAL)), camera, FLOAT)
    u, v, hit, _ = dp.chart_hits(camera, W, H)
    keep = _compared(hit, flat) & _compared(hit, real)
    exact = dp.object_normal(u, v)
    n_flat, n_real = flat.aov("normal"), real.aov("normal")
    between = dp.angles_deg(n_flat[keep], n_real[keep])
    mapped = dp.angles_deg(n_flat[keep], exact[keep])
    meshed = dp.angles_deg(n_real[keep], exact[keep])
    print(f"normal map vs displaced mesh over {keep.sum()} px: mean/p99/max {_stats(between)}°; "
          f"map vs exact {_stats(mapped)}°; mesh vs exact {_stats(meshed)}°")
    assert keep.sum() > 0.7 * W * H
    assert between.mean() < 1.0 and np.percentile(between, 99) < 3.0
    assert mapped.mean() < 1.0 and np.percentile(mapped, 99) < 3.0
    c_flat, c_real = flat.color[..., :3][keep], real.color[..., :3][keep]
    bound = _blinn_phong_slope() * np.radians(between)[:, None] + 2e-3
    diff = np.abs(c_flat - c_real)
    print(f"colour: mean |Δ| {diff.mean() * 255:.3f}/255, max {diff.max() * 255:.2f}/255; "
          f"pixels over the slope bound: {(diff > bound).any(-1).sum()}")
    assert np.all(diff <= bound)
    assert diff.mean() < 1.0 / 255.0
    # The bumps are really there: the colour varies across the chart far more than the two frames differ.
    assert c_flat.std(0).min() > 10 * diff.mean()


def test_constant_map_reproduces_the_unmapped_frame(renderer):
    """A constant (0.5, 0.5, 1) map: 8-bit stores 0.5 as 128/255, which decodes to (1/255, 1/255, 1), not (0, 0, 1):
    the mapped normal is the vertex normal tilted atan(√2/255) = 0.318° towards T + B.  So the normal AOV must
    be within that angle of the unmapped frame's (and no further: a decoding off by one step would be 0.64°+),
    on a flat chart and on a sphere (a curved, interpolated tangent frame), and the colour within the
    Blinn-Phong slope × that angle."""
    quantised = np.degrees(np.arctan(np.sqrt(2.0) / 255.0))
    flat_map = np.broadcast_to(np.array([0.5, 0.5, 1.0]), (4, 4, 3))
    for mesh, camera in ((dp.chart_mesh(), OBLIQUE), (cs.Mesh.uv_sphere(0.8, 48, 24), OBLIQUE)):
        plain = renderer.render(_scene(mesh, cs.Material(**MATERIAL)), camera, FLOAT)
        mapped = renderer.render(_scene(mesh, cs.Material(**MATERIAL, normal_map=flat_map)), camera, FLOAT)
        keep = (plain.aov("object_id") >= 0) & ~rc.silhouette_band(plain.aov("object_id"), 2)
        angle = dp.angles_deg(plain.aov("normal")[keep], mapped.aov("normal")[keep])
        diff = np.abs(plain.color[..., :3][keep] - mapped.color[..., :3][keep])
        print(f"{mesh.name}: constant map vs unmapped over {keep.sum()} px: angle max {angle.max():.4f}° "
              f"(8-bit 128/255: {quantised:.4f}°), colour max |Δ| {diff.max() * 255:.3f}/255")
        assert keep.sum() > 1500
        assert angle.max() < quantised + 0.02
        assert np.all(diff <= _blinn_phong_slope() * np.radians(quantised + 0.02) + 1e-5)


# -- spaces and handedness ---------------------------------------------------------------------------------------------
ROTATED = dp.rotation((1.0, 0.3, -0.5), 35.0) @ np.diag([1.3, 1.3, 1.3, 1.0])
ROTATED[:3, 3] = (0.1, -0.2, 0.05)
MIRRORED = np.diag([-1.0, 1.0, 1.0, 1.0]) @ dp.rotation((0.0, 1.0, 0.0), 20.0)


def _mapped_vs_exact(renderer, material, transform=np.eye(4), axes=dp.PLAIN, camera=OBLIQUE):
    """The normal AOV of the chart (uvs laid out along `axes`) with `material` under `transform` against the
    exact world normal of the raised surface, and the angle the bumps tilt it from the flat plane's."""
    frame = renderer.render(_scene(dp.chart_mesh(axes=axes), material, transform), camera, FLOAT)
    u, v, hit, _ = dp.chart_hits(camera, W, H, transform, axes)
    keep = _compared(hit, frame)
    exact = dp.world_normal(dp.object_normal(u, v, axes)[keep], transform)
    flat = dp.world_normal(np.broadcast_to(dp.UP, exact.shape), transform)
    got = frame.aov("normal")[keep]
    return dp.angles_deg(got, exact), dp.angles_deg(exact, flat), got


MIRROR_CASES = ["rotated", "mirrored transform", "mirrored uvs", "mirrored both"]


def test_mirroring_transform_keeps_the_visible_side(renderer):
    """The plain renderer's part of the mirrored case: a plane and a closed sphere under a mirroring transform
    show their outer side (normal AOV towards the viewer), as without the mirror."""
    mirror = np.diag([-1.0, 1.0, 1.0, 1.0])
    for mesh in (dp.chart_mesh(), cs.Mesh.icosphere(2, 0.6)):
        frame = renderer.render(_scene(mesh, cs.Material(**MATERIAL), mirror), OBLIQUE, FLOAT)
        keep = frame.aov("object_id") >= 0
        origins, dirs, _ = rc.camera_rays(OBLIQUE, W, H)
        facing = np.sum(frame.aov("normal")[keep] * dirs[keep], -1)
        assert keep.sum() > 300 and np.all(facing < 0), f"{mesh.name}: {np.mean(facing >= 0):.0%} of its normals face away"


@pytest.mark.parametrize("case", MIRROR_CASES)
@pytest.mark.parametrize("kind", ["tangent map", "object map", "bump map"])
def test_bumps_keep_their_direction(renderer, case, kind):
    """Rotated (and uniformly scaled), mirrored by the transform (determinant < 0), mirrored in the uvs
    (handedness −1) or both: every map gives the exact normal of the raised surface, mean < 1°, p99 < 3°.
    A bump going the wrong way (B flipped) would miss by twice the slope, up to ~30°."""
    transform, axes = {"rotated": (ROTATED, dp.PLAIN), "mirrored transform": (MIRRORED, dp.PLAIN),
                       "mirrored uvs": (ROTATED, dp.MIRRORED_UVS), "mirrored both": (MIRRORED, dp.MIRRORED_UVS)}[case]
    surface = {"tangent map": dict(normal_map=dp.tangent_normal_map()),
               "object map": dict(normal_map=dp.object_normal_map(axes=axes), normal_map_space="object"),
               "bump map": dict(surface=cs.BumpMap(dp.height_map(), scale=dp.AMPLITUDE))}[kind]
    error, tilt, _ = _mapped_vs_exact(renderer, cs.Material(**MATERIAL, **surface), transform, axes)
    print(f"{kind}, {case}: vs exact mean/p99/max {_stats(error)}° over {error.size} px (bumps tilt up to {tilt.max():.1f}°)")
    assert error.size > 2000 and tilt.max() > 10.0
    assert error.mean() < 1.0 and np.percentile(error, 99) < 3.0


def test_object_space_map_equals_tangent_space_on_a_rotated_object(renderer):
    """The same bumps baked in object space and in tangent space give the same normals on a rotated, scaled,
    moved object: within two 8-bit steps (each map rounds its own texels)."""
    _, _, tangent = _mapped_vs_exact(renderer, cs.Material(**MATERIAL, normal_map=dp.tangent_normal_map()), ROTATED)
    _, _, obj = _mapped_vs_exact(renderer, cs.Material(**MATERIAL, normal_map=dp.object_normal_map(),
                                                        normal_map_space="object"), ROTATED)
    between = dp.angles_deg(tangent, obj)
    print(f"object vs tangent space: mean/p99/max {_stats(between)}°")
    assert np.percentile(between, 99) < np.degrees(2 * STEP) and between.mean() < 0.3


def test_normal_scale_scales_the_slopes(renderer):
    """glTF's normalTexture.scale multiplies the tangent-space x and y: a map baked at half the amplitude with
    normal_scale 2 gives the full-amplitude normals (up to the 8-bit steps, now doubled)."""
    half = cs.Material(**MATERIAL, normal_map=dp.tangent_normal_map(amplitude=dp.AMPLITUDE / 2), normal_scale=2.0)
    error, _, _ = _mapped_vs_exact(renderer, half, ROTATED)
    print(f"normal_scale 2 on a half-amplitude map: vs exact mean/p99 {_stats(error)[:2]}°")
    assert error.mean() < 1.0 and np.percentile(error, 99) < 3.0


# -- the interpolated frame, exactly ---------------------------------------------------------------------------------
#: A constant map's texel, far from flat (44° off +z), and the normal_scale it is read with.
TILTED_TEXEL, TILTED_SCALE = (0.85, 0.25, 0.6), 1.25


@pytest.mark.parametrize("transform", [ROTATED, MIRRORED @ np.diag([0.7, 0.7, 0.7, 1.0])], ids=["rotated", "mirrored"])
def test_tilted_map_on_a_coarse_sphere_follows_the_interpolated_frame(renderer, transform):
    """On a 12 × 6 sphere the interpolated N is up to 4 % short of unit and the interpolated T leans off the
    plane ⟂ N: the shading normal must be the texel through exactly the frame §16 defines at the pixel,
    n = N/|N|, t = normalize(T − n(n·T)), b = w·n × t, normal = normalize(x·s·t + y·s·b + z·n), here with N and
    T interpolated in float64 at embree's hits (rasteriser barycentrics at the pixel centres) from the mesh's
    own vertex normals and tangents.  A frame left unnormalised or un-orthogonalised, or a wrong handedness, is
    off by 0.3° to 90°; float32 arithmetic and the hit's barycentrics are within 0.03°."""
    mesh = cs.Mesh.uv_sphere(0.9, 12, 6)
    texel = np.round(np.asarray(TILTED_TEXEL) * 255.0) / 255.0 * 2.0 - 1.0  # what the 8-bit map decodes to
    frame = renderer.render(_scene(mesh, cs.Material(**MATERIAL, normal_map=np.broadcast_to(TILTED_TEXEL, (4, 4, 3)),
                                                     normal_scale=TILTED_SCALE), transform), OBLIQUE, FLOAT)
    arrays = mesh.render
    m = np.asarray(transform, np.float64)[:3, :3]
    normals = arrays.normals.astype(np.float64) @ np.linalg.inv(m)  # (M⁻ᵀ n) as rows
    tangents = arrays.tangents[:, :3].astype(np.float64) @ m.T
    o, d, _ = rc.camera_rays(OBLIQUE, W, H)
    at = rc.interpolate_at_hits(arrays.positions, arrays.indices, transform, o.reshape(-1, 3), d.reshape(-1, 3),
                                np.concatenate([normals, tangents], 1)).reshape(H, W, 6)
    hit = np.all(np.isfinite(at), -1)
    at = np.where(hit[..., None], at, 1.0)
    n = at[..., :3] / np.linalg.norm(at[..., :3], axis=-1, keepdims=True)
    t = at[..., 3:] - n * np.sum(n * at[..., 3:], -1, keepdims=True)
    t /= np.linalg.norm(t, axis=-1, keepdims=True)
    handedness = arrays.tangents[0, 3] * np.sign(np.linalg.det(m))
    assert np.all(arrays.tangents[:, 3] == arrays.tangents[0, 3])  # one handedness on the whole sphere
    expected = texel[0] * TILTED_SCALE * t + texel[1] * TILTED_SCALE * handedness * np.cross(n, t) + texel[2] * n
    facing = np.sum(n * -d, -1) > 0.2
    keep = hit & facing & (frame.aov("object_id") >= 0) & ~rc.silhouette_band(hit, 2)
    error = dp.angles_deg(frame.aov("normal")[keep], expected[keep])
    shortfall = 1.0 - np.linalg.norm(at[..., :3][keep], axis=-1) / np.linalg.norm(normals, axis=-1).max()
    print(f"coarse sphere: mapped normal vs the exact interpolated frame over {keep.sum()} px: mean/p99/max {_stats(error)}°; "
          f"|N| up to {shortfall.max():.3f} short of its vertices'")
    assert keep.sum() > 1500 and shortfall.max() > 0.03
    assert error.max() < 0.05


# -- bump + environment map ------------------------------------------------------------------------------------------
def test_bump_mapped_mirror_reflects_about_the_perturbed_normal(renderer):
    """The lecture's bump + environment map: a mirror (reflectivity 1) with a BumpMap in a direction-encoding
    cube map (each texel holds its own direction) shows reflect(d, N') with N' the exact normal of the raised
    surface; the reflection turns twice the normal's error, and the 64² cube adds up to one texel (1.4°):
    mean < 2°, p99 < 6°.  Reflecting about the flat normal instead would miss by up to twice the tilt."""
    scene = _scene(dp.chart_mesh(), cs.Material(diffuse=(0, 0, 0), reflectivity=1.0,
                                                surface=cs.BumpMap(dp.height_map(), scale=dp.AMPLITUDE)))
    scene.environment = Environment.direction_encoding(64)
    frame = renderer.render(scene, OBLIQUE, FLOAT)
    u, v, hit, dirs = dp.chart_hits(OBLIQUE, W, H)
    keep = _compared(hit, frame)
    n = dp.object_normal(u, v)[keep]
    d = dirs[keep]
    mirror = d - 2.0 * np.sum(d * n, -1, keepdims=True) * n
    flat_mirror = d * np.array([1.0, -1.0, 1.0])
    error = dp.angles_deg(frame.color[..., :3][keep], mirror)
    unbumped = dp.angles_deg(frame.color[..., :3][keep], flat_mirror)
    print(f"bump + environment: reflection vs reflect(d, N') mean/p99/max {_stats(error)}°; vs the flat "
          f"mirror's mean {unbumped.mean():.2f}°")
    assert error.mean() < 2.0 and np.percentile(error, 99) < 6.0
    assert unbumped.mean() > 5 * error.mean()


# -- bad input -------------------------------------------------------------------------------------------------------
def _no_uvs():
    return cs.Mesh(np.array([[0, 0, 0], [1, 0, 0], [0, 0, -1.0]]), np.array([[0, 1, 2]]), name="bare")


@pytest.mark.parametrize("surface", [dict(normal_map=np.full((2, 2, 3), 0.5)),
                                     dict(surface=cs.BumpMap(np.full((2, 2), 0.5)))], ids=["normal map", "bump map"])
def test_maps_need_uvs(surface):
    what = "normal map" if "normal_map" in surface else "bump map"
    scene = cs.Scene()
    with pytest.raises(InputError, match=f"object 'bare': its material's {what} needs texture coordinates, and its mesh has none"):
        scene.add(_no_uvs(), cs.Material(**surface))
    obj = scene.add(_no_uvs())
    with pytest.raises(InputError, match=f"its material's {what} needs texture coordinates"):
        obj.material = cs.Material(**surface)
    assert obj.material.normal_map is None  # the refused material was not kept


@pytest.mark.parametrize("height, message", [
    (np.zeros(8), r"a bump map's height must be a 2-D array \(H×W\), got shape \(8,\)"),
    (np.zeros((4, 4, 3)), r"a bump map's height must be a 2-D array .*got shape \(4, 4, 3\)"),
    (np.zeros((1, 8)), r"a bump map's height must be from 2×2 to 4096×4096 texels, got 1×8"),
    (np.array([[0.0, np.nan], [0.5, 0.5]]), r"a bump map's height contains NaN or infinite values"),
    (np.array([[0.0, 1.5], [0.5, 0.5]]), r"a bump map's height's values must lie in \[0, 1\] \(got 0 … 1.5\)"),
    ("no/such/height.png", r"no such height map file: no/such/height.png"),
])
def test_bad_height_maps(height, message):
    with pytest.raises(InputError, match=message):
        cs.BumpMap(height)


def test_bump_map_and_normal_map_together():
    with pytest.raises(InputError, match=r"a material has both a normal map and a bump map: choose one \(both set the shading normal\)"):
        cs.Material(normal_map=np.full((2, 2, 3), 0.5), surface=cs.BumpMap(np.full((2, 2), 0.5)))


@pytest.mark.parametrize("kwargs, message", [
    (dict(normal_map=np.zeros((4, 4, 2))), r"a material's normal_map: a texture must be an H×W×3 or H×W×4 array"),
    (dict(normal_map=np.full((2, 2, 3), np.nan)), r"a material's normal_map: a texture must not contain NaN or infinite values"),
    (dict(normal_map=np.full((2, 2, 3), 0.5), normal_scale=float("inf")), r"a material's normal_scale must be a number, got inf"),
    (dict(normal_map=np.full((2, 2, 3), 0.5), normal_map_space="world"), r"a material's normal_map_space must be 'tangent' or 'object', got 'world'"),
])
def test_bad_normal_maps(kwargs, message):
    with pytest.raises(InputError, match=message):
        cs.Material(**kwargs)


def test_bad_bump_scale():
    with pytest.raises(InputError, match=r"a bump map's scale must be a positive number, got 0.0"):
        cs.BumpMap(np.full((2, 2), 0.5), scale=0.0)
