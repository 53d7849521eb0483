"""Every ```python block of README.md runs as written (in a temporary folder).

The one thing a test machine lacks is a screen: a block that opens the window gets rendercanvas's
offscreen canvas in its place and run() draws one frame instead of entering the event loop, so the
Viewer line is still constructed and drawn for real."""

import re
from pathlib import Path

import numpy as np
import pytest

import chiaroscuro as cs

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"^```python\n(.*?)^```", README.read_text(encoding="utf-8"), flags=re.S | re.M)


def test_the_readme_has_python_blocks():
    assert len(BLOCKS) >= 2


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_python_block_runs(index, tmp_path, monkeypatch):
    code = BLOCKS[index]
    if "cs.Scene(" in code:  # a snippet that builds a scene also shows it: a light, a camera, a render
        assert all(part in code for part in ("add_light(", "Camera.", ".render(")), "the snippet builds a scene it never renders"
    monkeypatch.chdir(tmp_path)
    drawn = []
    if "Viewer(" in code:
        offscreen = pytest.importorskip("rendercanvas.offscreen", reason="the window extra (rendercanvas) is not installed")
        monkeypatch.setattr("chiaroscuro.viewer._window_canvas", lambda size, title: offscreen.RenderCanvas(size=(64, 48)))
        monkeypatch.setattr(cs.Viewer, "run", lambda self: drawn.append(np.asarray(self.canvas.draw())))
    namespace = {"__name__": f"readme_block_{index}"}
    exec(compile(code, f"README.md python block {index}", "exec"), namespace)
    for name in re.findall(r'\.save\("([^"]+)"\)', code):
        assert (tmp_path / name).stat().st_size > 0, f"the block did not write {name}"
    if "Viewer(" in code:
        assert drawn and drawn[0].shape[:2] == (48, 64) and drawn[0][..., :3].std() > 0
