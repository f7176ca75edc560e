"""Render lessons someone has already executed, instead of executing them again.

``RLNAV_EDU_EXECUTED_NOTEBOOKS`` names a folder of executed copies ``<stem>.ipynb``
(the test suite's, see ``tests/notebook_tools.LessonRuns``). At ``source-read``, a
lesson ``notebooks/<stem>.ipynb`` with a copy there is replaced by that copy, marked
``execution_mode: off`` for MyST-NB, provided its code cells are exactly the source's
(otherwise the build stops: the copy's figures would be stale). Lessons without a copy,
and every build without the variable, are executed by MyST-NB as configured.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

ENV_VAR = "RLNAV_EDU_EXECUTED_NOTEBOOKS"


class StaleExecutedCopy(RuntimeError):
    """An executed copy whose code is not the lesson's current code."""


def code_sources(notebook: dict) -> list[str]:
    """The source of every code cell, in order."""
    return ["".join(cell["source"]) for cell in notebook["cells"] if cell["cell_type"] == "code"]


def substitute(docname: str, source: str, folder: str | os.PathLike | None) -> str:
    """The text to render for ``docname``: its executed copy from ``folder``, or ``source``."""
    if not folder or not docname.startswith("notebooks/") or docname.count("/") != 1:
        return source
    copy = Path(folder) / (docname.split("/", 1)[1] + ".ipynb")
    if not copy.exists():
        return source
    executed = json.loads(copy.read_text())
    if code_sources(executed) != code_sources(json.loads(source)):
        raise StaleExecutedCopy(f"{copy} was executed from other code than docs/{docname}.ipynb; "
                                "execute the lesson again (or unset " + ENV_VAR + ")")
    executed["metadata"].setdefault("mystnb", {})["execution_mode"] = "off"
    return json.dumps(executed)


def _on_source_read(app, docname: str, source: list[str]) -> None:
    source[0] = substitute(docname, source[0], os.environ.get(ENV_VAR))


def setup(app):
    app.connect("source-read", _on_source_read)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
