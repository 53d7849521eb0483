"""The `shadows` demo scene: casters with holes and self-shadowing over a ground plane.

A torus (one hole), a box frame (a cube with three square tunnels bored
through it: six windows, built with manifold3d) and a torus knot (which
shadows itself), standing on or above a flat ground plane (the receiver of
planar shadows), lit by a directional light and a point light.  Every caster
is a closed mesh, as shadow volumes need.
"""

from __future__ import annotations

import numpy as np

from ... import math3d
from ...scene.camera import Camera
from ...reference import checks
from ...render.registry import Card
from ...scene.demos import Demo, checker_texture
from ...scene.lights import DirectionalLight, PointLight
from ...scene.material import Material
from ...scene.mesh import Mesh
from ...scene.scene import Scene


def box_frame(size: float = 1.0, bar: float = 0.16, name: str = "box frame") -> Mesh:
    """A cube of side `size` with square tunnels of side `size − 2·bar` bored along x, y and z:
    the twelve edges of the cube remain as bars of thickness `bar` (one closed genus-5 surface)."""
    import manifold3d

    hole = size - 2.0 * bar
    long = 2.0 * size
    solid = manifold3d.Manifold.cube([size, size, size], center=True)
    for extent in ([long, hole, hole], [hole, long, hole], [hole, hole, long]):
        solid = solid - manifold3d.Manifold.cube(extent, center=True)
    mesh = solid.to_mesh()
    vertices = np.asarray(mesh.vert_properties, np.float64)[:, :3]
    faces = np.asarray(mesh.tri_verts, np.int64)
    # Flat sides: crease at every right angle.
    return Mesh(vertices, faces, crease_angle=30.0, name=name)


def shadows_scene() -> Scene:
    scene = Scene(background=(0.03, 0.035, 0.05), ambient=(0.16, 0.16, 0.18))
    scene.add(Mesh.plane((10, 10), (1, 1), name="ground"),
              material=Material(diffuse=(0.9, 0.9, 0.9), texture=checker_texture(256, 10, (0.8, 0.8, 0.78), (0.55, 0.55, 0.6)),
                                specular=(0.05, 0.05, 0.05), shininess=16))
    scene.add(Mesh.torus(0.62, 0.2, 96, 32, name="torus"),
              material=Material(diffuse=(0.75, 0.45, 0.85), specular=(0.5, 0.5, 0.5), shininess=64),
              transform=math3d.compose(math3d.translate((-2.1, 0.95, 0.2)), math3d.rotate((0, 1, 0), 35),
                                       math3d.rotate((1, 0, 0), 90)))
    scene.add(box_frame(1.3, 0.17),
              material=Material(diffuse=(0.3, 0.7, 0.4), specular=(0.2, 0.2, 0.2), shininess=24),
              transform=math3d.compose(math3d.translate((0.2, 1.05, -1.1)), math3d.rotate((0, 1, 0), 25),
                                       math3d.rotate((1, 0, 0), 15)))
    scene.add(Mesh.torus_knot(2, 3, radius=0.62, tube=0.2, segments=384, sides=32, name="torus knot"),
              material=Material(diffuse=(0.85, 0.3, 0.15), specular=(0.6, 0.6, 0.6), shininess=64),
              transform=math3d.translate((2.0, 1.25, 0.7)))
    scene.add_light(DirectionalLight(direction=(0.5, -1.0, 0.3), color=(1.0, 0.95, 0.85), intensity=0.7))
    scene.add_light(PointLight(position=(-0.6, 5.5, 1.2), color=(0.9, 0.95, 1.0), intensity=1.4, attenuation=(1, 0.0, 0.02)))
    scene.camera = Camera.look_at(eye=(0.6, 4.1, 6.6), target=(0.4, 0.5, 0.3), fov_y=45.0, near=0.1, far=100.0)
    return scene


# -- the chapter's named techniques, gallery cards, debug view and bench rows ---------------------------
def _shadow_map_view(frame, name: str) -> np.ndarray:
    """A shadow map's depth as grey (near = white, nothing = dark blue); cube faces side by side."""
    depth = frame.aov(name)
    if depth.ndim == 3:
        depth = np.concatenate(list(depth), axis=1)
    drawn = depth > 0.0  # reversed-Z: 1 at the light's near plane, 0 where nothing was drawn
    lo, hi = np.percentile(depth[drawn], [0.5, 99.5]) if drawn.any() else (0.0, 1.0)
    t = np.clip((depth - lo) / max(hi - lo, 1e-9), 0.0, 1.0)  # 1 = nearest
    return np.where(drawn[..., None], t[..., None].repeat(3, -1), np.array([0.05, 0.05, 0.2]))


def _map_frame_rerendered(frames: int = 10) -> dict:
    """The peer scene's shadow-map frame with the map re-rendered every frame (a changing scene)."""
    import statistics
    import time

    from ...render import Recipe, Renderer
    from ...render.registry import demo_scene

    renderer, scene = Renderer(1024, 768), demo_scene("peer")
    walls = []
    for i in range(frames + 3):
        scene.ambient = scene.ambient  # a new scene version: the light pass runs again
        t0 = time.perf_counter()
        renderer.render(scene, scene.camera, Recipe(shadows="map")).image_array()
        if i >= 3:
            walls.append((time.perf_counter() - t0) * 1e3)
    return {"name": "peer / shadow-map at 1024x768, 2048² map re-rendered every frame (render + readback)",
            "value": statistics.median(walls), "unit": "ms wall"}


# What this module adds to the shadows record (techniques/shadows/__init__.py).
DEMOS = (Demo("shadows", "casters with holes and self-shadowing (torus, box frame, torus knot) over a ground "
                         "plane, with a directional and a point light", shadows_scene),)
CLI_NAMES = {
    "planar": ("planar projected shadows (Blinn): casters flattened onto the flat objects, stencil-marked, opaque",
               {"shadows": "planar", "planar_opacity": 1.0}),
    "planar-translucent": ("planar projected shadows at opacity 0.6, each pixel darkened once",
                           {"shadows": "planar", "planar_opacity": 0.6}),
    "shadow-map": ("shadow maps for every light: 2048², slope-scaled bias, 3x3 PCF", {"shadows": "map"}),
    "shadow-map-planar": ("light 0 with a shadow map, every other light with planar shadows",
                          {"shadows": ("map",) + ("planar",) * 15}),
}
DEBUG_VIEWS = {f"shadow_map{i}": (lambda frame, name=f"shadow_map{i}": _shadow_map_view(frame, name)) for i in range(16)}
CARDS = (
    Card("shadows-planar", "Shadows: planar projected (opaque)", "shadows", ("blinn-phong", "planar"),
         "Blinn's M = (P·L)I − L Pᵀ flattens every caster onto the ground; the ground marks its visible "
         "pixels in the stencil and each flattened caster darkens a marked pixel once. Casters do not "
         "shadow themselves: only flat objects receive.", check=checks.visibility(receivers_only=True)),
    Card("shadows-planar-translucent", "Shadows: planar projected (semi-transparent)", "shadows",
         ("blinn-phong", "planar-translucent"),
         "planar_opacity = 0.6: the stencil is cleared on the first write, so each pixel is darkened "
         "exactly once although the flattened triangles of each closed caster overlap at least two deep.",
         check=checks.visibility(receivers_only=True)),
    Card("shadows-map", "Shadows: shadow maps, 3×3 PCF", "shadows", ("blinn-phong", "shadow-map"),
         "A 2048² orthographic map fitted to the scene for the sun, a six-face cube for the point light; "
         "slope-scaled depth bias, 3×3 PCF from gathered 2×2 comparison blocks weighted in the shader; the sun's map is looked up inside the shading pass. Casters shadow "
         "themselves and each other.", check=checks.visibility()),
    Card("shadows-map-debug", "Shadow map (debug view)", "shadows", ("blinn-phong", "shadow-map"),
         "Frame.aov('shadow_map0'): the sun's depth map (near = white, nothing = blue).", "shadow_map0", check=checks.visibility()),
)
BENCH_ROWS = (("shadows", ("planar",)), ("shadows", ("shadow-map",)), ("peer", ("shadow-map",)))
BENCH_FIGURES = (_map_frame_rerendered,)
