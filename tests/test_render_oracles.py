"""The forward renderer against independent CPU oracles (tests/oracles/).

Every test renders small (≤ 128×96) on whatever adapter is present (lavapipe
in CI) and compares against numbers computed here without chiaroscuro's
camera, projection or shading code.  Tolerances are stated next to each
assertion; measured errors are printed (run ``pytest -s`` to see them).
Silhouette pixels are excluded as a one-pixel band computed from the
ORACLE's labels (tests/oracles/raycast.silhouette_band), never from the GPU's.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

import chiaroscuro as cs
from oracles import plane_ellipsoid as pe
from oracles import raycast as rc
from oracles import shading as sh

W, H = 128, 96
FLOAT = cs.Recipe(color_format="rgba32float")


# --------------------------------------------------------------------------- helpers (plain numpy, not math3d)


def _translate(t):
    m = np.eye(4)
    m[:3, 3] = t
    return m


def _scale(s):
    return np.diag([*np.broadcast_to(np.asarray(s, float), (3,)), 1.0])


def _rotate(axis, degrees):
    """Rodrigues rotation matrix (right-handed), written out independently of math3d."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    th = math.radians(degrees)
    m = np.eye(4)
    m[:3, :3] = np.eye(3) + math.sin(th) * k + (1 - math.cos(th)) * (k @ k)
    return m


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


EYE, TARGET, UP = (0.0, 2.5, 6.0), (0.0, 0.8, 0.0), (0.0, 1.0, 0.0)
FOV = 50.0


def _rays(camera_kind, width=W, height=H, eye=EYE, target=TARGET, fov=FOV, ortho_height=4.0):
    if camera_kind == "ortho":
        return rc.orthographic_rays(eye, target, UP, ortho_height, width, height)
    return rc.perspective_rays(eye, target, UP, fov, width, height)


# --------------------------------------------------------------------------- depth vs analytic intersection

SPHERE_C, SPHERE_R = np.array([0.3, 1.0, 0.0]), 1.0
PLANE_HALF = 200.0  # a 400×400 ground plane: its far part is clipped by far=50, its edges visible with far=None


@pytest.fixture(scope="module")
def sphere_plane_scene():
    scene = cs.Scene(background=(0, 0, 0), ambient=(0.1, 0.1, 0.1))
    scene.add(cs.Mesh.plane((2 * PLANE_HALF, 2 * PLANE_HALF)))  # id 0, at y = 0
    # Subdivision 6: facets sag at most ~5e-5·r inside the sphere, i.e. < 2e-5 relative depth here.
    scene.add(cs.Mesh.icosphere(6, SPHERE_R), transform=_translate(SPHERE_C))  # id 1
    scene.add_light(cs.DirectionalLight(direction=(-0.3, -1, -0.4)))
    return scene


@pytest.mark.parametrize("camera_kind", ["finite", "infinite", "ortho"])
def test_depth_matches_analytic_sphere_and_plane(renderer, sphere_plane_scene, camera_kind):
    # near = 0.5: depth32float resolves eye distance d to ~2^-24·d/near relative, i.e. ≤ 2.4e-5 for
    # the farthest plane pixels here (d ≤ 200), comfortably inside the 1e-4 tolerance.
    near = 0.5
    far = {"finite": 50.0, "infinite": None, "ortho": 100.0}[camera_kind]
    cam = cs.Camera.look_at(EYE, TARGET, UP, fov_y=FOV, near=near, far=far,
                            orthographic=camera_kind == "ortho", ortho_height=4.0)
    o, d, fwd = _rays(camera_kind)
    t_plane = rc.ray_plane(o, d, (0, 0, 0), (0, 1, 0), axes=((1, 0, 0), (0, 0, 1)), half_extents=(PLANE_HALF, PLANE_HALF))
    t_sphere = rc.ray_sphere(o, d, SPHERE_C, SPHERE_R)
    t, ids = rc.nearest(t_plane, t_sphere)
    depth = rc.view_depth(o, d, t, fwd, EYE)
    if far is not None:  # the far plane clips; the ortho rays start on the image plane through the eye
        ids = np.where(depth > far, -1, ids)
        depth = np.where(depth > far, np.inf, depth)

    gpu = renderer.render(sphere_plane_scene, cam).depth
    assert gpu.shape == (H, W) and gpu.dtype == np.float32
    band = rc.silhouette_band(ids, width=1)
    outside = ~band
    cov_oracle, cov_gpu = np.isfinite(depth), np.isfinite(gpu)
    mismatch = int(np.sum((cov_oracle != cov_gpu) & outside))
    both = cov_oracle & cov_gpu & outside
    rel = np.abs(gpu[both].astype(np.float64) - depth[both]) / depth[both]
    frac = float(np.mean(rel < 1e-4))
    print(f"\n[depth {camera_kind}] covered={int(cov_oracle.sum())} band={int(band.sum())} coverage mismatches "
          f"outside band={mismatch}; rel err p50={np.median(rel):.2e} p99={np.quantile(rel, 0.99):.2e} "
          f"max={rel.max():.2e}; frac<1e-4={frac:.4f}; max depth compared={depth[both].max():.1f}")
    # Tolerance: coverage identical outside the one-pixel silhouette band (also at the far-clip edge).
    assert mismatch == 0
    # Tolerance: relative depth error < 1e-4 on >= 99 % of covered pixels outside the band.
    assert frac >= 0.99
    assert both.sum() > 0.5 * cov_oracle.sum()
    # Both objects are really being compared (not just the plane).
    assert np.sum(both & (ids == 1)) > 200 and np.sum(both & (ids == 0)) > 200
    # Where nothing is covered (sky above the horizon / beyond the far plane) depth reads inf.
    assert np.all(np.isinf(gpu[~cov_oracle & outside]))


# --------------------------------------------------------------------------- object ids vs embree


def test_object_id_matches_embree_cast(renderer):
    items = [
        (cs.Mesh.plane((6, 6), (3, 3)), _translate((0, 0, 0))),
        (cs.Mesh.box((1.0, 0.6, 0.8)), _translate((1.4, 0.5, -0.5)) @ _rotate((0.3, 1, 0.2), 35) @ _scale((1.2, 1.0, 0.7))),
        (cs.Mesh.icosphere(3, 0.7), _translate((-1.0, 0.8, 0.4)) @ _scale((1.0, 1.3, 0.9))),
        (cs.Mesh.torus(0.6, 0.2, 32, 16), _translate((0.3, 0.9, 1.6)) @ _rotate((1, 0, 0), 60)),
    ]
    scene = cs.Scene()
    for mesh, m in items:
        scene.add(mesh, material=cs.Material(two_sided=not mesh.is_closed), transform=m)
    scene.add_light(cs.PointLight(position=(2, 4, 3)))
    cam = cs.Camera.look_at(EYE, TARGET, UP, fov_y=FOV, near=0.1, far=100.0)
    gpu_ids = renderer.render(scene, cam, FLOAT).aov("object_id")

    o, d, fwd = _rays("finite")
    assert rc.have_embree(), "embreex is a chiaroscuro dependency; the oracle must use it"
    hit = rc.cast_meshes([(mesh.to_trimesh(), m) for mesh, m in items], o, d, require_embree=True)
    ids = hit["object"]
    band = rc.silhouette_band(ids, width=1)
    outside = ~band
    agree = float(np.mean(gpu_ids[outside] == ids[outside]))
    present = sorted(int(k) for k in set(np.unique(ids).tolist()) - {-1})
    print(f"\n[object_id vs embree] agreement outside band={agree:.5f} ({int(outside.sum())} px, band {int(band.sum())} px), "
          f"ids present={present}, total disagreeing incl. band={int(np.sum(gpu_ids != ids))}")
    assert gpu_ids.dtype == np.int32
    assert present == [0, 1, 2, 3]  # the camera sees all four objects
    # Tolerance: >= 99.5 % of pixels outside the one-pixel oracle silhouette band agree.
    assert agree >= 0.995
    # The GPU's depth agrees with the embree hit distance too (relative 1e-4 on >= 99 % of shared pixels).
    frame = renderer.render(scene, cam, FLOAT)
    depth_o = rc.view_depth(o, d, hit["t"], fwd, EYE)
    both = outside & np.isfinite(depth_o) & np.isfinite(frame.depth) & (frame.aov("object_id") == ids)
    rel = np.abs(frame.depth[both] - depth_o[both]) / depth_o[both]
    print(f"[depth vs embree] p99 rel={np.quantile(rel, 0.99):.2e} max={rel.max():.2e}")
    assert np.mean(rel < 1e-4) >= 0.99


# --------------------------------------------------------------------------- Blinn-Phong colour
#
# Oracle choice: the ORACLE's own geometry.  Positions and normals come from the analytic
# intersection of each pixel's ray with the true surfaces (a plane and an ellipsoid = unit sphere
# under a rotated, non-uniformly scaled model matrix), not from the GPU's depth or aov("normal").
# That way the test also checks the model matrix, the normal matrix (inverse transpose) and the
# normal interpolation instead of trusting the GPU's own AOVs, which would share their bugs.
# The price is the tessellation of the icosphere: with radial vertex normals, the interpolated
# normal at a facet point p is exactly normalize(M^-T·p_obj), so the GPU normal and the analytic
# one differ only because the facet point sits up to the sagitta s inside the surface along the
# same ray: |ΔN| ≲ s·tanθ/r.  Subdivision 5 has s ≈ 2e-4·r; restricting the comparison to
# pixels with N·V > 0.3 (tanθ < 3.2) bounds |ΔN| < 7e-4, i.e. < 1e-3 in diffuse and ≲ 3e-3 in a
# shininess-32 highlight (|d cos^s/dθ| ≤ √s·e^-½ ≈ 3.4) at unit radiance: inside 2/255 = 7.8e-3.

ELLIPSOID = _translate((0.2, 1.0, 0.0)) @ _rotate((0.2, 0.3, 1.0), 30) @ _scale((1.1, 0.8, 0.9))
PLANE_SIZE = 4.0
SHADE_EYE, SHADE_TARGET = (0.0, 2.2, 4.2), (0.0, 0.6, 0.0)
TOL = 2.0 / 255.0


def _shading_scene(lights, plane_material, sphere_material, ambient=(0.08, 0.07, 0.06)):
    return pe.scene(plane_material, sphere_material, ELLIPSOID, lights, ambient, PLANE_SIZE)


def _shading_oracle(scene, plane_material, sphere_material, texture=None):
    """(colour H×W×3, compare-mask H×W) from the analytic geometry and the numpy formula."""
    d, p, n, ids, _ = pe.hits(SHADE_EYE, SHADE_TARGET, UP, FOV, W, H, ELLIPSOID, PLANE_SIZE)
    color = np.zeros((H, W, 3))
    for k, mat in ((0, plane_material), (1, sphere_material)):
        sel = ids == k
        tex = None
        if k == 0 and texture is not None:
            uv = np.stack([p[sel][:, 0] / PLANE_SIZE + 0.5, 0.5 - p[sel][:, 2] / PLANE_SIZE], -1)  # u along +x, v along −z
            tex = sh.sample_bilinear_repeat(texture, uv, v_up=True)
        color[sel] = sh.blinn_phong(p[sel], n[sel], SHADE_EYE, mat, scene.lights, scene.ambient, texture_rgb=tex)
    color[ids < 0] = scene.background
    return color, pe.compared(d, n, ids)


def _compare_shading(renderer, name, lights, plane_material, sphere_material, texture=None, min_range=0.05):
    scene = _shading_scene(lights, plane_material, sphere_material)
    cam = cs.Camera.look_at(SHADE_EYE, SHADE_TARGET, UP, fov_y=FOV, near=0.1, far=50.0)
    gpu = renderer.render(scene, cam, FLOAT).color
    assert gpu.dtype == np.float32 and gpu.shape == (H, W, 4)
    oracle, mask = _shading_oracle(scene, plane_material, sphere_material, texture)
    diff = np.abs(gpu[..., :3].astype(np.float64) - oracle)[mask]
    worst = diff.max()
    print(f"\n[shading {name}] compared {int(mask.sum())} px; |Δ| mean={diff.mean():.2e} p99={np.quantile(diff, 0.99):.2e} "
          f"max={worst:.2e} (= {worst * 255:.2f}/255); oracle range {oracle[mask].min():.3f}..{oracle[mask].max():.3f}")
    assert mask.sum() > 0.3 * W * H
    # The scene really varies (a constant image would make the check vacuous).
    assert np.ptp(oracle[mask]) > min_range
    # Tolerance: |Δ| <= 2/255 in linear float colour at every compared pixel (all covered pixels
    # outside the one-pixel silhouette band with N·V > 0.3).
    assert worst <= TOL
    return gpu, oracle, mask


MAT_SPHERE = cs.Material(diffuse=(0.8, 0.35, 0.2), specular=(0.6, 0.6, 0.6), shininess=32.0, emissive=(0.02, 0.0, 0.03))
MAT_PLANE = cs.Material(diffuse=(0.6, 0.65, 0.7), ambient=(0.3, 0.3, 0.3), specular=(0.2, 0.2, 0.2), shininess=16.0)


def test_shading_point_light_with_attenuation(renderer):
    lights = [cs.PointLight(position=(1.5, 2.5, 2.0), color=(1.0, 0.9, 0.8), intensity=3.0, attenuation=(1.0, 0.3, 0.25))]
    _compare_shading(renderer, "point+attenuation", lights, MAT_PLANE, MAT_SPHERE)


def test_shading_directional_light(renderer):
    lights = [cs.DirectionalLight(direction=(-0.4, -1.0, -0.6), color=(0.9, 0.95, 1.0), intensity=0.9)]
    _compare_shading(renderer, "directional", lights, MAT_PLANE, MAT_SPHERE)


def test_shading_spot_light_cone(renderer):
    # The cone (inner 12°, outer 24°) aimed at the plane beside the sphere: lit disc, smoothstep rim, dark outside.
    lights = [cs.SpotLight(position=(0.8, 3.0, 1.5), direction=(-0.3, -1.0, -0.2), color=(1.0, 1.0, 0.9), intensity=2.5,
                           inner_angle=12.0, outer_angle=24.0, attenuation=(1.0, 0.05, 0.02))]
    gpu, oracle, mask = _compare_shading(renderer, "spot", lights, MAT_PLANE, MAT_SPHERE)
    # The cone edge is inside the compared region: both fully lit and unlit (ambient-only) plane pixels exist.
    lum = oracle[mask].sum(-1)
    assert lum.max() > 1.0 and lum.min() < 0.2


def test_shading_specular_highlight(renderer):
    # A tight highlight (shininess 96) from a light near the mirror direction of the view.
    sphere = cs.Material(diffuse=(0.1, 0.2, 0.6), specular=(1.0, 1.0, 1.0), shininess=96.0)
    lights = [cs.PointLight(position=(0.5, 3.5, 3.5), color=(1, 1, 1), intensity=1.5)]
    gpu, oracle, mask = _compare_shading(renderer, "specular", lights, MAT_PLANE, sphere)
    assert oracle[mask].max() > 1.0  # the highlight is really there (and unclamped in the float target)


def test_shading_many_lights(renderer):
    lights = [
        cs.PointLight(position=(2.0, 2.0, 2.0), color=(1.0, 0.2, 0.2), intensity=1.0, attenuation=(1.0, 0.2, 0.1)),
        cs.PointLight(position=(-2.0, 1.5, 1.0), color=(0.2, 1.0, 0.2), intensity=1.2, attenuation=(0.5, 0.0, 0.3)),
        cs.PointLight(position=(0.0, 0.4, 2.5), color=(0.2, 0.3, 1.0), intensity=0.8, attenuation=(1.0, 0.5, 0.0)),
        cs.PointLight(position=(0.0, 4.0, -1.0), color=(1.0, 1.0, 1.0), intensity=0.6),
        cs.DirectionalLight(direction=(1.0, -1.0, 0.0), color=(0.3, 0.3, 0.2), intensity=0.7),
        cs.DirectionalLight(direction=(0.0, -0.5, -1.0), color=(0.1, 0.2, 0.3), intensity=1.0),
        cs.DirectionalLight(direction=(-1.0, -0.2, 0.3), color=(0.4, 0.1, 0.3), intensity=0.5),
        cs.SpotLight(position=(-1.0, 3.0, 1.0), direction=(0.3, -1.0, -0.3), color=(1.0, 0.8, 0.4), intensity=1.5,
                     inner_angle=10.0, outer_angle=20.0, attenuation=(1.0, 0.1, 0.05)),
        cs.SpotLight(position=(1.5, 2.0, -1.0), direction=(-0.6, -0.7, 0.4), color=(0.5, 0.9, 1.0), intensity=2.0,
                     inner_angle=25.0, outer_angle=35.0),
        cs.SpotLight(position=(0.0, 5.0, 0.0), direction=(0.0, -1.0, 0.0), color=(0.6, 0.6, 0.6), intensity=1.0,
                     inner_angle=0.0, outer_angle=15.0),
    ]
    assert len(lights) >= 8
    _compare_shading(renderer, f"{len(lights)} lights", lights, MAT_PLANE, MAT_SPHERE)


def test_shading_textured_plane(renderer):
    # An 8×8-texel checker with a coloured gradient, magnified (each texel covers ≥ ~8 px), so
    # bilinear filtering of level 0 is what the sampler does; sRGB texels are decoded to linear
    # before filtering (rgba8unorm-srgb).  Lavapipe's 8-bit sub-texel weights give ≤ 1/256 of the
    # texel contrast (≤ 2.5e-3 here), inside the 2/255 tolerance.
    n = 8
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    texels = np.zeros((n, n, 4), np.uint8)
    texels[..., 0] = np.where((i + j) % 2 == 0, 230, 60)
    texels[..., 1] = (40 + 25 * j).astype(np.uint8)  # varies along u (columns)
    texels[..., 2] = (40 + 25 * i).astype(np.uint8)  # varies along rows (v): catches a flipped v
    texels[..., 3] = 255
    plane = cs.Material(diffuse=(1.0, 1.0, 1.0), ambient=(0.2, 0.2, 0.2), specular=(0.1, 0.1, 0.1), shininess=8.0, texture=texels)
    lights = [cs.DirectionalLight(direction=(-0.2, -1.0, -0.3), intensity=0.8),
              cs.PointLight(position=(-1.0, 2.0, 1.5), intensity=1.0, attenuation=(1.0, 0.0, 0.2))]
    _compare_shading(renderer, "textured plane", lights, plane, MAT_SPHERE, texture=texels)


# --------------------------------------------------------------------------- 8-bit sRGB image


def test_image_is_srgb_encoding_of_clamped_color(renderer):
    lights = [cs.PointLight(position=(1.0, 2.0, 2.0), intensity=4.0, attenuation=(1.0, 0.0, 0.3)),  # over-exposes: clamps
              cs.DirectionalLight(direction=(0.3, -1.0, -0.2), color=(0.2, 0.3, 0.6), intensity=0.5)]
    scene = _shading_scene(lights, MAT_PLANE, MAT_SPHERE)
    scene.background = (0.3, 0.02, 0.6)
    cam = cs.Camera.look_at(SHADE_EYE, SHADE_TARGET, UP, fov_y=FOV, near=0.1, far=50.0)
    frame = renderer.render(scene, cam, FLOAT)
    color = frame.color.astype(np.float64)
    image = frame.image_array()
    expected = np.round(sh.linear_to_srgb(np.clip(color[..., :3], 0.0, 1.0)) * 255.0)
    diff = np.abs(image[..., :3].astype(np.int64) - expected)
    print(f"\n[image vs sRGB(clamp(color))] max |Δ|={int(diff.max())} LSB, {100 * np.mean(diff > 0):.2f}% px off by 1, "
          f"{100 * np.mean(color[..., :3] > 1):.1f}% channels > 1 (clamped)")
    assert image.dtype == np.uint8 and image.shape == (H, W, 4)
    assert np.mean(color[..., :3] > 1.0) > 0.01  # clamping is exercised
    # Tolerance: every channel of every pixel within 1 LSB of the sRGB encoding of clamp(color, 0, 1).
    assert diff.max() <= 1
    assert np.all(image[..., 3] == 255)
    pil = frame.image()
    assert pil.size == (W, H) and np.array_equal(np.asarray(pil), image)


# --------------------------------------------------------------------------- infinite projection


def test_infinite_far_plane_keeps_far_geometry(renderer):
    # P-infinity in reversed-Z WebGPU form: z_ndc = near/d, so directions (w = 0) land exactly on
    # z_ndc = 0 (the far end) and every finite point in front is drawn, however far.  depth32float
    # resolves near/d to 2^-24 relative (the old 1 − near/d form: ~6e-8·d/near, 6e-4 at d/near = 1e4),
    # so the tolerance is 2e-5 relative for the (flat, exact) wall whatever d/near (float32 vertex and
    # interpolation round-off); the sphere adds its facets' departure from the analytic sphere (< 1e-4).
    near = 10.0
    eye, target = (0.0, 0.0, 0.0), (0.0, 0.0, -1.0)
    cam = cs.Camera.look_at(eye, target, UP, fov_y=40.0, near=near, far=None)
    proj = cam.projection(W, H)
    for direction in ([0.0, 0.0, -1.0, 0.0], [0.3, -0.2, -1.0, 0.0]):
        clip = proj @ np.array(direction)
        assert clip[3] > 0 and clip[2] == 0.0
    clip = proj @ np.array([0.0, 0.0, -1e5, 1.0])
    assert 0.0 < clip[2] / clip[3] < 1.0

    wall_m = _translate((0.0, 0.0, -1e5)) @ _rotate((0, 1, 0), 25) @ _rotate((1, 0, 0), 90)  # faces +z, tilted 25°
    wall_n = wall_m[:3, :3] @ np.array([0.0, 1.0, 0.0])
    ball_c, ball_r = np.array([-150.0, 80.0, -1e3]), 120.0
    scene = cs.Scene()
    scene.add(cs.Mesh.plane((6e4, 6e4)), transform=wall_m)  # id 0: covers the middle of the view only
    scene.add(cs.Mesh.icosphere(5, 1.0), transform=_translate(ball_c) @ _scale(ball_r))  # id 1
    frame = renderer.render(scene, cam)
    gpu = frame.depth

    o, d, fwd = rc.perspective_rays(eye, target, UP, 40.0, W, H)
    t_wall = rc.ray_plane(o, d, wall_m[:3, 3], wall_n, axes=(wall_m[:3, 0], wall_m[:3, 2]), half_extents=(3e4, 3e4))
    t, ids = rc.nearest(t_wall, rc.ray_sphere(o, d, ball_c, ball_r))
    depth = rc.view_depth(o, d, t, fwd, eye)
    outside = ~rc.silhouette_band(ids)
    assert np.array_equal(np.isfinite(gpu[outside]), np.isfinite(depth[outside]))
    for k, name, tolerance in ((0, "wall at 1e5", 2e-5), (1, "sphere at 1e3", 1e-4)):
        sel = outside & (ids == k)
        rel = np.abs(gpu[sel] - depth[sel]) / depth[sel]
        print(f"\n[infinite far, near={near}] {name}: {int(sel.sum())} px, depth {depth[sel].min():.4g}..{depth[sel].max():.4g}, "
              f"rel err max={rel.max():.2e} p99={np.quantile(rel, 0.99):.2e}")
        assert sel.sum() > 300
        assert np.all(np.isfinite(gpu[sel]))
        # Tolerance: relative depth error below `tolerance` at every covered pixel outside the silhouette band.
        assert rel.max() < tolerance
    assert np.any(~np.isfinite(depth) & outside)  # background around the wall stays inf
    # The same wall with a finite far plane (1e4) is clipped away entirely.
    clipped = renderer.render(scene, cam.with_far(1e4)).depth
    assert not np.any(np.isfinite(clipped[outside & (ids == 0)]))


# --------------------------------------------------------------------------- loaders


def _blob():
    """An asymmetric closed blob (float32-representable vertices), so axis swaps or flips show."""
    tm = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    v = np.asarray(tm.vertices, np.float64)
    v = v * np.array([1.3, 0.8, 0.9]) + 0.15 * np.sin(3.0 * v[:, [1, 2, 0]])
    v = v.astype(np.float32).astype(np.float64)
    return v, np.asarray(tm.faces, np.int64)


@pytest.mark.parametrize("ext", ["obj", "ply", "stl", "glb"])
def test_loaded_mesh_renders_like_the_original_arrays(renderer, tmp_path, ext):
    v, f = _blob()
    path = tmp_path / f"blob.{ext}"
    trimesh.Trimesh(vertices=v, faces=f, process=False).export(path)
    cam = cs.Camera.look_at((1.1, 1.3, 2.5), (0.0, 0.0, 0.0), UP, fov_y=45.0, near=0.1, far=20.0)

    def depth_of(mesh):
        scene = cs.Scene()
        scene.add(mesh, transform=_translate((0.1, 0.0, 0.0)))
        return renderer.render(scene, cam).depth

    reference = depth_of(cs.Mesh(v, f))
    loaded_mesh = cs.load_mesh(path)
    loaded = depth_of(loaded_mesh)
    same = np.isfinite(reference) & np.isfinite(loaded)
    rel = np.abs(loaded[same] - reference[same]) / reference[same]
    print(f"\n[load {ext}] {loaded_mesh.triangle_count} triangles, coverage mismatches={int(np.sum(np.isfinite(reference) != np.isfinite(loaded)))}, "
          f"max rel depth diff={rel.max():.2e}")
    assert loaded_mesh.triangle_count == len(f)
    assert np.isfinite(reference).sum() > 0.2 * W * H
    # Tolerance: identical coverage and max |Δdepth|/depth < 1e-5 (files store float32 or ≥ 8 decimals).
    assert np.array_equal(np.isfinite(reference), np.isfinite(loaded))
    assert rel.max() < 1e-5


# --------------------------------------------------------------------------- lazy frames and double buffering


def test_three_live_frames_each_keep_their_own_result(renderer, sphere_plane_scene):
    cams = [cs.Camera.look_at(eye, TARGET, UP, fov_y=FOV, near=0.5, far=50.0)
            for eye in ((0.0, 2.5, 6.0), (4.0, 1.5, 3.0), (-3.0, 4.0, 2.0))]
    # References: each rendered and read back at once, before the next render.
    refs = []
    for cam in cams:
        f = renderer.render(sphere_plane_scene, cam, FLOAT)
        refs.append((f.depth.copy(), f.color.copy(), f.image_array().copy()))
        del f
    # Now render all three, keep every Frame, read only afterwards (the first is evicted by the third).
    frames = [renderer.render(sphere_plane_scene, cam, FLOAT) for cam in cams]
    # Guard that the eviction path is what this test exercises: two target sets per format,
    # so the third render made the first frame copy its data out (Frame._evict).
    assert frames[0]._targets is None and frames[2]._targets is not None
    for k, (frame, (ref_depth, ref_color, ref_image)) in enumerate(zip(frames, refs)):
        assert np.array_equal(frame.depth, ref_depth, equal_nan=True), f"frame {k} depth"
        assert np.array_equal(frame.color, ref_color), f"frame {k} colour"
        assert np.array_equal(frame.image_array(), ref_image), f"frame {k} image"
        assert "scene" in frame.timings["passes"] or not frame.timings["passes"]
    # The three views really differ (a frame showing another's data would be caught above).
    assert not np.array_equal(refs[0][0], refs[1][0]) and not np.array_equal(refs[1][0], refs[2][0])
    # And each depth is the analytic one for its own camera (same oracle as the depth test, 1e-4 on 99 %).
    for k, cam in enumerate(cams):
        eye = cam.eye
        o, d, fwd = rc.perspective_rays(eye, TARGET, UP, FOV, W, H)
        t_plane = rc.ray_plane(o, d, (0, 0, 0), (0, 1, 0), axes=((1, 0, 0), (0, 0, 1)), half_extents=(PLANE_HALF, PLANE_HALF))
        t, ids = rc.nearest(t_plane, rc.ray_sphere(o, d, SPHERE_C, SPHERE_R))
        depth = rc.view_depth(o, d, t, fwd, eye)
        ok = ~rc.silhouette_band(ids) & np.isfinite(depth) & (depth < 50.0) & np.isfinite(frames[k].depth)
        rel = np.abs(frames[k].depth[ok] - depth[ok]) / depth[ok]
        print(f"\n[lazy frame {k}] {int(ok.sum())} px, rel depth err p99={np.quantile(rel, 0.99):.2e}")
        assert np.mean(rel < 1e-4) >= 0.99


def test_timings_report_the_scene_pass(renderer, sphere_plane_scene):
    frame = renderer.render(sphere_plane_scene, cs.Camera.look_at(EYE, TARGET, UP))
    timings = frame.timings
    print(f"\n[timings] {timings}")
    assert set(timings) >= {"passes", "gpu_ms", "cpu_encode_ms"}
    assert "scene" in timings["passes"]
    assert timings["passes"]["scene"] >= 0.0
    assert timings["cpu_encode_ms"] > 0.0
    assert timings["gpu_ms"] >= timings["passes"]["scene"] - 1e-9
