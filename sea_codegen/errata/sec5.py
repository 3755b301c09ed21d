"""The claims of Sec. 5 checked: the printed (23) and (25) against the derivation, on random
draws.

* :func:`~sea_codegen.derive.modelerr.sample_draws` -- random actuators, Δ factors and
  tunings around Table 1 (in :mod:`sea_codegen.derive.modelerr`, beside the expressions
  they are evaluated on: :mod:`sea_codegen.analysis.modelerr` draws them too);
* :func:`find_counterexample_25` -- a draw where the printed (25) holds but the closed loop
  is unstable (the Routh--Hurwitz determinant the paper leaves out);
* :func:`eq23_f_of_u`, :func:`check_f_u_claim` -- the :math:`f(u)` that makes the printed
  (23) exact, and the claim that it is positive and increasing.

The derivations they check are in :mod:`sea_codegen.derive.modelerr`; the printed
equations in :mod:`sea_codegen.derive.paper`.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive import paper
from sea_codegen.derive.modelerr import (
    characteristic_polynomial,
    closed_loop_matrices,
    hurwitz_quartic,
    sample_draws,
    stability_condition_21,
    stationary_point,
    u_P,
)
from sea_codegen.derive.rational import cancel_product

_ALL_SYMBOLS: tuple[sp.Symbol, ...] = (
    *m.PARAM_SYMBOLS,
    *m.DELTA_SYMBOLS,
    m.k_des,
    m.P,
    m.D,
)


def _lambdify(exprs: list[sp.Expr]) -> Callable[..., Any]:
    return sp.lambdify(_ALL_SYMBOLS, exprs, modules="numpy")  # type: ignore[no-any-return]


def _args(draws: dict[sp.Symbol, np.ndarray]) -> list[np.ndarray]:
    return [np.asarray(draws[x], dtype=float) for x in _ALL_SYMBOLS]


def find_counterexample_25(
    seed: int = 0,
    draws: int = 20000,
    sampler: Callable[[np.random.Generator, int], dict[sp.Symbol, np.ndarray]] = sample_draws,
) -> dict[str, Any] | None:
    """Search for a draw where the printed (25) holds but the closed loop is unstable.

    Conditions for a hit: both printed bounds of (25) hold
    (:mod:`sea_codegen.derive.paper`), all five coefficients of the derived quartic (24) are
    positive, yet a root of the quartic has a positive real part (checked with
    ``np.roots`` and with the eigenvalues of the numeric :math:`A_{cl,\\Delta}`), i.e.
    :math:`\\Delta_3 = a_3a_2a_1 - a_4a_1^2 - a_3^2a_0 \\le 0`.

    Parameters
    ----------
    seed : int
        Seed of the NumPy generator.
    draws : int
        Number of random draws (see :func:`~sea_codegen.derive.modelerr.sample_draws` for the
        ranges).
    sampler : callable
        ``(rng, n) -> {symbol: array}``; default
        :func:`~sea_codegen.derive.modelerr.sample_draws`.

    Returns
    -------
    dict or None
        The first hit (by largest root real part): ``"point"`` (symbol name -> value),
        ``"coefficients"`` (a4..a0), ``"roots"``, ``"eigenvalues"``, ``"max_real_part"``,
        ``"hurwitz"`` (the values of :func:`hurwitz_quartic`), ``"bounds_25"`` (printed),
        ``"hits"`` (number of draws that are counterexamples), ``"draws"``; or None if no
        draw is a counterexample.
    """
    rng = np.random.default_rng(seed)
    sample = sampler(rng, draws)
    args = _args(sample)
    coeffs_expr = characteristic_polynomial().all_coeffs()
    b25 = paper.conditions_25()
    fn = _lambdify([*coeffs_expr, b25[0], b25[1]])
    vals = [np.broadcast_to(np.asarray(v, dtype=float), (draws,)) for v in fn(*args)]
    coeffs = np.stack(vals[:5], axis=1)
    P = args[_ALL_SYMBOLS.index(m.P)]
    cond25 = (P > vals[5]) & (P > vals[6])
    positive = np.all(coeffs > 0, axis=1)
    hz = hurwitz_quartic(*coeffs.T)
    candidates = np.flatnonzero(cond25 & positive & (hz[6] <= 0))
    if candidates.size == 0:
        return None
    # Confirm by roots (companion eigenvalues), vectorised over the candidates.
    c = coeffs[candidates]
    mon = c[:, 1:] / c[:, :1]
    comp = np.zeros((candidates.size, 4, 4))
    comp[:, 0, :] = -mon
    comp[:, 1, 0] = comp[:, 2, 1] = comp[:, 3, 2] = 1.0
    maxre = np.max(np.linalg.eigvals(comp).real, axis=1)
    confirmed = candidates[maxre > 0]
    if confirmed.size == 0:
        return None
    best = confirmed[np.argmax(maxre[maxre > 0])]
    point = {x: float(a[best]) for x, a in zip(_ALL_SYMBOLS, args, strict=True)}
    A_cl = sp.lambdify(_ALL_SYMBOLS, sp.Matrix(closed_loop_matrices()[0]), modules="numpy")
    A_num = np.array(A_cl(*point.values()), dtype=float)
    roots = np.roots(coeffs[best])
    return {
        "point": {x.name: v for x, v in point.items()},
        "coefficients": coeffs[best].tolist(),
        "roots": roots.tolist(),
        "eigenvalues": np.linalg.eigvals(A_num).tolist(),
        "max_real_part": float(np.max(roots.real)),
        "hurwitz": [float(h[best]) for h in hz],
        "bounds_25": [float(vals[5][best]), float(vals[6][best])],
        "hits": int(confirmed.size),
        "draws": draws,
    }


EQ23_NORMALISATION = 4 * m.B_l * m.M_m**2
"""The printed (23) is :math:`4B_lM_m^2 N(\\omega_m^2)` (fixed by its (D+B_m)^4 term)."""


@lru_cache(maxsize=1)
def _f_of_u() -> sp.Expr:
    stat = stationary_point()
    P_omega, N_min = stat["P_omega"], stat["N_min"]
    lhs = sp.expand(EQ23_NORMALISATION * N_min.subs(m.P, P_omega + u_P))
    rest = sp.expand(lhs - sp.expand(paper.eq23_without_f()))
    divisor = 2 * m.M_m * m.M_l * (m.D + m.B_m)
    if sp.expand(rest.subs(m.D, -m.B_m)) != 0:
        raise ArithmeticError("(23): the remainder is not a multiple of 2 M_m M_l (D + B_m)")
    f = cancel_product([rest], [divisor])
    if sp.denom(f).free_symbols:
        raise ArithmeticError(f"(23): f(u) is not polynomial: denominator {sp.denom(f)}")
    return sp.expand(f)


def eq23_f_of_u() -> sp.Expr:
    """The :math:`f(u)` that makes the printed (23) exact, derived.

    .. math::

        f(u) = \\frac{4B_lM_m^2\\,N(\\omega_m^2)\\big|_{P = P_\\omega + u}
        - (\\text{printed terms of (23)})}{2M_mM_l(D + B_m)}

    (the division is exact). It is affine in :data:`u_P`:
    :math:`f(u) = f_0 + f_1 u` with
    :math:`f_1 = 2B_l\\Delta_k\\Delta_{M_l}M_l\\,(B_l\\Delta_k\\Delta_{M_l}(D + B_m)
    - M_m(\\Delta_{M_l} - \\Delta_{M_m})(k_{des} - \\Delta_k k))`.
    """
    return _f_of_u()


def _claim_verdict(vals: np.ndarray, skip_zero: bool, args: list[Any]) -> dict[str, Any]:
    """Of :func:`check_f_u_claim`: the fractions of draws (rows of ``vals``, one column per
    u factor) where the values are positive (``skip_zero``: but at u = 0) and increasing in
    u, and the first draw that fails (symbol name -> value of ``args``) or None."""
    v = vals[:, 1:] if skip_zero else vals
    pos = np.all(v > 0, axis=1)
    inc = np.all(np.diff(vals, axis=1) > 0, axis=1)
    bad = np.flatnonzero(~(pos & inc))
    example = None
    if bad.size:
        example = {x.name: float(a[bad[0]]) for x, a in zip(_ALL_SYMBOLS, args, strict=True)}
    return {
        "positive": float(np.mean(pos)),
        "increasing": float(np.mean(inc)),
        "example": example,
    }


def check_f_u_claim(
    seed: int = 0,
    draws: int = 2000,
    u_factors: tuple[float, ...] = (0.0, 0.01, 0.1, 0.5, 1.0, 2.0, 5.0),
    sampler: Callable[[np.random.Generator, int], dict[sp.Symbol, np.ndarray]] = sample_draws,
) -> dict[str, Any]:
    """Check the claim after (23): :math:`f(u)` is positive and increases with :math:`u`.

    Two readings are checked at random draws, with :math:`u = \\text{factor}\\cdot k`:

    * ``"f"``: the :math:`f(u)` that makes the printed (23) exact (:func:`eq23_f_of_u`):
      is :math:`f(u) > 0` for all u on the grid, and increasing?
    * ``"g"``: :math:`g(u) = N(\\omega_m^2)|_{P_\\omega + u} - N(\\omega_m^2)|_{P_\\omega}` (the
      u-dependent part of the minimum of the numerator, whatever f's constant term): is
      g(u) > 0 for u > 0 and increasing?

    Draws are restricted to those where the impedance is stable at :math:`P = P_\\omega`
    (``P_omega > P_min`` of (21), ``D + B_m > 0``), so the claim is tested where it matters.

    Returns
    -------
    dict
        For each reading ``"f"``, ``"g"``: ``{"positive": fraction, "increasing": fraction,
        "example": a failing draw (symbol name -> value, P = P_omega) or None}``;
        ``"draws"``: number of draws used; ``"affine"``: max relative deviation of
        f from an affine function of u; ``"verdict"``: ``"holds"`` if both readings hold at
        every draw, else ``"fails"``.
    """
    stat = stationary_point()
    P_omega, slope = stat["P_omega"], stat["dN_min_dP"]
    stab = stability_condition_21()
    f_expr = eq23_f_of_u()
    fn = sp.lambdify(
        (*_ALL_SYMBOLS, u_P), [f_expr, P_omega, slope, stab.P_min, stab.damping], "numpy"
    )
    rng = np.random.default_rng(seed)
    sample = sampler(rng, draws)
    iP = _ALL_SYMBOLS.index(m.P)
    args = _args(sample)
    pre = [np.broadcast_to(np.asarray(v, float), (draws,)) for v in fn(*args, 0.0)]
    P_w = pre[1]
    keep = (P_w > pre[3]) & (pre[4] > 0)
    args = [a[keep] for a in args]
    args[iP] = P_w[keep]
    n = int(np.sum(keep))
    kv = args[_ALL_SYMBOLS.index(m.k)]
    uu = np.outer(kv, np.asarray(u_factors))
    f_vals = np.stack(
        [np.broadcast_to(fn(*args, uu[:, j])[0], (n,)) for j in range(uu.shape[1])], axis=1
    )
    slope_v = np.broadcast_to(fn(*args, 0.0)[2], (n,))
    g_vals = slope_v[:, None] * uu  # N_min is affine in P with this slope
    f1 = (f_vals[:, -1] - f_vals[:, 0]) / uu[:, -1]
    scale = np.maximum(np.max(np.abs(f_vals), axis=1), 1e-300)
    affine = float(np.max(np.abs(f_vals - f_vals[:, :1] - f1[:, None] * uu) / scale[:, None]))

    res_f = _claim_verdict(f_vals, False, args)
    res_g = _claim_verdict(g_vals, True, args)
    ok = res_f["example"] is None and res_g["example"] is None
    return {
        "f": res_f,
        "g": res_g,
        "draws": n,
        "affine": affine,
        "verdict": "holds" if ok else "fails",
    }
