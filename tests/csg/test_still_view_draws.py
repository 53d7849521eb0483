"""What a still view's frames draw differently (its plan's second use, stage.plan_frame): CPU back-face culling
(techniques/csg/facing.py), merged draws (stage.DrawList: the solids of one SCS step as one instanced draw),
push boxes (scs.sample_boxes: each mark and push scissored to where the push moves depth), shading draws
of only the triangles that may pass `equal` (facing.may_pass_equal), marks and pushes of only the triangles
meeting their push box, and the depth passes replayed.

Checked: the per-triangle facing against the eye's side of each triangle's plane in world space (a different
formula: no projection, no clip space); frames with each switched off bit-identical to frames with all on
(colour, depth and an AOV, SCS and Goldfeather, non-convex layers, the camera inside a solid), and the depth
still the exact Boolean's (manifold3d ray cast with embree).
"""

from __future__ import annotations

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.gpu import get_gpu
from chiaroscuro.techniques.csg import facing, stage

from .oracle import compare, exact_depth
from .test_csg_render import FOV, H, RECIPES, TARGET, W, _camera, _scene


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


def _world_facing(mesh, model, camera):
    """+1 / −1 per triangle: the eye on the outer / inner side of its plane (outward = counter-clockwise
    winding), and the cosine between the plane's normal and the ray to the eye (orthographic: the view axis)."""
    r = mesh.render
    p = r.positions.astype(np.float64) @ model[:3, :3].T + model[:3, 3]
    a, b, c = (p[r.indices.reshape(-1, 3)[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    to_eye = -camera.forward[None, :] if camera.orthographic else camera.eye[None, :] - a
    cos = np.einsum("ij,ij->i", n, to_eye) / (np.linalg.norm(n, axis=1) * np.linalg.norm(to_eye, axis=1) + 1e-300)
    return np.sign(cos), cos


def _pixel_altitude(mesh, model, camera):
    """Per triangle, its smallest altitude in pixels on the W×H target (2·area / longest side; inf where a vertex
    is on or behind the eye plane, left to the w test)."""
    r = mesh.render
    p = np.c_[r.positions.astype(np.float64), np.ones(len(r.positions))] @ (np.asarray(camera.view_projection(W, H)) @ model).T
    w = p[:, 3:]
    pixels = np.where(w > 0, p[:, :2] / np.where(w > 0, w, 1.0), np.nan) * (0.5 * W, 0.5 * H)
    a, b, c = (pixels[r.indices.reshape(-1, 3)[:, k]] for k in range(3))
    area2 = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    longest = np.sqrt(np.max([np.sum(e * e, axis=1) for e in (b - a, c - a, c - b)], axis=0))
    return np.nan_to_num(area2 / np.maximum(longest, 1e-300), nan=np.inf)


CAMERAS = {
    "perspective": cs.Camera.look_at((3.2, 2.4, 4.4), (0, 0, 0), fov_y=40.0, near=0.5, far=None),
    "orthographic": cs.Camera.look_at((3.2, 2.4, 4.4), (0, 0, 0), near=0.5, far=20.0, orthographic=True, ortho_height=4.0),
    "jittered": cs.Camera.look_at((3.2, 2.4, 4.4), (0, 0, 0), fov_y=40.0, near=0.5, far=None).with_jitter(0.37, -0.21),
    "close": cs.Camera.look_at((0.9, 0.2, 0.3), (0, 0, 0), fov_y=70.0, near=0.05, far=None),
}


@pytest.mark.parametrize("view", sorted(CAMERAS))
def test_certain_facings_agree_with_the_eye_side_of_each_plane(view):
    camera = CAMERAS[view]
    rng = np.random.default_rng(7)
    meshes = [cs.csg.sphere(0.7, 40).mesh,
              cs.Mesh.torus(0.6, 0.2, 48, 24, name="torus"), cs.csg.box((1.0, 0.6, 1.4)).mesh]
    dropped = total = 0
    for mesh in meshes:
        for _ in range(4):
            model = cs.math3d.compose(cs.math3d.translate(rng.uniform(-0.8, 0.8, 3)),
                                      cs.math3d.rotate(rng.normal(size=3), rng.uniform(0, 360)))
            front, back = facing.facing_masks(mesh.render.positions, mesh.render.indices, model,
                                              camera.view_projection(W, H), (W, H))
            sign, cos = _world_facing(mesh, model, camera)
            assert not (front & back).any()
            assert np.all(sign[front] > 0) and np.all(sign[back] < 0), "a certain facing contradicts the plane's side"
            uncertain = ~(front | back)
            thin = _pixel_altitude(mesh, model, camera) <= facing.MIN_ALTITUDE
            # What stays uncertain is near edge-on, thinner than the snapping margin in pixels (or on / behind the
            # eye plane, only in the close view); every thin triangle stays.
            assert not (thin & (front | back)).any()
            if view != "close":
                assert np.all(np.abs(cos[uncertain & ~thin]) < 1e-3), np.abs(cos[uncertain & ~thin]).max()
            dropped += int((front | back).sum())
            total += int((~thin).sum())
    print(f"{view}: facing certain for {dropped} of {total} triangles")
    # The close view's eye sits among the solids: triangles crossing its eye plane stay (clipping decides).
    assert dropped >= (0.8 if view == "close" else 0.97) * total


def test_a_triangle_behind_the_eye_stays_in_both_ranges():
    camera = CAMERAS["perspective"]
    eye, fwd = camera.eye, camera.forward
    behind = eye - 2.0 * fwd  # a triangle behind the eye, and one straddling the eye plane
    side = np.cross(fwd, (0, 1, 0))
    side /= np.linalg.norm(side)
    up = np.cross(side, fwd)
    pts = np.array([behind, behind + side, behind + up, eye + 0.5 * fwd, eye - 0.5 * fwd + side, eye + up], np.float32)
    front, back = facing.facing_masks(pts, np.array([[0, 1, 2], [3, 4, 5]], np.uint32), np.eye(4),
                                      camera.view_projection(W, H), (W, H))
    assert not front.any() and not back.any()


GRID = cs.csg.Difference(cs.csg.box(2.0), *[cs.csg.sphere(0.58, 20).transformed(cs.math3d.translate((x, y, z)))
                                            for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1)])
TORUS = cs.csg.solid(cs.Mesh.torus(0.7, 0.25, 40, 20, name="torus"))
CASES = {
    "grid of 27, scs": (GRID, "scs", (3.0, 2.5, 4.5)),
    "grid of 27, goldfeather": (GRID, "goldfeather", (3.0, 2.5, 4.5)),
    "logo, scs": ((cs.csg.box(1.6) & cs.csg.sphere(1.05, 32)) - cs.csg.cylinder(2.4, 0.4, segments=24)
                  - cs.csg.cylinder(2.4, 0.4, segments=24).transformed(cs.math3d.rotate((1, 0, 0), 90)), "scs", (3.2, 2.4, 4.4)),
    "torus layers, goldfeather": ((cs.csg.box(1.8) - TORUS) | (TORUS.transformed(cs.math3d.translate((0.4, 0.9, 0)))
                                                                & cs.csg.sphere(1.0, 24)), "goldfeather", (3.2, 2.4, 4.4)),
    "union minus a cylinder, scs (two products)": ((cs.csg.box(1.2) | cs.csg.sphere(0.8, 24).transformed(cs.math3d.translate((0.6, 0.3, 0.2))))
                                                   - cs.csg.cylinder(2.6, 0.3, segments=20), "scs", (3.2, 2.4, 4.4)),
    "camera inside a subtracted solid": (cs.csg.box(2.0) - cs.csg.sphere(0.9, 24).transformed(cs.math3d.translate((0.6, 0.4, 0.6))),
                                         "goldfeather", (0.7, 0.5, 0.75)),
}


def _two_frames(renderer, node, algo, eye):
    """A view's second frame (planned, sampled, culled on the CPU and merged, as the switches say) and its plan."""
    scene, cam = _scene(node), _camera(eye)
    renderer.render(scene, cam, RECIPES[algo])
    frame = renderer.render(scene, cam, RECIPES[algo])
    tables = stage.scene_tables(renderer.gpu, scene, algo)
    return frame, tables.plans[(frame.camera.view_projection(W, H).tobytes(), W, H, algo)]


def _picture(frame):
    return frame.color.copy(), frame.depth_ndc.copy(), frame.aov("normal").copy()


def _assert_same(a, b):
    assert np.array_equal(a[0], b[0])
    assert np.array_equal(a[1], b[1])
    assert np.array_equal(a[2], b[2], equal_nan=True)  # NaN where nothing is drawn


@pytest.mark.parametrize("case", sorted(CASES))
def test_culled_frames_are_bit_identical_to_unculled_ones(renderer, case, monkeypatch):
    node, algo, eye = CASES[case]
    monkeypatch.setattr(stage, "CULL_SHADING", False)  # the facing ranges alone (shading's and boxes' own: below)
    monkeypatch.setattr(stage, "_boxed_draws", lambda products: set())
    culled, plan = _two_frames(renderer, node, algo, eye)
    assert plan.facing is not None
    tables = stage.scene_tables(renderer.gpu, culled._scene, algo)
    full_indices = sum(2 * tables.meshes[r[0] if isinstance(r, tuple) else r].index_count for r in plan.facing.ranges)
    picture = _picture(culled)
    monkeypatch.setattr(stage, "CULL_ON_CPU", False)
    unculled, plan_off = _two_frames(renderer, node, algo, eye)
    assert plan_off.facing is None
    print(f"{case}: culled draws read {plan.facing.index_count} of {full_indices} indices")
    # Each range keeps about half its mesh; from inside a solid, triangles crossing the eye plane keep both.
    assert plan.facing.index_count < (0.8 if "inside" in case else 0.62) * full_indices
    _assert_same(picture, _picture(unculled))
    ref, band = exact_depth(node, eye, TARGET, FOV, W, H, near=0.5)
    assert compare(culled.depth, ref, band)["agree"] >= 0.99


@pytest.mark.parametrize("case", ["grid of 27, scs", "logo, scs"])
@pytest.mark.parametrize("cull", [True, False])
def test_merged_frames_are_bit_identical_to_unmerged_ones(renderer, case, cull, monkeypatch):
    """The grid's steps hold several spheres of one mesh (merged, with and without CPU culling: a merged draw's
    range is the union of its records' triangles); the logo's steps one cylinder each (nothing to merge).
    Without push boxes, as for a sequence too long for them: the grid's boxes lie too far apart to merge."""
    from chiaroscuro.techniques.csg import scs

    node, algo, eye = CASES[case]
    monkeypatch.setattr(stage, "CULL_ON_CPU", cull)
    monkeypatch.setattr(scs, "PUSH_BOXES", False)
    merged, plan = _two_frames(renderer, node, algo, eye)
    sequence = plan.products[0].detail["sequence"]
    several = sum(1 for step in sequence if len(step) > 1)
    assert (plan.draws is not None) == (several > 0)
    assert (several > 0) == case.startswith("grid")
    picture = _picture(merged)
    monkeypatch.setattr(stage, "MERGE_DRAWS", False)
    unmerged, plan_off = _two_frames(renderer, node, algo, eye)
    assert plan_off.draws is None and plan_off.products[0].detail["sequence"] == sequence
    print(f"{case}: {len(sequence)} steps of {sum(map(len, sequence))} solids, {several} merged into one draw each way")
    _assert_same(picture, _picture(unmerged))
    ref, band = exact_depth(node, eye, TARGET, FOV, W, H, near=0.5)
    assert compare(merged.depth, ref, band)["agree"] >= 0.99


@pytest.mark.parametrize("case", ["grid of 27, scs", "logo, scs", "union minus a cylinder, scs (two products)"])
def test_push_and_shade_boxes_keep_the_frame_bit_identical(renderer, case, monkeypatch):
    """A still view's marks and pushes are scissored to the box each push moves depth in, and its shading
    draws to the box each shades (scs.sample_boxes, from occlusion queries over tiles of the solid's box):
    smaller than the solids' screen boxes, and the frame is the frame without them, bit for bit."""
    from chiaroscuro.techniques.csg import scs

    node, algo, eye = CASES[case]
    boxed, plan = _two_frames(renderer, node, algo, eye)
    boxes, members, area = [], [], {}
    for product in plan.products:
        assert product.detail["push_boxes"] is not None
        boxes += product.detail["push_boxes"]
        members += [r for step in product.detail["sequence"] for r in step]
        for r, rect in product.detail["solid_rects"].items():  # a solid's box within its product's
            area[r] = max(area.get(r, 0), stage._area(stage._intersect(rect, product.rect)))
    assert len(boxes) == len(members)
    inside = sum(stage._area(b) for b in boxes if b is not None)
    shaded = sum(stage._area(plan.shade_boxes[d]) for d in plan.shade_draws)
    pushed_area, shade_area = sum(area[r] for r in members), sum(area[d[0]] for d in plan.shade_draws)
    print(f"{case}: {len(members)} pushes scissored to {inside} of {pushed_area} pixels of their boxes, "
          f"{len(plan.shade_draws)} shading draws to {shaded} of {shade_area}")
    assert inside < 0.8 * pushed_area
    assert set(plan.shade_boxes) == set(plan.shade_draws) and shaded < 0.9 * shade_area
    picture = _picture(boxed)
    monkeypatch.setattr(scs, "PUSH_BOXES", False)
    plain, plan_off = _two_frames(renderer, node, algo, eye)
    assert all(p.detail.get("push_boxes") is None for p in plan_off.products) and not plan_off.shade_boxes
    _assert_same(picture, _picture(plain))
    ref, band = exact_depth(node, eye, TARGET, FOV, W, H, near=0.5)
    assert compare(boxed.depth, ref, band)["agree"] >= 0.99


def _slivers(seed, width, height, step=1 / 256):
    """One sliver over each pixel centre: a 2-px long needle whose far end is a few sub-pixel steps wide, at a
    random angle (NDC, z = 0.5): facings a rasteriser's snapping can flip."""
    rng = np.random.default_rng(seed)
    tris = []
    for j in range(height):
        for i in range(width):
            a = rng.uniform(0, 2 * np.pi)
            d, n = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
            c = np.array([i + 0.5, j + 0.5]) + n * rng.uniform(-step, step)
            s1, s2 = rng.uniform(-2 * step, 2 * step, 2)
            tris.append([c - d, c + d + n * s1, c + d + n * s2])
    px = np.array(tris)
    ndc = np.stack([px[..., 0] / width * 2 - 1, 1 - px[..., 1] / height * 2, np.full(px.shape[:2], 0.5)], axis=-1)
    return ndc.reshape(-1, 3).astype(np.float32)


def _drawn_slivers(positions, cull, width, height):
    """Which slivers (one per pixel, over its centre) the GPU draws under `cull` (front face ccw)."""
    from chiaroscuro.gpu.flags import BU, TU

    dev = get_gpu().device
    module = dev.create_shader_module(code="""
@vertex fn vs(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> { return vec4<f32>(p, 1.0); }
@fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }""")
    target = dev.create_texture(size=(width, height, 1), format="rgba8unorm", usage=TU.RENDER_ATTACHMENT | TU.COPY_SRC)
    pipeline = dev.create_render_pipeline(layout="auto", vertex={"module": module, "entry_point": "vs", "buffers": [
        {"array_stride": 12, "attributes": [{"format": "float32x3", "offset": 0, "shader_location": 0}]}]},
        primitive={"topology": "triangle-list", "front_face": "ccw", "cull_mode": cull},
        fragment={"module": module, "entry_point": "fs", "targets": [{"format": "rgba8unorm"}]})
    vertices = dev.create_buffer_with_data(data=positions.tobytes(), usage=BU.VERTEX)
    out = dev.create_buffer(size=width * height * 4, usage=BU.COPY_DST | BU.COPY_SRC)
    enc = dev.create_command_encoder()
    rp = enc.begin_render_pass(color_attachments=[{"view": target.create_view(), "load_op": "clear", "store_op": "store",
                                                   "clear_value": (0, 0, 0, 0)}])
    rp.set_pipeline(pipeline)
    rp.set_vertex_buffer(0, vertices)
    rp.draw(len(positions))
    rp.end()
    enc.copy_texture_to_buffer({"texture": target}, {"buffer": out, "bytes_per_row": width * 4}, (width, height, 1))
    dev.queue.submit([enc.finish()])
    return (np.frombuffer(dev.queue.read_buffer(out), np.uint8).reshape(height, width, 4)[..., 0] > 0).ravel()


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_no_certain_facing_is_one_the_rasterisers_snapping_flips(seed):
    """Review: a facing certain by the relative clip-space test alone flipped on slivers thinner than the
    sub-pixel grid (7 of 4096 here): a draw culling back (front) faces must never draw a triangle facing_masks
    calls certainly back (front)."""
    width = height = 64
    positions = _slivers(seed, width, height)
    front, back = facing.facing_masks(positions.astype(np.float64), np.arange(len(positions), dtype=np.uint32),
                                      np.eye(4), np.eye(4), (width, height))
    wrong = int((_drawn_slivers(positions, "back", width, height) & back).sum()) \
        + int((_drawn_slivers(positions, "front", width, height) & front).sum())
    assert wrong == 0, f"{wrong} of {len(back)} slivers: certain on the CPU, the GPU draws the other side"


@pytest.mark.parametrize("case", sorted(CASES))
def test_replayed_depth_passes_keep_the_frame_bit_identical(renderer, case, monkeypatch):
    """From a sampled plan's first frame its depth passes' commands are kept with the plan (stage._replayed) and
    later frames of the view repeat them: the third frame is the second, bit for bit, and so is a third frame
    that encodes every draw again."""
    node, algo, eye = CASES[case]
    second, plan = _two_frames(renderer, node, algo, eye)
    assert plan.sampled and plan.recorded
    picture = _picture(second)
    third = renderer.render(second._scene, second.camera, RECIPES[algo])
    _assert_same(picture, _picture(third))
    monkeypatch.setattr(stage, "_replayed", lambda plan, key, inputs, rp, encode: encode(rp))
    again, _ = _two_frames(renderer, node, algo, eye)
    fresh = renderer.render(again._scene, again.camera, RECIPES[algo])
    _assert_same(picture, _picture(fresh))


@pytest.mark.parametrize("case", ["grid of 27, scs", "logo, scs", "union minus a cylinder, scs (two products)"])
def test_shading_only_triangles_that_may_pass_keeps_the_frame_bit_identical(renderer, case, monkeypatch):
    """A still view's shading draws submit only the triangles that may pass `equal` on their product's depth
    (facing.may_pass_equal on the depth read back after sampling): fewer than CPU culling keeps, and the frame
    is the frame without it, bit for bit."""
    node, algo, eye = CASES[case]
    pruned, plan = _two_frames(renderer, node, algo, eye)
    culls = {"front": stage.SHADE_FRONT.cull, "back": stage.SHADE_BACK.cull}
    full = sum(plan.facing.range(r, culls[side])[1] for r, side, _ in plan.shade_draws)
    kept = sum((plan.facing.range(("shade", r), culls[side]) or plan.facing.range(r, culls[side]))[1]
               for r, side, _ in plan.shade_draws)
    print(f"{case}: shading draws submit {kept // 3} of {full // 3} triangles")
    # Two products shade the cylinder, which then keeps its whole range.
    assert kept < (0.97 if "two products" in case else 0.8) * full
    assert all("depth" not in p.detail for p in plan.products)  # read once, not kept with the plan
    picture = _picture(pruned)
    monkeypatch.setattr(stage, "CULL_SHADING", False)
    whole, plan_off = _two_frames(renderer, node, algo, eye)
    assert not any(isinstance(k, tuple) and k[0] == "shade" for k in plan_off.facing.ranges)
    _assert_same(picture, _picture(whole))
    ref, band = exact_depth(node, eye, TARGET, FOV, W, H, near=0.5)
    assert compare(pruned.depth, ref, band)["agree"] >= 0.99


@pytest.mark.parametrize("case", ["grid of 27, scs", "logo, scs"])
def test_boxed_draws_submit_only_triangles_meeting_their_box(renderer, case, monkeypatch):
    """A mark or push scissored to its push box reads an index range of only the triangles whose screen box
    meets it (FacingIndices `boxed`): the scissor dropped the others' fragments, so the frame is the frame
    drawing every triangle, bit for bit."""
    node, algo, eye = CASES[case]
    boxed, plan = _two_frames(renderer, node, algo, eye)
    pairs = stage._boxed_draws(plan.products)
    assert pairs and all(("box", r, b) in plan.facing.ranges for r, b in pairs)
    culls = (stage.Cull.BACK, stage.Cull.FRONT)
    own = sum(plan.facing.range(("box", r, b), c)[1] for r, b in pairs for c in culls)
    whole = sum(plan.facing.range(r, c)[1] for r, _ in pairs for c in culls)
    print(f"{case}: boxed marks and pushes read {own // 3} of {whole // 3} triangles")
    assert own < whole
    picture = _picture(boxed)
    monkeypatch.setattr(stage, "_boxed_draws", lambda products: set())
    unboxed, _ = _two_frames(renderer, node, algo, eye)
    _assert_same(picture, _picture(unboxed))


def test_replayed_shading_records_again_for_other_slot_choices(renderer):
    """The shading pass is replayed only for the inputs it was recorded with (frame group, groups, slot choices,
    constants): the same view drawn unlit between lit frames gets its own recording, and each frame is the one
    encoded afresh."""
    node, algo, eye = CASES["logo, scs"]
    scene, cam = _scene(node), _camera(eye)
    lit, unlit = RECIPES[algo], cs.Recipe(csg=algo, color_format="rgba32float", shading="unlit")
    frames = [renderer.render(scene, cam, r).color.copy() for r in (lit, lit, lit, unlit, unlit, lit)]
    plan = stage.scene_tables(renderer.gpu, scene, algo).plans[(cam.view_projection(W, H).tobytes(), W, H, algo)]
    assert len([k for k in plan.recorded if k[0] == "shade"]) == 2  # lit and unlit fragments: two recordings
    assert np.array_equal(frames[1], frames[2]) and np.array_equal(frames[2], frames[5])
    assert np.array_equal(frames[3], frames[4]) and not np.array_equal(frames[2], frames[3])
    fresh = _scene(node)
    renderer.render(fresh, cam, unlit)
    assert np.array_equal(renderer.render(fresh, cam, unlit).color, frames[4])


def _face_on_frames(renderer, camera, recipe, cull_shading):
    """Three frames of one CSG object on a fresh scene (the third a still view's: sampled, shading culled when
    `cull_shading`): its colour, depth, object ids and normals."""
    saved = stage.CULL_SHADING
    stage.CULL_SHADING = cull_shading
    try:
        scene = cs.Scene(background=(0, 0, 0), ambient=(0.2, 0.2, 0.2))
        scene.add((cs.csg.box(8.0) & cs.csg.sphere(5.2, 32)) - cs.csg.cylinder(12.0, 2.0, segments=24),
                  material=cs.Material(diffuse=(0.8, 0.6, 0.3)))
        scene.add_light(cs.DirectionalLight(direction=(-1, -2, -1.5)))
        for _ in range(3):
            frame = renderer.render(scene, camera, recipe)
        return frame.color.copy(), frame.depth_ndc.copy(), frame.aov("object_id").copy(), frame.aov("normal").copy()
    finally:
        stage.CULL_SHADING = saved


def test_shading_cull_keeps_faces_on_a_24_bit_depth_buffer(monkeypatch):
    """Review find: on a depth24plus device (gpu/device.py picks it without depth32float-stencil8) the depth the
    shading pass tests `equal` on is rounded to steps of 1/(2²⁴ − 1); the cull's margin, relative only, fell
    below that step on far faces (reversed Z: small z) and dropped faces that pass `equal` — a face-on object 70
    units away lost its shaded front face.  Culling on and off must agree bit for bit there too."""
    gpu = get_gpu()
    monkeypatch.setattr(gpu, "depth_stencil_format", "depth24plus-stencil8")
    r = cs.Renderer(160, 120)
    recipe = cs.Recipe(csg="scs", color_format="rgba32float")
    for distance in (30.0, 70.0, 85.0):
        camera = cs.Camera.look_at((1.0, 0.5, distance), (1.0, 0.5, 0.0))  # near 0.1, far 100 (the defaults)
        on = _face_on_frames(r, camera, recipe, True)
        off = _face_on_frames(r, camera, recipe, False)
        assert (off[2] >= 0).sum() > 50, "the object is on screen"
        for a, b in zip(on, off):
            np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("case", ["grid of 27, scs", "logo, scs", "union minus a cylinder, scs (two products)"])
def test_tiled_box_sampling_finds_the_boxes_whole_meshes_find(renderer, case, monkeypatch):
    """The box sampling's per-tile draws submit only the triangles that can reach each tile (facing.TileIndices):
    the push and shade boxes are those of the same draws of the whole meshes (every triangle, every tile), and
    the tiled draws submit fewer triangles."""
    from chiaroscuro.techniques.csg import scs

    node, algo, eye = CASES[case]
    submitted = {}
    tile_indices = facing.TileIndices

    def counting(gpu, tables, view_projection, size, draws):
        built = tile_indices(gpu, tables, view_projection, size, draws)
        submitted["tiled"] = submitted.get("tiled", 0) + sum(c for ranges in built.ranges.values() for _, c in ranges)
        submitted["whole"] = submitted.get("whole", 0) + sum(
            len(tiles) * tables.prims[r].mesh.render.indices.size for (r, _), tiles in draws.items())
        return built

    monkeypatch.setattr(facing, "TileIndices", counting)
    _, tiled = _two_frames(renderer, node, algo, eye)
    assert 0 < submitted["tiled"] < 0.5 * submitted["whole"]
    sample_boxes = scs.sample_boxes
    monkeypatch.setattr(scs, "sample_boxes", lambda *a: sample_boxes(*a[:8]))  # no view: whole meshes per tile
    _, whole = _two_frames(renderer, node, algo, eye)
    assert [p.detail["push_boxes"] for p in tiled.products] == [p.detail["push_boxes"] for p in whole.products]
    assert tiled.shade_boxes == whole.shade_boxes and tiled.shade_boxes
