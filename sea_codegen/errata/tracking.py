"""The laws with a position reference (:mod:`sea_codegen.derive.tracking`), checked twice.

Symbolically: the solved law is put back into the plant (1) and the identity
:math:`-F = I_o sX_l + Zs(X_l - X_{lr})` is cancelled to zero; the two routes to the SEFF
reference gains (solved feedforward, reference motion of the plant) are subtracted.
Numerically, at random parameters, tunings and frequencies, with plain NumPy linear
algebra and the *run-time* gains the generated C evaluates: SEFF on the state space
:math:`(sI - A + BK_x)X = (B_f - BK_f(s))F + BR(s)X_{lr}`, BIC / BIC-AF on (1) in the
Laplace domain with the filtered signals of the step. Both check

.. math:: T_r(s) = 1 + I_o(s)\\,s\\,T_F(s),

where :math:`T_F = X_l/F` (at :math:`X_{lr} = 0`) and :math:`T_r = X_l/X_{lr}` (at
:math:`F = 0`), which is the identity above for any rendered :math:`Z`; SEFF also checks
:math:`T_F = -1/((I_o + Z)s)` (the impedance of today's law, unchanged).

The same thing as :mod:`sea_codegen.derive.tracking` one level up: the derivation there,
checked here.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np
import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive import bic, seff
from sea_codegen.derive import tracking as tr
from sea_codegen.derive.rational import cancel_sum, is_zero
from sea_codegen.errata.compare import compare, default_sampler
from sea_codegen.errata.crosscheck import N_POINTS, numeric_plant

BIC_SWITCHES: tuple[tuple[str, tuple[float, float, float]], ...] = (
    ("BIC (9)", (0.0, 0.0, 0.0)), ("BIC, f_ref fed forward", (1.0, 0.0, 0.0)),
    ("BIC, f_s fed forward", (0.0, 1.0, 0.0)), ("BIC-AF", (0.0, 0.0, 1.0)),
)
"""The (ff_ref, ff_s, af) settings checked."""


@dataclass(frozen=True)
class TrackingCheck:
    """One checked identity.

    Attributes
    ----------
    what : str
        The law and the identity.
    symbolic : bool
        The symbolic difference cancels to zero.
    max_rel_error : float
        Largest relative error of the numeric check over the random points.
    points : int
        Random points evaluated.
    """

    what: str
    symbolic: bool
    max_rel_error: float
    points: int

    @property
    def holds(self) -> bool:
        """Both checks agree (relative error < 1e-9)."""
        return self.symbolic and self.max_rel_error < 1e-9


def _lambdify_row(args: list[sp.Symbol], row: sp.Matrix) -> Any:
    return sp.lambdify(args, list(row), modules="numpy")


def _seff_numeric(voigt: bool, n: int, seed: int) -> float:
    """max |T_r - (1 + I_o s T_F)|/|T_r| and |T_F (I_o + Z) s + 1| on the state space."""
    der = seff.derive_voigt() if voigt else seff.derive_spring()
    ref = tr.seff_feedforward(voigt)
    args = [*m.PARAM_SYMBOLS, m.k_des, m.b_des, m.P, m.D]
    K_fn = _lambdify_row(args, sp.Matrix(der.gains))
    R_fn = _lambdify_row(args, ref.K_r)
    own, Z = tr.split("seff-voigt" if voigt else "seff-spring")
    assert Z is not None
    target = sp.lambdify([*args, m.s], [own, Z], modules="numpy")
    rng = np.random.default_rng(seed)
    worst = 0.0
    for i in range(n):
        point = default_sampler(rng)
        vals = [point[a] for a in args]
        K = np.asarray(K_fn(*vals), dtype=np.float64)
        Kr = np.asarray(R_fn(*vals), dtype=np.float64)
        p = numeric_plant(point)
        A_cl = p["A"] - p["B"] @ K[:4].reshape(1, 4)
        sv = 1j * point[m.omega] if i % 2 == 0 else complex(rng.normal(0, 100),
                                                            rng.normal(0, 300))
        k_f = K[4] + (K[5] * sv if voigt else 0.0)
        R = sum(c * sv**j for j, c in enumerate(Kr))
        rhs = np.hstack([p["B_f"] - p["B"] * k_f, p["B"] * R])
        X = np.linalg.solve(sv * np.eye(4) - A_cl, rhs)
        T_F, T_r = X[3, 0], X[3, 1]
        o, z = (complex(v) for v in target(*vals, sv))
        worst = max(worst, abs(T_r - (1 + o * sv * T_F)) / abs(T_r),
                    abs(T_F * (o + z) * sv + 1.0))
    return worst


def _bic_functions() -> tuple[Any, Any]:
    """The run-time BIC gains and reference gains, lambdified once per expression."""
    targs, K_expr = bic.bic_gain_expressions()
    _, Kr_expr = tr.bic_reference_gain_expressions()
    args = (*m.PARAM_SYMBOLS, *targs)
    return (_lambdified(args, sp.ImmutableMatrix(K_expr)),
            _lambdified(args, sp.ImmutableMatrix(Kr_expr)))


@cache
def _lambdified(args: tuple[sp.Symbol, ...], row: sp.ImmutableMatrix) -> Any:
    return _lambdify_row(list(args), row)


def _bic_numeric(switches: tuple[float, float, float], voigt: bool, filtered: bool, n: int,
                 seed: int) -> float:
    """max |T_r - (1 + I_o s T_F)|/|T_r| of the run-time BIC law on (1)."""
    K_fn, Kr_fn = _bic_functions()
    rng = np.random.default_rng(seed)
    worst = 0.0
    for i in range(n):
        point = default_sampler(rng)
        tuning = [point[m.Lambda_P], point[m.Lambda_D], point[m.k_des],
                  point[m.b_des] if voigt else 0.0, *switches]
        pv = [point[s_] for s_ in m.PARAM_SYMBOLS]
        K = np.asarray(K_fn(*pv, *tuning), dtype=np.float64)
        Kr = np.asarray(Kr_fn(*pv, *tuning), dtype=np.float64)
        M_m, B_m, M_l, B_l, k = pv
        sv = 1j * point[m.omega] if i % 2 == 0 else complex(rng.normal(0, 100),
                                                            rng.normal(0, 300))
        t = 1.0 / (2 * np.pi * float(np.exp(rng.uniform(np.log(30.0), np.log(300.0)))))
        d = sv / (t * sv + 1) if filtered else sv
        # U = -K [X_m, X_l, dX_m, dX_l, d^2X_l, d^3X_l] + Kr [X_lr, dX_lr, d^2, d^3, s, s^2]
        cm = -(K[0] + K[2] * d)
        cl = -(K[1] + K[3] * d + K[4] * d**2 + K[5] * d**3)
        cr = Kr[0] + Kr[1] * d + Kr[2] * d**2 + Kr[3] * d**3 + Kr[4] * sv + Kr[5] * sv**2
        # (M_m s^2 + B_m s + k) X_m - k X_l = U;  (M_l s^2 + B_l s + k) X_l - k X_m = -F
        A = np.array([[M_m * sv**2 + B_m * sv + k - cm, -k - cl],
                      [-k, M_l * sv**2 + B_l * sv + k]])
        X = np.linalg.solve(A, np.array([[0.0, cr], [-1.0, 0.0]]))
        T_F, T_r = X[1, 0], X[1, 1]
        worst = max(worst, abs(T_r - (1 + (M_l * sv + B_l) * sv * T_F)) / abs(T_r))
    return worst


def _identity_cancels(control: sp.Expr, own: sp.Expr, Z: sp.Expr | None) -> bool:
    """The identity cancels symbolically (exact polynomial arithmetic: the numerator of
    each difference over a common denominator is zero)."""
    a, h = tr.force_map(control)
    if Z is None:
        Z = cancel_sum([-a / m.s, -own])
    return is_zero([a, (own + Z) * m.s]) and is_zero([h, -Z * m.s])


def run_checks(n: int = N_POINTS) -> list[TrackingCheck]:
    """Every identity of the reference derivation, symbolically and numerically."""
    out = []
    for voigt in (False, True):
        law = "SEFF Voigt" if voigt else "SEFF spring"
        der = seff.derive_voigt() if voigt else seff.derive_spring()
        ref = tr.seff_feedforward(voigt)
        own, Z = tr.split("seff-voigt" if voigt else "seff-spring")
        sym = _identity_cancels(seff._law(der.gains) + ref.R * tr.X_lr, own, Z)
        out.append(TrackingCheck(f"{law}: -F = I_o sX_l + Zs(X_l - X_lr); X_lr = 0: (15)/(17)",
                                 sym, _seff_numeric(voigt, n, seed=3 + voigt), n))
        diff = compare(tr.reference_state_gains(voigt), ref.K_r, n_points=n, seed=5)
        out.append(TrackingCheck(f"{law}: K_r = K_e x_e,ref + u_ref (reference motion of (1))",
                                 diff.symbolic_equal, diff.max_rel_error, n))
    for target in ("spring", "voigt"):
        for filtered in (False, True):
            law0 = tr.bic_law_on_error(target, filtered)  # type: ignore[arg-type]
            R = tr.bic_feedforward(target, filtered)  # type: ignore[arg-type]
            sym = _identity_cancels(law0 + R * tr.X_lr, tr.split("bic-spring")[0], None)
            filt = "filtered derivatives" if filtered else "ideal derivatives"
            for name, sw in BIC_SWITCHES:
                err = _bic_numeric(sw, target == "voigt", filtered, n, seed=7)
                out.append(TrackingCheck(
                    f"{name}, {target}, {filt}: -F = I_o sX_l + Z_law s(X_l - X_lr)",
                    sym, err, n))
    return out


ERROR_FREQUENCIES_HZ: tuple[float, ...] = (0.2, 1.0, 3.0)
"""The reference chirp of Sec. 7 spans 0.2-3 Hz."""
ERROR_TUNING = {"P": 4000.0, "D": 60.0}
"""P [N/m], D [N s/m] of the error table (the demo tuning; BIC Λ_P = P/k, Λ_D = D/k)."""


def _reference_polynomials() -> list[tuple[str, sp.Expr]]:
    """(law, R_total(s)) of the error table at the simulation preset (Table 1)."""
    from sea_codegen.params import SeaParams

    p = SeaParams.preset("simulation")
    P, D = ERROR_TUNING["P"], ERROR_TUNING["D"]
    sw = dict(zip(tr.SWITCHES, (0, 0, 0), strict=True))
    base = {**m.param_subs(p.as_dict()), m.P: P, m.D: D, m.Lambda_P: P / p.k,
            m.Lambda_D: D / p.k, m.b_des: 2 * p.B_l}
    rows = [
        ("SEFF spring, k_des = 2k", tr.seff_feedforward(False).R.subs(m.k_des, 2 * p.k)),
        ("SEFF Voigt, k_des = 2k, b_des = 2B_l",
         tr.seff_feedforward(True).R.subs(m.k_des, 2 * p.k)),
        ("BIC (f_ref fed forward), k_des = 0.5k", tr.bic_reference_polynomial("spring").subs(
            {**sw, tr.SWITCHES[0]: 1, m.k_des: 0.5 * p.k})),
        ("BIC-AF Voigt, k_des = 2k, b_des = 2B_l", tr.bic_reference_polynomial("voigt").subs(
            {**sw, tr.SWITCHES[2]: 1, m.k_des: 2 * p.k})),
    ]
    return [(name, sp.expand(R.subs(base))) for name, R in rows]


def error_table() -> list[tuple[str, str, list[float]]]:
    """|ε(j2πf)| [%] at :data:`ERROR_FREQUENCIES_HZ`: per law, the reference term's error
    when the highest derivative, the two highest are dropped, and when all are estimated by
    filtered derivatives at 100 Hz and 50 Hz (the paper's simulation and experiment)."""
    out = []
    w = 2j * np.pi * np.asarray(ERROR_FREQUENCIES_HZ)
    for name, R in _reference_polynomials():
        deg = sp.Poly(R, m.s).degree()
        cases: list[tuple[str, sp.Expr]] = [
            (f"without the {tr.REFERENCE[deg]}", tr.truncation_error(R, deg)),
            (f"without {tr.REFERENCE[deg - 1]}, {tr.REFERENCE[deg]}",
             tr.truncation_error(R, deg - 1))]
        for fc in (100.0, 50.0):
            eps = tr.filter_error(R).subs(tr.tau, 1.0 / (2 * np.pi * fc))
            cases.append((f"all derivatives filtered, {fc:g} Hz", eps))
        for what, eps in cases:
            fn = sp.lambdify(m.s, eps, modules="numpy")
            out.append((name, what, [float(100 * abs(complex(fn(v)))) for v in w]))
    return out
