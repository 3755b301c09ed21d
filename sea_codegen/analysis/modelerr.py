"""Model errors (Sec. 5) checked against the numerical truth on random draws.

For each draw of :math:`(\\Delta_{M_m}, \\Delta_{M_l}, \\Delta_{B_m}, \\Delta_{B_l},
\\Delta_k, P, D, k_{des})` (and the actuator parameters), the controller (15) (corrected)
built from the Δ-scaled parameters runs on the true plant. The truth is computed directly:

* **stability**: the eigenvalues of :math:`A_{cl,\\Delta}` (roots of its characteristic
  quartic, by batched companion matrices);
* **passivity**: :math:`I_\\Delta(s)` evaluated at :math:`s = j\\omega` on a dense grid
  (``Re >= 0`` everywhere), its poles apart from :math:`s = 0` in the open left half-plane
  and a positive residue at :math:`s = 0`.

Against it: the paper's conditions as printed (:mod:`sea_codegen.derive.paper`) and the derived
ones (:mod:`sea_codegen.derive.modelerr`): (25) and the full Routh–Hurwitz conditions for
stability; (21) with the stationary-point test of (22) and the exact positive-real
conditions for passivity. Everything is vectorised with NumPy over the draws.

The same thing as :mod:`sea_codegen.derive.modelerr` one level up: the conditions derived
there, evaluated and checked here.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive import modelerr, paper

Array = npt.NDArray[np.float64]
SYMBOLS: tuple[sp.Symbol, ...] = (*m.PARAM_SYMBOLS, *m.DELTA_SYMBOLS, m.k_des, m.P, m.D)
"""Argument order of every vectorised function here."""


@functools.cache
def _fns() -> dict[str, Callable[..., Any]]:
    """Lambdified expressions (built once per process)."""
    char = modelerr.characteristic_polynomial().all_coeffs()
    pc = modelerr.passivity_conditions()
    st = pc.stability
    stat = modelerr.stationary_point()
    b25 = paper.conditions_25()
    _, D_d = modelerr.impedance_parts()
    q = sp.Poly(sp.cancel(D_d / m.s), m.s).all_coeffs()  # quadratic: poles apart from s=0
    exprs = {
        "char": char, "rh": modelerr.routh_hurwitz_conditions(),
        "p25": [b25[0], b25[1]], "p21": [paper.bound_21()], "d21": [st.P_min, st.damping],
        "pass": [pc.A_n, pc.B_n, pc.C_n, pc.discriminant, pc.residue_0],
        "paper_pass": [paper.A_n(), paper.B_n(), paper.C_n(), paper.omega_m_squared(),
                       paper.P_omega_bound()],
        "derived_stat": [stat["omega_m2"]], "poles": q,
    }
    fns: dict[str, Callable[..., Any]] = {
        k: sp.lambdify(SYMBOLS, v, "numpy") for k, v in exprs.items()
    }
    fns["impedance"] = sp.lambdify((*SYMBOLS, m.s), modelerr.impedance_with_errors(), "numpy")
    return fns


def _eval(name: str, args: list[Array]) -> list[Array]:
    n = len(args[0])
    return [np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in _fns()[name](*args)]


def _roots_max_real(coeffs: list[Array]) -> Array:
    """Largest real part of the roots of a batch of polynomials (highest power first)."""
    c = np.stack(coeffs, axis=1)
    lead = c[:, :1]
    mon = c[:, 1:] / lead
    deg = mon.shape[1]
    comp = np.zeros((len(c), deg, deg))
    comp[:, 0, :] = -mon
    for i in range(1, deg):
        comp[:, i, i - 1] = 1.0
    return np.asarray(np.max(np.linalg.eigvals(comp).real, axis=1))


@dataclass(frozen=True)
class ConditionReport:
    """Agreement of one condition with the numerical truth over the draws.

    ``false_ok`` counts draws where the condition holds but the truth fails (the condition
    is not sufficient there); ``false_fail`` the converse (not necessary).
    """

    name: str
    truth: str
    agree: float
    false_ok: int
    false_fail: int
    example: dict[str, float] | None


def check_conditions(n: int = 10_000, seed: int = 0, n_freq: int = 1500
                     ) -> tuple[list[ConditionReport], dict[str, Any]]:
    """Evaluate every condition and the truth on ``n`` random draws.

    Draws: :func:`sea_codegen.derive.modelerr.sample_draws` (Table-1 parameters and Δ
    within a factor 2, :math:`k_{des}` in 0.1k–4k, P in [-k, 5k], D in [0, 150] N s/m).
    ``n_freq`` log-spaced frequencies from 0.01 to 1e5 rad/s decide the passivity truth.
    """
    rng = np.random.default_rng(seed)
    draws = modelerr.sample_draws(rng, n)
    args = [np.asarray(draws[s], dtype=float) for s in SYMBOLS]
    P = args[SYMBOLS.index(m.P)]
    k = args[SYMBOLS.index(m.k)]
    Dk = args[SYMBOLS.index(m.Delta_k)]

    stable = _roots_max_real(_eval("char", args)) < 0
    w = np.logspace(-2, 5, n_freq)
    re_min = np.full(n, np.inf)
    for chunk in np.array_split(np.arange(n_freq), 10):
        s = 1j * w[chunk][None, :]
        vals = _fns()["impedance"](*[a[:, None] for a in args], s)
        re_min = np.minimum(re_min, np.min(np.real(vals), axis=1))
    poles_ok = _roots_max_real(_eval("poles", args)) < 0
    s0 = 1e-7
    res0 = np.real(s0 * _fns()["impedance"](*args, s0))
    passive = (re_min >= 0) & poles_ok & (res0 > 0)

    p25 = _eval("p25", args)
    rh = _eval("rh", args)
    d21 = _eval("d21", args)
    p21 = _eval("p21", args)[0]
    A_n, B_n, C_n, disc, residue = _eval("pass", args)
    pA, pB, pC, pw2, pPw = _eval("paper_pass", args)

    conds: dict[str, tuple[npt.NDArray[np.bool_], str]] = {
        "(25) as printed": ((P > p25[0]) & (P > p25[1]), "stable"),
        "Routh-Hurwitz (derived)": (np.all(np.stack(rh) > 0, axis=0), "stable"),
        "(21) as printed": (P > p21, "impedance stable"),
        "(21) + D + B_m > 0 (derived)": ((P > d21[0]) & (d21[1] > 0), "impedance stable"),
    }
    # the paper's passivity test: (21), and where P > P_omega, N >= 0 at its printed omega_m
    n_at_printed = pA * pw2**2 + pB * pw2 + pC
    paper_pass = (P > p21) & (pC >= 0) & ((P <= pPw) | (pw2 < 0) | (n_at_printed >= 0))
    conds["(21)-(23) as printed"] = (paper_pass, "passive")
    exact = ((P > d21[0]) & (d21[1] > 0) & (residue > 0) & (A_n > 0) & (C_n >= 0)
             & ((B_n >= 0) | (disc <= 0)))
    conds["positive-real conditions (derived)"] = (exact, "passive")

    truths = {"stable": stable, "impedance stable": poles_ok, "passive": passive}
    names = [s.name for s in SYMBOLS]
    reports = []
    for name, (ok, truth_name) in conds.items():
        truth = truths[truth_name]
        false_ok = ok & ~truth
        example = None
        if np.any(false_ok):
            i = int(np.flatnonzero(false_ok)[0])
            example = {nm: float(a[i]) for nm, a in zip(names, args, strict=True)}
        reports.append(ConditionReport(name, truth_name, float(np.mean(ok == truth)),
                                       int(np.sum(false_ok)), int(np.sum(~ok & truth)),
                                       example))
    summary = {"draws": n, "stable": int(np.sum(stable)), "passive": int(np.sum(passive)),
               "P_below_minus_Dk_k": int(np.sum(P < -Dk * k))}
    return reports, summary


def format_report(reports: list[ConditionReport], summary: dict[str, Any]) -> str:
    """A plain-text table of :func:`check_conditions`."""
    lines = [f"{summary['draws']} random draws: {summary['stable']} stable, "
             f"{summary['passive']} passive (numerical truth)", "",
             f"{'condition':38s} {'vs truth':17s} {'agree':>7s} {'holds, truth fails':>19s}"
             f" {'fails, truth holds':>19s}"]
    for r in reports:
        lines.append(f"{r.name:38s} {r.truth:17s} {100 * r.agree:6.2f}% {r.false_ok:19d} "
                     f"{r.false_fail:19d}")
    for r in reports:
        if r.example is not None:
            ex = ", ".join(f"{k}={v:.4g}" for k, v in r.example.items())
            lines.append(f"\ncounterexample to {r.name} ({r.truth}): {ex}")
    return "\n".join(lines)
