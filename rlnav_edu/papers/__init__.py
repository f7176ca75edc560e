"""The five seed systems, rebuilt as small experiments (``rlnav-edu reproduce``).

One module per system; each has ``run(*, quick=False, seeds=None, executor=None) ->
Report``. :data:`SYSTEMS` maps the short id used on the command line to its module.
"""

from __future__ import annotations

import importlib

from rlnav_edu.papers.report import SUMMARY_COLUMNS, Report, summary_row

__all__ = ["SUMMARY_COLUMNS", "SYSTEMS", "Report", "get_system", "summary_row"]

#: Short id -> module name under ``rlnav_edu.papers``.
SYSTEMS: dict[str, str] = {"s0": "s0_telepresence", "s1": "s1_greenhouse", "s2": "s2_docking",
                          "s3": "s3_line_tracking",
                          "s4": "s4_sarsa_navigation"}


def get_system(name: str):
    """The module of seed system ``name`` (e.g. ``"s4"``); a clear error otherwise."""
    if name not in SYSTEMS:
        known = ", ".join(sorted(SYSTEMS)) or "none yet"
        raise ValueError(f"unknown seed system {name!r}; expected one of: {known}")
    return importlib.import_module(f"rlnav_edu.papers.{SYSTEMS[name]}")
