"""The architecture contracts of pyproject.toml ([tool.importlinter]) hold, and the linter catches a break.

Each check runs import-linter's `lint-imports` in a subprocess on a source tree (this one, or a temporary
copy with one bad import written into it), so `make test` fails the moment a module crosses a boundary.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

importlinter = pytest.importorskip(
    "importlinter", reason="import-linter is in the test extra (requirements.lock); `make setup` installs it")

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "pyproject.toml"
CONTRACTS = ("only gpu/ imports wgpu", "layers: gpu < scene", "techniques are independent of each other")


def lint(src: Path) -> subprocess.CompletedProcess:
    """lint-imports over the package under `src` (first on the path, so the copy is the one analysed)."""
    linter_path = str(Path(importlinter.__file__).resolve().parents[1])
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(src), linter_path]), NO_COLOR="1", COLUMNS="200")
    code = "from importlinter.cli import lint_imports_command; lint_imports_command()"
    return subprocess.run([sys.executable, "-c", code, str(CONFIG), "--no-cache", "--no-logo"],
                          capture_output=True, text=True, env=env, timeout=300)


def test_contracts_hold():
    result = lint(ROOT / "src")
    assert result.returncode == 0, result.stdout + result.stderr
    for name in CONTRACTS:
        assert name in result.stdout and "KEPT" in result.stdout


@pytest.fixture
def tree_copy(tmp_path):
    """A copy of src/chiaroscuro to write one bad import into."""
    shutil.copytree(ROOT / "src" / "chiaroscuro", tmp_path / "chiaroscuro",
                    ignore=shutil.ignore_patterns("__pycache__"))

    def add_import(module: str, line: str) -> Path:
        path = tmp_path / "chiaroscuro" / module
        path.write_text(path.read_text(encoding="utf-8") + f"\n{line}\n", encoding="utf-8")
        return tmp_path

    return add_import


@pytest.mark.parametrize("module, line, broken", [
    # a plain-data module reaching for wgpu itself
    ("scene/material.py", "import wgpu", "only gpu/ imports wgpu"),
    # the renderer reaching up into a technique
    ("render/frame.py", "from ..techniques.npr import edges", "layers: gpu < scene"),
    # the gpu layer reaching up into scene data
    ("gpu/targets.py", "from ..scene import material", "layers: gpu < scene"),
    # one technique importing another
    ("techniques/npr/edges.py", "from ..csg import stage", "techniques are independent of each other"),
])
def test_a_bad_import_breaks_its_contract(tree_copy, module, line, broken):
    result = lint(tree_copy(module, line))
    assert result.returncode != 0, result.stdout
    # (an upward import can break independence too: a technique may reach another one through it)
    broken_lines = [l for l in result.stdout.splitlines() if "BROKEN" in l]
    assert any(l.startswith(broken) for l in broken_lines), result.stdout
