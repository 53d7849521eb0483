"""One Renderer shared by two threads (issue #8): renders and Frame reads are serialised by Renderer.lock.

Before the lock this aborted the process (Rust panic "Buffer … still mapped", SIGABRT) or raised
"Can only map a buffer if its currently unmapped" from the shared staging buffers; the script runs in a
subprocess so an abort fails this test instead of killing pytest.
"""

import os
import subprocess
import sys
from pathlib import Path

import chiaroscuro as cs

SCRIPT = Path(__file__).with_name("shared_renderer_threads.py")


def test_two_threads_sharing_a_renderer_get_the_single_thread_images():
    env = dict(os.environ, PYTHONPATH=str(Path(cs.__file__).parents[1]), XDG_RUNTIME_DIR=os.environ.get("XDG_RUNTIME_DIR", "/tmp"))
    run = subprocess.run([sys.executable, str(SCRIPT), "20"], env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, f"exit {run.returncode}: {run.stdout[-800:]} {run.stderr[-800:]}"
    assert "mismatched frames: 0 of 40" in run.stdout


def test_a_frame_read_waits_for_the_renderer_lock():
    """Frame readbacks take the renderer's lock: while another thread holds it, a read does not start."""
    import threading

    scene = cs.Scene()
    scene.add(cs.Mesh.box(1.0))
    renderer = cs.Renderer(16, 16)
    frame = renderer.render(scene, cs.Camera.look_at((0, 1, 3), (0, 0, 0)))
    done = threading.Event()
    reader = threading.Thread(target=lambda: (frame.image_array(), done.set()))
    with renderer.lock:
        reader.start()
        assert not done.wait(0.5)  # blocked on the lock, not reading the targets
    reader.join(60)
    assert done.is_set() and frame.image_array().shape == (16, 16, 4)
