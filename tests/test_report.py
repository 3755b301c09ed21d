"""Golden test of `derivations/`: regenerate and compare byte for byte."""

from __future__ import annotations

import difflib
import os
import shutil
from pathlib import Path

import pytest
import sympy as sp

from sea_codegen.derive import seff
from sea_codegen.errata import writer as report

ROOT = Path(__file__).resolve().parent.parent
COMMITTED = ROOT / "derivations"


GOLDEN = ("derivations.md", "errata.md", "expressions.json")


@pytest.mark.slow
def test_derivations_are_up_to_date(tmp_path: Path, update_golden: bool) -> None:
    """derivations/ regenerated (16 s; one test, so that the xdist workers do not each
    derive it): each file byte for byte, the banners first, the expressions read back;
    ``meanwhile`` (what ``derive --formulas`` writes the formula modules by) runs once, in
    this process, and its files come last."""
    ran: list[int] = []

    def meanwhile() -> list[Path]:
        ran.append(os.getpid())
        return [tmp_path / "elsewhere.py"]

    written = report.write_derivations(tmp_path, meanwhile=meanwhile)
    assert ran == [os.getpid()]
    assert written == [tmp_path / name for name in GOLDEN] + [tmp_path / "elsewhere.py"]
    if update_golden:
        COMMITTED.mkdir(exist_ok=True)
        for name in GOLDEN:
            shutil.copyfile(tmp_path / name, COMMITTED / name)
        return
    stale = [_stale(tmp_path, name) for name in GOLDEN]
    stale = [s for s in stale if s]
    assert not stale, "\n".join(stale)
    for name in ("derivations.md", "errata.md"):
        first = (tmp_path / name).read_text(encoding="utf-8").splitlines()[0]
        assert "Do not edit" in first and "sea-codegen derive" in first
    exprs = report.load_expressions(tmp_path / "expressions.json")
    assert sp.simplify(exprs["seff.spring.gains"] - seff.derive_spring().gains) == sp.zeros(1, 5)
    assert len(exprs) > 100


def _stale(regenerated: Path, name: str) -> str:
    """The empty string if ``derivations/name`` is the regenerated file, else what
    differs."""
    new = (regenerated / name).read_text(encoding="utf-8")
    path = COMMITTED / name
    if not path.exists():
        return f"{path} missing: run `make derive` or pytest --update-golden"
    old = path.read_text(encoding="utf-8")
    if old == new:
        return ""
    diff = "".join(list(difflib.unified_diff(
        old.splitlines(True), new.splitlines(True), str(path), "regenerated", n=1))[:80])
    return f"{path} is stale (run `make derive` or pytest --update-golden):\n{diff}"


def test_second_process_titles_exist() -> None:
    """Every name of the second process's share is a section or a cross-check (a typo would
    silently move it back into the first process)."""
    from sea_codegen.errata import crosscheck

    titles = {t for t, _ in report._SECTIONS} | {t for t, _ in crosscheck.SECTIONS}
    assert report._SECOND <= titles
    assert {t for t, _ in report._SECTIONS} - report._SECOND  # both processes have work

