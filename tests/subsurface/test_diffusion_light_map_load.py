"""The light-map pass loads its irradiance target (ObjectLightMap.drawn_mesh) where the map last held the same
mesh. That holds only if the pass writes the same texels every time; a surface slot that discards
(DistanceMapped: a traced ray leaving the hull through its open side, which depends on the camera) writes fewer
texels from some views, and those must be 0 (uncovered), not the previous draw's irradiance (review find; fails
before the fix with 1723 stale texels)."""

import numpy as np

import chiaroscuro as cs
from chiaroscuro.techniques.surface import height_fields as hf

SIZE = (2.0, 1.5)
#: Looking straight down: no traced ray leaves the hull, every chart texel written.
TOP = cs.Camera.look_at((0.0, 3.0, 0.001), (0.0, 0.0, 0.0), fov_y=50.0, near=0.1, far=20.0)
#: Grazing (tests/surface/test_distance_map_slot.py): rays near the far edge leave through the open side.
GRAZING = cs.Camera.look_at((0.0, 0.42, 2.2), (0.0, -0.05, 0.0), fov_y=22.0, near=0.1, far=20.0)


def _scene():
    scene = cs.Scene()
    diffusion = cs.TextureSpaceDiffusion(size=64, profile=((0.0001, (1, 1, 1)),), scale=1.0, gutter=0, cache=False)
    material = cs.Material(diffuse=(0.7, 0.6, 0.5), subsurface=diffusion,
                           surface=cs.DistanceMapped(hf.sines(32), depth=0.3, iterations=16, slices=16))
    scene.add(cs.Mesh.plane(SIZE), material, name="carved")
    scene.add_light(cs.DirectionalLight(direction=(-0.3, -1.0, -0.4)))
    return scene


def _irradiance(renderer, scene, camera):
    return renderer.render(scene, camera).aov("diffusion_irradiance0")


def test_a_light_map_drawn_after_another_view_matches_a_fresh_one():
    fresh = _irradiance(cs.Renderer(48, 36), _scene(), GRAZING)
    empty = fresh[..., 3] < 0.5
    renderer, scene = cs.Renderer(48, 36), _scene()
    _irradiance(renderer, scene, TOP)  # every chart texel written
    again = _irradiance(renderer, scene, GRAZING)
    assert empty.any()  # the grazing view leaves some chart texels unwritten (discarded)
    assert np.abs(again - fresh).max() < 1e-6, (
        f"{int((again[..., 3] > 0.5)[empty].sum())} texels the grazing draw left empty still hold the top view's irradiance")


def test_a_plain_surface_still_loads_and_matches_a_fresh_map():
    """Without a discarding slot the load path stays (and gives the fresh map)."""
    def scene():
        s = cs.Scene()
        s.add(cs.Mesh.plane(SIZE), cs.Material(diffuse=(0.7, 0.6, 0.5), subsurface=cs.TextureSpaceDiffusion(
            size=64, profile=((0.0001, (1, 1, 1)),), scale=1.0, gutter=0, cache=False)), name="plain")
        s.add_light(cs.DirectionalLight(direction=(-0.3, -1.0, -0.4)))
        return s
    fresh = _irradiance(cs.Renderer(48, 36), scene(), GRAZING)
    renderer, s = cs.Renderer(48, 36), scene()
    _irradiance(renderer, s, TOP)
    assert np.abs(_irradiance(renderer, s, GRAZING) - fresh).max() < 1e-6


def test_a_kept_light_map_under_a_parallax_surface_follows_the_camera():
    """Parallax offsets the uv along the view ray, so the irradiance drawn into the light map depends on the
    camera: a kept map (cache=True) must be redrawn when only the camera moves (it was keyed on the scene alone;
    review find, fails before the fix)."""
    def scene():
        s = cs.Scene()
        diffusion = cs.TextureSpaceDiffusion(size=64, profile=((0.0001, (1, 1, 1)),), scale=1.0, gutter=0, cache=True)
        s.add(cs.Mesh.plane(SIZE), cs.Material(diffuse=(0.7, 0.6, 0.5), subsurface=diffusion,
                                               surface=cs.Parallax(hf.sines(32), depth=0.2)), name="carved")
        s.add_light(cs.DirectionalLight(direction=(-0.3, -1.0, -0.4)))
        return s
    fresh = _irradiance(cs.Renderer(48, 36), scene(), GRAZING)
    renderer, s = cs.Renderer(48, 36), scene()
    top = _irradiance(renderer, s, TOP)
    assert np.abs(top - fresh).max() > 1e-3  # the two views draw different maps
    assert np.abs(_irradiance(renderer, s, GRAZING) - fresh).max() < 1e-6
