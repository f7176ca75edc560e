"""The documentation site, built once (slow): zero warnings, every lesson and page with
its figures, every public function and class in the API reference, nothing loaded from
the network; then looked at in a real browser (headless Chromium, skipped without it).

The build renders the lessons the suite has already executed (``executed_lesson``,
shared with tests/test_notebooks.py), so no notebook runs twice.
"""

from __future__ import annotations

import functools
import html
import http.server
import importlib
import inspect
import json
import os
import pkgutil
import re
import subprocess
import sys
import threading
from dataclasses import dataclass
from pathlib import Path

import pytest

pytest.importorskip("sphinx")
pytest.importorskip("myst_nb")
pytest.importorskip("pydata_sphinx_theme")
pytest.importorskip("numpydoc")

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
LESSONS = sorted((REPO / "notebooks").glob("*.ipynb"))
EXERCISES = sorted((REPO / "notebooks" / "exercises").glob("*.ipynb"))
PAGES = sorted(path for path in DOCS.glob("*.md"))
CHROMIUM = "/usr/bin/chromium"
IMAGE_OUTPUTS = ("image/png", "image/svg+xml", "image/jpeg")


@dataclass
class Site:
    html: Path
    log: str
    returncode: int


@pytest.fixture(scope="module")
def site(tmp_path_factory, executed_lesson) -> Site:
    for path in LESSONS:
        executed_lesson(path)
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "RLNAV_EDU_EXECUTED_NOTEBOOKS": str(executed_lesson.folder)}
    command = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html",
               "-d", str(out / "doctrees"), str(DOCS), str(out / "html")]
    proc = subprocess.run(command, cwd=REPO, env=env, capture_output=True, text=True, timeout=900)
    return Site(out / "html", proc.stdout + proc.stderr, proc.returncode)


def _images(page: Path) -> list[str]:
    """``src`` of every ``<img>`` in the page's article (the theme's chrome has none)."""
    return [html.unescape(src) for src in re.findall(r'<img[^>]*\ssrc="([^"]+)"', page.read_text())]


def _assert_images_exist(page: Path) -> list[str]:
    sources = _images(page)
    for src in sources:
        assert not src.startswith(("http:", "https:", "//")), f"{page.name} loads {src} from the network"
        if not src.startswith("data:"):
            assert (page.parent / src).resolve().is_file(), f"{page.name}: {src} is missing"
    return sources


@pytest.mark.slow
def test_site_builds_without_warnings(site):
    problems = [line for line in site.log.splitlines()
                if re.search(r"\b(WARNING|ERROR|CRITICAL)\b", line) and "[IPKernelApp]" not in line]
    assert site.returncode == 0, site.log[-4000:]
    assert not problems, "\n".join(problems)
    assert (site.html / "index.html").is_file()


@pytest.mark.slow
@pytest.mark.parametrize("path", LESSONS, ids=lambda p: p.stem)
def test_every_lesson_is_rendered_with_its_figures(site, executed_lesson, path):
    page = site.html / "notebooks" / f"{path.stem}.html"
    assert page.is_file(), f"no page for {path.name}"
    executed = executed_lesson(path)
    figures = sum(1 for cell in executed.cells if cell.cell_type == "code" for output in cell.outputs
                  if any(kind in output.get("data", {}) for kind in IMAGE_OUTPUTS))
    assert figures >= 1, f"{path.name} displayed no figure when executed"
    assert len(_assert_images_exist(page)) >= figures


@pytest.mark.slow
def test_exercises_are_pages_as_handed_out(site):
    for path in EXERCISES:
        page = site.html / "notebooks" / "exercises" / f"{path.stem}.html"
        assert page.is_file(), f"no page for exercises/{path.name}"


@pytest.mark.slow
@pytest.mark.parametrize("path", PAGES, ids=lambda p: p.stem)
def test_every_docs_page_has_its_figures(site, path):
    page = site.html / f"{path.stem}.html"
    assert page.is_file(), f"no page for docs/{path.name}"
    wanted = re.findall(r"!\[[^\]]*\]\(([^)\s]+)\)", path.read_text())
    shown = [Path(src).stem for src in _assert_images_exist(page)]
    for target in wanted:  # Sphinx copies figures to _images/, numbering repeated names
        stem = Path(target).stem
        assert any(re.fullmatch(rf"{re.escape(stem)}\d*", name) for name in shown), \
            f"{path.name}: figure {target} is not on its page"


def _public_modules() -> list[str]:
    import rlnav_edu

    names = ["rlnav_edu"] + [info.name for info in pkgutil.walk_packages(rlnav_edu.__path__, "rlnav_edu.")]
    return [name for name in names if not any(part.startswith("_") for part in name.split("."))]


def _documented_ids(site) -> set[str]:
    ids: set[str] = set()
    for page in (site.html / "api").glob("*.html"):
        ids.update(re.findall(r'<dt class="sig sig-object py" id="([^"]+)"', page.read_text()))
    return ids


@pytest.mark.slow
def test_api_reference_covers_every_public_function_and_class(site):
    documented = _documented_ids(site)
    missing = []
    for name in _public_modules():
        assert (site.html / "api" / f"{name}.html").is_file(), f"no API page for {name}"
        module = importlib.import_module(name)
        exported = getattr(module, "__all__", None) or [
            member for member, value in vars(module).items() if not member.startswith("_")
            and getattr(value, "__module__", None) == name]
        for member in exported:
            value = getattr(module, member)
            if not (inspect.isfunction(value) or inspect.isclass(value)):
                continue
            if not value.__module__.startswith("rlnav_edu"):
                continue
            parts = value.__module__.split(".")
            while any(part.startswith("_") for part in parts):
                parts.pop()
            home = ".".join(parts)
            if f"{home}.{value.__qualname__}" not in documented:
                missing.append(f"{name}.{member} (expected as {home}.{value.__qualname__})")
    assert not missing, "not in the API reference:\n" + "\n".join(missing)
    assert "rlnav_edu.agents.tabular.q_learning_update" in documented


@pytest.mark.slow
def test_api_reference_renders_the_docstring_equations(site):
    page = (site.html / "api" / "rlnav_edu.agents.tabular.html").read_text()
    # numpydoc + sphinx.ext.mathjax: the ``.. math::`` blocks reach the page as MathJax input
    assert page.count('class="math notranslate nohighlight"') >= 4


@pytest.mark.slow
def test_site_loads_nothing_from_the_network(site):
    for page in site.html.rglob("*.html"):
        text = page.read_text()
        external = re.findall(r'<(?:script|link|img|iframe)\b[^>]*\s(?:src|href)="((?:https?:)?//[^"]+)"',
                              text)
        assert not external, f"{page.relative_to(site.html)} loads {external[:3]}"
    assert (site.html / "_static" / "mathjax" / "tex-chtml.js").is_file()


# --- in a real browser ------------------------------------------------------------------

CHECK_PAGE = """<!doctype html><html><body>
<iframe id="page" src="{src}" width="1280" height="900"></iframe>
<pre id="result">pending</pre>
<script>
const frame = document.getElementById("page");
frame.addEventListener("load", () => {{
  const doc = frame.contentDocument;
  const images = Array.from(doc.querySelectorAll("article img"));
  images.forEach((img) => {{ img.loading = "eager"; }});
  const started = Date.now();
  function report() {{
    const pending = images.some((img) => !img.complete);
    const math = doc.querySelectorAll("mjx-container").length;
    if ((pending || math === 0) && Date.now() - started < 20000) {{ setTimeout(report, 100); return; }}
    document.getElementById("result").textContent = JSON.stringify({{
      images: images.map((img) => ({{src: img.getAttribute("src"), complete: img.complete,
                                     width: img.naturalWidth, height: img.naturalHeight}})),
      math: math}});
  }}
  report();
}});
</script></body></html>"""


@pytest.fixture(scope="module")
def server(site):
    """The built site on a free localhost port, plus ``/__check__.html?src=...``."""

    class Handler(http.server.SimpleHTTPRequestHandler):
        def do_GET(self):
            if self.path.startswith("/__check__.html?src="):
                body = CHECK_PAGE.format(src=html.escape(self.path.split("=", 1)[1])).encode()
                self.send_response(200)
                self.send_header("Content-Type", "text/html; charset=utf-8")
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)
                return
            super().do_GET()

        def log_message(self, *args):
            pass

    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0),
                                            functools.partial(Handler, directory=str(site.html)))
    thread = threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.1}, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{httpd.server_address[1]}"
    finally:
        httpd.shutdown()
        httpd.server_close()
        thread.join(timeout=10)


def _chromium(tmp_path, *args: str) -> str:
    if not Path(CHROMIUM).exists():
        pytest.skip(f"{CHROMIUM} is not installed (Debian package chromium)")
    profile = tmp_path / "profile"
    profile.mkdir(exist_ok=True)
    command = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
               "--disable-background-networking", "--disable-component-update", "--disable-sync",
               f"--user-data-dir={profile}", "--window-size=1280,1000", *args]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


@pytest.mark.slow
def test_browser_shows_a_lesson_with_decoded_figures_and_rendered_equations(server, tmp_path):
    lesson = next(path for path in LESSONS if "q_learning" in path.stem)
    dom = _chromium(tmp_path, "--virtual-time-budget=30000", "--dump-dom",
                    f"{server}/__check__.html?src=/notebooks/{lesson.stem}.html")
    match = re.search(r'<pre id="result">(.*?)</pre>', dom, flags=re.DOTALL)
    assert match and match.group(1) != "pending", dom[-2000:]
    result = json.loads(html.unescape(match.group(1)))
    assert len(result["images"]) >= 3, result
    for image in result["images"]:
        assert image["complete"] and image["width"] > 100 and image["height"] > 100, image
    assert result["math"] >= 1, "MathJax rendered no equation"


@pytest.mark.slow
def test_browser_search_lists_the_page_of_q_learning_update(server, tmp_path):
    dom = _chromium(tmp_path, "--virtual-time-budget=20000", "--dump-dom",
                    f"{server}/search.html?q=q_learning_update")
    results = re.search(r'<ul[^>]*class="search"[^>]*>(.*?)</ul>', dom, flags=re.DOTALL)
    assert results, "the search page listed no results:\n" + dom[-2000:]
    links = re.findall(r'<a href="([^"]+)"', results.group(1))
    assert "api/rlnav_edu.agents.tabular.html#rlnav_edu.agents.tabular.q_learning_update" in links, links


@pytest.mark.slow
def test_browser_screenshot_of_the_front_page_is_not_blank(server, tmp_path):
    import matplotlib.image

    shot = tmp_path / "index.png"
    _chromium(tmp_path, "--virtual-time-budget=10000", f"--screenshot={shot}", f"{server}/index.html")
    pixels = matplotlib.image.imread(shot)[..., :3]
    assert pixels.shape[:2] == (1000, 1280)
    dark = (pixels.mean(axis=2) < 0.5).mean()  # text and headings on the theme's light page
    assert 0.005 < dark < 0.5, f"{dark:.1%} of the front page is dark: blank or unstyled"


# --- the reuse of executed lessons (docs/_ext/executed_lessons.py) ---------------------
def _notebook(*codes: str, outputs=()) -> dict:
    cells = [{"cell_type": "markdown", "metadata": {}, "source": "# A lesson"}]
    cells += [{"cell_type": "code", "metadata": {}, "source": code, "execution_count": None,
               "outputs": list(outputs)} for code in codes]
    return {"cells": cells, "metadata": {}, "nbformat": 4, "nbformat_minor": 5}


def test_an_executed_copy_replaces_its_lesson_only_while_the_code_is_the_same(tmp_path):
    sys.path.insert(0, str(DOCS / "_ext"))
    try:
        executed_lessons = importlib.import_module("executed_lessons")
    finally:
        sys.path.remove(str(DOCS / "_ext"))
    source = json.dumps(_notebook("x = 1\n", "print(x)"))
    output = {"output_type": "stream", "name": "stdout", "text": "1\n"}
    (tmp_path / "01_lesson.ipynb").write_text(json.dumps(_notebook("x = 1\n", "print(x)", outputs=[output])))
    rendered = json.loads(executed_lessons.substitute("notebooks/01_lesson", source, tmp_path))
    assert rendered["cells"][2]["outputs"] == [output]
    assert rendered["metadata"]["mystnb"]["execution_mode"] == "off"
    # no copy, no folder, or not a lesson: the source as it is (MyST-NB executes it)
    assert executed_lessons.substitute("notebooks/02_other", source, tmp_path) == source
    assert executed_lessons.substitute("notebooks/01_lesson", source, None) == source
    assert executed_lessons.substitute("notebooks/exercises/01_lesson", source, tmp_path) == source
    # the lesson's code changed since the copy was executed: its figures would be stale
    changed = json.dumps(_notebook("x = 2\n", "print(x)"))
    with pytest.raises(executed_lessons.StaleExecutedCopy, match="01_lesson"):
        executed_lessons.substitute("notebooks/01_lesson", changed, tmp_path)
