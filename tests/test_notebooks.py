"""Every lesson notebook runs headless, top to bottom, and imports only the package."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")

NOTEBOOK_DIR = Path(__file__).resolve().parents[1] / "notebooks"
LESSONS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
ALLOWED_IMPORTS = {"rlnav_edu", "numpy", "pandas", "matplotlib", "gymnasium", "math", "functools",
                   "itertools", "collections", "dataclasses", "pathlib", "tempfile", "time",
                   "warnings", "__future__", "concurrent", "IPython"}


def test_there_are_lessons():
    assert LESSONS


@pytest.mark.parametrize("path", LESSONS, ids=lambda p: p.stem)
def test_lesson_imports_only_the_package_and_its_dependencies(path):
    cells = json.loads(path.read_text())["cells"]
    for cell in cells:
        if cell["cell_type"] != "code":
            continue
        source = "".join(cell["source"])
        for match in re.finditer(r"^\s*(?:from|import)\s+([A-Za-z_][\w]*)", source, re.MULTILINE):
            assert match.group(1) in ALLOWED_IMPORTS, f"{path.name} imports {match.group(1)!r}"
        assert not cell.get("outputs"), f"{path.name} is committed with outputs; clear them"


@pytest.mark.parametrize("path", LESSONS, ids=lambda p: p.stem)
def test_lesson_runs_headless(path, executed_lesson):
    # Executed once per session; the docs build (tests/test_docs.py) renders the same run.
    executed_lesson(path)
