"""Shared test configuration: headless plotting, repository paths."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
matplotlib.use("Agg")

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _close_figures():
    """Close every matplotlib figure a test opened (keeps memory flat)."""
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture(scope="session")
def executed_lesson(tmp_path_factory):
    """``executed_lesson(path)``: the lesson executed once per session (tests/notebook_tools.py)."""
    from tests.notebook_tools import LessonRuns

    return LessonRuns(tmp_path_factory.mktemp("executed-lessons"))
