"""Loading what files hold: vertex colours, textures named with Windows paths, missing textures,
compressed glTF meshes, and the default lights of load_scene."""

import importlib.util
import json
import struct
import warnings

import numpy as np
import pytest
import trimesh
from PIL import Image

import chiaroscuro as cs
from chiaroscuro.scene.loaders import MissingAssetWarning

QUAD_OBJ = """mtllib {mtl}
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
usemtl m
f 1/1 2/2 3/3
f 1/1 3/3 4/4
"""


def quad_with_texture_line(tmp_path, map_line, texture_name="tex.png"):
    Image.new("RGB", (2, 2), (255, 0, 0)).save(tmp_path / texture_name)
    (tmp_path / "quad.mtl").write_text(f"newmtl m\nKd 1 1 1\n{map_line}\n")
    path = tmp_path / "quad.obj"
    path.write_text(QUAD_OBJ.format(mtl="quad.mtl"))
    return path


def head_on_unlit(scene, size=16):
    cam = cs.Camera.look_at((0.5, 0.5, 2), (0.5, 0.5, 0), orthographic=True, ortho_height=1.0, near=0.5, far=5)
    return cs.Renderer(size, size).render(scene, cam, cs.Recipe(shading="unlit", color_format="rgba32float")).color


def test_mtl_texture_path_with_backslashes_is_found(tmp_path):
    path = quad_with_texture_line(tmp_path, "map_Kd .\\tex.png")
    with warnings.catch_warnings():
        warnings.simplefilter("error", MissingAssetWarning)
        scene = cs.load_scene(path)
    assert scene.objects[0].material.texture is not None
    assert np.allclose(head_on_unlit(scene)[8, 8, :3], (1, 0, 0), atol=1e-3)  # the red texture, not white Kd


def test_missing_texture_is_a_warning_naming_the_file(tmp_path):
    path = quad_with_texture_line(tmp_path, "map_Kd textures/wood.png")
    with pytest.warns(MissingAssetWarning, match=r"'textures/wood.png'"):
        scene = cs.load_scene(path)
    assert scene.objects[0].material.texture is None
    with pytest.warns(MissingAssetWarning, match="wood.png"):
        cs.load_mesh(path)


def test_missing_material_library_is_a_warning(tmp_path):
    path = tmp_path / "quad.obj"
    path.write_text(QUAD_OBJ.format(mtl="gone.mtl"))
    with pytest.warns(MissingAssetWarning, match="gone.mtl"):
        cs.load_scene(path)


def draco_glb(path, extension="KHR_draco_mesh_compression"):
    """A glb shaped like a Draco- (or meshopt-) compressed file: the primitive's data lives in the
    extension, its accessors have a count but no bufferView (readers without the decoder see zeros)."""
    trimesh.creation.box().export(path)
    data = path.read_bytes()
    length = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + length])
    binary = data[20 + length:]
    for accessor in doc["accessors"]:
        accessor.pop("bufferView", None)
        accessor.pop("byteOffset", None)
    for primitive in doc["meshes"][0]["primitives"]:
        primitive["extensions"] = {extension: {"bufferView": 0, "attributes": {"POSITION": 0}}}
    doc["extensionsUsed"] = doc["extensionsRequired"] = [extension]
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    header = struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(text) + len(binary))
    path.write_bytes(header + struct.pack("<I4s", len(text), b"JSON") + text + binary)


@pytest.mark.parametrize("extension, name", [("KHR_draco_mesh_compression", "Draco"), ("EXT_meshopt_compression", "meshopt")])
def test_compressed_gltf_is_a_clear_error(tmp_path, extension, name):
    if name == "Draco" and importlib.util.find_spec("DracoPy") is not None:
        pytest.skip("DracoPy is installed: trimesh decodes Draco itself")
    path = tmp_path / "compressed.glb"
    draco_glb(path, extension)
    for load in (cs.load_scene, cs.load_mesh):
        with pytest.raises(cs.InputError, match=f"{name} compression .*{extension}.*cannot decode here; .*export it again without"):
            load(path)


def test_compressed_gltf_on_the_command_line(tmp_path, capsys):
    from chiaroscuro.cli import main

    if importlib.util.find_spec("DracoPy") is not None:
        pytest.skip("DracoPy is installed: trimesh decodes Draco itself")
    path = tmp_path / "compressed.gltf"
    draco_glb(tmp_path / "c.glb")
    data = (tmp_path / "c.glb").read_bytes()
    path.write_bytes(data[20:20 + struct.unpack_from("<I", data, 12)[0]])  # the JSON alone, as a .gltf
    out = tmp_path / "out.png"
    assert main(["render", str(path), "--size", "16x16", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "Draco compression" in err and "Traceback" not in err and not out.exists()


def vertex_coloured_triangle_pair():
    return trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]],
                           vertex_colors=[[255, 0, 0, 255], [0, 255, 0, 255], [0, 0, 255, 255], [128, 128, 128, 255]],
                           process=False)


@pytest.mark.parametrize("suffix", [".ply", ".obj", ".glb"])
def test_vertex_colours_are_loaded_and_rendered(tmp_path, suffix):
    path = tmp_path / f"coloured{suffix}"
    vertex_coloured_triangle_pair().export(path)
    scene = cs.load_scene(path, lights=False)
    (obj,) = scene.objects
    assert obj.mesh.has_colors and obj.material.diffuse == (1.0, 1.0, 1.0)
    # glTF's COLOR_0 is linear; PLY and OBJ colours are sRGB bytes.
    grey = 128 / 255 if suffix == ".glb" else ((128 / 255 + 0.055) / 1.055) ** 2.4
    by_corner = {tuple(np.round(p, 6)): c for p, c in zip(obj.mesh.render.positions, obj.mesh.render.colors[:, :3])}
    assert np.allclose(by_corner[(0.0, 1.0, 0.0)], grey, atol=1e-6) and np.allclose(by_corner[(1.0, 0.0, 0.0)], (0, 1, 0))
    colour = head_on_unlit(scene)
    # Near each corner the image takes that corner's colour (not one colour for the whole mesh).
    assert colour[15, 15, 1] > 0.8 and colour[15, 0, 0] > 0.8 and colour[0, 15, 2] > 0.8
    assert cs.load_mesh(path).has_colors


def test_load_scene_default_lights_can_be_left_out_or_cleared(tmp_path):
    path = tmp_path / "box.ply"
    trimesh.creation.box().export(path)
    assert len(cs.load_scene(path).lights) == 2
    assert cs.load_scene(path, lights=False).lights == []
    scene = cs.load_scene(path)
    scene.lights.clear()
    scene.add_light(cs.PointLight(position=(2, 3, 4)))
    frame = cs.Renderer(32, 32).render(scene, scene.camera)
    assert len(scene.lights) == 1 and frame.image_array().shape == (32, 32, 4)


def test_gltf_vertex_colours_multiply_the_base_colour(tmp_path):
    """glTF: COLOR_0 beside a material's baseColorFactor; the colour is their product (glTF 2.0 §3.9.2)."""
    plain = tmp_path / "plain.glb"
    vertex_coloured_triangle_pair().export(plain)
    data = plain.read_bytes()
    length = struct.unpack_from("<I", data, 12)[0]
    doc, binary = json.loads(data[20:20 + length]), data[20 + length:]
    doc["materials"] = [{"pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.5, 0.25, 1.0]}}]
    doc["meshes"][0]["primitives"][0]["material"] = 0
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    path = tmp_path / "material.glb"
    path.write_bytes(struct.pack("<4sII", b"glTF", 2, 20 + len(text) + len(binary)) + struct.pack("<I4s", len(text), b"JSON")
                     + text + binary)
    (obj,) = cs.load_scene(path, lights=False).objects
    assert obj.mesh.has_colors and np.allclose(obj.material.diffuse, (1.0, 0.5, 0.25), atol=1 / 255)  # trimesh keeps bytes
    colour = head_on_unlit(cs.load_scene(path, lights=False))
    assert colour[15, 15, 1] > 0.4 and colour[15, 15, 0] < 0.1  # the green corner × (1, 0.5, 0.25)
