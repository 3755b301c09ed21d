"""Sec. 5 conditions against the numerical truth (10^4 random draws)."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from sea_codegen.analysis import modelerr as robust
from sea_codegen.derive import modelerr


@pytest.fixture(scope="module")
def report() -> dict[str, robust.ConditionReport]:
    reports, summary = robust.check_conditions(10_000, seed=0)
    assert summary["draws"] == 10_000
    # both outcomes are well represented, so agreement is informative
    assert 2000 < summary["stable"] < 8000 and 1000 < summary["passive"] < 9000
    return {r.name: r for r in reports}


def test_derived_conditions_agree_with_the_truth(
    report: dict[str, robust.ConditionReport],
) -> None:
    for name in ("Routh-Hurwitz (derived)", "(21) + D + B_m > 0 (derived)",
                 "positive-real conditions (derived)"):
        assert report[name].agree >= 0.999, report[name]


def test_paper_conditions_are_not_sufficient(
    report: dict[str, robust.ConditionReport],
) -> None:
    r25 = report["(25) as printed"]
    assert r25.false_ok > 100 and r25.false_fail == 0  # necessary, not sufficient
    assert report["(21)-(23) as printed"].false_ok > 100


def test_counterexample_to_25_is_unstable(report: dict[str, robust.ConditionReport]) -> None:
    """The counterexample, checked with the eigenvalues of the numeric closed loop."""
    ex = report["(25) as printed"].example
    assert ex is not None
    point = {s: ex[s.name] for s in robust.SYMBOLS}
    A_cl, _ = modelerr.closed_loop_matrices()
    A = np.array(sp.Matrix(A_cl).subs(point), dtype=float)
    assert np.max(np.linalg.eigvals(A).real) > 0


def test_counterexample_to_passivity_has_negative_real_part(
    report: dict[str, robust.ConditionReport],
) -> None:
    ex = report["(21)-(23) as printed"].example
    assert ex is not None
    point = {s: ex[s.name] for s in robust.SYMBOLS}
    I = sp.lambdify(sp.Symbol("s"), modelerr.impedance_with_errors().subs(point), "numpy")
    w = np.logspace(-2, 5, 20000)
    assert np.min(np.real(I(1j * w))) < 0
