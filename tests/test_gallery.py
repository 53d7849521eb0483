"""The gallery as a person sees it: every card checked against its oracle, its command reproducing its
image, and the page opened in a real headless browser with every image loading.

The whole gallery is built once, small (96×72, one frame per card), for the module."""

from __future__ import annotations

import html
import re
import shutil
import subprocess

import numpy as np
import pytest
from PIL import Image

import chiaroscuro as cs
from chiaroscuro import gallery
from chiaroscuro.cli import main
from chiaroscuro.reference import checks
from chiaroscuro.render import recipe_from_techniques

W, H = 96, 72


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("gallery")
    index = gallery.build_gallery(out, W, H, frames=1, progress=None)
    return out, index.read_text(encoding="utf-8")


def test_every_card_with_an_oracle_meets_it(built):
    _, page = built
    checked = [c for c in gallery.CARDS if c.check is not None]
    assert not [c.name for c in gallery.CARDS if c.check is None], "every card measures its own frame"
    for card in checked:
        block = page.split(f'id="{card.name}"', 1)[1].split('<div class="card"', 1)[0]
        assert 'class="check ok"' in block, f"card {card.name} does not meet its oracle: {html.unescape(block)[:400]}"
        assert html.escape(card.check.oracle) in block


def test_a_wrong_frame_fails_its_check():
    """Positive control: the checks can fail. The demo scene rendered with its lights turned the
    other way, and its objects' ids shifted, no longer agrees with the references."""
    scene = cs.demo_scene("demo")
    renderer = cs.Renderer(W, H)
    right = renderer.render(scene, scene.camera)
    assert checks.BLINN_PHONG.measure(right, scene).ok and checks.GEOMETRY.measure(right, scene).ok
    wrong = renderer.render(scene, scene.camera, cs.Recipe(shading="unlit"))  # the Blinn-Phong oracle must reject albedo
    assert not checks.BLINN_PHONG.measure(wrong, scene).ok
    moved = cs.demo_scene("demo")
    m = np.array(moved.objects[-1].transform)
    m[:3, 3] += (0.3, 0.0, 0.0)
    moved.objects[-1].transform = m
    frame = renderer.render(moved, moved.camera)
    assert not checks.GEOMETRY.measure(frame, scene).ok  # the frame of a moved object against the original scene


def test_visibility_check_fails_without_shadows():
    scene = cs.demo_scene("shadows")
    frame = cs.Renderer(W, H).render(scene, scene.camera, cs.Recipe(shadows="map"))
    assert checks.visibility().measure(frame, scene).ok
    unshadowed = cs.Renderer(W, H).render(scene, scene.camera)
    assert not checks.visibility().measure(unshadowed, scene).ok


def test_the_technique_checks_fail_without_their_technique():
    renderer = cs.Renderer(W, H)
    scene = cs.demo_scene("multipass")
    assert checks.ANTIALIASING.measure(renderer.render(scene, scene.camera, cs.Recipe(samples=8)), scene).ok
    assert not checks.ANTIALIASING.measure(renderer.render(scene, scene.camera), scene).ok
    npr = cs.demo_scene("npr")
    assert checks.TOON.measure(renderer.render(npr, npr.camera, cs.Recipe(shading="toon")), npr).ok
    assert not checks.TOON.measure(renderer.render(npr, npr.camera), npr).ok
    room = cs.demo_scene("ambient")
    assert checks.ACCESSIBILITY.measure(renderer.render(room, room.camera, cs.Recipe(ambient_occlusion=True)), room).ok
    assert not checks.ACCESSIBILITY.measure(renderer.render(room, room.camera), room).ok
    for techniques in (("dof",), ("motion-blur",)):  # the accumulated frame passes; a plain 16-sample one does not
        recipe = recipe_from_techniques(techniques)
        assert checks.LENS_AND_SHUTTER.measure(renderer.render(scene, scene.camera, recipe), scene).ok
        plain = renderer.render(scene, scene.camera, cs.Recipe(samples=16))
        plain.recipe = recipe  # measured as if it were the technique's frame
        assert not checks.LENS_AND_SHUTTER.measure(plain, scene).ok
    edges = cs.Recipe(npr_edges=True, edge_width=3)
    assert checks.SOBEL_EDGES.measure(renderer.render(npr, npr.camera, edges), npr).ok
    too_few = renderer.render(npr, npr.camera, edges.with_(edge_threshold=2.0))
    too_few.recipe = edges
    assert not checks.SOBEL_EDGES.measure(too_few, npr).ok
    contours = cs.Recipe(contours=True)
    assert checks.CONTOURS.measure(renderer.render(npr, npr.camera, contours), npr).ok
    bare = renderer.render(npr, npr.camera)
    bare.recipe = contours
    assert not checks.CONTOURS.measure(bare, npr).ok
    cartoon = recipe_from_techniques(("toon", "edges", "contours"))
    assert checks.CARTOON.measure(renderer.render(npr, npr.camera, cartoon), npr).ok
    phong = renderer.render(npr, npr.camera, cartoon.with_(shading="blinn-phong"))
    phong.recipe = cartoon
    assert not checks.CARTOON.measure(phong, npr).ok
    from chiaroscuro.techniques.environment.scenes import sky

    env = cs.demo_scene("environment")
    assert checks.environment(sky).measure(renderer.render(env, env.camera), env).ok
    assert not checks.environment(sky).measure(renderer.render(env, env.camera, cs.Recipe(environment=False)), env).ok
    # Toon + environment: the check follows the toon BRDF; the same frame with toon's bands taken out (measured as if
    # it were toon) and one without the environment both fail.
    toon_env = cs.demo_scene("toon-environment")
    toon = cs.Recipe(shading="toon")
    assert checks.environment(sky).measure(renderer.render(toon_env, toon_env.camera, toon), toon_env).ok
    smooth = renderer.render(toon_env, toon_env.camera)
    smooth.recipe = toon
    assert not checks.environment(sky).measure(smooth, toon_env).ok
    assert not checks.environment(sky).measure(renderer.render(toon_env, toon_env.camera, toon.with_(environment=False)), toon_env).ok
    sundial = cs.demo_scene("sundial")
    assert checks.SOFT_SHADOWS.measure(renderer.render(sundial, sundial.camera, cs.Recipe(shadows="intervals")), sundial).ok
    assert not checks.SOFT_SHADOWS.measure(renderer.render(sundial, sundial.camera), sundial).ok


def test_each_card_command_reproduces_its_image(built, tmp_path, monkeypatch):
    out, page = built
    monkeypatch.chdir(tmp_path)
    for card in gallery.CARDS:
        command = card.command(W, H)
        assert html.escape(command) in page
        words = command.split()
        assert words[:2] == ["chiaroscuro", "render"]
        assert main(words[1:]) == 0, command
        mine = np.asarray(Image.open(tmp_path / f"{card.name}.png").convert("RGB"), np.int64)
        theirs = np.asarray(Image.open(out / f"{card.name}.png").convert("RGB"), np.int64)
        assert mine.shape == theirs.shape, command  # (a debug view may have its own size, e.g. a shadow map)
        # Accumulation cards average sub-frames: the same command gives the same picture to within a step.
        assert np.abs(mine - theirs).max() <= 1, f"{command} does not reproduce the card's image"


def test_render_view_rejects_an_unknown_view(tmp_path, capsys):
    assert main(["render", "demo", "--size", "32x24", "--view", "normals", "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "unknown --view 'normals'" in err and "normal" in err
    assert not (tmp_path / "x.png").exists()


def test_gallery_output_that_is_a_file_is_one_sentence(tmp_path, capsys):
    target = tmp_path / "taken"
    target.write_text("not a folder")
    assert main(["gallery", "-o", str(target), "--size", "32x24"]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err
    assert target.read_text() == "not a folder"


def _chromium():
    return shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")


@pytest.mark.skipif(_chromium() is None, reason="no headless Chromium (the set-up installs Debian's chromium when it can)")
def test_every_image_loads_in_a_real_browser(built):
    out, page = built
    # The probe replaces the page's body with one line the browser computes after loading every image.
    probe = out / "probe.html"
    probe.write_text(page + "<script>window.addEventListener('load', () => {"
                     "const imgs = [...document.images];"
                     "const bad = imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src);"
                     "const links = [...document.querySelectorAll('.card a')].length;"
                     "document.body.innerHTML = `<p id=result>images=${imgs.length} broken=${bad.length} links=${links} ${bad.join(' ')}</p>`;"
                     "});</script>", encoding="utf-8")
    result = subprocess.run(
        [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         f"--user-data-dir={out / 'chromium-profile'}", "--allow-file-access-from-files",
         "--virtual-time-budget=10000", "--dump-dom", probe.as_uri()],
        capture_output=True, text=True, timeout=120)
    found = re.search(r"images=(\d+) broken=(\d+) links=(\d+)([^<]*)", result.stdout)
    assert found, f"the browser printed no result: {result.stdout[-500:]} {result.stderr[-500:]}"
    images, broken, links = (int(found.group(k)) for k in (1, 2, 3))
    assert images == len(gallery.CARDS) and links == len(gallery.CARDS)
    assert broken == 0, f"images that did not load: {found.group(4)}"
