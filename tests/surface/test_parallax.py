"""Parallax mapping (offset limiting) and parallax occlusion mapping (techniques/surface/parallax.py;
TECHNIQUES.md §16) against the real carved geometry.

The reference is reference/surface.height_field_hits: embree rays through the pixel centres against a dense
mesh of the carved height field, refined on the bilinear surface (no code shared with the slot).  What the
slot found is read two ways, neither touching its code: s.position through the "position" AOV (its foot point
on the plane is the hit's uv by Mesh.plane's layout, u = x/sx + ½, v = ½ − z/sz), and s.uv through the colour
of an unlit-by-construction material (black diffuse and ambient, emissive = a texture whose red and green
are u and v), so the GPU's own texture lookup at s.uv reports it.  Errors are in height-map texels; measured
figures print with ``pytest -s``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

import chiaroscuro as cs
from chiaroscuro.errors import InputError
from chiaroscuro.reference import raycast as rc
from chiaroscuro.reference import surface as su

SIZE = (1.0, 1.0)   # the plane (Mesh.plane): 1 mesh unit per unit of u and of v
TEXELS = 32         # the height fields are TEXELS × TEXELS
DEPTH = 0.15        # carved depth (mesh units): 4.8 texels
PIXELS = 128


def _encode_srgb(x):
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)


def _uv_texture(n=256):
    """An sRGB texture whose linear red = u and green = v at texel centres (v = 1 at the top row): its
    bilinear lookup is uv itself, to 8-bit sRGB quantisation (≤ 0.005, 0.16 texel of the height map), except
    within half a texel of the wrap seams."""
    t = (np.arange(n) + 0.5) / n
    u, v = np.meshgrid(t, t[::-1])
    return _encode_srgb(np.stack([u, v, np.zeros_like(u)], -1))


UV_TEXTURE = _uv_texture()


def _random_field(seed=3):
    """Texel-scale bumps: the linear search's hardest case (thin peaks between its samples)."""
    return np.random.default_rng(seed).random((TEXELS, TEXELS))


def _smooth_field():
    uv = su.texel_centres((TEXELS, TEXELS))
    u, v = uv[..., 0], uv[..., 1]
    return np.clip(0.55 + 0.25 * np.sin(2 * np.pi * (2 * u + v)) + 0.2 * np.cos(2 * np.pi * 3 * v), 0.0, 1.0)


def _camera(theta, azimuth=110.0, orthographic=False, distance=1.7):
    """Looking at the plane's centre from theta degrees off its normal."""
    th, az = math.radians(theta), math.radians(azimuth)
    eye = (distance * math.sin(th) * math.cos(az), distance * math.cos(th), distance * math.sin(th) * math.sin(az))
    if orthographic:
        return cs.Camera.look_at(eye, (0, 0, 0), up=(0, 0, -1), orthographic=True, ortho_height=1.0, near=0.1, far=10.0)
    return cs.Camera.look_at(eye, (0, 0, 0), up=(0, 0, -1), fov_y=36.0, near=0.1, far=10.0)


def _uv_material(surface):
    return cs.Material(diffuse=(0, 0, 0), ambient=(0, 0, 0), emissive=(1, 1, 1), emissive_texture=UV_TEXTURE, surface=surface)


def _render(material, camera, transform=None, lights=(), pixels=PIXELS):
    scene = cs.Scene()
    scene.add(cs.Mesh.plane(SIZE), material, transform=transform)
    for light in lights:
        scene.add_light(light)
    return cs.Renderer(pixels, pixels).render(scene, camera)


def _texel_error(uv, reference):
    """Per-pixel max over u, v of |uv − reference| in texels, across the tiling's wrap."""
    e = (uv - reference + 0.5) % 1.0 - 0.5
    return np.abs(e * TEXELS).max(-1)


def _found_uvs(frame, transform):
    """The slot's s.uv (from the colour) and the foot point of its s.position (from the position AOV)."""
    colour_uv = frame.color[..., :2].astype(np.float64)
    p = frame.aov("position").astype(np.float64)
    inverse = np.linalg.inv(transform)
    p = p @ inverse[:3, :3].T + inverse[:3, 3]
    return colour_uv, np.stack([p[..., 0] / SIZE[0] + 0.5, 0.5 - p[..., 2] / SIZE[1]], -1)


def _placed():
    """Rotated 30° about y, scaled 1.4 uniformly, moved: the model's scale multiplies the carved depth."""
    c, s = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
    m = np.eye(4)
    m[:3, :3] = 1.4 * np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    m[:3, 3] = (0.05, -0.1, 0.02)
    return m


def _scale_of(transform):
    return float(np.cbrt(abs(np.linalg.det(transform[:3, :3]))))


BOX_AT = np.array([[1, 0, 0, 0.1], [0, 1, 0, 0.25], [0, 0, 1, -0.05], [0, 0, 0, 1]], float)  # a caster above the plane


# --------------------------------------------------------------------------- parallax occlusion mapping


@pytest.mark.parametrize("theta, orthographic, placed", [
    (0.0, False, False), (30.0, False, False), (55.0, False, False), (45.0, True, False), (40.0, False, True),
])
def test_pom_finds_the_carved_surface_the_view_ray_hits(theta, orthographic, placed):
    height = _random_field()
    transform = _placed() if placed else np.eye(4)
    camera = _camera(theta, orthographic=orthographic, distance=1.7 * _scale_of(transform))
    frame = _render(_uv_material(cs.Parallax(height, DEPTH)), camera, transform)
    hits = su.height_field_hits(camera, PIXELS, PIXELS, SIZE, height, DEPTH, "carve", transform)
    drawn = hits["hit"] & frame.coverage
    assert drawn.sum() > 0.3 * PIXELS ** 2

    colour_uv, position_uv = _found_uvs(frame, transform)
    err_uv = _texel_error(colour_uv, hits["uv"])[drawn]
    err_position = _texel_error(position_uv, hits["uv"])[drawn]
    err_unshifted = _texel_error(hits["entry_uv"], hits["uv"])[drawn]
    print(f"\nPOM θ={theta:g}° {'ortho' if orthographic else 'persp'}{' placed' if placed else ''}: "
          f"s.uv within 1 texel {np.mean(err_uv <= 1):.4f} (p50 {np.median(err_uv):.3f}, p95 {np.percentile(err_uv, 95):.3f}); "
          f"s.position {np.mean(err_position <= 1):.4f} (p95 {np.percentile(err_position, 95):.3f}); "
          f"the mesh's own uv {np.mean(err_unshifted <= 1):.4f}")
    assert np.mean(err_uv <= 1.0) >= 0.95
    assert np.mean(err_position <= 1.0) >= 0.95
    # The carved point lies where the oracle's hit does (world distance, in texels of the placed plane).
    err_world = np.linalg.norm(frame.aov("position")[drawn] - hits["position"][drawn], axis=-1) * TEXELS / (SIZE[0] * _scale_of(transform))
    assert np.mean(err_world <= 1.0) >= 0.95


def test_pom_height_is_the_hits_height():
    """s.position's depth below the plane is (1 − h)·depth with h the oracle hit's height."""
    height = _random_field(5)
    camera = _camera(35.0)
    frame = _render(_uv_material(cs.Parallax(height, DEPTH)), camera)
    hits = su.height_field_hits(camera, PIXELS, PIXELS, SIZE, height, DEPTH, "carve")
    drawn = hits["hit"] & frame.coverage
    found_h = 1.0 + frame.aov("position")[..., 1][drawn] / DEPTH
    err = np.abs(found_h - hits["height"][drawn])
    print(f"\nPOM height of the hit: p50 {np.median(err):.4f}, p95 {np.percentile(err, 95):.4f}")
    assert np.mean(err <= 0.05) >= 0.95


# --------------------------------------------------------------------------- offset limiting


def test_offset_limiting_error_distribution():
    """Offset limiting is an approximation (one lookup, no 1/V.z): its error is reported; asserted only that it
    moves the lookup towards the true hit (a wrong sign or a missing shift does not)."""
    height = _smooth_field()
    depth = 0.08
    for theta, floor in ((20.0, 0.9), (40.0, 0.8), (55.0, 0.6)):
        camera = _camera(theta, azimuth=30.0)
        frame = _render(_uv_material(cs.Parallax(height, depth, occlusion=False)), camera)
        hits = su.height_field_hits(camera, PIXELS, PIXELS, SIZE, height, depth, "carve")
        drawn = hits["hit"] & frame.coverage
        colour_uv, position_uv = _found_uvs(frame, np.eye(4))
        err = _texel_error(colour_uv, hits["uv"])[drawn]
        err_position = _texel_error(position_uv, hits["uv"])[drawn]
        err_unshifted = _texel_error(hits["entry_uv"], hits["uv"])[drawn]
        print(f"\noffset limiting θ={theta:g}°: within 1 texel {np.mean(err <= 1):.4f}, p50 {np.median(err):.3f}, "
              f"p95 {np.percentile(err, 95):.3f}, max {err.max():.2f} texels; unshifted p50 {np.median(err_unshifted):.3f}")
        assert np.mean(err <= 1.0) >= floor
        assert np.median(err) < 0.5 * np.median(err_unshifted)
        assert np.mean(np.abs(err_position - err) <= 0.25) >= 0.95  # s.position is the point at s.uv


def test_pom_reads_the_normal_map_at_the_found_uv():
    """With a normal map the shading normal is the map's at the hit's uv (not at the mesh's uv, not the height
    field's): the normal AOV against the map decoded by hand at the oracle's uv."""
    height = _random_field(11)
    n = 64
    uv = su.texel_centres((n, n))
    tilt = 0.3 * np.sin(2 * np.pi * uv[..., 0]) + 0.2 * np.cos(2 * np.pi * uv[..., 1])
    mapped = np.stack([tilt, 0.5 * tilt, np.ones_like(tilt)], -1)
    mapped /= np.linalg.norm(mapped, axis=-1, keepdims=True)
    texels = np.round((mapped + 1.0) * 127.5).astype(np.uint8)
    unit = texels.astype(np.float64) / 255.0  # rgba8unorm, linear
    camera = _camera(45.0)
    material = cs.Material(normal_map=texels, surface=cs.Parallax(height, DEPTH))
    frame = _render(material, camera)
    hits = su.height_field_hits(camera, PIXELS, PIXELS, SIZE, height, DEPTH, "carve")
    drawn = hits["hit"] & frame.coverage

    def world_normals(at_uv):
        t = np.stack([su.height_at(unit[..., k], at_uv) for k in range(3)], -1) * 2.0 - 1.0  # bilinear, tiling
        w = np.stack([t[..., 0], t[..., 2], -t[..., 1]], -1)  # T = +x, B = +v = −z, N = +y (Mesh.plane)
        return w / np.linalg.norm(w, axis=-1, keepdims=True)

    def angles(at_uv):
        cos = np.sum(frame.aov("normal")[drawn] * world_normals(np.nan_to_num(at_uv[drawn])), -1)
        return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))

    at_hit, at_mesh_uv = angles(hits["uv"]), angles(hits["entry_uv"])
    print(f"\nPOM + normal map: angle to the map at the hit's uv p50 {np.median(at_hit):.3f}°, p95 "
          f"{np.percentile(at_hit, 95):.3f}°; at the mesh's uv p50 {np.median(at_mesh_uv):.3f}°")
    assert np.mean(at_hit <= 1.0) >= 0.95
    assert np.median(at_mesh_uv) > 4.0 * np.median(at_hit)


# --------------------------------------------------------------------------- flat field, steps


@pytest.mark.parametrize("occlusion", [True, False])
def test_flat_height_reproduces_the_unmapped_frame(occlusion):
    camera = _camera(40.0)
    lights = (cs.DirectionalLight(direction=(-0.4, -1.0, 0.3)), cs.PointLight(position=(0.3, 0.6, 0.4)))
    plain = cs.Material(diffuse=(0.7, 0.5, 0.3), specular=(0.4, 0.4, 0.4), shininess=20.0, texture=UV_TEXTURE)
    mapped = cs.Material(diffuse=(0.7, 0.5, 0.3), specular=(0.4, 0.4, 0.4), shininess=20.0, texture=UV_TEXTURE,
                         surface=cs.Parallax(np.ones((8, 8)), 0.1, occlusion=occlusion))
    a = _render(plain, camera, lights=lights, pixels=64)
    b = _render(mapped, camera, lights=lights, pixels=64)
    assert np.array_equal(a.coverage, b.coverage)
    assert np.abs(a.color - b.color).max() <= 1e-5
    drawn = a.coverage
    assert np.abs(a.aov("position")[drawn] - b.aov("position")[drawn]).max() <= 1e-6
    assert np.abs(a.aov("normal")[drawn] - b.aov("normal")[drawn]).max() <= 1e-6


def _steps_frame(theta, min_steps, max_steps):
    camera = _camera(theta, orthographic=True)  # V is the same at every pixel: one step count for all
    return _render(_uv_material(cs.Parallax(_random_field(7), DEPTH, min_steps=min_steps, max_steps=max_steps)),
                   camera, pixels=64).color


def test_steps_follow_the_view_angle():
    """n = round(mix(max_steps, min_steps, |V.z|)): near head-on (V.z = 0.9) 6.4 -> 6 of 4..28, at 60° (V.z = ½)
    halfway, 16.  (Exactly head-on every count finds the same point: the uv does not move and the chord is exact.)"""
    steep = math.degrees(math.acos(0.9))
    near_normal = _steps_frame(steep, 4, 28)
    assert np.array_equal(near_normal, _steps_frame(steep, 6, 6))
    assert not np.allclose(near_normal, _steps_frame(steep, 4, 4), atol=1e-3)
    oblique = _steps_frame(60.0, 4, 28)
    assert np.array_equal(oblique, _steps_frame(60.0, 16, 16))
    assert not np.allclose(oblique, _steps_frame(60.0, 4, 4), atol=1e-3)
    assert not np.allclose(oblique, _steps_frame(60.0, 28, 28), atol=1e-3)


# --------------------------------------------------------------------------- self-shadowing


def _shadowed_by_field(height, depth, hits, light_direction):
    """The oracle's shadow test: from each hit, does the ray towards the light meet the field before it leaves
    the carved volume (z = 1 in the reference's tangent space)?  Dense search on the bilinear surface."""
    to_tangent = su.tangent_from_model(SIZE, depth, "carve")
    wi = -np.asarray(light_direction, np.float64) / np.linalg.norm(light_direction)
    d = to_tangent[:3, :3] @ wi
    hit = hits["hit"]
    p = hits["position"][hit]
    o = p @ to_tangent[:3, :3].T + to_tangent[:3, 3]
    dirs = np.broadcast_to(d, o.shape)
    t_exit = (1.0 - o[:, 2]) / d[2]
    t_min = 1e-4 * np.ones(len(o))
    t = su.exact_height_field_hit(o, dirs, su.height_function(height), t_min, np.maximum(t_exit, 2e-4), samples=256)
    out = np.zeros(hit.shape, bool)
    out[hit] = np.isfinite(t)
    return out


def test_self_shadow_darkens_what_the_field_hides():
    """A single bump in a carved basin, lit low from one side: the pixels whose hit the bump hides from the
    light go dark (no ambient: the light is all there is), the others keep their light."""
    uv = su.texel_centres((TEXELS, TEXELS))
    r2 = ((uv[..., 0] - 0.5) ** 2 + (uv[..., 1] - 0.5) ** 2) / 0.12 ** 2
    height = 0.05 + 0.95 * np.exp(-r2)
    depth = 0.2
    light = cs.DirectionalLight(direction=(-1.0, -0.45, 0.0))  # 24° above the horizon, travelling along −x
    camera = _camera(25.0, azimuth=90.0)

    def shaded(self_shadow):
        material = cs.Material(diffuse=(0.8, 0.8, 0.8), ambient=(0, 0, 0), surface=cs.Parallax(height, depth, self_shadow=self_shadow))
        return _render(material, camera, lights=(light,)).color[..., 0]

    lit, shadowed = shaded(False), shaded(True)
    hits = su.height_field_hits(camera, PIXELS, PIXELS, SIZE, height, depth, "carve")
    hidden = _shadowed_by_field(height, depth, hits, light.direction)
    visible = hits["hit"] & ~hidden
    seen = hits["hit"] & (lit > 0.02)  # where the light reaches the surface at all (N·L > 0)
    dark = shadowed < 0.1 * np.maximum(lit, 1e-6)
    assert (hidden & seen).sum() > 300  # the configuration casts a real shadow
    frac_dark = np.mean(dark[hidden & seen])
    frac_kept = np.mean(np.abs(shadowed - lit)[visible & seen] <= 1e-5 + 1e-3 * lit[visible & seen])
    print(f"\nself-shadow: {(hidden & seen).sum()} hidden pixels, {frac_dark:.4f} of them dark; "
          f"{frac_kept:.4f} of {(visible & seen).sum()} visible ones unchanged")
    assert frac_dark >= 0.90
    assert frac_kept >= 0.90


ACNE_PIXELS = 128


def _bevelled_bricks(texels=64):
    """Bricks with concave (√) bevels down to mortar lines: the chord between two search samples runs below
    such a field, the case where a shadow march started from the refined point shadows its own surface."""
    uv = su.texel_centres((texels, texels))
    bu = (uv[..., 0] * 4 + 0.5 * (np.floor(uv[..., 1] * 8) % 2)) % 1.0
    bv = (uv[..., 1] * 8) % 1.0
    return np.sqrt(np.clip(np.minimum(np.minimum(bu, 1 - bu) * 10, np.minimum(bv, 1 - bv) * 5), 0.0, 1.0))


def test_self_shadow_does_not_shadow_the_surface_it_found():
    """Lit from 50° up, the bevels hide almost nothing: where the oracle sees the light, the self-shadowed
    frame keeps it (a march from below the field would draw dark lines across the bricks)."""
    height = _bevelled_bricks()
    depth = 0.06
    light = cs.DirectionalLight(direction=(-0.5, -0.8, -0.4))
    camera = cs.Camera.look_at((0.0, 0.55, 0.75), (0.0, 0.0, -0.1), fov_y=50.0, near=0.05, far=10.0)

    def shaded(self_shadow):
        material = cs.Material(diffuse=(0.8, 0.8, 0.8), ambient=(0, 0, 0), surface=cs.Parallax(height, depth, self_shadow=self_shadow))
        scene = cs.Scene()
        scene.add(cs.Mesh.plane(SIZE), material)
        scene.add_light(light)
        return cs.Renderer(ACNE_PIXELS, ACNE_PIXELS).render(scene, camera).color[..., 0]

    lit, shadowed = shaded(False), shaded(True)
    hits = su.height_field_hits(camera, ACNE_PIXELS, ACNE_PIXELS, SIZE, height, depth, "carve")
    visible = hits["hit"] & ~_shadowed_by_field(height, depth, hits, light.direction) & (lit > 0.02)
    false_dark = visible & (shadowed < 0.5 * lit)
    print(f"\nself-shadow acne: {false_dark.sum()} of {visible.sum()} lit pixels darkened")
    assert visible.sum() > 0.3 * ACNE_PIXELS ** 2
    assert false_dark.sum() <= 0.002 * visible.sum()


@pytest.mark.parametrize("occlusion", [True, False])
def test_shadow_maps_see_other_casters_not_the_mesh_above_the_carved_point(occlusion):
    """The light's map holds the flat mesh (parallax writes no depth), so a carved point, below it, must be
    looked up where the mesh is: with nothing else casting, shadows="map" changes nothing; a box above the
    plane still shadows it where the embree ray towards the light from the mesh point meets the box."""
    height = _random_field(13)
    light = cs.DirectionalLight(direction=(-0.3, -1.0, 0.2))
    camera = _camera(35.0)

    def frame(shadows, box):
        scene = cs.Scene(ambient=(0.0, 0.0, 0.0))
        scene.add(cs.Mesh.plane(SIZE), cs.Material(diffuse=(0.8, 0.8, 0.8), ambient=(0, 0, 0),
                                                   surface=cs.Parallax(height, 0.05, occlusion=occlusion)))
        if box:
            scene.add(cs.Mesh.box((0.3, 0.05, 0.3)), cs.Material(diffuse=(0.2, 0.2, 0.2)), transform=BOX_AT)
        scene.add_light(light)
        return cs.Renderer(96, 96).render(scene, camera, cs.Recipe(shadows=shadows) if shadows else None)

    plain, mapped = frame(None, False), frame("map", False)
    drawn = plain.coverage
    assert np.mean(np.abs(mapped.color[..., 0] - plain.color[..., 0])[drawn] <= 1e-3) >= 0.99
    shadowed = frame("map", True)
    origins, dirs, _ = rc.camera_rays(camera, 96, 96)
    t = rc.ray_plane(origins, dirs, np.zeros(3), np.array([0.0, 1.0, 0.0]))
    on_plane = origins + np.where(np.isfinite(t), t, 0.0)[..., None] * dirs
    box = trimesh.creation.box(extents=(0.3, 0.05, 0.3))  # the same box, for embree
    to_light = -np.asarray(light.direction) / np.linalg.norm(light.direction)
    blocked = np.isfinite(rc.cast_meshes([(box, BOX_AT)], on_plane + 1e-4 * to_light, np.broadcast_to(to_light, on_plane.shape))["t"])
    plane_px = drawn & (shadowed.aov("object_id") == plain.aov("object_id")) & (plain.color[..., 0] > 0.02)
    band = rc.silhouette_band(blocked, 2)
    dark = shadowed.color[..., 0] < 0.05 * plain.color[..., 0]
    assert (plane_px & blocked & ~band).sum() > 100
    assert np.mean(dark[plane_px & blocked & ~band]) >= 0.95
    assert np.mean(~dark[plane_px & ~blocked & ~band]) >= 0.99


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("kwargs, words", [
    ({"min_steps": 40, "max_steps": 16}, "max_steps"),
    ({"min_steps": 0}, "min_steps"),
    ({"max_steps": 1000}, "max_steps"),
    ({"depth": 0.0}, "depth"),
    ({"depth": float("nan")}, "depth"),
    ({"occlusion": 1}, "occlusion"),
    ({"self_shadow": "yes"}, "self_shadow"),
])
def test_bad_parallax_settings_say_what_to_fix(kwargs, words):
    with pytest.raises(InputError, match=words) as info:
        cs.Parallax(np.full((4, 4), 0.5), **({"depth": 0.05} | kwargs))
    assert "\n" not in str(info.value)


def test_parallax_needs_uvs():
    mesh = cs.Mesh(np.array([[0, 0, 0], [1, 0, 0], [0, 0, -1]], float), np.array([[0, 1, 2]]))
    with pytest.raises(InputError, match="texture coordinates"):
        cs.Scene().add(mesh, cs.Material(surface=cs.Parallax(np.full((4, 4), 0.5), 0.05)))
