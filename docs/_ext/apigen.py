"""Write one API page per public module of :mod:`rlnav_edu`, from the package itself.

Run at ``builder-inited``, before Sphinx reads its sources: every module found by
walking the package (no path component starting with ``_``, no ``__main__``) gets
``api/<module>.rst`` with its docstring, a summary table and the full numpydoc
documentation of every function, class and constant whose *home* is that module.
A module added later appears on the next build with nothing to edit.

Home: the public module that defines an object (a function or class's
``__module__``, a constant's top-level assignment). An object defined in a private
module (``exercises/_checking.py``) lives on the page of the public package that
exports it (``rlnav_edu.exercises``); one no public module exports is internal.
Re-exports (``rlnav_edu.agents.Sarsa``) are listed on the package page as links to
the home page, so nothing is documented twice. ``tests/test_docs.py`` checks the
built site against its own walk of the package.
"""

from __future__ import annotations

import ast
import functools
import importlib
import inspect
import pkgutil
from pathlib import Path

PACKAGE = "rlnav_edu"
OUT_DIR = "api"


def is_public(module_name: str) -> bool:
    """True for a module whose dotted name has no ``_``-prefixed part."""
    return not any(part.startswith("_") for part in module_name.split("."))


def public_modules(package: str = PACKAGE) -> list[str]:
    """Every public module and package of ``package``, sorted, the package first."""
    root = importlib.import_module(package)
    names = [package]
    for info in pkgutil.walk_packages(root.__path__, prefix=package + "."):
        if is_public(info.name):
            names.append(info.name)
    return sorted(names)


def home_of(module_name: str) -> str:
    """The public module an object defined in ``module_name`` is documented on."""
    parts = module_name.split(".")
    while parts and not is_public(".".join(parts)):
        parts.pop()
    return ".".join(parts)


def _assigned_names(module) -> set[str]:
    """Names bound by a top-level assignment in the module's own source."""
    return _assigned_in(module.__name__)


@functools.cache
def _assigned_in(module_name: str) -> frozenset[str]:
    module = importlib.import_module(module_name)
    try:
        tree = ast.parse(inspect.getsource(module))
    except (OSError, TypeError):
        return frozenset()
    names: set[str] = set()
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else (
            [node.target] if isinstance(node, ast.AnnAssign) else [])
        for target in targets:
            for sub in ast.walk(target):
                if isinstance(sub, ast.Name):
                    names.add(sub.id)
    return frozenset(names)


def exported_names(module) -> list[str]:
    """``__all__``; without one, the public functions and classes the module defines (or,
    for a package, re-exports from its own modules) and its UPPER_CASE constants."""
    if hasattr(module, "__all__"):
        return list(module.__all__)
    def mine(value) -> bool:  # defined here, or (for a package) in one of its modules
        defined = getattr(value, "__module__", None) or ""
        return defined == module.__name__ or (
            hasattr(module, "__path__") and defined.startswith(module.__name__ + "."))

    names = [name for name, value in vars(module).items()
             if not name.startswith("_") and (inspect.isfunction(value) or inspect.isclass(value))
             and mine(value)]
    names += [name for name in _assigned_names(module) if name.isupper() and not name.startswith("_")]
    return sorted(names)


def _defining_module(module, name: str) -> str | None:
    """The module that defines ``module.<name>`` (None: defined outside the package)."""
    value = getattr(module, name)
    if inspect.isfunction(value) or inspect.isclass(value):
        defined = getattr(value, "__module__", "") or ""
        return defined if defined.split(".")[0] == PACKAGE else None
    if inspect.ismodule(value):
        return None
    if name in _assigned_names(module):
        return module.__name__
    for candidate in _all_modules():  # a constant imported from elsewhere in the package
        other = importlib.import_module(candidate)
        if other is not module and name in _assigned_names(other) and getattr(other, name, None) is value:
            return candidate
    return None


def _all_modules() -> list[str]:
    root = importlib.import_module(PACKAGE)
    return [PACKAGE] + [info.name for info in pkgutil.walk_packages(root.__path__, prefix=PACKAGE + ".")
                        if not info.name.endswith("__main__")]


def public_api() -> dict[str, dict[str, list[str]]]:
    """Per public module: the names documented there (``own``) and re-exported (``links``).

    ``own`` maps to kinds: ``{"functions": [...], "classes": [...], "data": [...]}``;
    ``links`` lists full dotted names of objects whose home is another module.
    """
    api: dict[str, dict[str, list[str]]] = {}
    for name in public_modules():
        entry = api[name] = {"functions": [], "classes": [], "data": [], "links": []}
        module = importlib.import_module(name)
        for member in exported_names(module):
            if member.startswith("__"):
                continue
            value = getattr(module, member)
            defined = _defining_module(module, member)
            if defined is None:
                continue
            home = home_of(defined)
            if home == name:
                kind = ("classes" if inspect.isclass(value) else
                        "functions" if inspect.isroutine(value) else "data")
                entry[kind].append(member)
            else:
                entry["links"].append(f"{home}.{getattr(value, '__qualname__', member)}")
    return api


def _title(text: str, char: str = "=") -> str:
    return f"{text}\n{char * len(text)}\n"


def render_page(name: str, entry: dict[str, list[str]], children: list[str]) -> str:
    """The reStructuredText of one module's page."""
    module = importlib.import_module(name)

    def relative(target: str) -> str:  # autosummary resolves names against the current module
        return target.removeprefix(name + ".")

    lines = [_title(f"``{name}``"), f".. automodule:: {name}", "   :no-members:", ""]
    if children:
        lines += [".. rubric:: Modules", "", ".. autosummary::", ""]
        lines += [f"   {relative(child)}" for child in children]
        lines += ["", ".. toctree::", "   :hidden:", ""]
        lines += [f"   {child}" for child in children]
        lines.append("")
    sections = [("functions", "Functions"), ("classes", "Classes"), ("data", "Constants")]
    for kind, heading in sections:
        if entry[kind]:
            lines += [f".. rubric:: {heading}", "", ".. autosummary::", ""]
            lines += [f"   {member}" for member in entry[kind]]
            lines.append("")
    if entry["links"]:
        lines += [".. rubric:: Re-exported here (documented on their own module's page)", "",
                  ".. autosummary::", ""]
        lines += [f"   {relative(target)}" for target in entry["links"]]
        lines.append("")
    for member in entry["functions"]:  # the pure functions first: the maths lives there
        lines += [f".. autofunction:: {name}.{member}", ""]
    for member in entry["classes"]:
        lines += [f".. autoclass:: {name}.{member}", "   :members:", "   :show-inheritance:", ""]
    for member in entry["data"]:
        value = getattr(module, member)
        lines += [f".. autodata:: {name}.{member}"]
        if len(repr(value)) > 80:
            lines.append("   :no-value:")
        lines.append("")
    return "\n".join(lines)


def write_pages(srcdir: Path) -> list[Path]:
    """Write (or refresh) ``api/*.rst`` under ``srcdir``; delete pages of vanished modules."""
    out = srcdir / OUT_DIR
    out.mkdir(exist_ok=True)
    api = public_api()
    written = []
    for name, entry in api.items():
        children = [other for other in api if other.rsplit(".", 1)[0] == name and other != name]
        path = out / f"{name}.rst"
        text = render_page(name, entry, children)
        if not path.exists() or path.read_text() != text:  # unchanged pages keep their mtime
            path.write_text(text)
        written.append(path)
    for stale in set(out.glob("*.rst")) - set(written):
        stale.unlink()
    return written


def _on_builder_inited(app) -> None:
    write_pages(Path(app.srcdir))


def setup(app):
    app.connect("builder-inited", _on_builder_inited)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
