"""Surface slot "distance-map" (techniques/surface/distance_map.py): sphere tracing the distance volume.

References that share no code with the slot: embree ray casts against the carved bilinear surface
(reference/surface.height_field_hits, mode="carve"), analytic ray-plane intersections for a flat carved
floor, and a numpy replica of the fixed march (scipy.ndimage.map_coordinates, order=1) on the same volume
(it checks the GPU's march, not the bake).  The renderer's pixel-centre convention is reference/raycast's.
Measured errors print with ``pytest -s``.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import map_coordinates

import chiaroscuro as cs
from chiaroscuro.errors import InputError
from chiaroscuro.reference import raycast as rc
from chiaroscuro.reference import surface as su
from chiaroscuro.techniques.surface import height_fields as hf
from chiaroscuro.techniques.surface.distance_map import material_volume, volume_texels

SIZE = (2.0, 1.5)  # Mesh.plane: x across sx (+u), z across sz (v along −z)
W, H = 96, 72      # pixels
#: Looking down at the plane 35° off its normal (the 1-texel oracle holds for views < 60° off the normal).
OBLIQUE = cs.Camera.look_at((0.0, 1.9, 1.35), (0.0, -0.1, 0.0), fov_y=50.0, near=0.1, far=20.0)
#: Grazing: 78° off the normal at the centre; rays entering near the far edge leave through the open side.
GRAZING = cs.Camera.look_at((0.0, 0.42, 2.2), (0.0, -0.05, 0.0), fov_y=22.0, near=0.1, far=20.0)
#: Parallel rays (the view ray is the camera's axis, not the line from the eye).
ORTHOGRAPHIC = cs.Camera.look_at((0.6, 1.6, 1.6), (0.0, -0.1, 0.0), near=0.1, far=20.0, orthographic=True, ortho_height=1.6)


def _field():
    return hf.sines(32)


def _scene(height, depth, iterations=16, slices=16, two_sided=False):
    scene = cs.Scene()
    material = cs.Material(diffuse=(0.7, 0.6, 0.5), two_sided=two_sided,
                           surface=cs.DistanceMapped(height, depth=depth, iterations=iterations, slices=slices))
    scene.add(cs.Mesh.plane(SIZE), material, name="carved")
    scene.add_light(cs.DirectionalLight(direction=(-0.3, -1.0, -0.4)))
    return scene


def _render(scene, camera, w=W, h=H):
    frame = cs.Renderer(w, h).render(scene, camera)
    return frame, frame.aov("position"), frame.depth


def _uv_of_world(p):
    """The plane's foot-point uv of world points (Mesh.plane's layout: u = x/sx + ½, v = ½ − z/sz)."""
    return np.stack([p[..., 0] / SIZE[0] + 0.5, 0.5 - p[..., 2] / SIZE[1]], -1)


def _texel_error(uv_a, uv_b, shape):
    """|Δuv| in height-map texels (u scaled by W, v by H of the map)."""
    d = (uv_a - uv_b) * np.array([shape[1], shape[0]])
    return np.linalg.norm(d, axis=-1)


# --------------------------------------------------------------------------- a flat carved floor, analytic


@pytest.mark.parametrize("camera, iterations", [(OBLIQUE, 16), (GRAZING, 64), (ORTHOGRAPHIC, 16)],
                         ids=["oblique", "grazing", "orthographic"])
def test_flat_floor_is_hit_where_the_ray_meets_the_plane_depth_below(camera, iterations):
    """h ≡ 0: the carved surface is the plane y = −depth; the march must converge onto it, never pass it
    (below the lowest slice's centre the volume's value is clamped, not the floor's distance).  Over a
    flat floor each step leaves (1 − cos θ) of the way: 64 steps converge at 78° off the normal."""
    depth = 0.3
    frame, position, distance = _render(_scene(np.zeros((16, 16), np.float32), depth, iterations), camera)
    origins, dirs, forward = rc.camera_rays(camera, W, H)
    t = rc.ray_plane(origins, dirs, (0.0, -depth, 0.0), (0.0, 1.0, 0.0))
    # Hull semantics: the ray must come down through the base plane inside its extent, and meet the floor
    # below the extent too (the volume's sides are open).
    t_top = rc.ray_plane(origins, dirs, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), axes=((1, 0, 0), (0, 0, 1)),
                         half_extents=(SIZE[0] / 2, SIZE[1] / 2))
    foot = origins + np.where(np.isfinite(t), t, 0.0)[..., None] * dirs
    inside = np.all(np.abs(foot[..., [0, 2]]) <= np.array(SIZE) / 2, -1)
    hit = np.isfinite(t_top) & np.isfinite(t) & inside
    drawn = np.isfinite(distance)
    both = hit & drawn
    err = np.abs(position[both] - foot[both]).max()
    eye = origins if camera.orthographic else np.linalg.inv(np.asarray(camera.view, np.float64))[:3, 3]
    d_err = np.abs(distance[both] - np.einsum("...i,i", foot - eye, forward)[both]).max()
    mismatch = (hit != drawn).mean()
    print(f"\nflat floor: {both.sum()} px, max |Δposition| {err:.2e}, max |Δdepth| {d_err:.2e}, coverage mismatch {mismatch:.4f}")
    assert both.sum() > 0.1 * W * H
    assert err < 2e-3 and d_err < 2e-3
    assert mismatch < 0.01  # only pixels whose centre lies within float error of an edge


# --------------------------------------------------------------------------- vs embree on the carved surface


def _oracle(camera, height, depth, w=W, h=H):
    return su.height_field_hits(camera, w, h, SIZE, height, depth, mode="carve")


def test_hits_match_embree_on_the_carved_surface():
    """Per pixel, the traced hit's uv (its foot on the base plane) within 1 texel of embree's first hit on the
    carved bilinear surface for most pixels, the traced depth close to the ray-cast one."""
    height, depth = _field(), 0.3
    frame, position, distance = _render(_scene(height, depth), OBLIQUE)
    ref = _oracle(OBLIQUE, height, depth)
    both = ref["hit"] & np.isfinite(distance)
    err = _texel_error(_uv_of_world(position[both]), ref["uv"][both], height.shape)
    # The traced depth's error in texels (world length of one texel along u): the march stops within about
    # a voxel of the surface (trilinear distances over an unsigned field reach 0 up to a voxel inside it).
    depth_err = np.abs(distance[both] - ref["distance"][both]) / (SIZE[0] / height.shape[1])
    within = (err <= 1.0).mean()
    print(f"\nvs embree (oblique, 16 iterations, 32×32 sines, depth {depth} = "
          f"{depth * height.shape[1] / SIZE[0]:.2f} texels): {both.sum()} px, within 1 texel {within:.4f}, "
          f"texel error median {np.median(err):.3f} p95 {np.percentile(err, 95):.3f} p99 {np.percentile(err, 99):.3f} "
          f"max {err.max():.3f}; depth error (texels) median {np.median(depth_err):.3f} p99 {np.percentile(depth_err, 99):.3f} "
          f"max {depth_err.max():.3f}")
    assert both.sum() > 0.2 * W * H
    assert within >= 0.98
    assert np.median(err) < 0.25
    assert np.percentile(depth_err, 99) < 1.0


def test_grazing_misses_are_discarded_and_hits_kept():
    """At grazing angles rays entering near the far edge leave through the open side before meeting the
    carved surface: the oracle's misses inside the hull must be discarded, its hits drawn.  The 16 fixed
    steps converge slowly along rays grazing a ridge, so the carved silhouette may sit up to 2 px off."""
    height, depth = _field(), 0.3
    frame, position, distance = _render(_scene(height, depth, iterations=16), GRAZING)
    ref = _oracle(GRAZING, height, depth)
    hull = np.isfinite(ref["entry_uv"][..., 0])
    drawn = np.isfinite(distance)
    misses = (hull & ~ref["hit"]).sum()
    rates = []
    for band in (0, 1, 2):
        away = ~rc.silhouette_band(ref["hit"], band) if band else np.ones_like(hull)
        rates.append(((hull & ~ref["hit"] & drawn & away).sum(), (hull & ref["hit"] & ~drawn & away).sum()))
    print(f"\ngrazing (78° off the normal, 16 iterations): {hull.sum()} hull px, {misses} oracle misses inside the hull; "
          + "; ".join(f"{'all px' if b == 0 else f'outside a {b}-px band'}: misses drawn {m} ({m / hull.sum():.4f} of "
                      f"the hull), hits discarded {k} ({k / hull.sum():.4f})" for b, (m, k) in enumerate(rates)))
    assert misses > 0.03 * hull.sum()  # the view does reach past the open side
    assert rates[2] == (0, 0)
    assert sum(rates[0]) <= 0.08 * hull.sum()


# --------------------------------------------------------------------------- the GPU's march, replicated


def _replica_march(volume, start_uv, dir_world, depth_texels, iterations, shape):
    """The slot's fixed march in numpy: p from (u·W, v·H, depth_texels) along the view ray in the volume's
    texel metric (Mesh.plane: T = +x, B = −z, N = +y), trilinear samples by map_coordinates(order=1),
    wrapping in u, v, clamped in z and bounded beyond the outer slice centres by the Lipschitz property;
    every ray takes all `iterations` steps (the slot has no early stop)."""
    slices, rows, cols = volume.shape
    padded = np.pad(volume, ((0, 0), (1, 1), (1, 1)), mode="wrap")
    view = np.stack([dir_world[:, 0], -dir_world[:, 2], dir_world[:, 1]], -1)
    lengths = np.array([SIZE[0] / shape[1], SIZE[1] / shape[0], SIZE[0] / shape[1]])
    d = view / lengths
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    p = np.concatenate([start_uv * np.array([cols, rows]), np.full((len(d), 1), depth_texels)], -1)
    half = 0.5 * depth_texels / slices
    for _ in range(iterations):
        s, t, r = p[:, 0] / cols, 1.0 - p[:, 1] / rows, p[:, 2] / depth_texels
        k = np.clip(r * slices - 0.5, 0.0, slices - 1)
        j = np.mod(t * rows - 0.5, rows) + 1.0
        i = np.mod(s * cols - 0.5, cols) + 1.0
        dist = map_coordinates(padded, [k, j, i], order=1, mode="nearest")
        beyond = np.abs(p[:, 2] - np.clip(p[:, 2], half, depth_texels - half))
        dist = np.maximum(dist - beyond, 0.0)
        p = p + d * dist[:, None]
    return p[:, :2] / np.array([cols, rows])


@pytest.mark.parametrize("iterations", [4, 16])
def test_gpu_march_matches_a_cpu_replica(iterations):
    height, depth = hf.bricks(32, rows=4, columns=2), 0.3
    scene = _scene(height, depth, iterations=iterations)
    frame, position, distance = _render(scene, OBLIQUE)
    obj = scene.objects[0]
    volume = volume_texels(material_volume(obj.material.surface, obj.mesh))[..., 0].astype(np.float32)
    origins, dirs, _ = rc.camera_rays(OBLIQUE, W, H)
    ref = _oracle(OBLIQUE, height, depth)  # only its entry_uv: where the pixel's ray crosses the base plane
    drawn = np.isfinite(distance) & np.isfinite(ref["entry_uv"][..., 0])
    uv = _replica_march(volume, ref["entry_uv"][drawn], dirs[drawn], depth * height.shape[1] / SIZE[0], iterations,
                        height.shape)
    delta = np.abs(_uv_of_world(position[drawn]) - uv).max(-1)
    print(f"\nGPU march vs CPU replica ({iterations} iterations): {drawn.sum()} px, |Δuv| median {np.median(delta):.2e} "
          f"p99 {np.percentile(delta, 99):.2e} max {delta.max():.2e}")
    assert drawn.sum() > 0.2 * W * H
    assert delta.max() < 1e-4


# --------------------------------------------------------------------------- shadows on the traced surface


def _shadow_scene():
    """The carved plane under a low sun and a box floating over it: the box's shadow falls on the carved
    surface up to depth·cot(elevation) away from where it falls on the hull."""
    scene = _scene(_field(), 0.3)
    scene.lights[0] = cs.DirectionalLight(direction=(-1.0, -0.7, -0.3))
    scene.add(cs.Mesh.box((0.5, 0.1, 0.5)), cs.Material(diffuse=(0.3, 0.6, 0.3)), name="blocker",
              transform=cs.math3d.translate((0.45, 0.45, 0.1)))
    return scene


def _sunlit(scene, points, depth):
    """Whether each world point sees the sun past the blocker and past the carved relief itself (embree on the
    box; reference/surface.py's carved plane, from below its top, for the relief's own shadow)."""
    lit = np.ones(points.shape[:-1], bool)
    ok = np.all(np.isfinite(points), -1)
    blocker = scene.objects[1]
    to_sun = -np.asarray(scene.lights[0].direction, np.float64)
    to_sun = np.broadcast_to(to_sun / np.linalg.norm(to_sun), points[ok].shape)
    t = rc.cast_meshes([(blocker.mesh.to_trimesh(), blocker.transform)], points[ok], to_sun, require_embree=True)["t"]
    # from just above the relief's triangle grid (16 steps per texel: within 2e-4 of the bilinear surface)
    relief = su.cast_height_field(points[ok] + 2e-3 * to_sun, to_sun, scene.objects[0].material.surface.height, SIZE,
                                  depth, mode="carve", hull=False, resolution=16)["hit"]
    lit[ok] = ~np.isfinite(t) & ~relief
    return lit


@pytest.mark.parametrize("in_pass", [True, False], ids=["in-pass lookup", "full-screen lookup"])
def test_shadow_maps_shadow_the_traced_surface(monkeypatch, in_pass):
    """The light pass traces the distance map too (shadow_map._face_bundle), and both lookups read the traced
    point: the box's shadow and the relief's own shadow fall where embree says, on the carved surface."""
    from chiaroscuro.techniques.shadows import shadow_map

    monkeypatch.setattr(shadow_map, "LOOKUP_IN_SHADING", in_pass)
    scene, w, h = _shadow_scene(), 128, 96
    frame = cs.Renderer(w, h).render(scene, OBLIQUE, cs.Recipe(shadows="map", shadow_map_size=2048))
    ref = _oracle(OBLIQUE, scene.objects[0].material.surface.height, 0.3, w, h)
    lit = _sunlit(scene, ref["position"], 0.3)
    ids = frame.aov("object_id")
    keep = (ids == 0) & ref["hit"] & ~rc.silhouette_band(ids, 1) & ~rc.silhouette_band(lit, 2)
    agree = np.mean((frame.aov("visibility", light=0) > 0.5)[keep] == lit[keep])
    print(f"\n{'in-pass' if in_pass else 'full-screen'} map lookup on the traced surface: agreement {agree:.4f} on "
          f"{keep.sum()} px, {np.mean(~lit[keep]):.2f} of them in shadow")
    assert ("shadow lookup 0" in frame.passes) != in_pass
    assert np.mean(~lit[keep]) > 0.1  # the box's shadow and the relief's own
    assert agree >= 0.95


# --------------------------------------------------------------------------- refusals


def test_csg_refuses_a_distance_mapped_primitive():
    material = cs.Material(surface=cs.DistanceMapped(_field(), depth=0.1))
    scene = cs.Scene()
    # csg.solid of a Mesh with uvs (csg.box has none: that is refused earlier, for the missing uvs)
    scene.add(cs.csg.solid(cs.Mesh.box((1.0, 1.0, 1.0)), material=material) - cs.csg.sphere(0.6, 24))
    scene.add_light(cs.DirectionalLight(direction=(0.0, -1.0, -1.0)))
    with pytest.raises(InputError, match=r"a surface that writes its own depth \(distance-map displacement\) cannot be "
                                         r"a CSG primitive"):
        cs.Renderer(32, 32).render(scene, cs.Camera.look_at((2.0, 2.0, 3.0), (0.0, 0.0, 0.0)))


def test_depth_bigger_than_the_closed_hull_is_refused():
    material = cs.Material(surface=cs.DistanceMapped(_field(), depth=0.3))
    scene = cs.Scene()
    with pytest.raises(InputError, match=r"object 'slab': the distance map's depth 0.3 is bigger than its mesh \(0.2 thick\)"):
        scene.add(cs.Mesh.box((1.0, 0.2, 1.0)), material, name="slab")
    scene.add(cs.Mesh.box((1.0, 0.4, 1.0)), material, name="block")  # thick enough
    scene.add(cs.Mesh.plane((1.0, 1.0)), material, name="sheet")  # open: nothing to fit inside


def test_a_mesh_without_uvs_is_refused():
    tetra = cs.Mesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], np.float32),
                    np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]))
    with pytest.raises(InputError, match=r"object 'tetra': its material's distance map needs texture coordinates"):
        cs.Scene().add(tetra, cs.Material(surface=cs.DistanceMapped(_field(), depth=0.01)), name="tetra")


@pytest.mark.parametrize("height, message", [
    (np.full((8, 8), np.nan), r"a distance map's height contains NaN or infinite values"),
    (np.zeros((3, 4, 5)), r"a distance map's height must be a 2-D array \(H×W\), got shape \(3, 4, 5\)"),
    (np.full((8, 8), 1.5), r"a distance map's height's values must lie in \[0, 1\]"),
])
def test_bad_height_fields_are_refused(height, message):
    with pytest.raises(InputError, match=message):
        cs.DistanceMapped(height, depth=0.1)


@pytest.mark.parametrize("field, value, message", [
    ("depth", -0.1, r"a distance map's depth must be a positive number"),
    ("iterations", 0, r"a distance map's iterations must be a whole number from 1 to 256"),
    ("slices", 1, r"a distance map's slices must be a whole number from 2 to 64"),
    ("slices", 65, r"a distance map's slices must be a whole number from 2 to 64"),  # the bake's limit, checked when made
])
def test_bad_march_parameters_are_refused(field, value, message):
    with pytest.raises(InputError, match=message):
        cs.DistanceMapped(_field(), **{field: value})


# --------------------------------------------------------------------------- the shading normal at the hit


def _angles(a, b):
    return np.degrees(np.arccos(np.clip(np.einsum("...i,...i", a, b), -1.0, 1.0)))


def test_normal_at_the_hit_is_the_carved_surfaces():
    """Without a normal map: the height field's normal at the traced uv vs the exact normal of the bilinear
    surface at embree's hit.  The slot's normal is a central difference one texel apart (tangent_frame.wgsl
    height_normal): on the 32-texel sines it flattens the shortest wave by ~17 % (5° median), so a finer
    field here."""
    height, depth = hf.sines(128), 0.3
    frame, position, distance = _render(_scene(height, depth), OBLIQUE)
    ref = _oracle(OBLIQUE, height, depth)
    both = ref["hit"] & np.isfinite(distance)
    angle = _angles(frame.aov("normal")[both], ref["normal"][both])
    print(f"\nnormal at the hit vs the bilinear surface's: median {np.median(angle):.2f}° p95 {np.percentile(angle, 95):.2f}° "
          f"max {angle.max():.2f}°")
    flat = _angles(np.array([0.0, 1.0, 0.0]), ref["normal"][both])  # what the mesh's own normal would give
    assert np.median(angle) < 2.0 and np.percentile(angle, 95) < 6.0
    assert np.median(flat) > 4 * np.median(angle)


def test_a_normal_map_shades_the_traced_point():
    """With a normal map the traced point is shaded with it: a constant tangent-space normal n is
    n.x·T + n.y·B + n.z·N = (n.x, n.z, −n.y) on Mesh.plane (T = +x, B = −z, N = +y)."""
    n = np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0])
    texels = np.broadcast_to(np.round((n * 0.5 + 0.5) * 255) / 255, (4, 4, 3)).astype(np.float32)
    decoded = texels[0, 0] * 2 - 1
    expected = np.array([decoded[0], decoded[2], -decoded[1]]) / np.linalg.norm(decoded)
    scene = cs.Scene()
    scene.add(cs.Mesh.plane(SIZE), cs.Material(normal_map=texels, surface=cs.DistanceMapped(_field(), depth=0.3)))
    scene.add_light(cs.DirectionalLight(direction=(-0.3, -1.0, -0.4)))
    frame = cs.Renderer(W, H).render(scene, OBLIQUE)
    drawn = np.isfinite(frame.depth)
    angle = _angles(frame.aov("normal")[drawn], expected)
    print(f"\nnormal-mapped distance map: normal AOV vs the map's normal: max {angle.max():.3f}°")
    assert drawn.mean() > 0.2 and angle.max() < 0.5


# --------------------------------------------------------------------------- the passes agree


def test_depth_prepass_and_aov_pass_trace_the_same_surface(monkeypatch):
    """The depth pre-pass (fs_depth_surface), the forward pass after it (nearer-or-equal) and the AOV pass
    each trace the surface again: the same depth and coverage as the frame without a pre-pass, and AOV
    positions at the frame's depth."""
    from chiaroscuro.techniques.shadows import shadow_map

    scene = _scene(hf.bricks(32, rows=4, columns=2), 0.3)
    alone = cs.Renderer(W, H).render(scene, GRAZING)
    depth_alone, color_alone, position = alone.depth.copy(), alone.color.copy(), alone.aov("position").copy()
    monkeypatch.setattr(shadow_map, "LOOKUP_IN_SHADING", False)  # a shadow-map lookup pass needs the pre-pass
    with_prepass = cs.Renderer(W, H).render(scene, GRAZING, cs.Recipe(shadows="map"))
    assert "depth" in with_prepass.passes
    drawn = np.isfinite(depth_alone)
    assert np.array_equal(np.isfinite(with_prepass.depth), drawn)
    assert np.array_equal(with_prepass.depth[drawn], depth_alone[drawn])
    assert np.all(with_prepass.color[drawn][:, :3] <= color_alone[drawn][:, :3] + 1e-3)  # shadowed or not, drawn
    forward = -np.asarray(GRAZING.view, np.float64)[2, :3]
    eye = np.linalg.inv(np.asarray(GRAZING.view, np.float64))[:3, 3]
    aov_distance = (position[drawn] - eye) @ forward
    assert np.abs(aov_distance - depth_alone[drawn]).max() < 1e-4 * depth_alone[drawn].max()
