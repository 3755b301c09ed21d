"""Model errors (Sec. 5): SEFF pure-spring gains computed with wrong parameters.

The controller (15) -- in its *derived* form, :func:`sea_codegen.derive.seff.derive_spring`,
with :math:`K_f = M_m(k - k_{des})/(M_l k)` -- is evaluated with the multiplicatively
perturbed parameters

.. math::

    M_m \\Delta_{M_m},\\ B_m \\Delta_{B_m},\\ M_l \\Delta_{M_l},\\ B_l \\Delta_{B_l},\\
    k \\Delta_k

(:math:`k_{des}, P, D` unchanged) and applied to the *true* plant (1). Everything below is
derived from that closed loop:

* :func:`impedance_with_errors`, :func:`impedance_parts` -- :math:`I_\\Delta(s)`,
  :math:`N_\\Delta, D_\\Delta` (Sec. 5.1);
* :func:`stability_condition_21` -- stability of the impedance, (21);
* :func:`real_part_coefficients` -- :math:`\\Re\\{I_\\Delta(j\\omega)\\}` with
  :math:`A_n, \\dots, C_d`;
* :func:`stationary_point`, :func:`passivity_conditions` -- (22), (23) and the exact
  positivity condition of the quartic numerator;
* :func:`characteristic_polynomial`, :func:`routh_hurwitz_conditions`,
  :func:`conditions_25_derived` -- (24), (25) and the full Routh--Hurwitz test (Sec. 5.2);
* :func:`sample_draws` -- random points of that space (actuators, Δ and tunings around
  Table 1), vectorised, to evaluate the expressions above on.

The numeric checks of the paper's claims (counterexamples to
(25), :math:`f(u)` of (23)) are in :mod:`sea_codegen.errata.sec5`, the numeric model-error
analysis in :mod:`sea_codegen.analysis.modelerr`.

All symbolic functions are pure and cached (each derivation runs once per process); they
return fresh SymPy objects (matrices are copied).

The same thing as :mod:`sea_codegen.analysis.modelerr` one level down: the conditions
derived here are evaluated and checked there.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive import seff
from sea_codegen.derive.laplace import load_port_impedance
from sea_codegen.derive.rational import cancel_product, cancel_sum
from sea_codegen.params import PRESETS

s = m.s
u_P = sp.Symbol("u", nonnegative=True)
"""Excess of :math:`P` over :math:`P_\\omega` in (23): :math:`P = P_\\omega + u` [N/m]."""

NAMES_RE: tuple[str, ...] = ("A_n", "B_n", "C_n", "A_d", "B_d", "C_d")
"""Keys of :func:`real_part_coefficients`."""


def delta_substitution() -> dict[sp.Symbol, sp.Expr]:
    """The substitution :math:`M_m \\to \\Delta_{M_m} M_m, \\dots, k \\to \\Delta_k k`."""
    return {p: d * p for p, d in zip(m.PARAM_SYMBOLS, m.DELTA_SYMBOLS, strict=True)}


@lru_cache(maxsize=1)
def _spring_gains() -> sp.ImmutableMatrix:
    return sp.ImmutableMatrix(seff.derive_spring().gains)


@lru_cache(maxsize=1)
def _perturbed_gains() -> sp.ImmutableMatrix:
    g = _spring_gains().subs(delta_substitution(), simultaneous=True)
    return sp.ImmutableMatrix(1, 5, [sp.factor(x) for x in g])


def perturbed_gains() -> sp.Matrix:
    """SEFF spring gains (15) (derived form) evaluated with the Δ-scaled parameters.

    Returns
    -------
    sympy.Matrix
        1×5 row :math:`K_{e,\\Delta}` with :math:`u = -K_{e,\\Delta} x_e`,
        :math:`x_e = [\\dot x_m, x_m, \\dot x_l, x_l, f_{ext}]`.
    """
    return sp.Matrix(_perturbed_gains())


@lru_cache(maxsize=1)
def _impedance() -> sp.Expr:
    return load_port_impedance(seff._law(_perturbed_gains()))


def impedance_with_errors() -> sp.Expr:
    """Rendered load-port impedance :math:`I_\\Delta(s) = -F_{ext}/(s X_l)` [N s/m].

    Returns
    -------
    sympy.Expr
        One cancelled rational function of :math:`s`; at all Δ = 1 it reduces to
        :math:`M_l s + B_l + k_{des}/s`.
    """
    return _impedance()


@lru_cache(maxsize=1)
def _parts() -> tuple[sp.Expr, sp.Expr]:
    num, den = sp.fraction(_impedance())
    den_poly = sp.Poly(den, s)
    target = m.Delta_k * m.Delta_Ml * m.M_l * m.M_m
    if den_poly.degree() != 3:
        raise ArithmeticError(f"I_Δ: expected a cubic denominator, got degree {den_poly.degree()}")
    scale = sp.cancel(target / den_poly.LC())
    d_poly = sp.Poly(sp.expand(den * scale), s)
    n_poly = sp.Poly(sp.expand(num * scale), s)
    quotient, remainder = sp.div(n_poly, d_poly)
    if sp.expand(quotient.as_expr() - (m.B_l + m.M_l * s)) != 0:
        raise ArithmeticError(f"I_Δ: polynomial part is {quotient.as_expr()}, not B_l + M_l s")
    return remainder.as_expr(), d_poly.as_expr()


def impedance_parts() -> tuple[sp.Expr, sp.Expr]:
    """:math:`N_\\Delta, D_\\Delta` with :math:`I_\\Delta = B_l + M_l s + N_\\Delta/D_\\Delta`.

    Normalised as the paper: :math:`D_\\Delta` is a cubic with leading coefficient
    :math:`\\Delta_k \\Delta_{M_l} M_l M_m` and no constant term (:math:`D_\\Delta = s\\,q(s)`),
    :math:`N_\\Delta` the quadratic remainder. Both are expanded polynomials in :math:`s`.
    """
    return _parts()


def _quadratic_coeffs(expr: sp.Expr) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """Coefficients (x2, x1, x0) of a polynomial of degree <= 2 in s."""
    c = sp.Poly(expr, s).all_coeffs()
    c = [sp.Integer(0)] * (3 - len(c)) + c
    if len(c) != 3:
        raise ArithmeticError(f"expected degree <= 2 in s, got {expr}")
    return c[0], c[1], c[2]


def _q_coeffs() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(a, b, c) with D_Δ(s) = s (a s^2 + b s + c)."""
    _, den = _parts()
    q, r = sp.div(sp.Poly(den, s), sp.Poly(s, s))
    if not r.is_zero:
        raise ArithmeticError("D_Δ has a constant term")
    return _quadratic_coeffs(q.as_expr())


@dataclass(frozen=True)
class ImpedanceStability:
    """Stability of :math:`I_\\Delta` (condition (21)), from :math:`D_\\Delta = s(a s^2 + b s + c)`.

    The roots of :math:`D_\\Delta/s` are in the open left half plane iff (:math:`a > 0`
    always) ``damping > 0`` and ``P > P_min``; the remaining pole at :math:`s = 0` is the
    rendered spring.

    Attributes
    ----------
    P_min : sympy.Expr
        Lower bound on :math:`P` [N/m] (:math:`c > 0`), the derived (21).
    damping : sympy.Expr
        :math:`D + B_m` [N s/m] (:math:`b > 0` iff it is positive).
    a, b, c : sympy.Expr
        Coefficients of :math:`D_\\Delta/s`.
    """

    P_min: sp.Expr
    damping: sp.Expr
    a: sp.Expr
    b: sp.Expr
    c: sp.Expr


def _solve_linear_bound(expr: sp.Expr) -> sp.Expr:
    """For ``expr`` linear in P with P-coefficient > 0, the root P* (expr > 0 iff P > P*).

    The coefficient must be provably nonnegative (it may vanish only if a damping
    parameter such as B_l, declared nonnegative, is zero: then no bound exists).
    """
    poly = sp.Poly(sp.expand(expr), m.P)
    if poly.degree() != 1:
        raise ArithmeticError(f"expected an expression linear in P, got {expr}")
    slope, offset = poly.all_coeffs()
    if not sp.factor(slope).is_nonnegative or slope == 0:
        raise ArithmeticError(f"P-coefficient {slope} is not positive")
    return sp.expand(-offset / slope)


def stability_condition_21() -> ImpedanceStability:
    """Derived stability condition (21) of :math:`I_\\Delta(s)`.

    Returns
    -------
    ImpedanceStability
        The impedance is stable (except for its pole at :math:`s = 0`) iff
        ``P > P_min`` and ``D + B_m > 0``.
    """
    a, b, c = _q_coeffs()
    damping = sp.factor(b / (m.Delta_k * m.Delta_Ml * m.M_l))
    return ImpedanceStability(P_min=_solve_linear_bound(c), damping=damping, a=a, b=b, c=c)


@lru_cache(maxsize=1)
def _re_coeffs() -> tuple[sp.Expr, ...]:
    num, _ = _parts()
    n2, n1, n0 = _quadratic_coeffs(num)
    a, b, c = _q_coeffs()
    # N_Δ(jω)/D_Δ(jω) = N(jω)/(jω q(jω)), q(jω) = (c - a ω²) + j b ω, |q|² = (aω² - c)² + b²ω²;
    # Re = [n1 (c - a ω²) - b (n0 - n2 ω²)] / |q|².  Adding B_l = B_l |q|²/|q|²:
    A_n = m.B_l * a**2
    B_n = m.B_l * (b**2 - 2 * a * c) + b * n2 - a * n1
    C_n = m.B_l * c**2 + n1 * c - b * n0
    return tuple(sp.expand(x) for x in (A_n, B_n, C_n, a, c, b**2))


def real_part_coefficients() -> dict[str, sp.Expr]:
    """Coefficients of :math:`\\Re\\{I_\\Delta(j\\omega)\\}` (the full real part, with B_l).

    .. math::

        \\Re\\{I_\\Delta(j\\omega)\\} = \\frac{A_n\\omega^4 + B_n\\omega^2 + C_n}
        {(A_d\\omega^2 - B_d)^2 + C_d\\omega^2}

    normalised so that :math:`A_d = \\Delta_k\\Delta_{M_l}M_lM_m`, :math:`B_d, C_d` are the
    coefficients of :math:`D_\\Delta(s)/s = A_d s^2 + \\sqrt{C_d} s + B_d`.

    Returns
    -------
    dict of str to sympy.Expr
        Keys :data:`NAMES_RE`; expanded polynomials in the parameters.
    """
    return dict(zip(NAMES_RE, _re_coeffs(), strict=True))


@lru_cache(maxsize=1)
def _stationary() -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]:
    A_n, B_n, C_n = _re_coeffs()[:3]
    omega_m2 = cancel_product([-B_n], [2 * A_n])
    # B_n is linear in P with negative slope: B_n < 0 iff P > P_omega.
    P_omega = _solve_linear_bound(-B_n)
    N_min = sp.expand(cancel_sum([C_n, -B_n**2 / (4 * A_n)]))
    slope = sp.expand(sp.diff(N_min, m.P))
    return omega_m2, P_omega, N_min, slope


def stationary_point() -> dict[str, sp.Expr]:
    """Stationary point of :math:`N(\\omega^2) = A_n\\omega^4 + B_n\\omega^2 + C_n`, (22)-(23).

    Returns
    -------
    dict of str to sympy.Expr
        ``"omega_m2"``: :math:`\\omega_m^2 = -B_n/(2A_n)` [rad²/s²];
        ``"P_omega"``: the bound of :math:`P_\\omega`: :math:`B_n < 0` (a stationary point at
        :math:`\\omega_m^2 > 0`) iff :math:`P > P_\\omega` [N/m];
        ``"N_min"``: :math:`N(\\omega_m^2) = C_n - B_n^2/(4A_n)` as a function of P
        (the :math:`P^2` terms cancel: it is affine in P);
        ``"dN_min_dP"``: its slope in P (constant), so that
        :math:`N_{min}(P_\\omega + u) = N_{min}(P_\\omega) + u\\,\\partial N_{min}/\\partial P`.
    """
    omega_m2, P_omega, N_min, slope = _stationary()
    return {"omega_m2": omega_m2, "P_omega": P_omega, "N_min": N_min, "dN_min_dP": slope}


@dataclass(frozen=True)
class PassivityConditions:
    """Exact passivity (positive-realness) conditions of :math:`I_\\Delta(s)`.

    :math:`I_\\Delta` is positive real iff

    1. it is stable apart from :math:`s = 0` (:func:`stability_condition_21`: ``P > P_min``
       and ``D + B_m > 0``);
    2. its pole at :math:`s = 0` has a positive residue: ``residue_0 > 0``
       (:math:`N_\\Delta(0)/c = \\Delta_{M_l}M_lk_{des}(P + \\Delta_k k)/c`, i.e.
       :math:`P > -\\Delta_k k` once (21) holds); the pole at infinity has residue
       :math:`M_l > 0`;
    3. :math:`N(x) = A_n x^2 + B_n x + C_n \\ge 0` for all :math:`x = \\omega^2 \\ge 0`, which
       holds iff ``A_n > 0`` (true for :math:`B_l > 0`), ``C_n >= 0`` and
       (``B_n >= 0`` or ``discriminant <= 0``) with
       ``discriminant`` :math:`= B_n^2 - 4A_nC_n`. (The denominator
       :math:`(A_d\\omega^2 - B_d)^2 + C_d\\omega^2` is positive for :math:`\\omega > 0`
       under 1.)

    The paper (22)-(23) states only the branch :math:`B_n < 0` (:math:`P > P_\\omega`) with
    :math:`N(\\omega_m^2) \\ge 0`; if :math:`B_n \\ge 0`, :math:`C_n \\ge 0` alone suffices.
    """

    A_n: sp.Expr
    B_n: sp.Expr
    C_n: sp.Expr
    discriminant: sp.Expr
    residue_0: sp.Expr
    stability: ImpedanceStability

    def holds(self, values: dict[sp.Symbol, float]) -> bool:
        """Evaluate all conditions at a numeric point (all symbols given)."""
        ev = {
            name: float(getattr(self, name).subs(values))
            for name in ("A_n", "B_n", "C_n", "discriminant", "residue_0")
        }
        st = self.stability
        stable = float(st.damping.subs(values)) > 0 and float((m.P - st.P_min).subs(values)) > 0
        quartic = ev["A_n"] > 0 and ev["C_n"] >= 0 and (ev["B_n"] >= 0 or ev["discriminant"] <= 0)
        return bool(stable and ev["residue_0"] > 0 and quartic)


def passivity_conditions() -> PassivityConditions:
    """Exact passivity conditions of :math:`I_\\Delta` (see :class:`PassivityConditions`)."""
    A_n, B_n, C_n = _re_coeffs()[:3]
    num, _ = _parts()
    n0 = _quadratic_coeffs(num)[2]
    stab = stability_condition_21()
    return PassivityConditions(
        A_n=A_n,
        B_n=B_n,
        C_n=C_n,
        discriminant=sp.expand(B_n**2 - 4 * A_n * C_n),
        residue_0=sp.cancel(n0 / stab.c),
        stability=stab,
    )


@lru_cache(maxsize=1)
def _closed_loop() -> tuple[sp.ImmutableMatrix, sp.ImmutableMatrix]:
    A_cl, B_cl = seff.closed_loop_matrices(sp.Matrix(_perturbed_gains()))
    return sp.ImmutableMatrix(A_cl), sp.ImmutableMatrix(B_cl)


def closed_loop_matrices() -> tuple[sp.Matrix, sp.Matrix]:
    """:math:`A_{cl,\\Delta}, B_{cl,\\Delta}` of (16) with the perturbed gains on the true plant."""
    A_cl, B_cl = _closed_loop()
    return sp.Matrix(A_cl), sp.Matrix(B_cl)


CHAR_POLY_LEADING = m.Delta_k * m.Delta_Ml * m.M_l**2 * m.M_m
"""Normalisation of (24): leading coefficient of the characteristic polynomial."""


@lru_cache(maxsize=1)
def _char_poly() -> sp.Poly:
    A_cl = sp.Matrix(_closed_loop()[0])
    det = (s * sp.eye(4) - A_cl).det(method="berkowitz")
    poly = sp.Poly(sp.cancel(det * CHAR_POLY_LEADING), s)
    for c in poly.all_coeffs():
        if sp.denom(sp.together(c)) != 1:
            raise ArithmeticError("characteristic polynomial: coefficients are not polynomial")
    return sp.Poly([sp.expand(c) for c in poly.all_coeffs()], s)


def characteristic_polynomial() -> sp.Poly:
    """:math:`\\det(sI - A_{cl,\\Delta})\\,\\Delta_k\\Delta_{M_l}M_l^2M_m`, the quartic of (24).

    Returns
    -------
    sympy.Poly
        In :math:`s`, degree 4, leading coefficient :math:`\\Delta_k\\Delta_{M_l}M_l^2M_m`;
        coefficients expanded polynomials in the parameters. (The paper writes it in
        :math:`z` as :math:`z` times this quartic: :math:`z^5 \\dots z^1 \\leftrightarrow
        s^4 \\dots s^0`.)
    """
    return _char_poly()


def hurwitz_quartic(a4: Any, a3: Any, a2: Any, a1: Any, a0: Any) -> list[Any]:
    """Routh--Hurwitz conditions of :math:`a_4 s^4 + a_3 s^3 + a_2 s^2 + a_1 s + a_0`.

    All roots are in the open left half plane iff every returned quantity is > 0:
    :math:`a_4, a_3, a_2, a_1, a_0`, :math:`\\Delta_2 = a_3a_2 - a_4a_1` and
    :math:`\\Delta_3 = a_3a_2a_1 - a_4a_1^2 - a_3^2a_0`. Works for SymPy expressions and
    NumPy arrays alike (element-wise).
    """
    return [
        a4,
        a3,
        a2,
        a1,
        a0,
        a3 * a2 - a4 * a1,
        a3 * a2 * a1 - a4 * a1**2 - a3**2 * a0,
    ]


def routh_hurwitz_conditions() -> list[sp.Expr]:
    """Full Routh--Hurwitz conditions of the quartic (24), each an expression that must be > 0.

    Returns
    -------
    list of sympy.Expr
        ``[a4, a3, a2, a1, a0, a3 a2 - a4 a1, a3 a2 a1 - a4 a1² - a3² a0]`` with the
        coefficients of :func:`characteristic_polynomial` (the determinants are left as
        products, not expanded).
    """
    a4, a3, a2, a1, a0 = characteristic_polynomial().all_coeffs()
    return [sp.sympify(x) for x in hurwitz_quartic(a4, a3, a2, a1, a0)]


def conditions_25_derived() -> dict[str, sp.Expr]:
    """The P bounds making the :math:`s^2` and :math:`s^1` coefficients of (24) positive.

    Returns
    -------
    dict of str to sympy.Expr
        ``"s2"``: :math:`a_2 > 0` iff :math:`P >` this (the paper's :math:`z^3`, first line
        of (25)); ``"s1"``: :math:`a_1 > 0` iff :math:`P >` this (needs :math:`B_l > 0`; the
        paper's :math:`z^2`, second line of (25)).
    """
    coeffs = characteristic_polynomial().all_coeffs()
    return {"s2": _solve_linear_bound(coeffs[2]), "s1": _solve_linear_bound(coeffs[3])}


SIM_PARAMS: dict[sp.Symbol, float] = m.param_subs(dict(PRESETS["simulation"]))
"""Table 1, simulation column."""


def sample_draws(rng: np.random.Generator, n: int) -> dict[sp.Symbol, np.ndarray]:
    """Random parameter draws for the numeric checks (vectorised, ``n`` draws), of
    :mod:`sea_codegen.errata.sec5` and :mod:`sea_codegen.analysis.modelerr`.

    Ranges: each Table-1 simulation parameter times a log-uniform factor in [0.5, 2];
    each Δ log-uniform in [0.5, 2]; :math:`k_{des} = k \\cdot` log-uniform [0.1, 4];
    :math:`P` uniform in [-k, 5k] [N/m]; :math:`D` uniform in [0, 150] N s/m.

    Parameters
    ----------
    rng : numpy.random.Generator
        The generator the draws come from.
    n : int
        Number of draws.

    Returns
    -------
    dict of sympy.Symbol to numpy.ndarray
        ``(n,)`` values of each of :data:`sea_codegen.model.PARAM_SYMBOLS` (SI units),
        :data:`sea_codegen.model.DELTA_SYMBOLS` (factors), :math:`k_{des}` and :math:`P`
        [N/m], :math:`D` [N s/m].
    """

    def logu(lo: float, hi: float) -> np.ndarray:
        return np.exp(rng.uniform(np.log(lo), np.log(hi), n))

    draws: dict[sp.Symbol, np.ndarray] = {p: v * logu(0.5, 2.0) for p, v in SIM_PARAMS.items()}
    for d in m.DELTA_SYMBOLS:
        draws[d] = logu(0.5, 2.0)
    kv = draws[m.k]
    draws[m.k_des] = kv * logu(0.1, 4.0)
    draws[m.P] = rng.uniform(-1.0, 5.0, n) * kv
    draws[m.D] = rng.uniform(0.0, 150.0, n)
    return draws
