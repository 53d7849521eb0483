"""The normal and bump maps' normal on an object squashed almost flat: the model matrices the library accepts
(math3d.normal_matrix: condition number ≤ 1e14) must keep it.  A review found the frame-free form
(tangent_frame.wgsl frame_normal) growing as |N|³·|T|, which overflowed float32 below a squash of ~4e-7 (normal 0,
90° off).  Oracle: the same disc squashed by 1e-4, whose true normals differ from the 1e-7 disc's by ≲ 0.01° off the
rim."""
import numpy as np
import pytest

import chiaroscuro as cs

CAM = cs.Camera.look_at((0.0, 3.0, 0.01), (0, 0, 0), fov_y=50.0, near=0.1, far=20.0)
FLOAT = cs.Recipe(color_format="rgba32float")
MATS = {"normal map": dict(normal_map=np.broadcast_to((0.85, 0.25, 0.6), (4, 4, 3)), normal_scale=1.25),
        "bump map": dict(surface=cs.BumpMap(np.random.default_rng(0).random((16, 16)), scale=0.05))}


def _normals(renderer, mat, s):
    scene = cs.Scene(background=(0, 0, 0), ambient=(0.05, 0.05, 0.05))
    scene.add(cs.Mesh.uv_sphere(0.9, 24, 12), cs.Material(diffuse=(0.7, 0.6, 0.5), **mat), transform=np.diag([1.0, s, 1.0, 1.0]))
    scene.add_light(cs.DirectionalLight(direction=(-0.5, -1.0, -0.3), color=(1, 1, 1), intensity=1.0))
    f = renderer.render(scene, CAM, FLOAT)
    return f.aov("normal"), f.aov("object_id") >= 0, f.color[..., :3]


@pytest.mark.parametrize("kind", MATS)
def test_squashed_disc_keeps_its_mapped_normal(kind):
    r = cs.Renderer(96, 96)
    ref, cov_ref, col_ref = _normals(r, MATS[kind], 1e-4)
    got, cov, col = _normals(r, MATS[kind], 1e-7)
    keep = cov & cov_ref
    cosine = np.sum(ref[keep] * got[keep], -1) / np.maximum(np.linalg.norm(got[keep], axis=-1), 1e-30)
    angle = np.degrees(np.arccos(np.clip(cosine, -1, 1)))
    print(f"{kind}: squash 1e-7 vs 1e-4 over {keep.sum()} px: median {np.median(angle):.3f}°, max {angle.max():.3f}°; "
          f"|normal| min {np.linalg.norm(got[keep], axis=-1).min():.3f}; colour max |Δ| {np.abs(col - col_ref)[keep].max():.3f}")
    assert keep.sum() > 2000
    assert np.percentile(angle, 99) < 0.5
