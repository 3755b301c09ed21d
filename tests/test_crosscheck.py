"""The verdicts of the paper cross-check (a change in any derivation shows up here)."""

from __future__ import annotations

from collections.abc import Callable

import pytest
import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive import bic, paper
from sea_codegen.errata import crosscheck

EXPECTED_DIFFERS = {
    "eq8_C_e",
    "eq13",
    "remark2_real",
    "eq15_4",
    "seff_equals_bicaf",
    "eq17_Lambda_Dl2",
    "eq19",
    "eq20",
    "sec4_tf_0",
    "sec4_tf_1",
    "sec4_tf_2",
    "sec4_tf_3",
    "sec4_tf_4",
    "eq22_omega_m",
    "eq23",
}


@pytest.fixture(scope="module")
def checks() -> dict[str, crosscheck.Check]:
    return {c.key: c for _, cs in crosscheck.run_all() for c in cs}


def test_every_printed_equation_has_the_expected_verdict(
    checks: dict[str, crosscheck.Check],
) -> None:
    differs = {k for k, c in checks.items() if c.verdict != "matches"}
    assert differs == EXPECTED_DIFFERS
    assert len(checks) >= 50


def test_matches_are_equal_both_ways(checks: dict[str, crosscheck.Check]) -> None:
    for c in checks.values():
        if c.verdict == "matches" and c.difference is not None:
            assert c.difference.symbolic_equal and c.difference.max_rel_error < 1e-9, c.key


def test_differences_show_numerically(checks: dict[str, crosscheck.Check]) -> None:
    for c in checks.values():
        if c.verdict != "matches" and c.difference is not None:
            assert c.difference.max_rel_error > 1e-6, c.key


def test_evidence_decides_for_the_derivation(checks: dict[str, crosscheck.Check]) -> None:
    assert "derived < 1e-9" in checks["eq15_4"].evidence
    assert "derived < 1e-9" in checks["eq13"].evidence
    assert checks["eq17_Lambda_Dl2"].evidence.endswith("derived < 1e-9")
    assert "unstable" in checks["eq25_1"].evidence


def test_feedforward_11_is_checked(checks: dict[str, crosscheck.Check]) -> None:
    for target in ("spring", "voigt"):
        c = checks[f"eq11_uff_{target}"]
        assert c.equation == "(11)" and c.verdict == "matches", target
        assert c.evidence.endswith("symbolically equal, rel. error < 1e-9"), target


_G_m_INV = m.M_m * m.s + m.B_m
_WRONG_11: dict[str, Callable[[sp.Expr], sp.Expr]] = {
    # plausible transcription slips of (11)
    "without -1": lambda I: _G_m_INV / m.s * (m.s * I / m.k) + I / m.s,
    "sign of I/s": lambda I: _G_m_INV / m.s * (m.s * I / m.k - 1) - I / m.s,
    "k_des for k": lambda I: _G_m_INV / m.s * (m.s * I / m.k_des - 1) + I / m.s,
    "without B_m": lambda I: m.M_m * (m.s * I / m.k - 1) + I / m.s,
    "I for I/s": lambda I: _G_m_INV / m.s * (m.s * I / m.k - 1) + I,
}


@pytest.mark.parametrize("target", ["spring", "voigt"])
@pytest.mark.parametrize("slip", sorted(_WRONG_11))
def test_a_wrong_transcription_of_11_differs(
    monkeypatch: pytest.MonkeyPatch, target: bic.Target, slip: str
) -> None:
    monkeypatch.setattr(paper, "feedforward_11", _WRONG_11[slip])
    c = crosscheck.check_feedforward_11(target)
    assert c.verdict == "differs"
    assert c.difference is not None and not c.difference.symbolic_equal
    assert c.difference.max_rel_error > 1e-6
    assert "symbolic diff ≠ 0" in c.evidence and "< 1e-9" not in c.evidence
