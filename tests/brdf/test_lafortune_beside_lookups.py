"""Lafortune materials beside per-light slots that read textures (in-pass shadow-map lookups, depth-map absorption)
must compile and draw on lavapipe: branches ahead of those slots' gathers crashed its compiler (SIGSEGV at the first
submit) beside the lobes' loop once the light index was a constant — forward.wgsl's written-out lights, or a lone
spot light before them. Each scene renders in a child process: a segfault would end pytest."""
import os, subprocess, sys, textwrap
import pytest

SCRIPT = textwrap.dedent("""
    import math, sys
    import numpy as np
    import chiaroscuro as cs
    kinds, technique = sys.argv[1], sys.argv[2]
    brdf = cs.Lafortune.preset("clay")
    scene = cs.Scene(background=(0, 0, 0), ambient=(0.02, 0.02, 0.02))
    for k, c in enumerate(kinds):
        a = 2.4 * k
        d = np.array((math.cos(a), 0.6, math.sin(a)))
        if c == "d":
            scene.add_light(cs.DirectionalLight(direction=tuple(-d), intensity=0.7))
        elif c == "p":
            scene.add_light(cs.PointLight(position=tuple(2.5 * d), intensity=2.0))
        else:
            scene.add_light(cs.SpotLight(position=tuple(2.5 * d), direction=tuple(-d), intensity=2.5,
                                         inner_angle=40.0, outer_angle=70.0))
    sub = cs.Absorption(map_size=128) if technique.startswith("absorption") else None
    scene.add(cs.Mesh.plane((6.0, 6.0)), material=cs.Material(brdf=brdf))
    scene.add(cs.Mesh.uv_sphere(0.6), material=cs.Material(brdf=brdf, subsurface=sub),
              transform=cs.math3d.translate((0.0, 0.7, 0.0)))
    camera = cs.Camera.look_at((1.8, 2.2, 2.6), (0.0, 0.2, 0.0), (0.0, 1.0, 0.0), fov_y=50.0, near=0.05, far=50.0)
    shadows = "map" if technique.endswith("map") else None
    color = cs.Renderer(40, 30).render(scene, camera, cs.Recipe(color_format="rgba32float", shadows=shadows,
                                                                shadow_map_size=256)).color
    assert np.all(np.isfinite(color))
    print("rendered")
""")

@pytest.mark.parametrize("kinds, technique", [("s", "map"), ("dps", "map"), ("dpsdp", "map"), ("dp", "absorption"), ("ppp", "absorption"), ("dps", "absorption+map")])
def test_lafortune_beside_a_texture_reading_light_slot_draws(kinds, technique):
    env = dict(os.environ, XDG_RUNTIME_DIR=os.environ.get("XDG_RUNTIME_DIR", "/tmp"))
    run = subprocess.run([sys.executable, "-c", SCRIPT, kinds, technique], env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0 and "rendered" in run.stdout, f"rc={run.returncode}\n{run.stderr[-2000:]}"
