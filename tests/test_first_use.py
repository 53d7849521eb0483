"""First use, as a new user tries it (issue #7): a mesh file with shadows has a ground to cast on, -t environment
brings a sky, -t dof focuses at the framing target, the framing camera follows the scene's bounds, conflicting
-t choices are an error, output files follow the umask, new flags, --version, `python -m chiaroscuro`, and no
XDG_RUNTIME_DIR noise from the library."""

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image

import chiaroscuro as cs
from chiaroscuro.cli import main
from chiaroscuro.techniques.environment.scenes import sky
from oracles import raycast as rc
from shadows.oracle import boundary_band, visibility_raycast

SRC = Path(cs.__file__).resolve().parents[1]


def run(capsys, *argv):
    rc_ = main(list(argv))
    out, err = capsys.readouterr()
    return rc_, out, err


def srgb8(linear):
    """8-bit sRGB of linear values in [0, 1] (the standard transfer curve, written out here)."""
    c = np.clip(np.asarray(linear, np.float64), 0.0, 1.0)
    return np.round(255 * np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055))


@pytest.fixture
def ball(tmp_path):
    path = tmp_path / "ball.ply"
    trimesh.creation.icosphere(3).export(path)  # radius 1 at the origin
    return path


def read_rgb(path):
    return np.asarray(Image.open(path))[..., :3].astype(np.float64)


# --------------------------------------------------------------------------- ground


def test_load_scene_ground_is_a_receiver_under_the_model(ball):
    plain = cs.load_scene(ball)
    scene = cs.load_scene(ball, ground=True)
    assert len(scene.objects) == len(plain.objects) + 1
    ground = scene.objects[-1]
    (lo, hi) = plain.bounds()
    size = float(np.max(hi - lo))
    # Flat, slightly below the model's lowest point, and wider than the model on every side.
    gb = ground.mesh.bounds @ ground.transform[:3, :3].T + ground.transform[:3, 3]
    assert abs(gb[1, 1] - gb[0, 1]) < 1e-9
    assert lo[1] - 0.02 * size < gb[0, 1] < lo[1]
    assert gb[0, 0] < lo[0] - size and gb[1, 0] > hi[0] + size and gb[0, 2] < lo[2] - size and gb[1, 2] > hi[2] + size
    # The camera still frames the model, not the (much larger) ground.
    assert np.allclose(scene.camera.view, plain.camera.view)


@pytest.mark.parametrize("shadows, band, allowed", [("planar", 1, 0.0), ("map", 2, 0.005)])
def test_shadows_of_a_mesh_file_fall_on_the_ground(ball, shadows, band, allowed):
    """Before: "planar shadows need a flat receiver object"; now the ground receives the sphere's shadows of
    both default lights where embree says the light is blocked (planar: exactly; shadow map: but for a
    2-pixel band at shadow edges — and only with a near plane fitted to what is in view: a near plane at
    far/1000 put a quarter of the covered pixels in the point light's shadow)."""
    scene = cs.load_scene(ball, ground=True)
    w, h = 128, 96
    frame = cs.Renderer(w, h).render(scene, scene.camera, cs.Recipe(shadows=shadows, color_format="rgba32float"))
    camera = frame.camera
    ground = len(scene.objects) - 1
    for light in range(len(scene.lights)):
        visible, covered, points, normals, ids = visibility_raycast(scene, camera, w, h, light)
        on_ground = (ids == ground) & ~boundary_band(ids, 1) & ~boundary_band(visible, band)
        rendered = frame.aov("visibility", light=light)
        if light == 0:
            assert (on_ground & ~visible).sum() > 10  # the key light's shadow is in view (the point light's is behind)
        wrong = (rendered[on_ground] < 0.5) != ~visible[on_ground]
        assert wrong.mean() <= allowed, (light, wrong.sum())


def test_cli_shadow_technique_on_a_mesh_file_has_a_ground_by_default(ball, tmp_path, capsys):
    with_ground, without = tmp_path / "g.png", tmp_path / "n.png"
    assert run(capsys, "render", str(ball), "-t", "planar", "--size", "96x72", "-o", str(with_ground))[0] == 0
    rc_, _, err = run(capsys, "render", str(ball), "-t", "shadow-map", "--no-ground", "--size", "96x72", "-o", str(without))
    assert rc_ == 0
    a, b = read_rgb(with_ground), read_rgb(without)
    # The bottom rows: ground (lit, not the background colour) with, background without.
    assert np.abs(a[-4:] - a[-1, 0]).max() < 60 and a[-4:].mean() > b[-4:].mean() + 40
    assert np.abs(b[-4:] - srgb8((0.05, 0.05, 0.08))).max() <= 1
    # And no ground unless asked for when no shadow technique is used.
    plain = tmp_path / "p.png"
    assert run(capsys, "render", str(ball), "--size", "96x72", "-o", str(plain))[0] == 0
    assert np.abs(read_rgb(plain)[-4:] - srgb8((0.05, 0.05, 0.08))).max() <= 1
    forced = tmp_path / "f.png"
    assert run(capsys, "render", str(ball), "--ground", "--size", "96x72", "-o", str(forced))[0] == 0
    assert read_rgb(forced)[-4:].mean() > b[-4:].mean() + 40


def test_cli_built_in_scenes_keep_their_own_ground(tmp_path, capsys):
    def triangles(*argv):
        rc_, out, _ = run(capsys, "render", "shadows", *argv, "--size", "32x24", "-o", str(tmp_path / "s.png"))
        assert rc_ == 0
        return int(out.split(" triangles")[0].rsplit("(", 1)[1].split(", ")[-1].replace(",", ""))

    plain = triangles()
    assert triangles("-t", "shadow-map") == plain  # nothing added by default
    assert triangles("-t", "shadow-map", "--ground") == plain + 2  # one more plane (two triangles) when asked


# --------------------------------------------------------------------------- the camera follows the scene


def test_framing_camera_follows_objects_added_after_loading(ball):
    """An object added after load_scene, far beyond the file's bounds, is drawn (the framing camera's near/far
    follow the scene at render time); its coverage matches the analytic sphere."""
    scene = cs.load_scene(ball)
    cam = scene.camera
    eye, forward = cam.eye, cam.forward
    right, up = cam.view[0, :3], cam.view[1, :3]
    towards = forward + 0.22 * right + 0.18 * up  # off the axis, so the ball does not hide it
    centre = eye + towards / np.linalg.norm(towards) * 60.0  # ~7x the file's fitted far plane
    scene.add(cs.Mesh.icosphere(4, 5.0), material=cs.Material(diffuse=(1, 1, 1)), transform=cs.math3d.translate(tuple(centre)))
    w, h = 64, 48
    frame = cs.Renderer(w, h).render(scene, cam, cs.Recipe(shading="unlit"))
    origins, dirs = rc.perspective_rays(eye, eye + forward, (0, 1, 0), cam.fov_y, w, h)[:2]
    t_far = rc.ray_sphere(origins, dirs, centre, 5.0)
    t_ball = rc.ray_sphere(origins, dirs, np.zeros(3), 1.0)
    expected = np.isfinite(t_far) | np.isfinite(t_ball)
    band = boundary_band(expected, 1)
    assert (np.isfinite(t_far) & ~np.isfinite(t_ball)).sum() > 60
    assert np.array_equal(frame.coverage[~band], expected[~band])


def test_a_camera_with_near_far_set_by_the_user_keeps_them(ball):
    scene = cs.load_scene(ball)
    cam = cs.Camera.look_at((0, 0, 4), (0, 0, 0), near=1.0, far=3.5)  # clips the sphere's back half only
    frame = cs.Renderer(32, 32).render(scene, cam, cs.Recipe(shading="unlit"))
    assert frame.camera.near == 1.0 and frame.camera.far == 3.5
    assert scene.camera.with_far(10.0).fit_to_scene is False  # choosing a far plane is choosing it


# --------------------------------------------------------------------------- environment, depth of field


def test_cli_environment_without_one_brings_a_sky(ball, tmp_path, capsys):
    """Before: -t environment on a scene without one changed no pixel. Now the background is the procedural
    sky: each background pixel is the sky's radiance in its ray's direction (cube map 128², bilinear)."""
    env, plain = tmp_path / "e.png", tmp_path / "p.png"
    args = ("--eye", "0,0.5,4", "--target", "0,0.5,0", "--size", "96x72")
    assert run(capsys, "render", str(ball), "-t", "environment", *args, "-o", str(env))[0] == 0
    assert run(capsys, "render", str(ball), *args, "-o", str(plain))[0] == 0
    scene = cs.load_scene(ball)
    origins, dirs = rc.perspective_rays((0, 0.5, 4), (0, 0.5, 0), (0, 1, 0), scene.camera.fov_y, 96, 72)[:2]
    background = ~np.isfinite(rc.ray_sphere(origins, dirs, np.zeros(3), 1.0))
    background &= ~boundary_band(background, 1)
    expected = srgb8(sky(dirs))
    image = read_rgb(env)
    assert np.abs(image[background] - expected[background]).max() <= 6
    assert np.abs(image[background] - read_rgb(plain)[background]).mean() > 50


def test_depth_of_field_focuses_at_the_camera_target_by_default():
    """Recipe.focus_distance None: the lens-shifted sub-frame cameras all project the look-at target to the
    same point (the accFrustum shift about the focus plane); the old default (5) moved it."""
    from chiaroscuro.techniques.multipass.accumulate import sample_cameras

    target = np.array([0.5, 0.6, 0.0, 1.0])
    camera = cs.Camera.look_at((0.0, 2.2, 8.0), target[:3], fov_y=45.0, near=0.5, far=60.0)
    assert camera.target_distance == pytest.approx(np.linalg.norm(target[:3] - (0.0, 2.2, 8.0)))
    recipe = cs.Recipe(aperture=0.25, samples=16)
    assert recipe.focus_distance is None
    lens = sample_cameras(camera, recipe.with_(samples=1), 64, 64)  # samples=1: lens offsets, no pixel jitter
    assert len(lens) >= 8
    points = np.array([(c.view_projection(64, 64) @ target)[:2] / (c.view_projection(64, 64) @ target)[3] for c in lens])
    assert np.abs(points - points[0]).max() < 1e-9
    # A camera that knows no target needs a focus distance.
    bare = cs.Camera(view=camera.view)
    with pytest.raises(cs.InputError, match="focus"):
        sample_cameras(bare, recipe, 64, 64)
    # An explicit focus distance still wins.
    moved = sample_cameras(camera, recipe.with_(samples=1, focus_distance=3.0), 64, 64)
    q = np.array([(c.view_projection(64, 64) @ target)[:2] / (c.view_projection(64, 64) @ target)[3] for c in moved])
    assert np.abs(q - q[0]).max() > 1e-3


def test_cli_dof_keeps_the_target_sharp(tmp_path, capsys):
    """-t dof on a checkered quad (unlit) at the target: the same image as -t aa16 (same sub-pixel jitter, lens samples
    focused on the quad's plane); before, the focus stayed at 6 and the quad was blurred."""
    texels = ((np.indices((64, 64)) // 8).sum(0) % 2 * 255).astype(np.uint8)  # 8×8 cells of 8×8 texels
    quad = trimesh.Trimesh(vertices=[[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], faces=[[0, 1, 2], [0, 2, 3]], process=False)
    quad.visual = trimesh.visual.TextureVisuals(uv=[[0, 0], [1, 0], [1, 1], [0, 1]],
                                                image=Image.fromarray(np.stack([texels] * 3, -1)))
    path = tmp_path / "quad.obj"
    quad.export(path)
    args = (str(path), "--eye", "0,0,3", "--target", "0,0,0", "--size", "64x64", "-t", "unlit")
    assert run(capsys, "render", *args, "-t", "dof", "-o", str(tmp_path / "dof.png"))[0] == 0
    assert run(capsys, "render", *args, "-t", "aa16", "-o", str(tmp_path / "aa.png"))[0] == 0
    dof, aa = read_rgb(tmp_path / "dof.png"), read_rgb(tmp_path / "aa.png")
    inner = (slice(16, 48), slice(16, 48))
    assert aa[inner].std() > 30  # the checker is there
    # With depth of field the sub-pixel jitter is the lens pattern in a 1-px disk, not aa16's Halton square
    # (techniques/multipass sample_offsets), so checker edges differ by the pixel filter only: a small step at
    # each edge pixel, against 119/255 when the focus stayed at 6.
    diff = np.abs(dof[inner] - aa[inner])
    print(f"dof vs aa16 at the target: max {diff.max():.0f}/255, mean {diff.mean():.2f}/255")
    assert diff.max() <= 24 and diff.mean() <= 2.0
    # --focus moves the focus plane away: the checker blurs.
    assert run(capsys, "render", *args, "-t", "dof", "--focus", "1.5", "-o", str(tmp_path / "near.png"))[0] == 0
    assert np.abs(read_rgb(tmp_path / "near.png")[inner] - aa[inner]).mean() > 10


# --------------------------------------------------------------------------- conflicting choices


@pytest.mark.parametrize("first, second, what", [
    ("shadow-map", "volumes", "shadow technique"),
    ("toon", "unlit", "shading model"),
    ("environment", "no-environment", "environment"),
    ("aa4", "dof", "sub-frames"),
    ("planar", "planar-translucent", "planar shadows' opacity"),
    ("csg-scs", "csg-goldfeather", "CSG algorithm"),
    ("gpu-silhouettes", "compute-silhouettes", "silhouettes"),
    ("sun-morning", "sun-evening", "sun's place"),
])
def test_conflicting_techniques_are_an_error(tmp_path, capsys, first, second, what):
    out = tmp_path / "x.png"
    rc_, _, err = run(capsys, "render", "spheres", "-t", first, "-t", second, "--size", "32x32", "-o", str(out))
    assert rc_ == 2 and f"-t {first}" in err and f"-t {second}" in err and what in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not list(tmp_path.iterdir())


def test_repeating_or_combining_compatible_techniques_is_fine():
    r = cs.render.recipe_from_techniques(["blinn-phong", "blinn-phong", "dof", "motion-blur", "shadow-map"])
    assert r.samples == 16 and r.aperture == 0.25 and r.shutter == 0.25 and r.shadows == "map"


def test_every_pair_of_techniques_either_combines_or_names_both():
    from chiaroscuro.render import TECHNIQUES, recipe_from_techniques

    def choices(name):
        """A technique's changes, its options objects (Recipe.options) one choice per class: -t hatching and
        -t wrap both give options, which combine; -t wrap and -t tinted-wrap both give a Wrap, which clash."""
        changes = dict(TECHNIQUES[name][1])
        options = changes.pop("options", ())
        return {**changes, **{type(o): o for o in options}}

    for a in TECHNIQUES:
        for b in TECHNIQUES:
            ca, cb = choices(a), choices(b)
            clash = {k for k, v in ca.items() if k in cb and cb[k] != v}
            if clash:
                with pytest.raises(cs.InputError, match=f"-t {a} and -t {b}"):
                    recipe_from_techniques([a, b])
            else:
                recipe_from_techniques([a, b])


# --------------------------------------------------------------------------- flags


def test_fov_flag_matches_the_analytic_sphere(ball, tmp_path, capsys):
    out = tmp_path / "fov.png"
    rc_, _, _ = run(capsys, "render", str(ball), "--fov", "90", "--eye", "0,0,4", "--target", "0,0,0", "-t", "unlit",
                    "--size", "64x64", "-o", str(out))
    assert rc_ == 0
    image = read_rgb(out)
    origins, dirs = rc.perspective_rays((0, 0, 4), (0, 0, 0), (0, 1, 0), 90.0, 64, 64)[:2]
    inside = np.isfinite(rc.ray_sphere(origins, dirs, np.zeros(3), 1.0))
    band = boundary_band(inside, 1)
    drawn = np.abs(image - srgb8((0.05, 0.05, 0.08))).max(-1) > 3
    assert np.array_equal(drawn[~band], inside[~band])
    assert inside.sum() < 0.2 * 64 * 64  # a radius of ~8 px, not the ~1/2 image a 40° view gives


def test_background_flag(tmp_path, capsys):
    out = tmp_path / "bg.png"
    assert run(capsys, "render", "spheres", "--background", "1,0.5,0", "--size", "48x32", "-o", str(out))[0] == 0
    assert np.abs(read_rgb(out)[0, 0] - srgb8((1, 0.5, 0))).max() <= 1


def test_samples_flag_antialiases_like_the_technique(tmp_path, capsys):
    for name, extra in (("s.png", ("--samples", "4")), ("t.png", ("-t", "aa4")), ("one.png", ())):
        assert run(capsys, "render", "spheres", *extra, "--size", "48x32", "-o", str(tmp_path / name))[0] == 0
    s, t, one = (read_rgb(tmp_path / n) for n in ("s.png", "t.png", "one.png"))
    assert np.array_equal(s, t) and np.abs(s - one).max() > 20


@pytest.mark.parametrize("argv, message", [
    (["--fov", "0"], "--fov must be"),
    (["--fov", "180"], "--fov must be"),
    (["--fov", "wide"], "--fov must be"),
    (["--samples", "0"], "--samples must be"),
    (["--samples", "2000"], "--samples must be"),
    (["--samples", "two"], "--samples must be"),
    (["--background", "1,2"], "--background must be"),
    (["--background=-1,0,0"], "--background must be"),
    (["--focus", "0"], "--focus must be"),
    (["--focus", "nan"], "--focus must be"),
    (["--focus", "far"], "--focus must be"),
])
def test_new_flags_bad_values(tmp_path, capsys, argv, message):
    out = tmp_path / "x.png"
    rc_, _, err = run(capsys, "render", "spheres", *argv, "-o", str(out))
    assert rc_ == 2 and message in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not list(tmp_path.iterdir())


def test_version_flag(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"chiaroscuro {cs.__version__}"


def test_help_says_output_folders_are_created(capsys):
    with pytest.raises(SystemExit):
        main(["render", "--help"])
    assert "missing folders are created" in " ".join(capsys.readouterr().out.split())


# --------------------------------------------------------------------------- files and processes


def test_output_files_follow_the_umask(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("CHIAROSCURO_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "deep" / "er" / "m.png"
    baked = tmp_path / "sun.npz"
    old = os.umask(0o022)
    try:
        assert run(capsys, "render", "spheres", "--size", "16x16", "-o", str(out))[0] == 0
        assert run(capsys, "bake", "intervals", "sundial", "--resolution", "8", "--steps", "8", "-o", str(baked))[0] == 0
        os.umask(0o077)
        assert run(capsys, "render", "spheres", "--size", "16x16", "-o", str(tmp_path / "private.png"))[0] == 0
    finally:
        os.umask(old)
    assert out.stat().st_mode & 0o777 == 0o644 and baked.stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "private.png").stat().st_mode & 0o777 == 0o600
    assert not [p.name for p in tmp_path.rglob(".chiaroscuro-*")]  # no temporary files left


def _env_without_xdg():
    env = {k: v for k, v in os.environ.items() if k != "XDG_RUNTIME_DIR"}
    env["PYTHONPATH"] = str(SRC)
    return env


def test_library_prints_nothing_without_xdg_runtime_dir(tmp_path):
    code = ("import chiaroscuro as cs; s = cs.demo_scene('spheres'); "
            "cs.Renderer(16, 16).render(s, s.camera).image()")
    done = subprocess.run([sys.executable, "-c", code], env=_env_without_xdg(), cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""


def test_python_dash_m_chiaroscuro(tmp_path):
    out = tmp_path / "m.png"
    done = subprocess.run([sys.executable, "-m", "chiaroscuro", "render", "spheres", "--size", "16x16", "-o", str(out)],
                          env=_env_without_xdg(), cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and out.is_file() and done.stderr == ""
    bad = subprocess.run([sys.executable, "-m", "chiaroscuro", "render", "nope"], env=_env_without_xdg(), cwd=tmp_path,
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "unknown scene" in bad.stderr and "Traceback" not in bad.stderr


def test_fitted_near_far_bracket_the_visible_part_of_the_box():
    """Against ray-box slabs through a dense pixel grid: the fitted planes keep every visible point of the box
    and are no looser than 5% of its visible depth range (pixel centres stop half a pixel short of the edges) (eye outside, eye over a wide flat box, eye inside)."""
    w, h = 200, 150
    for eye, target, lo, hi in (((3, 2, 5), (0, 0, 0), (-1, -1, -1), (1, 1, 1)),
                                ((1, 1.5, 3), (0, 0, 0), (-6, -1, -6), (6, -1, 6)),
                                ((0, 0, 0), (0, 0, -1), (-2, -2, -2), (2, 2, 2))):
        cam = cs.Camera.look_at(eye, target, fov_y=50, fit_to_scene=True).fitted_to(np.array([lo, hi], float), w / h)
        origins, dirs, forward = rc.perspective_rays(eye, target, (0, 1, 0), 50, w, h)
        with np.errstate(divide="ignore", invalid="ignore"):
            t0 = (np.array(lo) - origins) / dirs
            t1 = (np.array(hi) - origins) / dirs
        enter = np.nanmax(np.minimum(t0, t1), -1).clip(0)
        leave = np.nanmin(np.maximum(t0, t1), -1)
        hit = leave >= enter
        cos = dirs @ forward
        nearest, deepest = (enter * cos)[hit].min(), (leave * cos)[hit].max()
        span = deepest - nearest
        assert cam.far >= deepest and cam.far <= deepest + 0.05 * span
        assert cam.near <= max(nearest, cam.far * 1e-3) + 1e-9 and cam.near >= min(nearest - 0.05 * span, cam.far * 1e-3) - 1e-9


def test_bad_ground_and_target_distance_values(ball):
    with pytest.raises(cs.InputError, match="ground must be True or False"):
        cs.load_scene(ball, ground="yes")
    with pytest.raises(cs.InputError, match="target distance must be a positive number"):
        cs.Camera.look_at((0, 0, 4), (0, 0, 0), target_distance=-1.0)
