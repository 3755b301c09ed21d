"""The cache key of a design's generated C (:mod:`sea_codegen.codegen.backend`): every file
that decides the C takes part (issue 25: the hand-picked list left out the estimator,
exact arithmetic and the model formulas, so a change there could reuse stale C)."""

from __future__ import annotations

import shutil
from pathlib import Path

from sea_codegen.codegen import backend

PACKAGE = Path(backend.__file__).resolve().parents[1]


def test_the_sources_hold_what_bakes_the_constants_in() -> None:
    names = {p.relative_to(PACKAGE).as_posix() for p in backend.generator_sources(PACKAGE)}
    assert {"numeric/estimator.py", "numeric/exact/fixed_expm.py", "numeric/exact/dare.py",
            "numeric/exact/linalg.py", "gen/model_formulas.py", "model.py", "laws.py",
            "params.py", "codegen/emit.py", "numeric/steps.py", "derive/seff.py",
            "codegen/templates/step_api.c.in"} <= names
    assert not any(n.startswith(("sim/", "analysis/", "cli/")) for n in names)


def test_a_change_to_the_estimator_changes_the_key(tmp_path: Path) -> None:
    copy = tmp_path / "sea_codegen"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = backend.fingerprint(copy, "v")
    assert backend.fingerprint(copy, "v") == before  # deterministic
    assert backend.fingerprint(copy, "w") != before  # the tool versions count
    for name in ("numeric/estimator.py", "numeric/exact/fixed_expm.py", "numeric/exact/dare.py",
                 "laws.py", "gen/model_formulas.py"):
        path = copy / name
        text = path.read_text(encoding="utf-8")
        path.write_text(text + "\n# changed\n", encoding="utf-8")
        assert backend.fingerprint(copy, "v") != before, name
        path.write_text(text, encoding="utf-8")
    assert backend.fingerprint(copy, "v") == before
    (copy / "sim" / "loop.py").write_text("# not the generator\n", encoding="utf-8")
    assert backend.fingerprint(copy, "v") == before
