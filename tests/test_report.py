"""Golden test of `derivations/`: regenerate and compare byte for byte."""

from __future__ import annotations

import difflib
import shutil
from pathlib import Path

import pytest
import sympy as sp

from sea_codegen.derive import seff
from sea_codegen.errata import writer as report

ROOT = Path(__file__).resolve().parent.parent
COMMITTED = ROOT / "derivations"


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("derivations")
    report.write_derivations(out)
    return out


@pytest.mark.parametrize("name", ["derivations.md", "errata.md", "expressions.json"])
def test_derivations_are_up_to_date(regenerated: Path, name: str, update_golden: bool) -> None:
    new = (regenerated / name).read_text(encoding="utf-8")
    path = COMMITTED / name
    if update_golden:
        COMMITTED.mkdir(exist_ok=True)
        shutil.copyfile(regenerated / name, path)
        return
    assert path.exists(), f"{path} missing: run `make derive` or pytest --update-golden"
    old = path.read_text(encoding="utf-8")
    if old != new:
        diff = "".join(list(difflib.unified_diff(
            old.splitlines(True), new.splitlines(True), str(path), "regenerated", n=1))[:80])
        pytest.fail(f"{path} is stale (run `make derive` or pytest --update-golden):\n{diff}")


def test_banner_first(regenerated: Path) -> None:
    for name in ("derivations.md", "errata.md"):
        first = (regenerated / name).read_text(encoding="utf-8").splitlines()[0]
        assert "Do not edit" in first and "sea-codegen derive" in first


def test_expressions_read_back(regenerated: Path) -> None:
    exprs = report.load_expressions(regenerated / "expressions.json")
    assert sp.simplify(exprs["seff.spring.gains"] - seff.derive_spring().gains) == sp.zeros(1, 5)
    assert len(exprs) > 100


def test_second_process_titles_exist() -> None:
    """Every name of the second process's share is a section or a cross-check (a typo would
    silently move it back into the first process)."""
    from sea_codegen.errata import crosscheck

    titles = {t for t, _ in report._SECTIONS} | {t for t, _ in crosscheck.SECTIONS}
    assert report._SECOND <= titles
    assert {t for t, _ in report._SECTIONS} - report._SECOND  # both processes have work

