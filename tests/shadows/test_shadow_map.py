"""Shadow maps (TECHNIQUES.md §2) against embree ray casts, the GPU's own map readback, and the acne pair."""

from __future__ import annotations

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.techniques.shadows import shadow_map

from .oracle import boundary_band, texel_band, visibility_raycast
from .test_planar import receiver_agreement, scene_with_lights

W, H = 160, 120
SIZE = 1024


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def texel_radius(scene, light, points, size):
    """World size of 1.5 shadow texels at each point (orthographic maps span at most the scene's diagonal)."""
    if isinstance(light, cs.DirectionalLight):
        return 1.5 * float(np.linalg.norm(np.subtract(*scene.bounds()))) / size
    # Cube faces and spot frusta: 2·tan(fov/2)/size per unit of distance along the face's axis.
    offset = np.nan_to_num(np.abs(points - np.asarray(light.position)))
    if isinstance(light, cs.SpotLight):
        return 1.5 * 2 * np.tan(np.radians(light.outer_angle + 1)) * np.linalg.norm(offset, axis=-1) / size
    return 1.5 * 2 * offset.max(axis=-1) / size


def map_agreement(frame, scene, camera, light, size, where=None):
    """Agreement of the GPU mask (> 0.5 = lit) with the ray cast outside 1-px silhouette/shadow bands and
    the 1.5-shadow-texel band."""
    visible, covered, points, normals, ids = visibility_raycast(scene, camera, W, H, light)
    radius = texel_radius(scene, scene.lights[light], points, size)
    band = boundary_band(ids, 1) | boundary_band(visible, 1) | texel_band(scene, points, normals, visible, covered, light, radius)
    keep = covered & ~band & (True if where is None else where(points, ids))
    vis = frame.aov("visibility", light=light)
    agree = float(((vis > 0.5) == visible)[keep].mean())
    print(f"light {light} ({type(scene.lights[light]).__name__}, {size}² map): {agree:.5f} agreement on {keep.sum()} "
          f"pixels, {(~visible[keep]).sum()} of them in shadow; {(covered & ~keep).sum()} in bands")
    return agree, visible, keep


def test_shadow_map_matches_ray_cast_for_directional_and_point_lights(renderer):
    scene = cs.demo_scene("shadows")
    frame = renderer.render(scene, scene.camera, cs.Recipe(shadows="map", shadow_map_size=SIZE))
    assert "shadow map 0" in frame.steps and "shadow lookup 1" in frame.steps
    assert [p for p in frame.passes if p.startswith("shadow map 1 ")] == [f"shadow map 1 {f}" for f in shadow_map.CUBE_FACES]
    for light in (0, 1):
        agree, visible, keep = map_agreement(frame, scene, scene.camera, light, SIZE)
        assert (~visible[keep]).sum() > 1000  # shadows on the ground and on the casters themselves
        assert agree >= 0.995
        vis = frame.aov("visibility", light=light)
        assert vis.min() >= 0 and vis.max() <= 1


@pytest.mark.parametrize("kind", ["infinite far plane with epsilon", "orthographic"])
def test_lookup_rebuilds_positions_for_every_camera_kind(renderer, kind):
    """The lookup linearises the camera's depth by its projection: infinite far plane (with the
    Everitt–Kilgard epsilon, as shadow volumes use) and orthographic cameras too."""
    from dataclasses import replace

    scene = cs.demo_scene("shadows")
    if kind == "orthographic":
        camera = replace(scene.camera, orthographic=True, ortho_height=7.0, near=0.5, far=30.0)
    else:
        camera = replace(scene.camera, far=None, far_epsilon=1e-6)
    frame = renderer.render(scene, camera, cs.Recipe(shadows="map", shadow_map_size=SIZE))
    for light in (0, 1):
        agree, visible, keep = map_agreement(frame, scene, camera, light, SIZE)
        assert (~visible[keep]).sum() > 500 and agree >= 0.995


def test_spot_light_uses_a_perspective_map(renderer):
    scene = cs.demo_scene("shadows")
    spot = cs.SpotLight(position=(-1.2, 4.0, -1.8), direction=(0.5, -1.0, 0.6), inner_angle=30, outer_angle=40)
    scene.set_light(1, spot)
    frame = renderer.render(scene, scene.camera, cs.Recipe(shadows=(None, "map"), shadow_map_size=SIZE))
    assert "shadow map 1" in frame.passes

    def inside_cone(points, ids):
        to_point = points - np.asarray(spot.position)
        cos = to_point @ np.asarray(spot.direction) / np.linalg.norm(to_point, axis=-1)
        return np.nan_to_num(cos) > np.cos(np.radians(spot.outer_angle))

    agree, visible, keep = map_agreement(frame, scene, scene.camera, 1, SIZE, where=inside_cone)
    assert (~visible[keep]).sum() > 300 and agree >= 0.995
    assert np.all(frame.aov("visibility", light=0) == 1)  # light 0 has no shadow technique


def test_map_is_reused_until_the_scene_changes(renderer):
    scene = cs.demo_scene("shadows")
    recipe = cs.Recipe(shadows=("map", None), shadow_map_size=SIZE)
    first = renderer.render(scene, scene.camera, recipe)
    assert "shadow map 0" in first.passes
    again = renderer.render(scene, scene.camera.with_jitter(0.0, 0.0), recipe)
    assert "shadow map 0" not in again.steps and "shadow lookup 0" in again.steps  # static scene: map reused
    scene.objects[3].transform = cs.math3d.translate((-0.3, 1.0, 1.6))  # the knot moves next to the frame
    moved = renderer.render(scene, scene.camera, recipe)
    assert "shadow map 0" in moved.passes
    agree, _, _ = map_agreement(moved, scene, scene.camera, 0, SIZE)
    assert agree >= 0.995


def test_point_light_inside_a_closed_caster_shadows_everything_outside(renderer):
    scene = cs.Scene(ambient=(0.1, 0.1, 0.1))
    scene.add(cs.Mesh.plane((8, 8)), name="ground")
    scene.add(cs.Mesh.box((1, 1, 1)), transform=cs.math3d.translate((0, 2, 0)), name="lantern")
    scene.add(cs.Mesh.icosphere(3, 0.5), transform=cs.math3d.translate((1.5, 0.5, 0.5)))
    scene.add_light(cs.PointLight(position=(0.1, 2.2, 0.0)))
    camera = cs.Camera.look_at((0, 4, 6), (0, 0.5, 0))
    frame = renderer.render(scene, camera, cs.Recipe(shadows="map", shadow_map_size=512))
    # The lantern's own outside (a surface without thickness, facing away from the light) is the wall the
    # map stores, so it compares as lit there: judged on everything else.
    agree, visible, keep = map_agreement(frame, scene, camera, 0, 512, where=lambda points, ids: ids != 1)
    assert agree >= 0.995 and visible[keep].mean() < 0.01  # the ray cast sees nothing lit from outside
    assert frame.aov("visibility", light=0)[frame.aov("object_id") == 0].max() == 0.0


def test_acne_pair_bias_on_and_off(renderer):
    """An unoccluded plane at 60° to the light: lit with the default bias, acne without any."""
    scene = cs.Scene(ambient=(0.1, 0.1, 0.1))
    scene.add(cs.Mesh.plane((4, 4), (8, 8)), name="slope")
    direction = np.array([0.0, -np.cos(np.radians(60)), -np.sin(np.radians(60))])  # 60° from the normal
    scene.add_light(cs.DirectionalLight(direction=tuple(direction)))
    camera = cs.Camera.look_at((0.5, 4, 3), (0, 0, 0))
    lit = {}
    for label, bias, slope in (("default", cs.Recipe().shadow_bias, cs.Recipe().shadow_slope_bias), ("none", 0.0, 0.0)):
        frame = renderer.render(scene, camera, cs.Recipe(shadows="map", shadow_map_size=512, shadow_pcf=1,
                                                         shadow_bias=bias, shadow_slope_bias=slope))
        vis = frame.aov("visibility", light=0)[frame.coverage]
        lit[label] = float((vis > 0.5).mean())
        print(f"bias {label}: {lit[label]:.4f} of the plane lit, mean visibility {vis.mean():.4f}")
    assert lit["default"] >= 0.999
    assert lit["none"] <= 0.99


@pytest.mark.parametrize("pcf", [1, 3, 5])
def test_pcf_equals_a_cpu_filter_of_the_gpus_own_map(renderer, pcf):
    """The mean of k×k bilinear comparisons one texel apart (the GPU gets it from ((k+1)/2)² gathered
    2×2 comparison blocks), recomputed on the CPU from the map readback and the camera depth readback
    (tolerance: the sampler's sub-texel precision, 1/16 at the specification's minimum; the shader
    weights the gathered comparisons in float precision, so also within 1e-3 of the CPU everywhere)."""
    scene = cs.demo_scene("shadows")
    size = 256
    frame = renderer.render(scene, scene.camera, cs.Recipe(shadows=("map", None), shadow_map_size=size, shadow_pcf=pcf))
    stored = frame.aov("shadow_map0").astype(np.float64)
    # Reversed-Z depth (gpu/state.py), light maps and camera alike: 1 at the near plane, 0 far / cleared.
    assert stored.shape == (size, size) and 0 < stored.max() < 1 and stored.min() == 0
    z = frame.depth_ndc.astype(np.float64)
    drawn = z > 0
    ys, xs = np.nonzero(drawn)
    ndc = np.stack([(xs + 0.5) / W * 2 - 1, 1 - (ys + 0.5) / H * 2, z[drawn], np.ones(len(xs))], axis=1)
    world = ndc @ np.linalg.inv(scene.camera.view_projection(W, H)).T
    world /= world[:, 3:]
    light_clip = world @ shadow_map.light_projection(scene, scene.lights[0], size).lookup.T
    p = light_clip[:, :3] / light_clip[:, 3:]
    u, v, ref = 0.5 * p[:, 0] + 0.5, 0.5 - 0.5 * p[:, 1], p[:, 2]
    expected = np.zeros(len(xs))
    close = np.zeros(len(xs), bool)
    h = pcf // 2
    for j in range(-h, h + 1):
        for i in range(-h, h + 1):
            tx, ty = (u + i / size) * size - 0.5, (v + j / size) * size - 0.5
            x0, y0 = np.floor(tx).astype(int), np.floor(ty).astype(int)
            fx, fy = tx - x0, ty - y0
            for dx, dy, weight in ((0, 0, (1 - fx) * (1 - fy)), (1, 0, fx * (1 - fy)), (0, 1, (1 - fx) * fy), (1, 1, fx * fy)):
                texel = stored[np.clip(y0 + dy, 0, size - 1), np.clip(x0 + dx, 0, size - 1)]
                expected += weight * (ref >= texel)  # lit: the reference at or in front of the stored depth
                close |= np.abs(ref - texel) < 1e-5
    expected /= pcf * pcf
    gpu = frame.aov("visibility", light=0)[drawn]
    err = np.abs(gpu - expected)[~close]
    print(f"PCF {pcf}x{pcf}: max |GPU - CPU| = {err.max():.5f}, 99.9th percentile {np.percentile(err, 99.9):.5f}, "
          f"{(~close).sum()} pixels compared ({close.sum()} with a texel within 1e-5 of the reference left out); "
          f"{((expected > 0) & (expected < 1)).sum()} in penumbrae")
    assert err.max() <= 1 / 16 and np.percentile(err, 99.9) <= 1 / 64
    assert err.max() <= 1e-3  # float weights, not the sampler's sub-texel bits
    assert ((expected > 0) & (expected < 1)).sum() > 50  # the filter is really exercised


def test_debug_view_is_the_depth_seen_from_the_light(renderer):
    """Frame.aov("shadow_map0") against orthographic ray casts from the light through texel centres (no bias)."""
    from oracles import raycast as rc

    scene = cs.demo_scene("shadows")
    size = 128
    frame = renderer.render(scene, scene.camera, cs.Recipe(shadows="map", shadow_map_size=size, shadow_bias=0, shadow_slope_bias=0))
    stored = frame.aov("shadow_map0").astype(np.float64)
    cube = frame.aov("shadow_map1")
    assert cube.shape == (6, size, size) and cube[3].max() > 0  # the −y face sees the ground (reversed-Z: 0 = nothing)
    proj = shadow_map.light_projection(scene, scene.lights[0], size)
    inv = np.linalg.inv(proj.lookup)
    c = (np.arange(size) + 0.5) / size
    x, y = np.meshgrid(c * 2 - 1, 1 - c * 2)
    # Reversed-Z: the near plane at depth 1, the far plane at 0.
    ends = [np.stack([x, y, np.full_like(x, z), np.ones_like(x)], -1) @ inv.T for z in (1.0, 0.0)]
    start, end = (e[..., :3] / e[..., 3:] for e in ends)
    hit = rc.cast_meshes([(o.mesh.to_trimesh(), o.transform) for o in scene.objects], start, end - start, require_embree=True)
    depth = np.where(np.isfinite(hit["t"]), 1.0 - hit["t"], 0.0)  # orthographic: depth is linear along the ray
    keep = ~boundary_band(hit["object"], 1)
    err = np.abs(stored - depth)[keep]
    print(f"shadow map 0 vs ray cast: {keep.sum()} texels, max |Δ| = {err.max():.2e}, {(err > 1e-4).sum()} beyond 1e-4")
    assert (err <= 1e-4).mean() >= 0.99 and (hit["object"] >= 0).sum() > 0.3 * size * size


def test_several_lights_each_with_its_own_technique_add_up(renderer):
    scene = cs.demo_scene("shadows")
    recipe = cs.Recipe(shadows=("map", "planar"), shadow_map_size=SIZE, color_format="rgba32float")
    frame = renderer.render(scene, scene.camera, recipe)
    assert {"shadow lookup 0", "planar shadows 1"} <= set(frame.steps)
    assert "planar shadows 0" not in frame.steps and "shadow lookup 1" not in frame.steps
    color = frame.color.copy()
    agree, _, _ = map_agreement(frame, scene, scene.camera, 0, SIZE)
    assert agree >= 0.995
    agree, _ = receiver_agreement(frame, scene, scene.camera, 1, [0])
    assert agree >= 0.995
    rgba = cs.Recipe(color_format="rgba32float", shadow_map_size=SIZE)
    only_map = renderer.render(scene_with_lights(scene, [0]), scene.camera, rgba.with_(shadows="map")).color.copy()
    only_planar = renderer.render(scene_with_lights(scene, [1]), scene.camera, rgba.with_(shadows="planar")).color.copy()
    unlit = renderer.render(scene_with_lights(scene, []), scene.camera, rgba).color.copy()
    err = np.abs(color - (only_map + only_planar - unlit))[..., :3].max()
    print(f"(map, planar) frame vs map-only + planar-only - unlit: max |Δ| = {err:.2e}")
    assert err < 1e-5


# -- the lookup inside the shading pass --------------------------------------------------------------
def scene_with_spot():
    """The shadows demo plus a spot light: light 0 (directional) and 2 (spot) are looked up in the
    shading pass, light 1 (point, a cube map) by the lookup pass."""
    scene = cs.demo_scene("shadows")
    scene.add_light(cs.SpotLight(position=(-1.2, 4.0, -1.8), direction=(0.5, -1.0, 0.6), inner_angle=30,
                                 outer_angle=40, intensity=0.8))
    return scene


def compare_with_lookup_pass(renderer, monkeypatch, scene, recipe, lights):
    """(colour max |Δ|, fraction of pixels with |Δ| > 1e-3) between the frame with 2D maps looked up in the
    shading pass and the one with a depth pre-pass and a lookup pass per light (whose colour is exactly its
    visibility AOVs times the lights); checks the AOVs are identical and which passes ran."""
    inline = renderer.render(scene, scene.camera, recipe)
    color = inline.color.copy()
    visibility = [inline.aov("visibility", light=i).copy() for i in range(len(scene.lights))]
    timed = set(inline.timings["passes"])
    monkeypatch.setattr(shadow_map, "LOOKUP_IN_SHADING", False)
    masked = renderer.render(scene, scene.camera, recipe)
    assert "depth" in masked.passes and {f"shadow lookup {i}" for i in lights} <= set(masked.timings["passes"])
    for i in range(len(scene.lights)):
        assert np.array_equal(visibility[i], masked.aov("visibility", light=i))
    diff = np.abs(color - masked.color)[..., :3].max(axis=-1)
    penumbra = sum(((v > 0) & (v < 1)).sum() for v in visibility)
    print(f"shading-pass lookup vs lookup pass: max |Δcolour| = {diff.max():.2e}, {(diff > 1e-3).sum()} pixels "
          f"beyond 1e-3 of {diff.size} ({penumbra} penumbra pixels over all lights)")
    return diff.max(), float((diff > 1e-3).mean()), inline, timed


def test_lookup_in_the_shading_pass_matches_the_lookup_pass(renderer, monkeypatch):
    """Directional and spot maps looked up inside the forward pass (light-space positions interpolated from
    the vertices) shade like the depth pre-pass + full-screen lookup path, up to float rounding of positions."""
    scene = scene_with_spot()
    recipe = cs.Recipe(shadows="map", shadow_map_size=SIZE, color_format="rgba32float")
    worst, beyond, inline, timed = compare_with_lookup_pass(renderer, monkeypatch, scene, recipe, (0, 1, 2))
    assert {"shadow lookup 0", "shadow lookup 1", "shadow lookup 2"} <= set(inline.steps) and "depth" in inline.steps
    assert "shadow lookup 1" in timed and not {"shadow lookup 0", "shadow lookup 2"} & timed  # inside "scene"
    assert beyond <= 1e-3 and worst < 0.1


def test_lookup_in_the_shading_pass_needs_no_depth_prepass(renderer, monkeypatch):
    scene = cs.demo_scene("shadows")
    recipe = cs.Recipe(shadows=("map", None), shadow_map_size=SIZE, color_format="rgba32float")
    worst, beyond, inline, timed = compare_with_lookup_pass(renderer, monkeypatch, scene, recipe, (0,))
    assert inline.steps == ("shadow map 0", "shadow lookup 0", "scene") and inline.passes == ("shadow map 0", "scene") and set(timed) == {"shadow map 0", "scene"}
    assert beyond <= 1e-3 and worst < 0.1
    unlit = renderer.render(scene, scene.camera, recipe.with_(shading="unlit"))
    assert np.array_equal(unlit.aov("visibility", light=0), inline.aov("visibility", light=0))


def test_more_2d_maps_than_the_shading_pass_takes_use_the_lookup_pass(renderer, monkeypatch):
    scene = cs.Scene(ambient=(0.1, 0.1, 0.1))
    scene.add(cs.Mesh.plane((8, 8)), name="ground")
    scene.add(cs.Mesh.icosphere(3, 0.6), transform=cs.math3d.translate((0, 0.8, 0)))
    for k in range(shadow_map.SHADED_MAPS + 1):
        a = 2 * np.pi * k / (shadow_map.SHADED_MAPS + 1)
        scene.add_light(cs.DirectionalLight(direction=(np.cos(a), -2.0, np.sin(a)), intensity=0.3))
    scene.camera = cs.Camera.look_at((0, 5, 6), (0, 0.3, 0))
    recipe = cs.Recipe(shadows="map", shadow_map_size=512, color_format="rgba32float")
    last = shadow_map.SHADED_MAPS
    worst, beyond, inline, timed = compare_with_lookup_pass(renderer, monkeypatch, scene, recipe, range(last + 1))
    assert "depth" in inline.passes and f"shadow lookup {last}" in timed and "shadow lookup 0" not in timed
    assert beyond <= 1e-3 and worst < 0.1


def test_objects_a_technique_draws_itself_get_the_lookup_pass(renderer):
    """When a stage takes objects out of the forward pass (ctx.skip_objects, as CSG does), they are shaded
    elsewhere from the visibility masks, so every map light gets its lookup pass (after a depth pre-pass)."""
    from chiaroscuro.render import context, registry

    def skip_knot(recipe, scene):
        return [context.Stage("skip knot", context.LIGHT_SPACE - 1, lambda ctx: ctx.skip_objects.add(3))]

    scene = cs.demo_scene("shadows")
    with registry.registered(registry.Technique("skip knot", stages=(skip_knot,))):
        frame = renderer.render(scene, scene.camera, cs.Recipe(shadows=("map", None), shadow_map_size=SIZE))
        assert {"depth", "shadow lookup 0"} <= set(frame.timings["passes"])
        assert frame.passes.index("depth") < frame.passes.index("shadow lookup 0")
        assert frame.aov("visibility", light=0).min() == 0.0


def test_visibility_read_late_is_what_the_frame_was_shaded_with(renderer):
    """A frame's visibility is computed when read: still its own after later frames re-render the map
    (the scene changed) and after its targets are reused (the frame is evicted)."""
    scene = cs.demo_scene("shadows")
    recipe = cs.Recipe(shadows=("map", None), shadow_map_size=SIZE)
    before = renderer.render(scene, scene.camera, recipe).aov("visibility", light=0).copy()
    held = renderer.render(scene, scene.camera, recipe)
    scene.objects[3].transform = cs.math3d.translate((-0.3, 1.0, 1.6))  # the knot moves next to the frame
    moved = renderer.render(scene, scene.camera, recipe)
    assert "shadow map 0" in moved.passes and held._targets is not None
    assert np.array_equal(held.aov("visibility", light=0), before)
    later = renderer.render(scene, scene.camera, recipe)
    after = later.aov("visibility", light=0).copy()
    assert not np.array_equal(after, before)
    renderer.render(scene, scene.camera, recipe)  # both targets held (later, moved): the older is reused
    assert moved._targets is None  # evicted by the frames after it, before its visibility was read
    assert np.array_equal(moved.aov("visibility", light=0), after)
    print(f"visibility changed on {(after != before).sum()} pixels when the knot moved")


def test_a_dropped_frames_visibility_is_not_computed_into_the_next(renderer):
    """Targets reused by a frame that shadows the light another way start with nothing deferred."""
    scene = cs.demo_scene("shadows")
    planar = cs.Recipe(shadows=("planar", None))
    first = renderer.render(scene, scene.camera, planar).aov("visibility", light=0).copy()
    mapped = renderer.render(scene, scene.camera, cs.Recipe(shadows=("map", None), shadow_map_size=SIZE))
    assert not np.array_equal(mapped.aov("visibility", light=0), first)  # the map shadows the casters too
    renderer.render(scene, scene.camera, cs.Recipe(shadows=("map", None), shadow_map_size=SIZE))  # dropped unread
    again = renderer.render(scene, scene.camera, planar)
    assert np.array_equal(again.aov("visibility", light=0), first)


# -- bad input -------------------------------------------------------------------------------------
def test_zero_size_or_bad_kernel_is_a_clear_error():
    with pytest.raises(cs.InputError, match="shadow_map_size must be a whole number of texels from 1 to 16384, got 0"):
        cs.Recipe(shadows="map", shadow_map_size=0)
    with pytest.raises(cs.InputError, match="shadow_map_size must be a whole number"):
        cs.Recipe(shadows="map", shadow_map_size=512.5)
    with pytest.raises(cs.InputError, match="shadow_pcf must be an odd kernel size >= 1, got 2"):
        cs.Recipe(shadows="map", shadow_pcf=2)
    with pytest.raises(cs.InputError, match="shadow_bias and shadow_slope_bias must be finite numbers, got nan"):
        cs.Recipe(shadows="map", shadow_bias=float("nan"))


def test_map_larger_than_the_device_allows_is_a_clear_error(renderer, monkeypatch):
    scene = cs.demo_scene("spheres")
    monkeypatch.setitem(renderer.gpu.limits, "max-texture-dimension-2d", 1024)
    with pytest.raises(cs.InputError, match=r"shadow_map_size 2048 exceeds this device's largest texture \(1024"):
        renderer.render(scene, scene.camera, cs.Recipe(shadows="map", shadow_map_size=2048))


def test_a_redrawn_maps_fit_reads_each_meshs_box_without_rescanning_its_vertices(renderer):
    """A map redrawn every frame fits its view to every object's box again: the box of a mesh (read-only
    vertices) is computed once, kept, read-only, and still the vertices' extent."""
    scene = cs.Scene()
    sphere = cs.Mesh.icosphere(3, 0.5)
    scene.add(cs.Mesh.plane((4, 4)))
    scene.add(sphere, transform=cs.math3d.translate((0.0, 0.5, 0.0)))
    scene.add_light(cs.DirectionalLight(direction=(-1.0, -2.0, -1.0)))
    camera = cs.Camera.look_at((0, 3, 4), (0, 0, 0))
    recipe = cs.Recipe(shadows="map", shadow_map_size=64)
    boxes = []
    for _ in range(2):
        scene.ambient = scene.ambient  # a new scene version: the map is fitted and drawn again
        assert "shadow map 0" in renderer.render(scene, camera, recipe).passes
        boxes.append(sphere.bounds)
    assert boxes[0] is boxes[1] and not boxes[0].flags.writeable
    np.testing.assert_array_equal(boxes[0], [sphere.vertices.min(axis=0), sphere.vertices.max(axis=0)])


@pytest.mark.parametrize("pcf", [3, 5, 7])
def test_wider_kernels_keep_an_unoccluded_slope_lit_at_the_default_bias(renderer, pcf):
    """The PCF of a k×k kernel reads texels up to (k + 1)/2 texels from the looked-up point, whose stored depths
    differ from the point's by that many texels' depth slope: the light pass's slope bias grows with the kernel
    (light_depth_state), so the plane at 60° to the light (nothing occludes it) stays lit — without, 5×5 and
    7×7 showed acne rings at the default bias."""
    scene = cs.Scene(ambient=(0.1, 0.1, 0.1))
    scene.add(cs.Mesh.plane((4, 4), (8, 8)), name="slope")
    direction = np.array([0.0, -np.cos(np.radians(60)), -np.sin(np.radians(60))])
    scene.add_light(cs.DirectionalLight(direction=tuple(direction)))
    camera = cs.Camera.look_at((0.5, 4, 3), (0, 0, 0))
    frame = renderer.render(scene, camera, cs.Recipe(shadows="map", shadow_map_size=512, shadow_pcf=pcf))
    vis = frame.aov("visibility", light=0)[frame.coverage]
    print(f"{pcf}×{pcf} PCF: {(vis > 0.999).mean():.4f} of the plane fully lit, mean visibility {vis.mean():.5f}")
    assert (vis > 0.999).mean() >= 0.999
