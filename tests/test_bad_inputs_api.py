"""A systematic sweep of bad arguments to the Python API (issue #8): every public constructor and function ×
bad values (wrong type, NaN, inf, negative, wrong shape, empty, huge).  Each must raise a ChiaroscuroError
(never a bare ValueError/TypeError/IndexError or numpy error), with a message, within a time limit.
Camera numeric ranges belong to tests/test_camera.py; here the camera only gets wrong types."""

from __future__ import annotations


import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro import csg
from chiaroscuro.bake.ambient import bake_ambient_occlusion
from chiaroscuro.bake.intervals import SunPath, bake_intervals, load_intervals
from chiaroscuro.render import recipe_from_techniques
from time_limit import time_limit

LIMIT_S = 20
NAN, INF = float("nan"), float("inf")

TRIANGLE = ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])


def _mesh(**kwargs):
    return cs.Mesh(*TRIANGLE, **kwargs)


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(16, 16)


@pytest.fixture(scope="module")
def scene():
    return cs.demo_scene("spheres")


@pytest.fixture(scope="module")
def frame(renderer, scene):
    return renderer.render(scene, scene.camera)


def _scene_with(**attributes):
    s = cs.Scene()
    for name, value in attributes.items():
        setattr(s, name, value)
    return s


# Each case: a function of (renderer, scene, frame, tmp_path) that must raise a ChiaroscuroError.
CASES = {
    # -- Mesh
    "mesh-vertices-none": lambda r, s, f, t: cs.Mesh(None, [[0, 1, 2]]),
    "mesh-vertices-string": lambda r, s, f, t: cs.Mesh("abc", [[0, 1, 2]]),
    "mesh-vertices-empty": lambda r, s, f, t: cs.Mesh([], [[0, 1, 2]]),
    "mesh-vertices-2d": lambda r, s, f, t: cs.Mesh([[0, 0], [1, 0], [0, 1]], [[0, 1, 2]]),
    "mesh-vertices-ragged": lambda r, s, f, t: cs.Mesh([[0, 0, 0], [1, 0], [0, 1, 0]], [[0, 1, 2]]),
    "mesh-vertices-nan": lambda r, s, f, t: cs.Mesh([[0, 0, 0], [1, 0, 0], [NAN, 1, 0]], [[0, 1, 2]]),
    "mesh-vertices-inf": lambda r, s, f, t: cs.Mesh([[0, 0, 0], [1, 0, 0], [INF, 1, 0]], [[0, 1, 2]]),
    "mesh-vertices-complex": lambda r, s, f, t: cs.Mesh(np.ones((3, 3), complex), [[0, 1, 2]]),
    "mesh-faces-none": lambda r, s, f, t: cs.Mesh(TRIANGLE[0], None),
    "mesh-faces-empty": lambda r, s, f, t: cs.Mesh(TRIANGLE[0], []),
    "mesh-faces-float": lambda r, s, f, t: cs.Mesh(TRIANGLE[0], [[0.5, 1, 2]]),
    "mesh-faces-quads": lambda r, s, f, t: cs.Mesh(TRIANGLE[0] + [[1, 1, 0]], [[0, 1, 2, 3]]),
    "mesh-faces-out-of-range": lambda r, s, f, t: cs.Mesh(TRIANGLE[0], [[0, 1, 3]]),
    "mesh-faces-negative": lambda r, s, f, t: cs.Mesh(TRIANGLE[0], [[0, 1, -1]]),
    "mesh-faces-huge-index": lambda r, s, f, t: cs.Mesh(TRIANGLE[0], [[0, 1, 2**62]]),
    "mesh-faces-string": lambda r, s, f, t: cs.Mesh(TRIANGLE[0], "012"),
    "mesh-normals-shape": lambda r, s, f, t: _mesh(normals=[[0, 0, 1]]),
    "mesh-normals-nan": lambda r, s, f, t: _mesh(normals=[[0, 0, NAN]] * 3),
    "mesh-uvs-shape": lambda r, s, f, t: _mesh(uvs=[[0, 0, 0]] * 3),
    "mesh-uvs-inf": lambda r, s, f, t: _mesh(uvs=[[0, INF]] * 3),
    "mesh-colors-shape": lambda r, s, f, t: _mesh(colors=[[1, 0]] * 3),
    "mesh-colors-rows": lambda r, s, f, t: _mesh(colors=[[1, 0, 0]] * 2),
    "mesh-colors-range": lambda r, s, f, t: _mesh(colors=[[2.0, 0, 0]] * 3),
    "mesh-colors-string": lambda r, s, f, t: _mesh(colors="red"),
    "mesh-crease-nan": lambda r, s, f, t: _mesh(crease_angle=NAN),
    "mesh-crease-negative": lambda r, s, f, t: _mesh(crease_angle=-1),
    "mesh-crease-string": lambda r, s, f, t: _mesh(crease_angle="40"),
    "mesh-name-not-string": lambda r, s, f, t: _mesh(name=3),
    "mesh-from-trimesh-not-trimesh": lambda r, s, f, t: cs.Mesh.from_trimesh("not a mesh"),
    "mesh-from-trimesh-none": lambda r, s, f, t: cs.Mesh.from_trimesh(None),
    "mesh-transformed-shape": lambda r, s, f, t: _mesh().transformed(np.eye(3)),
    "mesh-transformed-nan": lambda r, s, f, t: _mesh().transformed(np.full((4, 4), NAN)),
    "mesh-transformed-string": lambda r, s, f, t: _mesh().transformed("identity"),
    # -- Mesh primitives
    "box-negative": lambda r, s, f, t: cs.Mesh.box((-1, 1, 1)),
    "box-nan": lambda r, s, f, t: cs.Mesh.box((NAN, 1, 1)),
    "box-string": lambda r, s, f, t: cs.Mesh.box("big"),
    "box-two-numbers": lambda r, s, f, t: cs.Mesh.box((1, 1)),
    "icosphere-subdivisions-negative": lambda r, s, f, t: cs.Mesh.icosphere(-1),
    "icosphere-subdivisions-float": lambda r, s, f, t: cs.Mesh.icosphere(1.5),
    "icosphere-subdivisions-huge": lambda r, s, f, t: cs.Mesh.icosphere(50),
    "icosphere-radius-zero": lambda r, s, f, t: cs.Mesh.icosphere(1, 0.0),
    "icosphere-radius-inf": lambda r, s, f, t: cs.Mesh.icosphere(1, INF),
    "uv-sphere-segments-zero": lambda r, s, f, t: cs.Mesh.uv_sphere(1.0, 0, 8),
    "uv-sphere-segments-huge": lambda r, s, f, t: cs.Mesh.uv_sphere(1.0, 10**9, 10**9),
    "uv-sphere-rings-string": lambda r, s, f, t: cs.Mesh.uv_sphere(1.0, 8, "8"),
    "cylinder-radius-negative": lambda r, s, f, t: cs.Mesh.cylinder(-0.5),
    "cylinder-height-nan": lambda r, s, f, t: cs.Mesh.cylinder(0.5, NAN),
    "cylinder-sections-two": lambda r, s, f, t: cs.Mesh.cylinder(0.5, 1.0, 2),
    "cylinder-sections-huge": lambda r, s, f, t: cs.Mesh.cylinder(0.5, 1.0, 10**12),
    "plane-size-zero": lambda r, s, f, t: cs.Mesh.plane((0, 1)),
    "plane-subdivisions-zero": lambda r, s, f, t: cs.Mesh.plane((1, 1), (0, 1)),
    "plane-subdivisions-huge": lambda r, s, f, t: cs.Mesh.plane((1, 1), (10**6, 10**6)),
    "plane-size-string": lambda r, s, f, t: cs.Mesh.plane("1x1"),
    "torus-nan": lambda r, s, f, t: cs.Mesh.torus(NAN),
    "torus-string": lambda r, s, f, t: cs.Mesh.torus("big"),
    "torus-knot-string": lambda r, s, f, t: cs.Mesh.torus_knot("2"),
    # -- Material
    "material-diffuse-short": lambda r, s, f, t: cs.Material(diffuse=(1, 1)),
    "material-diffuse-nan": lambda r, s, f, t: cs.Material(diffuse=(NAN, 0, 0)),
    "material-diffuse-negative": lambda r, s, f, t: cs.Material(diffuse=(-1, 0, 0)),
    "material-diffuse-unknown-name": lambda r, s, f, t: cs.Material(diffuse="notacolour"),
    "material-diffuse-empty-string": lambda r, s, f, t: cs.Material(diffuse=""),
    "material-diffuse-dict": lambda r, s, f, t: cs.Material(diffuse={"r": 1}),
    "material-specular-inf": lambda r, s, f, t: cs.Material(specular=(INF, 0, 0)),
    "material-ambient-short": lambda r, s, f, t: cs.Material(ambient=(1,)),
    "material-emissive-string-list": lambda r, s, f, t: cs.Material(emissive=["a", "b", "c"]),
    "material-shininess-string": lambda r, s, f, t: cs.Material(shininess="shiny"),
    "material-shininess-none": lambda r, s, f, t: cs.Material(shininess=None),
    "material-shininess-nan": lambda r, s, f, t: cs.Material(shininess=NAN),
    "material-shininess-negative": lambda r, s, f, t: cs.Material(shininess=-1),
    "material-shininess-list": lambda r, s, f, t: cs.Material(shininess=[1, 2]),
    "material-reflectivity-string": lambda r, s, f, t: cs.Material(reflectivity="0.5"),
    "material-reflectivity-nan": lambda r, s, f, t: cs.Material(reflectivity=NAN),
    "material-transmission-negative": lambda r, s, f, t: cs.Material(transmission=-0.5),
    "material-reflect-plus-transmit": lambda r, s, f, t: cs.Material(reflectivity=0.7, transmission=0.7),
    "material-ior-zero": lambda r, s, f, t: cs.Material(ior=0),
    "material-ior-string": lambda r, s, f, t: cs.Material(ior="glass"),
    "material-ior-two": lambda r, s, f, t: cs.Material(ior=(1.5, 1.6)),
    "material-two-sided-string": lambda r, s, f, t: cs.Material(two_sided="yes"),
    "material-dynamic-env-int": lambda r, s, f, t: cs.Material(dynamic_environment=1),
    "material-texture-missing": lambda r, s, f, t: cs.Material(texture=str(t / "missing.png")),
    "material-texture-folder": lambda r, s, f, t: cs.Material(texture=str(t)),
    "material-texture-garbage": lambda r, s, f, t: cs.Material(texture=_write(t / "bad.png", b"not a png")),
    "material-texture-shape": lambda r, s, f, t: cs.Material(texture=np.zeros((4, 4, 2))),
    "material-texture-empty": lambda r, s, f, t: cs.Material(texture=np.zeros((0, 4, 3))),
    "material-texture-nan": lambda r, s, f, t: cs.Material(texture=np.full((4, 4, 3), NAN)),
    "material-texture-strings": lambda r, s, f, t: cs.Material(texture=np.array([["a"]])),
    "material-texture-number": lambda r, s, f, t: cs.Material(texture=3),
    # -- lights
    "point-position-short": lambda r, s, f, t: cs.PointLight(position=(0, 1)),
    "point-position-string": lambda r, s, f, t: cs.PointLight(position="up"),
    "point-position-none": lambda r, s, f, t: cs.PointLight(position=None),
    "point-position-nan": lambda r, s, f, t: cs.PointLight(position=(NAN, 0, 0)),
    "point-color-negative": lambda r, s, f, t: cs.PointLight(color=(-1, 0, 0)),
    "point-color-name": lambda r, s, f, t: cs.PointLight(color="notacolour"),
    "point-intensity-string": lambda r, s, f, t: cs.PointLight(intensity="bright"),
    "point-intensity-nan": lambda r, s, f, t: cs.PointLight(intensity=NAN),
    "point-intensity-negative": lambda r, s, f, t: cs.PointLight(intensity=-1),
    "point-attenuation-zero": lambda r, s, f, t: cs.PointLight(attenuation=(0, 0, 0)),
    "point-attenuation-string": lambda r, s, f, t: cs.PointLight(attenuation="none"),
    "directional-zero": lambda r, s, f, t: cs.DirectionalLight(direction=(0, 0, 0)),
    "directional-string": lambda r, s, f, t: cs.DirectionalLight(direction="down"),
    "directional-inf": lambda r, s, f, t: cs.DirectionalLight(direction=(INF, -1, 0)),
    "spot-angles-reversed": lambda r, s, f, t: cs.SpotLight(inner_angle=40, outer_angle=30),
    "spot-angle-nan": lambda r, s, f, t: cs.SpotLight(inner_angle=NAN),
    "spot-angle-string": lambda r, s, f, t: cs.SpotLight(outer_angle="wide"),
    "spot-angle-none": lambda r, s, f, t: cs.SpotLight(inner_angle=None),
    "spot-direction-zero": lambda r, s, f, t: cs.SpotLight(direction=(0, 0, 0)),
    # -- Scene
    "scene-background-short": lambda r, s, f, t: cs.Scene(background=(1, 1)),
    "scene-background-nan": lambda r, s, f, t: cs.Scene(background=(NAN, 0, 0)),
    "scene-ambient-string": lambda r, s, f, t: cs.Scene(ambient="lots"),
    "scene-add-not-mesh": lambda r, s, f, t: cs.Scene().add("a mesh"),
    "scene-add-none": lambda r, s, f, t: cs.Scene().add(None),
    "scene-add-bad-material": lambda r, s, f, t: cs.Scene().add(_mesh(), material="red"),
    "scene-add-bad-transform": lambda r, s, f, t: cs.Scene().add(_mesh(), transform=np.eye(3)),
    "scene-add-nan-transform": lambda r, s, f, t: cs.Scene().add(_mesh(), transform=np.full((4, 4), NAN)),
    "scene-add-light-not-light": lambda r, s, f, t: cs.Scene().add_light("sun"),
    "scene-add-light-none": lambda r, s, f, t: cs.Scene().add_light(None),
    "scene-too-many-lights": lambda r, s, f, t: _many_lights(),
    "scene-set-light-index": lambda r, s, f, t: cs.Scene().set_light(5, cs.PointLight()),
    "scene-set-light-not-light": lambda r, s, f, t: _one_light_scene().set_light(0, "sun"),
    "scene-set-light-string-index": lambda r, s, f, t: _one_light_scene().set_light("0", cs.PointLight()),
    "scene-remove-not-object": lambda r, s, f, t: cs.Scene().remove("ball"),
    "scene-object-material-string": lambda r, s, f, t: setattr(_one_object_scene().objects[0], "material", "red"),
    "scene-object-transform-shape": lambda r, s, f, t: setattr(_one_object_scene().objects[0], "transform", np.eye(2)),
    "scene-object-velocity-nan": lambda r, s, f, t: setattr(_one_object_scene().objects[0], "velocity", (NAN, 0, 0)),
    "scene-environment-not-environment": lambda r, s, f, t: r.render(_scene_with(environment="sky"), s.camera),
    # -- Camera: wrong types only (the numeric ranges are tests/test_camera.py's)
    "camera-look-at-eye-string": lambda r, s, f, t: cs.Camera.look_at("here", (0, 0, 0)),
    "camera-look-at-target-none": lambda r, s, f, t: cs.Camera.look_at((0, 0, 1), None),
    "camera-look-at-up-short": lambda r, s, f, t: cs.Camera.look_at((0, 0, 1), (0, 0, 0), (0, 1)),
    "camera-look-at-fov-string": lambda r, s, f, t: cs.Camera.look_at((0, 0, 1), (0, 0, 0), fov_y="wide"),
    "camera-look-at-near-string": lambda r, s, f, t: cs.Camera.look_at((0, 0, 1), (0, 0, 0), near="close"),
    # -- Recipe
    "recipe-unknown-field": lambda r, s, f, t: cs.Recipe(shadow="map"),
    "recipe-shading": lambda r, s, f, t: cs.Recipe(shading="phong"),
    "recipe-shading-none": lambda r, s, f, t: cs.Recipe(shading=None),
    "recipe-color-format": lambda r, s, f, t: cs.Recipe(color_format="rgba8unorm"),
    "recipe-exposure-nan": lambda r, s, f, t: cs.Recipe(exposure=NAN),
    "recipe-exposure-negative": lambda r, s, f, t: cs.Recipe(exposure=-1),
    "recipe-exposure-string": lambda r, s, f, t: cs.Recipe(exposure="bright"),
    "recipe-tone-mapping": lambda r, s, f, t: cs.Recipe(tone_mapping="filmic"),
    "recipe-shadows-unknown": lambda r, s, f, t: cs.Recipe(shadows="soft"),
    "recipe-shadows-number": lambda r, s, f, t: cs.Recipe(shadows=3),
    "recipe-shadows-tuple-unknown": lambda r, s, f, t: cs.Recipe(shadows=("map", "soft")),
    "recipe-shadow-map-size-zero": lambda r, s, f, t: cs.Recipe(shadow_map_size=0),
    "recipe-shadow-map-size-float": lambda r, s, f, t: cs.Recipe(shadow_map_size=512.5),
    "recipe-shadow-map-size-string": lambda r, s, f, t: cs.Recipe(shadow_map_size="big"),
    "recipe-shadow-pcf-even": lambda r, s, f, t: cs.Recipe(shadow_pcf=0),
    "recipe-shadow-bias-nan": lambda r, s, f, t: cs.Recipe(shadow_bias=NAN),
    "recipe-slope-bias-string": lambda r, s, f, t: cs.Recipe(shadow_slope_bias="x"),
    "recipe-volume-silhouettes": lambda r, s, f, t: cs.Recipe(volume_silhouettes="magic"),
    "recipe-planar-opacity-range": lambda r, s, f, t: cs.Recipe(planar_opacity=1.5),
    "recipe-planar-opacity-nan": lambda r, s, f, t: cs.Recipe(planar_opacity=NAN),
    "recipe-sun-time-range": lambda r, s, f, t: cs.Recipe(sun_time=2.0),
    "recipe-sun-time-string": lambda r, s, f, t: cs.Recipe(sun_time="noon"),
    "recipe-sun-size-negative": lambda r, s, f, t: cs.Recipe(sun_angular_size=-0.1),
    "recipe-ao-string": lambda r, s, f, t: cs.Recipe(ambient_occlusion="yes"),
    "recipe-ao-rays-zero": lambda r, s, f, t: cs.Recipe(ambient_occlusion_rays=0),
    "recipe-ao-distance-negative": lambda r, s, f, t: cs.Recipe(ambient_occlusion_distance=-1),
    "recipe-csg": lambda r, s, f, t: cs.Recipe(csg="fast"),
    "recipe-samples-zero": lambda r, s, f, t: cs.Recipe(samples=0),
    "recipe-samples-float": lambda r, s, f, t: cs.Recipe(samples=2.5),
    "recipe-samples-huge": lambda r, s, f, t: cs.Recipe(samples=10**9),
    "recipe-samples-string": lambda r, s, f, t: cs.Recipe(samples="4"),
    "recipe-samples-bool": lambda r, s, f, t: cs.Recipe(samples=True),
    "recipe-aperture-negative": lambda r, s, f, t: cs.Recipe(aperture=-0.1),
    "recipe-aperture-nan": lambda r, s, f, t: cs.Recipe(aperture=NAN),
    "recipe-focus-zero": lambda r, s, f, t: cs.Recipe(focus_distance=0),
    "recipe-focus-inf": lambda r, s, f, t: cs.Recipe(focus_distance=INF),
    "recipe-shutter-negative": lambda r, s, f, t: cs.Recipe(shutter=-1),
    "recipe-environment-string": lambda r, s, f, t: cs.Recipe(environment="sky"),
    "recipe-with-unknown": lambda r, s, f, t: cs.Recipe().with_(colour="red"),
    "recipe-with-bad-value": lambda r, s, f, t: cs.Recipe().with_(samples=-1),
    "recipe-from-unknown-technique": lambda r, s, f, t: recipe_from_techniques(["nope"]),
    "recipe-from-conflict": lambda r, s, f, t: recipe_from_techniques(["toon", "unlit"]),
    "recipe-from-a-string": lambda r, s, f, t: recipe_from_techniques("toon"),
    "recipe-from-none-entry": lambda r, s, f, t: recipe_from_techniques([None]),
    "recipe-from-number": lambda r, s, f, t: recipe_from_techniques(3),
    # -- Renderer and render()
    "renderer-zero": lambda r, s, f, t: cs.Renderer(0, 16),
    "renderer-negative": lambda r, s, f, t: cs.Renderer(16, -16),
    "renderer-float": lambda r, s, f, t: cs.Renderer(16.5, 16),
    "renderer-string": lambda r, s, f, t: cs.Renderer("16", 16),
    "renderer-none": lambda r, s, f, t: cs.Renderer(None, 16),
    "renderer-nan": lambda r, s, f, t: cs.Renderer(NAN, 16),
    "renderer-inf": lambda r, s, f, t: cs.Renderer(INF, 16),
    "renderer-huge": lambda r, s, f, t: cs.Renderer(10**6, 10**6),
    "renderer-huger": lambda r, s, f, t: cs.Renderer(10**30, 16),
    "render-scene-none": lambda r, s, f, t: r.render(None, s.camera),
    "render-scene-string": lambda r, s, f, t: r.render("spheres", s.camera),
    "render-camera-none": lambda r, s, f, t: r.render(s, None),
    "render-camera-tuple": lambda r, s, f, t: r.render(s, (0, 0, 5)),
    "render-recipe-string": lambda r, s, f, t: r.render(s, s.camera, "toon"),
    "render-recipe-dict": lambda r, s, f, t: r.render(s, s.camera, {"shading": "toon"}),
    # -- Viewer (each fails before a window would open)
    "viewer-scene-string": lambda r, s, f, t: cs.Viewer("spheres"),
    "viewer-scene-none": lambda r, s, f, t: cs.Viewer(None),
    "viewer-recipe-string": lambda r, s, f, t: cs.Viewer(s, "toon"),
    "viewer-camera-tuple": lambda r, s, f, t: cs.Viewer(s, camera=(0, 0, 5)),
    "viewer-size-zero": lambda r, s, f, t: cs.Viewer(s, size=(0, 0)),
    "viewer-size-string": lambda r, s, f, t: cs.Viewer(s, size="960x640"),
    "viewer-size-huge": lambda r, s, f, t: cs.Viewer(s, size=(10**6, 10**6)),
    # -- Frame
    "frame-aov-unknown": lambda r, s, f, t: f.aov("nope"),
    "frame-aov-none": lambda r, s, f, t: f.aov(None),
    "frame-aov-number": lambda r, s, f, t: f.aov(3),
    "frame-aov-light-unknown": lambda r, s, f, t: f.aov("normal", light=99),
    # -- files: load_mesh / load_scene
    "load-mesh-missing": lambda r, s, f, t: cs.load_mesh(t / "missing.obj"),
    "load-mesh-folder": lambda r, s, f, t: cs.load_mesh(t),
    "load-mesh-none": lambda r, s, f, t: cs.load_mesh(None),
    "load-mesh-number": lambda r, s, f, t: cs.load_mesh(3),
    "load-mesh-empty-string": lambda r, s, f, t: cs.load_mesh(""),
    "load-mesh-under-a-file": lambda r, s, f, t: cs.load_mesh("/etc/passwd/x.obj"),
    "load-mesh-unknown-suffix": lambda r, s, f, t: cs.load_mesh(_write(t / "m.xyz", b"1 2 3")),
    "load-mesh-no-suffix": lambda r, s, f, t: cs.load_mesh(_write(t / "m", b"v 0 0 0")),
    **{f"load-mesh-empty{x}": (lambda x: lambda r, s, f, t: cs.load_mesh(_write(t / f"e{x}", b"")))(x)
       for x in (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")},
    **{f"load-mesh-binary{x}": (lambda x: lambda r, s, f, t: cs.load_mesh(_write(t / f"b{x}", bytes(range(256)) * 8)))(x)
       for x in (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")},
    "load-mesh-crease-nan": lambda r, s, f, t: cs.load_mesh(_write(t / "ok.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), NAN),
    "load-mesh-crease-string": lambda r, s, f, t: cs.load_mesh(_write(t / "ok.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), "x"),
    "load-scene-missing": lambda r, s, f, t: cs.load_scene(t / "missing.ply"),
    "load-scene-binary": lambda r, s, f, t: cs.load_scene(_write(t / "b.glb", bytes(range(256)))),
    "load-scene-ground-string": lambda r, s, f, t: cs.load_scene(_write(t / "ok.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
                                                                 ground="yes"),
    "load-scene-lights-string": lambda r, s, f, t: cs.load_scene(_write(t / "ok.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
                                                                 lights="yes"),
    # -- demo scenes
    "demo-unknown": lambda r, s, f, t: cs.demo_scene("nope"),
    "demo-empty": lambda r, s, f, t: cs.demo_scene(""),
    "demo-none": lambda r, s, f, t: cs.demo_scene(None),
    "demo-number": lambda r, s, f, t: cs.demo_scene(3),
    "demo-list": lambda r, s, f, t: cs.demo_scene(["demo"]),
    # -- CSG constructors
    "csg-box-negative": lambda r, s, f, t: csg.box(-1),
    "csg-box-nan": lambda r, s, f, t: csg.box(NAN),
    "csg-box-string": lambda r, s, f, t: csg.box("big"),
    "csg-box-short": lambda r, s, f, t: csg.box((1, 1)),
    "csg-box-material-string": lambda r, s, f, t: csg.box(1, material="red"),
    "csg-sphere-zero": lambda r, s, f, t: csg.sphere(0),
    "csg-sphere-inf": lambda r, s, f, t: csg.sphere(INF),
    "csg-sphere-string": lambda r, s, f, t: csg.sphere("1"),
    "csg-sphere-segments-zero": lambda r, s, f, t: csg.sphere(1, segments=0),
    "csg-sphere-segments-huge": lambda r, s, f, t: csg.sphere(1, segments=10**7),
    "csg-sphere-segments-float": lambda r, s, f, t: csg.sphere(1, segments=2.5),
    "csg-cylinder-negative": lambda r, s, f, t: csg.cylinder(-1),
    "csg-cylinder-radii-zero": lambda r, s, f, t: csg.cylinder(1, 0, 0),
    "csg-cylinder-nan": lambda r, s, f, t: csg.cylinder(1, NAN),
    "csg-polyhedron-empty": lambda r, s, f, t: csg.polyhedron([], []),
    "csg-polyhedron-bad-index": lambda r, s, f, t: csg.polyhedron([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 1, 9]]),
    "csg-polyhedron-string": lambda r, s, f, t: csg.polyhedron("points", "faces"),
    "csg-solid-not-mesh": lambda r, s, f, t: csg.solid("mesh"),
    "csg-union-empty": lambda r, s, f, t: csg.union(),
    "csg-union-not-node": lambda r, s, f, t: csg.union(csg.box(1), "box"),
    "csg-difference-number": lambda r, s, f, t: csg.difference(csg.box(1), 3),
    "csg-intersection-none": lambda r, s, f, t: csg.intersection(None, csg.box(1)),
    "csg-transformed-shape": lambda r, s, f, t: csg.box(1).transformed(np.eye(3)),
    "csg-transformed-nan": lambda r, s, f, t: csg.box(1).transformed(np.full((4, 4), NAN)),
    "csg-with-material-string": lambda r, s, f, t: csg.box(1).with_material("red"),
    "csg-sub-number": lambda r, s, f, t: csg.box(1) - 3,
    # -- Environment
    "env-faces-shape": lambda r, s, f, t: cs.Environment(np.zeros((6, 4, 5, 3))),
    "env-faces-five": lambda r, s, f, t: cs.Environment(np.zeros((5, 4, 4, 3))),
    "env-faces-empty": lambda r, s, f, t: cs.Environment(np.zeros((6, 0, 0, 3))),
    "env-faces-nan": lambda r, s, f, t: cs.Environment(np.full((6, 2, 2, 3), NAN)),
    "env-faces-string": lambda r, s, f, t: cs.Environment("sky"),
    "env-faces-none": lambda r, s, f, t: cs.Environment(None),
    "env-format": lambda r, s, f, t: cs.Environment(np.zeros((6, 2, 2, 3)), format="rgba8unorm"),
    "env-function-not-callable": lambda r, s, f, t: cs.Environment.from_function("sky"),
    "env-function-wrong-shape": lambda r, s, f, t: cs.Environment.from_function(lambda d: np.zeros(7), 4),
    "env-function-size-zero": lambda r, s, f, t: cs.Environment.from_function(lambda d: d, 0),
    "env-function-size-huge": lambda r, s, f, t: cs.Environment.from_function(lambda d: d, 10**6),
    "env-function-size-float": lambda r, s, f, t: cs.Environment.from_function(lambda d: d, 4.5),
    "env-constant-short": lambda r, s, f, t: cs.Environment.constant((1, 1)),
    "env-constant-nan": lambda r, s, f, t: cs.Environment.constant((NAN, 1, 1)),
    "env-constant-string": lambda r, s, f, t: cs.Environment.constant("notacolour"),
    "env-equirect-shape": lambda r, s, f, t: cs.Environment.from_equirect(np.zeros((4, 4, 3), np.float32)),
    "env-equirect-2d": lambda r, s, f, t: cs.Environment.from_equirect(np.zeros((4, 8), np.float32)),
    "env-equirect-missing": lambda r, s, f, t: cs.Environment.from_equirect(str(t / "missing.hdr")),
    "env-equirect-none": lambda r, s, f, t: cs.Environment.from_equirect(None),
    "env-equirect-nan": lambda r, s, f, t: cs.Environment.from_equirect(np.full((4, 8, 3), NAN, np.float32)),
    "env-images-five": lambda r, s, f, t: cs.Environment.from_images([np.zeros((2, 2, 3), np.float32)] * 5),
    "env-images-sizes": lambda r, s, f, t: cs.Environment.from_images([np.zeros((2, 2, 3), np.float32)] * 5
                                                                      + [np.zeros((4, 4, 3), np.float32)]),
    "env-images-not-square": lambda r, s, f, t: cs.Environment.from_images([np.zeros((2, 4, 3), np.float32)] * 6),
    "env-images-number": lambda r, s, f, t: cs.Environment.from_images(6),
    "env-direction-encoding-size": lambda r, s, f, t: cs.Environment.direction_encoding(-1),
    # -- bakes
    "bake-intervals-not-scene": lambda r, s, f, t: bake_intervals("sundial"),
    "bake-intervals-resolution-zero": lambda r, s, f, t: bake_intervals(cs.demo_scene("sundial"), 0),
    "bake-intervals-resolution-float": lambda r, s, f, t: bake_intervals(cs.demo_scene("sundial"), 4.5),
    "bake-intervals-resolution-huge": lambda r, s, f, t: bake_intervals(cs.demo_scene("sundial"), 10**6),
    "bake-intervals-steps-one": lambda r, s, f, t: bake_intervals(cs.demo_scene("sundial"), 4, 1),
    "bake-intervals-steps-huge": lambda r, s, f, t: bake_intervals(cs.demo_scene("sundial"), 4, 10**9),
    "bake-intervals-huge-work": lambda r, s, f, t: bake_intervals(cs.demo_scene("sundial"), 4096, 2048),
    "bake-intervals-steps-string": lambda r, s, f, t: bake_intervals(cs.demo_scene("sundial"), 4, "8"),
    "bake-intervals-path-string": lambda r, s, f, t: bake_intervals(cs.demo_scene("sundial"), 4, 4, path="noon"),
    "bake-intervals-receivers-unknown": lambda r, s, f, t: bake_intervals(cs.demo_scene("sundial"), 4, 4, receivers=["nope"]),
    "bake-intervals-receivers-index": lambda r, s, f, t: bake_intervals(cs.demo_scene("sundial"), 4, 4, receivers=[99]),
    "bake-intervals-no-uvs": lambda r, s, f, t: bake_intervals(cs.demo_scene("spheres"), 4, 4),
    "bake-intervals-empty-scene": lambda r, s, f, t: bake_intervals(cs.Scene(), 4, 4),
    "sun-path-elevation-nan": lambda r, s, f, t: SunPath(NAN),
    "sun-path-elevation-zero": lambda r, s, f, t: SunPath(0),
    "sun-path-elevation-string": lambda r, s, f, t: SunPath("high"),
    "sun-path-azimuth-inf": lambda r, s, f, t: SunPath(60, INF),
    "sun-path-light-negative": lambda r, s, f, t: SunPath(60, 0, -1),
    "load-intervals-missing": lambda r, s, f, t: load_intervals(t / "missing.npz"),
    "load-intervals-garbage": lambda r, s, f, t: load_intervals(_write(t / "g.npz", b"garbage")),
    "load-intervals-folder": lambda r, s, f, t: load_intervals(t),
    "bake-save-folder": lambda r, s, f, t: _small_bake().save(t),
    "bake-save-under-a-file": lambda r, s, f, t: _small_bake().save("/etc/passwd/b.npz"),
    "bake-ao-not-scene": lambda r, s, f, t: bake_ambient_occlusion("demo"),
    "bake-ao-rays-zero": lambda r, s, f, t: bake_ambient_occlusion(cs.demo_scene("spheres"), 0),
    "bake-ao-rays-huge": lambda r, s, f, t: bake_ambient_occlusion(cs.demo_scene("spheres"), 10**12),
    "bake-ao-rays-string": lambda r, s, f, t: bake_ambient_occlusion(cs.demo_scene("spheres"), "many"),
    "bake-ao-distance-negative": lambda r, s, f, t: bake_ambient_occlusion(cs.demo_scene("spheres"), 4, -1),
    "bake-ao-distance-nan": lambda r, s, f, t: bake_ambient_occlusion(cs.demo_scene("spheres"), 4, NAN),
    "bake-ao-seed-string": lambda r, s, f, t: bake_ambient_occlusion(cs.demo_scene("spheres"), 4, seed="x"),
}


def _write(path, content: bytes) -> str:
    path.write_bytes(content)
    return str(path)


def _one_light_scene():
    s = cs.Scene()
    s.add_light(cs.PointLight())
    return s


def _one_object_scene():
    s = cs.Scene()
    s.add(_mesh())
    return s


def _many_lights():
    s = cs.Scene()
    for _ in range(100):
        s.add_light(cs.PointLight())


_BAKE = []


def _small_bake():
    if not _BAKE:
        _BAKE.append(bake_intervals(cs.demo_scene("sundial"), 4, 4, cache=False))
    return _BAKE[0]


def _params():
    for name, case in CASES.items():
        yield pytest.param(case, id=name)


@pytest.mark.parametrize("case", list(_params()))
def test_bad_argument_raises_a_chiaroscuro_error(renderer, scene, frame, tmp_path, case):
    with time_limit(LIMIT_S, "the call"), pytest.raises(cs.ChiaroscuroError) as raised:
        case(renderer, scene, frame, tmp_path)
    message = str(raised.value)
    assert len(message) > 10 and "\n" not in message.strip(), message
