"""The README's Python example runs and prints what it says; its Quickstart holds two commands."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", README.read_text(), flags=re.DOTALL)


def test_python_examples_run(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    blocks = _blocks("python")
    assert blocks
    for source in blocks:
        exec(compile(source, str(README), "exec"), {"__name__": "readme"})
    assert "-17.0" in capsys.readouterr().out


def test_quickstart_has_exactly_two_commands_and_ci_runs_the_second():
    quickstart = README.read_text().split("## Quickstart", 1)[1]
    block = re.search(r"```\w*\n(.*?)```", quickstart, flags=re.DOTALL).group(1)
    commands = [line for line in block.splitlines() if line.strip() and not line.startswith("#")]
    assert len(commands) == 2
    assert commands[1] in (README.parent / ".ci" / "run").read_text()
