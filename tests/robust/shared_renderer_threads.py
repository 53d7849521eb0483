"""Run as a script by tests/robust/test_threads.py: two threads render different scenes through one shared
Renderer N times each; every image, colour, depth and visibility mask must equal the single-thread ones
bit for bit.  Exits 1 on any mismatch or exception; an abort (the old "Buffer … still mapped" Rust panic)
shows as a signal exit."""

import sys
import threading

import numpy as np

import chiaroscuro as cs

N = int(sys.argv[1]) if len(sys.argv) > 1 else 20


def scene(offset):
    s = cs.Scene(background=(0.1, 0.2, 0.3))
    s.add(cs.Mesh.plane((4, 4)), material=cs.Material(two_sided=True))
    s.add(cs.Mesh.box(1.0), transform=cs.math3d.translate((offset, 0.5, 0)), material=cs.Material(diffuse=(0.9, 0.3, 0.2)))
    s.add_light(cs.DirectionalLight(direction=(-0.4, -1, -0.3)))
    return s


def read(frame):
    return frame.image_array(), frame.color, frame.depth, frame.aov("visibility", light=0)


renderer = cs.Renderer(48, 32)
camera = cs.Camera.look_at((0, 2.5, 4), (0, 0.3, 0))
recipe = cs.Recipe(shadows="map", shadow_map_size=128, color_format="rgba32float")
scenes = [scene(-0.8), scene(0.8)]
expected = [tuple(a.copy() for a in read(renderer.render(s, camera, recipe))) for s in scenes]
assert not np.array_equal(expected[0][0], expected[1][0]), "the two scenes must give different images"
bad = []


def work(k):
    for i in range(N):
        try:
            got = read(renderer.render(scenes[k], camera, recipe))
        except Exception as exc:  # counted: an exception in a thread would otherwise only be printed
            bad.append((k, i, repr(exc)))
            continue
        if not all(np.array_equal(a, b) for a, b in zip(got, expected[k])):
            bad.append((k, i, "wrong image"))


threads = [threading.Thread(target=work, args=(k,)) for k in (0, 1)]
for t in threads:
    t.start()
for t in threads:
    t.join()
print(f"mismatched frames: {len(bad)} of {2 * N}", bad[:3])
sys.exit(1 if bad else 0)
