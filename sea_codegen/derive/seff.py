"""SEFF: state and external force feedback (Sec. 3.3), derived by solving for the gains.

The law is :math:`u = -K_e x_e` with :math:`x_e = [\\dot x_m, x_m, \\dot x_l, x_l, f_{ext}]`
(pure spring) or :math:`x_e = [\\dot x_m, x_m, \\dot x_l, x_l, f_{ext}, \\dot f_{ext}]`
(Voigt). The gains are *solved for* so that the load-port impedance equals the target:

* pure spring: :math:`I(s) = M_l s + B_l + k_{des}/s`;
* Voigt: :math:`I(s) = M_l s + b_{des} + k_{des}/s`.

The two free parameters are fixed as the paper does: :math:`D` and :math:`P` set the
closed-loop motor-side mode :math:`M_m s^2 + (B_m + D)s + (k + P)` (the eigenvalues
:math:`\\lambda_{1,2}` after (16)).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from functools import cache

import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive.laplace import F, X_l, X_m, load_port_impedance

SPRING_STATE: tuple[str, ...] = (*m.STATE_NAMES, "f_ext")
VOIGT_STATE: tuple[str, ...] = (*m.STATE_NAMES, "f_ext", "fdot_ext")

_a = sp.symbols("Lambda_Dm Lambda_Pm Lambda_Dl Lambda_Pl Lambda_f Lambda_df", real=True)


def _law(gains: sp.Matrix | list[sp.Expr]) -> sp.Expr:
    """U(s) = -K x_e in the Laplace domain (5 or 6 gains)."""
    g = list(gains)
    x_e = [m.s * X_m, X_m, m.s * X_l, X_l, F, m.s * F][: len(g)]
    return -sum((gi * xi for gi, xi in zip(g, x_e, strict=True)), sp.Integer(0))


def target_impedance(kd: sp.Expr = m.k_des, damping: sp.Expr = m.B_l) -> sp.Expr:
    """Target load-port impedance :math:`M_l s + b + k_{des}/s` [N s/m]."""
    return m.M_l * m.s + damping + kd / m.s


def closed_loop_matrices(gains: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix]:
    """Closed loop (16) of the full-state law: :math:`A_{cl} = A - B K_x`,
    :math:`B_{cl} = B_f - B K_f` (pure spring gains, 5 entries)."""
    plant = m.plant_model()
    K_x = sp.Matrix([list(gains)[:4]])
    K_f = gains[4]
    return plant.A - plant.B * K_x, plant.B_f - plant.B * K_f


def _impedance_identity(gains: list[sp.Expr], target: sp.Expr) -> list[sp.Expr]:
    """Coefficients (in s) of numerator(I(s) - target): all must vanish."""
    num = sp.numer(sp.together(load_port_impedance(_law(gains)) - target))
    coeffs: list[sp.Expr] = sp.Poly(sp.expand(num), m.s).all_coeffs()
    return coeffs


@dataclass(frozen=True)
class SeffDerivation:
    """Result of a SEFF derivation.

    Attributes
    ----------
    gains : sympy.Matrix
        Row of gains :math:`K_e` (u = -K_e x_e), in ``state`` order.
    state : tuple of str
        Names of :math:`x_e`.
    impedance : sympy.Expr
        Rendered load-port impedance with these gains (cancelled; derived on first use:
        the numeric gains need only ``gains``).
    char_poly : sympy.Expr
        Characteristic polynomial of the free-motion loop (:math:`f_{ext} = 0`),
        :math:`\\det(sI - A + BK_x)` times M_m M_l (derived on first use).
    """

    gains: sp.ImmutableMatrix
    state: tuple[str, ...]

    @functools.cached_property
    def impedance(self) -> sp.Expr:
        return load_port_impedance(_law(self.gains))

    @functools.cached_property
    def char_poly(self) -> sp.Expr:
        return _char_poly(self.gains)


@cache
def derive_spring() -> SeffDerivation:
    """Solve for the SEFF pure-spring gains (15).

    Step 1: for generic :math:`\\Lambda_{Dm}, \\Lambda_{Pm}` solve the impedance identity
    :math:`I(s) = M_l s + B_l + k_{des}/s` for :math:`\\Lambda_{Dl}, \\Lambda_{Pl}, K_f`
    (three linear equations). Step 2: the closed-loop characteristic polynomial then
    factors as :math:`(M_l s^2 + B_l s + k_{des})\\,q(s)`; matching
    :math:`q(s) = M_m s^2 + (B_m + D)s + (k + P)` fixes :math:`\\Lambda_{Dm}, \\Lambda_{Pm}`.
    """
    a_dm, a_pm, a_dl, a_pl, a_f = _a[:5]
    eqs = _impedance_identity([a_dm, a_pm, a_dl, a_pl, a_f], target_impedance())
    sol = sp.solve(eqs, [a_dl, a_pl, a_f], dict=True)
    if len(sol) != 1:
        raise ArithmeticError(f"SEFF spring: expected one solution, got {sol}")
    partial = [a_dm, a_pm, sol[0][a_dl], sol[0][a_pl], sol[0][a_f]]
    char = _char_poly(sp.Matrix([partial]))
    quotient, remainder = sp.div(
        sp.Poly(char, m.s), sp.Poly(m.M_l * m.s**2 + m.B_l * m.s + m.k_des, m.s)
    )
    if not remainder.is_zero:
        raise ArithmeticError("SEFF spring: load mode does not factor out")
    motor_mode = m.M_m * m.s**2 + (m.B_m + m.D) * m.s + (m.k + m.P)
    eqs2 = sp.Poly(quotient.as_expr() - motor_mode, m.s).all_coeffs()
    sol2 = sp.solve(eqs2, [a_dm, a_pm], dict=True)[0]
    gains = sp.ImmutableMatrix([[sp.factor(g.subs(sol2)) for g in partial]])
    return SeffDerivation(
        gains=gains,
        state=SPRING_STATE,
    )


@cache
def derive_voigt() -> SeffDerivation:
    """Solve for the SEFF Voigt gains (17).

    The motor-side gains :math:`\\Lambda_{Dm} = D`, :math:`\\Lambda_{Pm}` are kept from the
    pure-spring law (as (17) does: :math:`u = -K_e x_e - \\dots` adds terms on
    :math:`x_l, \\dot x_l, f_{ext}, \\dot f_{ext}` only); the other four gains are solved
    from :math:`I(s) = M_l s + b_{des} + k_{des}/s`.
    """
    spring = derive_spring()
    a_dl, a_pl, a_f, a_df = _a[2:]
    gains = [spring.gains[0], spring.gains[1], a_dl, a_pl, a_f, a_df]
    eqs = _impedance_identity(gains, target_impedance(damping=m.b_des))
    sol = sp.solve(eqs, [a_dl, a_pl, a_f, a_df], dict=True)
    if len(sol) != 1:
        raise ArithmeticError(f"SEFF Voigt: expected one solution, got {sol}")
    solved = sp.ImmutableMatrix([[sp.factor(g.subs(sol[0])) for g in gains]])
    return SeffDerivation(
        gains=solved,
        state=VOIGT_STATE,
    )


def voigt_extra_gains(voigt: SeffDerivation, spring: SeffDerivation) -> dict[str, sp.Expr]:
    """The terms (17) adds to the spring law: Λ_Pl2, Λ_Dl2, Λ_f2, Λ_df."""
    return {
        "Lambda_Dl2": sp.factor(voigt.gains[2] - spring.gains[2]),
        "Lambda_Pl2": sp.factor(voigt.gains[3] - spring.gains[3]),
        "Lambda_f2": sp.factor(voigt.gains[4] - spring.gains[4]),
        "Lambda_df": sp.factor(voigt.gains[5]),
    }


def _char_poly(gains: sp.Matrix) -> sp.Expr:
    """det(sI - (A - B K_x)) * M_m * M_l, expanded (K_x = first four gains).

    Computed as the determinant of the 2×2 Laplace-domain system of (1) under the law
    (f_ext = 0) in (X_m, X_l), which equals :math:`M_m M_l\\det(sI - A_{cl})` and is much
    cheaper than the 4×4 symbolic determinant; ``tests/test_seff.py`` checks it against
    the eigenvalues of the numeric :math:`A_{cl}`.
    """
    from sea_codegen.derive.laplace import U, plant_equations

    law = _law(sp.Matrix([[*list(gains)[:4], 0]]))
    eqs = [e.subs(U, law).subs(F, 0) for e in plant_equations()]
    jac = sp.Matrix(eqs).jacobian(sp.Matrix([X_m, X_l]))
    return sp.expand(jac[0, 0] * jac[1, 1] - jac[0, 1] * jac[1, 0])


def eigenvalues_spring() -> list[sp.Expr]:
    """Eigenvalues of :math:`A_{cl}` with the spring gains (after (16))."""
    return list(sp.roots(sp.Poly(derive_spring().char_poly, m.s)).keys())
