"""The README's Python API script runs as printed."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def _api_script() -> str:
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text.split("## Python API", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(blocks) == 1
    return blocks[0]


def test_the_readme_script_is_short_and_runs(tmp_path: Path) -> None:
    script = _api_script()
    assert 10 <= len(script.strip().splitlines()) <= 22
    (tmp_path / "examples").mkdir()
    shutil.copy(REPO / "examples" / "my_design.toml", tmp_path / "examples")
    env = dict(os.environ, PYTHONPATH=str(REPO))
    # python-control's deprecations are errors: the README shows the current accessors
    proc = subprocess.run([sys.executable, "-W", "error::FutureWarning", "-c", script],
                          cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "passive: True" in out
    assert re.search(r"Re I \[N s/m\] \[[-0-9. e]+\] at \[", out), out
    rho = float(re.search(r"spectral radius ([0-9.]+)", out).group(1))  # type: ignore[union-attr]
    assert rho < 1.0
    k = float(re.search(r"rendered stiffness ([0-9.]+) N/m", out).group(1))  # type: ignore[union-attr]
    assert abs(k - 2500.0) / 2500.0 < 0.05  # k_des of the design
    assert (tmp_path / "build" / "my_design_c" / "seff_spring_f32_api.c").is_file()
    from sea_codegen import load_design

    tuned = load_design(tmp_path / "build" / "my_design_tuned.toml")
    assert tuned.sea == load_design(REPO / "examples" / "my_design.toml").sea


def test_the_readme_gains_json_example_is_what_the_command_prints(
        capsys: pytest.CaptureFixture[str]) -> None:
    """The README's `gains --json` example is the command's output, every key of it (it
    lacked "reference" and "K_r" once these were added)."""
    from sea_codegen.cli import main

    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text.split("### `sea-codegen gains`", 1)[1].split("\n## ", 1)[0]
    command = re.search(r"^sea-codegen (gains .* --json)$", section, re.M)
    example = re.findall(r"```json\n(.*?)\n```", section, re.S)
    assert command is not None and len(example) == 1
    assert main(command.group(1).split()) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(example[0])


def _slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading: lower case, punctuation but ``-`` and ``_``
    dropped, spaces as ``-``."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def test_every_in_page_link_of_the_docs_names_a_heading() -> None:
    """Each ``](#anchor)`` of README.md and docs/*.md (embedding.md's integration guide
    links every step to its section) is the anchor of a heading of the same page."""
    pages = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
    broken = []
    for page in pages:
        text = page.read_text(encoding="utf-8")
        heads = {_slug(h) for h in re.findall(r"^#{1,6} (.*)$", text, re.M)}
        broken += [f"{page.name}#{a}" for a in re.findall(r"\]\(#([^)\s]+)\)", text)
                   if a not in heads]
    assert broken == []
