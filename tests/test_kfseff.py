"""KF-SEFF error dynamics (19)-(20) and the error-to-velocity transfer functions."""

from __future__ import annotations

import numpy as np
import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive import kfseff, paper, seff
from sea_codegen.errata.compare import default_sampler
from tests import _numeric as num


def _numeric_L(rng: np.random.Generator, ed: kfseff.ErrorDynamics) -> dict[sp.Symbol, float]:
    return {sym: float(rng.normal(0, 10)) for sym in ed.L}


def test_error_dynamics_from_numeric_observer() -> None:
    """ė computed from numeric truth and observer equals A_err e."""
    ed = kfseff.error_dynamics()
    rng = np.random.default_rng(0)
    K_expr = seff.derive_spring().gains
    for _ in range(4):
        point = default_sampler(rng)
        point |= _numeric_L(rng, ed)
        pl = num.plant(point)
        Ae = np.block([[pl["A"], pl["B_f"]], [np.zeros((1, 5))]])
        Be = np.vstack([pl["B"], [[0.0]]])
        Ce = np.hstack([pl["C"], pl["D_f"]])
        L = np.array(ed.L.subs(point), dtype=float)
        K = num.row(K_expr, point)
        x, xh = rng.normal(size=5), rng.normal(size=5)
        u = -K @ xh
        xdot = Ae @ x + Be[:, 0] * u
        xhdot = Ae @ xh + Be[:, 0] * u + L @ (Ce @ x - Ce @ xh)
        A_err = np.array(ed.A_err.subs(point), dtype=float)
        assert num.rel(A_err @ (x - xh), xdot - xhdot) < 1e-9
        A_true = np.array(ed.A_true.subs(point), dtype=float)
        B_err = np.array(ed.B_err.subs(point), dtype=float)
        assert num.rel(A_true @ x + B_err @ (x - xh), xdot) < 1e-9
        printed = np.array(paper.error_dynamics_19(ed.L).subs(point), dtype=float)
        assert num.rel(printed @ (x - xh), xdot - xhdot) > 1e-3


def test_error_to_velocity_numeric_and_printed_denominator() -> None:
    tf = kfseff.error_to_load_velocity()
    K_expr = seff.derive_spring().gains
    rng = np.random.default_rng(1)
    for _ in range(4):
        point = default_sampler(rng)
        pl = num.plant(point)
        K = num.row(K_expr, point)
        A_cl = pl["A"] - pl["B"] @ K[:4].reshape(1, 4)
        for sv in num.freqs(rng, 3):
            g = np.linalg.solve(sv * np.eye(4) - A_cl, pl["B"])[2, 0]
            want = g * K
            got = np.array(tf.subs(point).subs(m.s, sv).evalf(), dtype=complex).ravel()
            assert num.rel(got, want) < 1e-9
    # Printed: numerators 1, 2, 5 are k M_l K_i; 3, 4 have the opposite (k - k_des) sign.
    nums = paper.error_to_velocity_numerators_sec4()
    same = [sp.simplify(n - m.k * m.M_l * K_expr[i]) == 0 for i, n in enumerate(nums)]
    assert same == [True, True, False, False, True]
