"""examples/notebook.ipynb: its code cells run in order (plain JSON, no Jupyter needed), and what a cell
ends with is displayable — a Frame's _repr_png_ is a PNG.  The cell tagged "jupyter-canvas" needs
rendercanvas's Jupyter backend (jupyter_rfb); without it that cell alone is skipped, with the reason."""

import ast
import json
from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "notebook.ipynb"


def code_cells():
    cells = json.loads(NOTEBOOK.read_text(encoding="utf-8"))["cells"]
    return [("".join(c["source"]), c.get("metadata", {}).get("tags", [])) for c in cells if c["cell_type"] == "code"]


def run_cell(source, namespace):
    """Like a kernel: run the cell, and evaluate a last expression statement as the cell's result."""
    tree = ast.parse(source)
    last = tree.body.pop() if tree.body and isinstance(tree.body[-1], ast.Expr) else None
    exec(compile(tree, "notebook cell", "exec"), namespace)
    return None if last is None else eval(compile(ast.Expression(last.value), "notebook cell", "eval"), namespace)


def jupyter_canvas_available():
    try:
        import rendercanvas.jupyter  # noqa: F401  (imports jupyter_rfb)
    except ImportError:
        return False
    return True


def run_notebook(with_canvas: bool) -> int:
    """Run the code cells in order (the canvas cell only `with_canvas`); the number of frames shown."""
    namespace = {"__name__": "notebook"}
    shown = 0
    for source, tags in code_cells():
        if "jupyter-canvas" in tags and not with_canvas:
            continue
        result = run_cell(source, namespace)
        if hasattr(result, "_repr_png_"):
            assert result._repr_png_()[:8] == b"\x89PNG\r\n\x1a\n"
            shown += 1
    return shown


def test_notebook_cells_run_and_show_frames(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run_notebook(with_canvas=False) == 2


def test_notebook_viewer_cell_on_the_jupyter_canvas(tmp_path, monkeypatch):
    if not jupyter_canvas_available():
        pytest.skip("rendercanvas's Jupyter canvas (jupyter_rfb) is not installed: the viewer cell was not run")
    monkeypatch.chdir(tmp_path)
    assert run_notebook(with_canvas=True) == 2


def test_the_notebook_has_a_viewer_cell_on_the_jupyter_canvas():
    canvas_cells = [s for s, tags in code_cells() if "jupyter-canvas" in tags]
    assert len(canvas_cells) == 1 and "rendercanvas.jupyter" in canvas_cells[0] and "cs.Viewer(" in canvas_cells[0]
