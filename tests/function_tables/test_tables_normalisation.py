"""The normalisation cube map (techniques/function_tables/normalisation.py): Material(surface=
cs.VertexNormal(normalise="cube")) normalises the interpolated normal by a cube lookup; its normals (the
"normal" AOV, the surface slot's own output) lie within NORMALISATION_BOUND_DEG of normalize()'s and are
unit to the cube's bound, on a coarse sphere whose interpolated normals are far from unit."""

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.techniques.function_tables import normalisation

SIZE = 128


def _normals(renderer, surface):
    scene = cs.Scene(background=(0, 0, 0), ambient=(0.1, 0.1, 0.1))
    # Two subdivisions: the normal interpolated across a face is up to ~8 % short of unit in its middle.
    scene.add(cs.Mesh.icosphere(2, 1.0), material=cs.Material(diffuse=(0.7, 0.6, 0.5), specular=(0.4, 0.4, 0.4),
                                                             surface=surface))
    scene.add_light(cs.DirectionalLight(direction=(-0.3, -0.5, -1.0)))
    camera = cs.Camera.look_at((0.3, 0.4, 3.5), (0, 0, 0), fov_y=40.0, near=0.5, far=20.0)
    frame = renderer.render(scene, camera, cs.Recipe(color_format="rgba32float"))
    return frame.aov("normal"), frame.color[..., :3].copy()


def test_cube_normals_match_normalize():
    renderer = cs.Renderer(SIZE, SIZE)
    exact, exact_color = _normals(renderer, None)
    cube, cube_color = _normals(renderer, cs.VertexNormal(normalise="cube"))
    drawn = np.isfinite(exact[..., 0]) & np.isfinite(cube[..., 0])
    a, b = exact[drawn], cube[drawn]
    angle = np.degrees(np.arccos(np.clip(np.sum(a * b, -1) / np.linalg.norm(a, axis=-1) / np.linalg.norm(b, axis=-1), -1, 1)))
    length = np.abs(np.linalg.norm(b, axis=-1) - 1)
    shade = np.abs(cube_color[drawn] - exact_color[drawn]).max()
    print(f"normalisation cube {normalisation.CUBE_SIZE}²: angle to normalize()'s max {angle.max():.4f}°, mean {angle.mean():.4f}°; "
          f"| |n| − 1 | max {length.max():.2e}; shaded colour differs by at most {shade:.2e} ({drawn.sum()} px)")
    assert np.abs(np.linalg.norm(a, axis=-1) - 1).max() < 1e-5  # the reference path really is normalize()
    assert angle.max() <= normalisation.NORMALISATION_BOUND_DEG
    assert length.max() <= normalisation.LENGTH_BOUND
    assert shade < 0.01


def test_the_cube_really_normalises():
    """Not the identity: a lookup along a long, off-axis vector returns its unit direction."""
    from chiaroscuro.gpu.device import get_gpu
    from chiaroscuro.render.cube_tables import numpy_cube_table, sample_cube_table

    gpu = get_gpu()
    d = np.array([[3.0, -1.0, 0.5], [-0.2, 0.1, -4.0], [0.3, 2.0, 0.2]])
    # The slot's function tabulated into a one-cube array (what the probe reads), as the slot's cube is.
    probe = numpy_cube_table(gpu, normalisation.unit, normalisation.CUBE_SIZE, "normalisation", dimension="cube-array")
    got = sample_cube_table(gpu, probe, d)
    assert np.allclose(got, d / np.linalg.norm(d, axis=1, keepdims=True), atol=2e-3)


def test_bad_normalise_choices():
    with pytest.raises(cs.InputError, match="normalise must be one of 'normalize', 'cube'"):
        cs.VertexNormal(normalise="fast")
    with pytest.raises(cs.InputError, match="carries no tangent frame"):
        cs.VertexNormal(tangent_frame=True, normalise="cube")
    with pytest.raises(cs.InputError, match="anisotropic"):
        cs.Material(brdf=cs.Lafortune.preset("anisotropic"), surface=cs.VertexNormal(normalise="cube"))
