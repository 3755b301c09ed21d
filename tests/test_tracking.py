"""The laws with a position reference x_lr (derive/tracking.py, errata/tracking.py).

Each solved feedforward is compared with an independent route (the motor mode of the
loop, the reference motion of the plant), the checks of ``derivations/`` must hold, and
they must fail for a wrong law (a mutant).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive import bic, seff
from sea_codegen.derive import tracking as tr
from sea_codegen.errata import tracking as checks
from sea_codegen.errata.compare import compare
from sea_codegen.numeric.gains import bic_gains, bic_reference_gains, seff_gains
from sea_codegen.params import SeaParams

PARAMS = SeaParams.preset("simulation")


def motor_mode(voigt: bool) -> sp.Expr:
    """The motor mode of the loop, from the characteristic polynomial divided by the load
    mode (an independent route to D(s))."""
    der = seff.derive_voigt() if voigt else seff.derive_spring()
    if not voigt:
        q, rem = sp.div(sp.Poly(der.char_poly, m.s),
                        sp.Poly(m.M_l * m.s**2 + m.B_l * m.s + m.k_des, m.s))
        assert rem.is_zero
        return sp.expand(q.as_expr())
    K = list(der.gains)  # the hidden mode of closed_loop_poles: D_f(s)/s of Sec. 3.3
    return m.M_m * m.s**2 + (m.B_m + K[0] + m.k * K[5]) * m.s + (m.k + K[1] + m.k * K[4])


@pytest.mark.parametrize("voigt", [False, True])
def test_seff_feedforward_inverts_the_motor_mode(voigt: bool) -> None:
    """R(s) = Z(s) s D(s)/k: spring x_lr..xddot_lr, Voigt up to the jerk."""
    ref = tr.seff_feedforward(voigt)
    _, Z = tr.split("seff-voigt" if voigt else "seff-spring")
    assert Z is not None
    assert sp.cancel(ref.R - Z * m.s * motor_mode(voigt) / m.k) == 0
    assert ref.reference == tr.REFERENCE[: 4 if voigt else 3]
    poly = sp.Poly(ref.R, m.s)
    assert list(ref.K_r) == [sp.factor(poly.coeff_monomial(m.s**i))
                             for i in range(len(ref.reference))]
    if not voigt:  # (k_des/k)(k + P, B_m + D, M_m)
        assert sp.simplify(ref.K_r - m.k_des / m.k * sp.Matrix(
            [[m.k + m.P, m.B_m + m.D, m.M_m]])) == sp.zeros(1, 3)


@pytest.mark.parametrize("voigt", [False, True])
def test_reference_motion_gives_the_same_gains(voigt: bool) -> None:
    d = compare(tr.reference_state_gains(voigt), tr.seff_feedforward(voigt).K_r)
    assert d.equal
    x_ref, u_ref = tr.seff_reference_state(voigt)
    # the load at the reference, the motor carried along by u_ref
    assert x_ref[3] == tr.ref_syms[0] and x_ref[2] == tr.ref_syms[1]
    if not voigt:
        assert x_ref[1] == tr.ref_syms[0]  # no spring force: motor and load together
        assert sp.expand(u_ref - (m.M_m * tr.ref_syms[2] + m.B_m * tr.ref_syms[1])) == 0


@pytest.mark.parametrize("target", ["spring", "voigt"])
def test_bic_feedforward_is_the_motor_force(target: bic.Target) -> None:
    for filtered in (False, True):
        R = tr.bic_feedforward(target, filtered)
        assert sp.expand(R - (m.M_m * m.s**2 + m.B_m * m.s)) == 0
    degree = sp.Poly(tr.bic_reference_polynomial(target), m.s).degree()
    assert degree == (3 if target == "voigt" else 2)  # BIC-AF Voigt: its u_ff has the jerk


def test_bic_af_reference_is_seff_with_lambda() -> None:
    """Sec. 3.3 with the reference: BIC-AF (af = 1, ff_ref = 0) with Λ_P = P/k, Λ_D = D/k
    feeds the SEFF spring's R(s)."""
    sw = dict(zip(tr.SWITCHES, (0, 0, 1), strict=True))
    R_af = tr.bic_reference_polynomial("spring").subs(
        {**sw, m.Lambda_P: m.P / m.k, m.Lambda_D: m.D / m.k})
    assert sp.cancel(R_af - tr.seff_feedforward(False).R) == 0


def test_a_law_that_misses_its_target_is_refused() -> None:
    der = seff.derive_spring()
    own, Z = tr.split("seff-spring")
    assert Z is not None
    wrong = seff._law([*der.gains[:4], 0])  # no force feedback: not I_o + Z
    with pytest.raises(ArithmeticError, match="does not render"):
        tr.solve_feedforward(wrong, own, Z)


def test_every_check_holds() -> None:
    out = checks.run_checks(n=6)
    assert len(out) == 4 + 2 * 2 * len(checks.BIC_SWITCHES)
    assert all(c.holds for c in out), [c for c in out if not c.holds]


def test_numeric_check_catches_a_missing_derivative(monkeypatch: pytest.MonkeyPatch) -> None:
    """The numeric route sees a SEFF law without its xddot_lr gain, and a BIC law without
    its motor feedforward."""
    good = tr.seff_feedforward(False)
    mutant = dataclasses.replace(good, K_r=sp.ImmutableMatrix([[*good.K_r[:2], 0]]))
    monkeypatch.setattr(tr, "seff_feedforward", lambda voigt=False: mutant)
    assert checks._seff_numeric(False, 6, seed=3) > 1e-3
    monkeypatch.undo()
    args, Kr = tr.bic_reference_gain_expressions()
    no_motor = sp.Matrix([[*Kr[:4], 0, 0]])
    monkeypatch.setattr(tr, "bic_reference_gain_expressions", lambda: (args, no_motor))
    assert checks._bic_numeric((0.0, 0.0, 1.0), False, True, 6, seed=7) > 1e-3


def test_truncation_and_filter_errors() -> None:
    """Dropping xddot_lr: ε ≈ -M_m ω²/(k + P) at low frequency (second order); dropping
    both derivatives: first order; filtered derivatives: vanish with τ."""
    R = tr.seff_feedforward(False).R
    P, D = 4000.0, 60.0
    subs = {**m.param_subs(PARAMS.as_dict()), m.P: P, m.D: D, m.k_des: 2 * PARAMS.k}
    w = 2 * math.pi * 0.05
    e1 = complex(tr.truncation_error(R, 2).subs(subs).subs(m.s, 1j * w))
    assert e1 == pytest.approx(-PARAMS.M_m * w**2 / (PARAMS.k + P), rel=1e-2)
    e2 = complex(tr.truncation_error(R, 1).subs(subs).subs(m.s, 1j * w))
    assert e2 == pytest.approx(1j * w * (PARAMS.B_m + D) / (PARAMS.k + P), rel=2e-2)
    ef = tr.filter_error(R).subs(subs)
    small = [abs(complex(ef.subs({tr.tau: t, m.s: 2j * math.pi * 3.0})))
             for t in (1e-3, 1e-4)]
    assert small[1] < small[0] / 5
    table = checks.error_table()
    assert {row[0] for row in table} == {name for name, _ in checks._reference_polynomials()}
    for _, _, vals in table:  # grows with frequency
        assert vals == sorted(vals)


def test_numeric_gains_are_the_derived_ones() -> None:
    """seff_gains / bic_reference_gains evaluate the derived K_r; X_lr = 0 keeps K."""
    g = seff_gains(PARAMS, 2 * PARAMS.k, 4000.0, 60.0)
    want = [float(v) for v in tr.seff_feedforward(False).K_r.subs(
        {**m.param_subs(PARAMS.as_dict()), m.k_des: 2 * PARAMS.k, m.P: 4000.0, m.D: 60.0})]
    assert np.allclose(g.K_r, want, rtol=1e-14)
    assert g.reference == ("x_lr", "xdot_lr", "xddot_lr")
    t = (1.0, 0.01, PARAMS.k, 0.0, 1.0, 0.0, 0.0)
    Kr = bic_reference_gains(PARAMS, t)
    assert Kr.shape == (6,)
    assert Kr[4] == pytest.approx(PARAMS.B_m) and Kr[5] == pytest.approx(PARAMS.M_m)
    # on x_lr: what the law applies to x_l through f_ref (ff_ref + Λ_P) k_des
    assert Kr[0] == pytest.approx((1.0 + 1.0) * PARAMS.k)
    assert bic_gains(PARAMS, t).shape == (6,)
