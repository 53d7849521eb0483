"""Normal and bump maps from files (issue 10): glTF normalTexture with its scale, OBJ/MTL norm / map_Bump / bump
with -bm, through load_scene; small files generated here.  The loaded maps are checked texel for texel against
what was written, and one render checks the loaded normal map tilts the normal the way the file says."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh
from PIL import Image

import chiaroscuro as cs
from chiaroscuro.cli import main
from chiaroscuro.scene.loaders import MTL_BUMP_HEIGHT

QUAD = dict(vertices=[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], faces=[[0, 1, 2], [0, 2, 3]])
UVS = [[0, 0], [1, 0], [1, 1], [0, 1]]
#: A tangent-space normal map tilted towards +u: n = normalize(0.5, 0, 1) as 8-bit texels.
TILT = np.array([0.5, 0.0, 1.0]) / np.linalg.norm([0.5, 0.0, 1.0])
NORMAL_TEXELS = np.tile(np.round((TILT + 1) / 2 * 255).astype(np.uint8), (4, 4, 1))
HEIGHT_TEXELS = np.tile(np.array([0, 64, 128, 255], np.uint8), (4, 1))


def _gltf(tmp_path, scale=None, uvs=True):
    """A .gltf quad whose material has NORMAL_TEXELS as normalTexture (and `scale` written into the JSON)."""
    quad = trimesh.Trimesh(**QUAD, process=False)
    material = trimesh.visual.material.PBRMaterial(name="bumpy", baseColorFactor=[200, 200, 200, 255],
                                                   normalTexture=Image.fromarray(NORMAL_TEXELS))
    quad.visual = trimesh.visual.TextureVisuals(uv=UVS if uvs else None, material=material)
    files = trimesh.Scene(quad).export(file_type="gltf")
    document = json.loads(files["model.gltf"])
    (mat,) = document["materials"]
    assert "normalTexture" in mat, mat  # trimesh wrote the texture; the scale is ours to add
    if scale is not None:
        mat["normalTexture"]["scale"] = scale
    files["model.gltf"] = json.dumps(document).encode()
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    return tmp_path / "model.gltf"


def _obj(tmp_path, statement, image, uvs=True):
    """quad.obj + quad.mtl whose material has the map statement `statement` naming map.png (`image`)."""
    (tmp_path / "map.png").write_bytes(b"") if image is None else Image.fromarray(image).save(tmp_path / "map.png")
    (tmp_path / "quad.mtl").write_text(f"newmtl bumpy\nKd 0.8 0.8 0.8\n{statement} map.png\n")
    lines = ["mtllib quad.mtl", "usemtl bumpy"] + [f"v {x} {y} {z}" for x, y, z in QUAD["vertices"]]
    if uvs:
        lines += [f"vt {u} {v}" for u, v in UVS]
        lines += ["f 1/1 2/2 3/3", "f 1/1 3/3 4/4"]
    else:
        lines += ["f 1 2 3", "f 1 3 4"]
    (tmp_path / "quad.obj").write_text("\n".join(lines) + "\n")
    return tmp_path / "quad.obj"


@pytest.mark.parametrize("scale", [None, 0.5])
def test_gltf_normal_texture_and_scale(tmp_path, scale):
    (obj,) = cs.load_scene(_gltf(tmp_path, scale)).objects
    m = obj.material
    assert m.normal_map is not None and np.array_equal(m.normal_map[..., :3], NORMAL_TEXELS)
    assert m.normal_scale == (1.0 if scale is None else scale) and m.normal_map_space == "tangent"
    assert m.surface.slot_name == "normal-map"


def test_gltf_normal_map_tilts_the_normal_towards_u(tmp_path):
    """The loaded map, rendered: the quad (u = +x, v = +y, N = +z) leans by the file's texel towards +x,
    atan(0.5 · scale); 8-bit texels: within 0.5°."""
    scene = cs.load_scene(_gltf(tmp_path, 0.5), lights=False)
    cam = cs.Camera.look_at((0.5, 0.5, 2), (0.5, 0.5, 0), fov_y=20, near=0.5, far=5)
    n = cs.Renderer(32, 32).render(scene, cam).aov("normal")[16, 16]
    expected = np.array([0.25, 0.0, 1.0]) / np.linalg.norm([0.25, 0.0, 1.0])
    angle = np.degrees(np.arccos(np.clip(n @ expected, -1, 1)))
    print(f"loaded glTF normal map at the centre: {n}, {angle:.3f}° from normalize(0.25, 0, 1)")
    assert angle < 0.5


def test_gltf_normal_texture_needs_uvs(tmp_path):
    """Without uvs the map cannot be placed: dropped, as the loader drops every texture then."""
    (obj,) = cs.load_scene(_gltf(tmp_path, uvs=False)).objects
    assert obj.material.normal_map is None and obj.material.surface.slot_name == "vertex-normal"


@pytest.mark.parametrize("statement, scale", [("norm", 1.0), ("norm -bm 0.7", 0.7), ("map_Bump -bm 2", 2.0),
                                              ("bump", 1.0)])
def test_mtl_colour_maps_are_normal_maps(tmp_path, statement, scale):
    """`norm` always, `map_Bump` / `bump` when the image has colour: a tangent-space normal map, -bm its scale."""
    (obj,) = cs.load_scene(_obj(tmp_path, statement, NORMAL_TEXELS)).objects
    m = obj.material
    assert m.normal_map is not None and np.array_equal(m.normal_map[..., :3], NORMAL_TEXELS)
    assert m.normal_scale == scale


@pytest.mark.parametrize("statement, multiplier", [("map_Bump", 1.0), ("bump -bm 0.5", 0.5), ("map_bump -bm 3", 3.0)])
@pytest.mark.parametrize("grey", ["L", "RGB"])
def test_mtl_grey_bump_maps_are_height_fields(tmp_path, statement, multiplier, grey):
    """A grey map_Bump / bump (one channel, or r = g = b) is a height field: BumpMap with h = grey / 255 and the
    height of h = 1 at -bm × MTL_BUMP_HEIGHT × the mesh's size (the unit quad: √2)."""
    image = HEIGHT_TEXELS if grey == "L" else np.repeat(HEIGHT_TEXELS[..., None], 3, -1)
    (obj,) = cs.load_scene(_obj(tmp_path, statement, image)).objects
    bump = obj.material.surface
    assert isinstance(bump, cs.BumpMap) and obj.material.normal_map is None
    assert np.allclose(bump.height, HEIGHT_TEXELS / 255.0, atol=1e-6)
    assert bump.scale == pytest.approx(multiplier * MTL_BUMP_HEIGHT * np.sqrt(2.0))


def test_mtl_norm_wins_over_map_bump(tmp_path):
    path = _obj(tmp_path, "norm", NORMAL_TEXELS)
    Image.fromarray(HEIGHT_TEXELS).save(tmp_path / "height.png")
    (tmp_path / "quad.mtl").write_text("newmtl bumpy\nKd 0.8 0.8 0.8\nmap_Bump height.png\nnorm map.png\n")
    (obj,) = cs.load_scene(path).objects
    assert obj.material.normal_map is not None and obj.material.surface.slot_name == "normal-map"


def test_mtl_maps_without_uvs_are_dropped(tmp_path):
    (obj,) = cs.load_scene(_obj(tmp_path, "norm", NORMAL_TEXELS, uvs=False)).objects
    assert obj.material.normal_map is None


@pytest.mark.parametrize("statement, message", [
    ("norm -bm x", "the material library's -bm option must be a number, got 'x'"),
    ("map_Bump -bm -1", "the material library's map_bump map 'map.png' has a bump multiplier -bm -1; a height map needs a positive one"),
])
def test_bad_mtl_bump_options(tmp_path, statement, message):
    image = NORMAL_TEXELS if statement.startswith("norm") else HEIGHT_TEXELS
    with pytest.raises(cs.InputError, match=message):
        cs.load_scene(_obj(tmp_path, statement, image))


@pytest.mark.parametrize("statement, image, says", [
    ("norm", None, "could not read texture 'map.png' named by the mesh file: it is not an image file (PNG, JPEG, ...)"),
    ("map_Bump -bm -1", HEIGHT_TEXELS, "a height map needs a positive one")], ids=["broken image", "bad -bm"])
def test_cli_bad_normal_map_exits_2(tmp_path, capsys, statement, image, says):
    """Through the CLI: one sentence, exit 2, no output file."""
    path = _obj(tmp_path, statement, image)
    out = tmp_path / "out.png"
    rc = main(["render", str(path), "--size", "16x16", "-o", str(out)])
    _, err = capsys.readouterr()
    print(err)
    lines = err.splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("chiaroscuro: ") and "Traceback" not in err
    assert says in lines[0]
    assert not out.exists()
