"""The folders show the layers, and imports point one way (down).

model (errors, params, model, model_formulas, plant) → derive/ → errata/ → numeric/ → reference →
codegen/ → sim/ → analysis/ → cli/. A module may import its own layer and the layers
below; every import counts, also one inside a function (a lazy import is still a
dependency). The package face ``sea_codegen/__init__.py`` re-exports the public API and
sits above everything.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "sea_codegen"
LAYERS: tuple[tuple[str, ...], ...] = (
    ("sea_codegen.errors", "sea_codegen.params", "sea_codegen.model", "sea_codegen.model_formulas",
     "sea_codegen.plant"),
    ("sea_codegen.derive",),
    ("sea_codegen.errata",),
    ("sea_codegen.numeric",),
    ("sea_codegen.reference",),
    ("sea_codegen.codegen",),
    ("sea_codegen.sim",),
    ("sea_codegen.analysis",),
    ("sea_codegen.cli",),
)
MAX_LINES = 500
"""No module over about 500 lines, except the transcriptions in derive/paper.py."""


def rank(module: str) -> int:
    """The layer of a module (``sea_codegen`` itself, the face, is above all)."""
    if module == "sea_codegen":
        return len(LAYERS)
    for i, prefixes in enumerate(LAYERS):
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return i
    raise AssertionError(f"{module} is in no layer: add it to LAYERS")


def module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(source: str, module: str) -> list[str]:
    """Every ``sea_codegen`` module the source imports (at any depth)."""
    out = []
    package = module if module.count(".") == 0 else module.rsplit(".", 1)[0]
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [a.name for a in node.names if a.name.startswith("sea_codegen")]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1]
                                + ([base] if base else []))
            if not base.startswith("sea_codegen"):
                continue
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                is_module = (PACKAGE.parent / (sub.replace(".", "/") + ".py")).exists() or (
                    PACKAGE.parent / sub.replace(".", "/") / "__init__.py").exists()
                out.append(sub if is_module else base)
    return out


def upward_imports(source: str, module: str) -> list[str]:
    """The imports of ``source`` that point to a higher layer than ``module``'s."""
    return [f"{module} -> {target}" for target in imports(source, module)
            if rank(target) > rank(module)]


MODULES = sorted(PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_upward_import(path: Path) -> None:
    module = module_name(path)
    if module == "sea_codegen":
        return  # the face re-exports every layer
    assert upward_imports(path.read_text(encoding="utf-8"), module) == []


def test_every_module_is_in_a_layer() -> None:
    names = [module_name(p) for p in MODULES]
    assert len(names) > 40
    for name in names:
        rank(name)


def test_the_checker_catches_an_upward_import() -> None:
    lazy = "def f():\n    from sea_codegen.sim.run import simulate\n    return simulate\n"
    assert upward_imports(lazy, "sea_codegen.numeric.gains") == [
        "sea_codegen.numeric.gains -> sea_codegen.sim.run"]
    face = "from sea_codegen import Design\n"
    assert upward_imports(face, "sea_codegen.reference") == [
        "sea_codegen.reference -> sea_codegen"]
    assert upward_imports("from sea_codegen import model as m\n", "sea_codegen.derive.seff") == []
    relative = "from ..analysis import tuning\n"
    assert upward_imports(relative, "sea_codegen.sim.loop") == [
        "sea_codegen.sim.loop -> sea_codegen.analysis.tuning"]


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_module_size(path: Path) -> None:
    if path.name == "paper.py":
        return
    n = len(path.read_text(encoding="utf-8").splitlines())
    assert n <= MAX_LINES, f"{path.relative_to(PACKAGE)} has {n} lines: split it"
