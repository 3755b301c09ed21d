"""The cache key of a design's generated C (:mod:`sea_codegen.codegen.paths`, named in
:mod:`sea_codegen.codegen.backend` too): every file that decides the C takes part (issue
25: the hand-picked list left out the estimator, exact arithmetic and the model formulas,
so a change there could reuse stale C)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from sea_codegen.codegen import backend, paths

PACKAGE = Path(backend.__file__).resolve().parents[1]


def test_the_sources_hold_what_bakes_the_constants_in() -> None:
    names = {p.relative_to(PACKAGE).as_posix() for p in paths.generator_sources(PACKAGE)}
    assert {"numeric/estimator.py", "numeric/exact/fixed_expm.py", "numeric/exact/dare.py",
            "numeric/exact/linalg.py", "gen/model_formulas.py", "model.py", "laws.py",
            "params.py", "codegen/emit.py", "numeric/steps.py", "derive/seff.py",
            "codegen/templates/step_api.c.in"} <= names
    assert not any(n.startswith(("sim/", "analysis/", "cli/")) for n in names)


def test_a_change_to_the_estimator_changes_the_key(tmp_path: Path) -> None:
    copy = tmp_path / "sea_codegen"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = paths.fingerprint(copy, "v")
    assert paths.fingerprint(copy, "v") == before  # deterministic
    assert paths.fingerprint(copy, "w") != before  # the tool versions count
    for name in ("numeric/estimator.py", "numeric/exact/fixed_expm.py", "numeric/exact/dare.py",
                 "laws.py", "gen/model_formulas.py"):
        path = copy / name
        text = path.read_text(encoding="utf-8")
        path.write_text(text + "\n# changed\n", encoding="utf-8")
        assert paths.fingerprint(copy, "v") != before, name
        path.write_text(text, encoding="utf-8")
    assert paths.fingerprint(copy, "v") == before
    (copy / "sim" / "loop.py").write_text("# not the generator\n", encoding="utf-8")
    assert paths.fingerprint(copy, "v") == before


def _module_path(module: str) -> Path:
    path = PACKAGE.parent / (module.replace(".", "/") + ".py")
    return path if path.exists() else PACKAGE.parent / module.replace(".", "/") / "__init__.py"


def test_the_sources_hold_every_module_the_generator_imports() -> None:
    """Every module that writing the C imports, at any depth (also lazily, inside a
    function: the static imports of tests/test_layers.py), is a fingerprinted source: a
    module added to a new folder (as gen/ was) cannot be left out of the key unseen."""
    from tests.test_layers import imports

    sources = {p.resolve() for p in paths.generator_sources(PACKAGE)}
    seen: set[str] = set()
    todo = ["sea_codegen.codegen.emit", "sea_codegen.codegen.backend"]
    while todo:
        module = todo.pop()
        if module not in seen:
            seen.add(module)
            todo += imports(_module_path(module).read_text(encoding="utf-8"), module)
    assert {"sea_codegen.numeric.estimator", "sea_codegen.gen.model_formulas"} <= seen
    assert sorted(m for m in seen if _module_path(m).resolve() not in sources) == []


def test_the_cache_key_is_the_fingerprint_of_the_package(monkeypatch: pytest.MonkeyPatch
                                                          ) -> None:
    """:func:`generator_fingerprint` (the part of the cache key of a design's C) is
    :func:`fingerprint` of the installed package: a changed byte of
    ``numeric/estimator.py`` there (seen through a patched ``read_bytes``) changes it."""
    import casadi
    import sympy

    versions = f"{casadi.__version__}|{sympy.__version__}"
    paths.generator_fingerprint.cache_clear()
    try:
        key = paths.generator_fingerprint()
        assert key == paths.fingerprint(PACKAGE, versions)
        estimator = (PACKAGE / "numeric" / "estimator.py").resolve()
        read_bytes = Path.read_bytes

        def changed(path: Path) -> bytes:
            data = read_bytes(path)
            return data.replace(b"def ", b"def  ", 1) if path.resolve() == estimator else data

        monkeypatch.setattr(Path, "read_bytes", changed)
        paths.generator_fingerprint.cache_clear()
        assert paths.generator_fingerprint() != key
    finally:
        monkeypatch.undo()
        paths.generator_fingerprint.cache_clear()
    assert paths.generator_fingerprint() == key


def test_the_old_names_are_the_moved_functions() -> None:
    """The folder and cache-key functions moved from backend (and cbuild) to paths, which
    imports neither (no import circle); the old names still work."""
    from sea_codegen.codegen import cbuild

    for name in ("fingerprint", "generator_sources", "generator_fingerprint",
                 "generated_dir_for", "paper_generated_dir", "GENERATOR_PACKAGES"):
        assert getattr(backend, name) is getattr(paths, name), name
    assert cbuild.cache_dir is paths.cache_dir
    assert cbuild.DEFAULT_GENERATED_DIR == paths.DEFAULT_GENERATED_DIR
