"""The core's surface-slot machinery (render/varyings.py, render/shading.py): per-vertex tangent frames and
surfaces that write their own depth, seen by the depth pre-pass, the AOV pass, the shading pass and the
shadow maps' light pass.  A test-only slot ("sunk") moves a plane's surface 0.25 below the mesh, along the
viewer's ray as a displacement slot does, and discards where the moved point has x < 0; every expectation is the plane geometry's own (analytic), not the GPU's."""

from dataclasses import dataclass

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.gpu.layout import register_generated
from chiaroscuro.render import varyings
from chiaroscuro.render.registry import Technique, registered
from chiaroscuro.render.shading import MaterialSlot, Slot, SlotFill
from chiaroscuro.scene.material import SurfaceDetail

SINK = 0.25
register_generated("tests/surface/sunk.wgsl", """
#include "forward_shading.wgsl"
fn surface_vertex(v: VertexIn, tangent: vec4<f32>) -> SurfaceVarying {
    return SurfaceVarying(tangent);
}
fn surface_sample(in: VertexOut, sv: SurfaceVarying, front: bool) -> Surface {
    let n = normalize(in.normal);
    let none = vec3<f32>(0.0);
    // where the viewer's ray through this fragment meets the plane SINK below the mesh; the half of that
    // plane with x < 0 is missing (the test's plane is untransformed), whoever looks
    let v = toward_eye(in.world);
    let p = in.world - v * (%r / dot(v, n));
    if (p.x < 0.0) {
        discard;
    }
    return Surface(p, toward_viewer(n, front), in.uv, none, none, n, 0.5);
}
fn surface_light(s: Surface, wi: vec3<f32>) -> f32 {
    return 1.0;
}
""" % SINK)
SUNK_SLOT = Slot("surface", "sunk", "tests/surface/sunk.wgsl", per_vertex=True, writes_depth=True)


@dataclass(frozen=True)
class Sunk(SurfaceDetail):
    slot_name = "sunk"


SUNK = Technique("sunk-test", slots=(MaterialSlot("surface", "sunk", lambda ctx, obj, choice: SlotFill(SUNK_SLOT)),))


def test_every_combination_has_entries_and_distinct_locations():
    from chiaroscuro.gpu.layout import GENERATED

    entries, io = GENERATED["render/shaders/forward_entries.wgsl"], GENERATED["render/shaders/forward_io.wgsl"]
    for kinds in varyings.subsets():
        vertex, fragment = varyings.entry_points(kinds)
        assert f"fn {vertex}(" in entries and f"fn {fragment}(" in entries
        if "surface" in kinds:
            assert f"fn {varyings.entry_points(kinds, True)[1]}(" in entries
    locations = [f.location for f in varyings.CORE] + [f.location for p in varyings.PER_VERTEX for f in p.fields]
    assert len(locations) == len(set(locations))
    assert "struct VaryingsSurfaceAmbientVisibility" in io
    with pytest.raises(ValueError, match="writes depth"):
        varyings.entry_points(("ambient",), True)


def _scene(with_floor=False):
    scene = cs.Scene(ambient=(0.2, 0.2, 0.2))
    scene.add(cs.Mesh.plane((2, 2)), material=cs.Material(diffuse=(0.8, 0.8, 0.8), surface=Sunk()), name="sunk")
    if with_floor:
        scene.add(cs.Mesh.plane((16, 8)), material=cs.Material(diffuse=(0.8, 0.8, 0.8)), name="floor",
                  transform=cs.math3d.translate((0, -3.0, 0)))
    scene.add_light(cs.DirectionalLight(direction=(1, -1, 0) if with_floor else (0, -1, 0), intensity=1.0))
    return scene


def _top_camera():
    return cs.Camera.look_at(eye=(0, 3, 0.001), target=(0, 0, 0), fov_y=40.0, near=0.5, far=20.0)


def _pixel_world(camera, w, h):
    """World x, z of each pixel centre on a horizontal plane seen from straight above (numpy pinhole)."""
    tan = np.tan(np.radians(camera.fov_y) / 2)
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    ndc_x, ndc_y = 2 * xs / w - 1, 1 - 2 * ys / h
    return ndc_x * tan * (w / h), ndc_y * tan  # per unit of distance below the eye


@pytest.mark.parametrize("recipe", [cs.Recipe(), cs.Recipe(shadows="volumes")], ids=["no-prepass", "prepass"])
def test_depth_writing_surface_in_depth_shading_and_aov(recipe):
    with registered(SUNK):
        scene, camera = _scene(), _top_camera()
        frame = cs.Renderer(96, 96).render(scene, camera, recipe)
        depth, position = frame.depth, frame.aov("position")
        lit = frame.color[..., :3]  # a direct frame renders its colour again: while SUNK is registered
    sx, sy = _pixel_world(camera, 96, 96)
    distance = 3.0 + SINK
    x, z = sx * distance, -sy * distance  # the camera's up is −z seen from above
    inside = (np.abs(x) < 0.97) & (np.abs(z) < 0.97)
    kept = inside & (x > 0.03)  # u = (x + 1)/2 >= 0.5, away from the edge pixels
    gone = inside & (x < -0.03)
    assert np.all(np.isinf(depth[gone])), "discarded fragments must leave the depth empty"
    # the eye sits 0.001 off the axis (look_at's up), tilting the view axis by 3e-4 rad: ±3e-4 over the plane
    assert np.allclose(depth[kept], distance, atol=4e-4), "the written depth is the slot's, 0.25 below the mesh"
    assert np.abs(depth[kept] - 3.0).min() > 0.2
    assert np.allclose(position[kept][:, 1], -SINK, atol=1e-6)
    assert np.all(np.isnan(position[gone]))
    lit = lit[kept]
    assert np.allclose(lit, 0.8 * 1.0 + 0.8 * 0.2, atol=2e-3), "shaded over its own pre-pass depth"


def test_shadow_map_light_pass_traces_the_surface():
    """The floor 2.75 below the sunk surface, lit at 45°, is shadowed only where the half the slot keeps casts
    (x in [2.75, 3.75]), not where the discarded half would (x in [1.75, 2.75]): the light pass runs the slot."""
    with registered(SUNK):
        scene = _scene(with_floor=True)
        camera = cs.Camera.look_at(eye=(1.5, 8, 0.001), target=(1.5, -3, 0), fov_y=60.0, near=0.5, far=50.0)
        frame = cs.Renderer(128, 128).render(scene, camera, cs.Recipe(shadows="map"))
        object_id, position = frame.aov("object_id"), frame.aov("position")
        color = frame.color  # a direct frame renders its colour again: while SUNK is registered
    floor = object_id == 1
    x, z = position[..., 0], position[..., 2]
    under_kept = floor & (x > 2.85) & (x < 3.65) & (np.abs(z) < 0.9)
    under_gone = floor & (x > 1.85) & (x < 2.65) & (np.abs(z) < 0.9)
    ambient, lit = 0.8 * 0.2, 0.8 * 0.2 + 0.8 * np.sqrt(0.5)
    assert under_kept.sum() > 50 and under_gone.sum() > 50
    assert np.all(np.abs(color[under_kept][:, 0] - ambient) < 0.02), "shadow of the kept half"
    assert np.all(np.abs(color[under_gone][:, 0] - lit) < 0.02), "no shadow of the discarded half"
