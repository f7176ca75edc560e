"""Sphinx configuration: the rlnav_edu site (docs pages, executed lessons, API reference).

Build: ``sphinx-build -W --keep-going -b html docs docs/_build/html`` (README). Every
warning fails the build, and so does a notebook cell that raises.

- Pages: the Markdown files in this folder (MyST).
- Lessons: ``docs/notebooks`` is a link to ``../notebooks``; every ``notebooks/*.ipynb``
  is executed by the build (``nb_execution_mode = "force"``: the figures on the site
  come from the code as it is now, never from a cache). The student notebooks in
  ``notebooks/exercises/`` are shown as handed out, unexecuted.
  The test suite executes each lesson once and hands the executed copies to its build
  through ``RLNAV_EDU_EXECUTED_NOTEBOOKS`` (a folder of ``<stem>.ipynb``): a copy whose
  code cells equal the source's is rendered as it is, instead of being run twice
  (``_ext/executed_lessons.py``).
- API reference: ``_ext/apigen.py`` writes ``api/<module>.rst`` for every public module
  found by walking the package, so new modules appear with nothing to edit.
- Nothing is fetched from the network: no intersphinx; MathJax is served from the
  site's own ``_static/mathjax`` (``sphinx-mathjax-offline``).
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))

import rlnav_edu  # noqa: E402

project = "rlnav_edu"
author = "rlnav_edu developers"
copyright = "rlnav_edu developers"
release = version = rlnav_edu.__version__

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",
    "numpydoc",
    "apigen",
    "executed_lessons",
]

exclude_patterns = [
    "_build",
    "**.ipynb_checkpoints",
    "notebooks/exercises/*/**",  # nbgrader's own folders (source/, release/...) are not pages
    "notebooks/**.md",  # a README beside the notebooks is for the repository, not the site
    "notebooks/**.rst",
]
# Links between pages and to API objects that do not resolve are warnings (so errors
# under -W). Not yet nitpicky: docstrings still name some undocumented attributes and
# other modules' objects by short name (`sphinx-build -n` lists them).
nitpicky = False

# --- MyST and MyST-NB --------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
myst_heading_anchors = 3
nb_execution_mode = "force"
nb_execution_excludepatterns = ["notebooks/exercises/*"]
nb_execution_timeout = 600
nb_execution_in_temp = True  # files a lesson writes land in a temporary folder
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True
# Lessons show their figures as PNG outputs: matplotlib's inline backend, as in Jupyter,
# whatever MPLBACKEND the build was started with (under Agg a kernel displays nothing).
os.environ["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"

# --- autodoc, autosummary, numpydoc -----------------------------------------------------
autosummary_generate = False  # the pages are apigen's; autosummary only draws tables
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # numpydoc's Parameters sections carry the types
autodoc_inherit_docstrings = False
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_attributes_as_param_list = True

# --- HTML -----------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = "rlnav_edu"
html_static_path = ["_static"]
html_css_files = ["rlnav.css"]
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "header_links_before_dropdown": 6,
}
html_show_sourcelink = False


# --- Gymnasium's docstring sections ----------------------------------------------------
_GYMNASIUM_SECTION = re.compile(r"^(\s*)## (\S.*)$")


def _gymnasium_sections(app, what, name, obj, options, lines: list[str]) -> None:
    """Environment classes use Gymnasium's ``## Description`` / ``## Action Space`` ...
    headings (Markdown, as gymnasium's own envs do); show them as rubrics, with the
    blank line reStructuredText needs before the section's body."""
    converted: list[str] = []
    for line in lines:
        match = _GYMNASIUM_SECTION.match(line)
        if match:
            if converted and converted[-1].strip():
                converted.append("")
            converted += [f"{match.group(1)}.. rubric:: {match.group(2)}", ""]
        else:
            converted.append(line)
    lines[:] = converted


def setup(app):
    app.connect("autodoc-process-docstring", _gymnasium_sections, priority=400)
