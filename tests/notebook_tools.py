"""Running notebooks headless in tests (lessons and autograded exercises alike)."""

from __future__ import annotations

import pytest


def execute_notebook(notebook, tmp_path, timeout: int = 300):
    """Execute ``notebook`` (an nbformat node) top to bottom in a fresh kernel.

    The kernel starts in ``tmp_path`` so files a notebook writes land there, and
    inherits ``MPLBACKEND=Agg`` from ``tests/conftest.py``. Returns the executed
    notebook; a failing cell raises ``nbclient.exceptions.CellExecutionError``.
    """
    nbclient = pytest.importorskip("nbclient")
    client = nbclient.NotebookClient(notebook, timeout=timeout, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    return client.execute()


def text_outputs(notebook) -> str:
    """Everything the code cells of an executed notebook printed or displayed as text."""
    return "".join(output.get("text", "") + str(output.get("data", {}).get("text/plain", ""))
                   for cell in notebook.cells if cell.cell_type == "code" for output in cell.outputs)
