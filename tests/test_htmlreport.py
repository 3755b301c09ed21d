"""Tests of :mod:`sea_codegen.errata.html` and ``sea-codegen report``."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from sea_codegen.cli import main
from sea_codegen.errata.html import SOURCES, render_report

DERIVATIONS = Path(__file__).resolve().parents[1] / "derivations"


def _formula_count(folder: Path) -> int:
    """Number of $$...$$ and $...$ formulas in the sources (as the renderer finds them)."""
    total = 0
    for name in SOURCES:
        text = (folder / name).read_text(encoding="utf-8")
        display = re.findall(r"\$\$.+?\$\$", text, flags=re.DOTALL)
        rest = re.sub(r"\$\$.+?\$\$", "", text, flags=re.DOTALL)
        total += len(display) + len(re.findall(r"\$[^$\n]+?\$", rest))
    return total


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    out = tmp_path_factory.mktemp("report") / "sub" / "derivations.html"
    assert main(["report", "--derivations", str(DERIVATIONS), "--out", str(out)]) == 0
    return out, out.read_text(encoding="utf-8")


def test_report_is_written(written: tuple[Path, str]) -> None:
    path, text = written
    assert path.is_file()
    assert text.startswith("<!DOCTYPE html>")
    assert "Derived equations" in text and "Errata" in text
    assert "<table>" in text


def test_most_formulas_become_mathml(written: tuple[Path, str]) -> None:
    _, text = written
    n_formulas = _formula_count(DERIVATIONS)
    n_math = text.count("<math")
    assert n_formulas > 50
    assert n_math >= 0.95 * n_formulas, (n_math, n_formulas)
    result = render_report(DERIVATIONS)
    assert result.converted + result.failed == n_formulas
    assert result.converted == n_math


def test_no_latex_delimiters_or_placeholders_left(written: tuple[Path, str]) -> None:
    _, text = written
    assert "$$" not in text
    assert "SEAMATHTOKEN" not in text


def test_offline(written: tuple[Path, str]) -> None:
    _, text = written
    assert "<script" not in text
    assert "http://" not in text.replace('xmlns="http://www.w3.org/1998/Math/MathML"', "")
    assert "https://" not in text


def test_deterministic(written: tuple[Path, str], tmp_path: Path) -> None:
    _, first = written
    again = tmp_path / "again.html"
    assert main(["report", "--derivations", str(DERIVATIONS), "--out", str(again)]) == 0
    assert again.read_text(encoding="utf-8") == first


def test_cli_prints_the_counts(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r.html"
    assert main(["report", "--derivations", str(DERIVATIONS), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert re.search(r"\d+ formula\(s\) converted to MathML, \d+ kept as LaTeX code", printed)


def test_unconvertible_formula_is_kept_as_code(tmp_path: Path) -> None:
    (tmp_path / "derivations.md").write_text(
        "# T\n\nok $x^2$ and bad $\\frac{1}{$ end\n\n$$\n\\begin{matrix}a\n$$\n"
    )
    (tmp_path / "errata.md").write_text("# E\n\n| a | b |\n|---|---|\n| $y$ | 1 |\n")
    result = render_report(tmp_path)
    assert result.failed >= 1
    assert result.converted >= 2
    assert 'class="math-failed"' in result.html
    assert "$" not in result.html
