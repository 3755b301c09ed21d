"""The impedance rendered around a moving equilibrium: the load-position reference x_lr.

The paper derives every law for a constant null reference :math:`X_{lr}(s) = 0` (Sec. 3).
Here the target impedance of each law is split into the load's own part :math:`I_o(s)` and
the rendered part :math:`Z(s)`, and the law is asked to render

.. math:: -F_{ext} = I_o(s)\\,sX_l + Z(s)\\,s(X_l - X_{lr}),

the virtual spring (and damper) sitting between the reference and the load:

======================  =====================  =====================================
law                     :math:`I_o(s)`         :math:`Z(s)`
======================  =====================  =====================================
SEFF spring (15)        :math:`M_l s + B_l`    :math:`k_{des}/s`
SEFF Voigt (17)         :math:`M_l s`          :math:`b_{des} + k_{des}/s`
BIC-AF (10)-(13)        :math:`M_l s + B_l`    :math:`k_{des}/s\\ (+ b_{des})`
BIC (9)                 :math:`M_l s + B_l`    what (9) renders at the spring port,
                                               :math:`I_{BIC}(s) - G_l^{-1}(s)`
======================  =====================  =====================================

Every law is today's law plus a feedforward :math:`R(s)X_{lr}`: today's law fixes the
:math:`X_l` part of :math:`F_{ext}` (so :math:`X_{lr} = 0` is today's law), and the
:math:`X_{lr}` part is linear in :math:`R`, so :math:`R` is *solved for* from the identity
(:func:`solve_feedforward`), as a polynomial of generic coefficients. Its degree is the
number of derivatives of :math:`x_{lr}` the law needs.

* SEFF: :math:`u = -K_e x_e + K_r r`, :math:`r = [x_{lr}, \\dot x_{lr}, \\ddot x_{lr}
  (, \\dddot x_{lr})]`; the same gains follow from the reference motion of the plant
  (:func:`seff_reference_state`): :math:`u = u_{ref} - K_e(x_e - x_{e,ref})`.
* BIC / BIC-AF: the law acts on the load's error :math:`e = x_l - x_{lr}` wherever it acts
  on the load position (:math:`f_{ref}`, :math:`u_{ff}`), and the motor feedforward
  :math:`R(s) = M_m s^2 + B_m s` (solved) carries the motor along; the same :math:`R` for
  ideal and for filtered derivatives (:func:`bic_feedforward`).

The same thing as :mod:`sea_codegen.errata.tracking` one level down: the derivation
here is checked there.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Literal

import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive import bic, seff
from sea_codegen.derive.laplace import F, U, X_l, X_m, plant_equations
from sea_codegen.derive.rational import cancel_sum, is_zero, transfer_2x2

X_lr = sp.Symbol("X_lr")
"""Laplace transform of the load-position reference x_lr [m s]."""
tau = sp.Symbol("tau", positive=True)
"""Time constant of the filtered derivative :math:`s/(\\tau s + 1)` [s]."""
SWITCHES = sp.symbols("ff_ref ff_s af", real=True)
"""The BIC switches of :data:`sea_codegen.derive.bic.BIC_TUNING`, kept symbolic."""

REFERENCE: tuple[str, ...] = ("x_lr", "xdot_lr", "xddot_lr", "xdddot_lr")
"""The reference and its derivatives [m, m/s, m/s², m/s³], in the order of ``r``."""
ref_syms: tuple[sp.Symbol, ...] = sp.symbols(" ".join(REFERENCE), real=True)
"""Time-domain symbols of :data:`REFERENCE` (and, for :func:`time_derivative`, the snap)."""
_SNAP = sp.Symbol("xddddot_lr", real=True)

BIC_REFERENCE_SIGNALS: tuple[str, ...] = (
    "x_lr", "xdot_lr_f", "xddot_lr_f", "xdddot_lr_f", "xdot_lr", "xddot_lr"
)
"""What the reference contributes to the BIC / BIC-AF step: ``x_lr`` [m], its filtered
derivatives :math:`(s/(\\tau s + 1))^n x_{lr}` (the filters of the load encoder, so that the
law sees :math:`e = x_l - x_{lr}` through the same filters), and the exact
:math:`\\dot x_{lr}, \\ddot x_{lr}` of the motor feedforward."""

TrackingCase = Literal["seff-spring", "seff-voigt", "bic-spring", "bic-voigt"]
"""A controller and its target, as the tracking derivations distinguish them: the two SEFF
laws (:data:`sea_codegen.laws.SEFF_SPRING`, :data:`~sea_codegen.laws.SEFF_VOIGT`) and BIC /
BIC-AF with a spring or a Voigt target (their tracking does not tell BIC from BIC-AF)."""


def split(law: TrackingCase) -> tuple[sp.Expr, sp.Expr | None]:
    """(own part :math:`I_o(s)`, rendered part :math:`Z(s)`) [N s/m]; ``Z`` None for BIC,
    whose rendered part is what its law renders (:func:`bic_feedforward`)."""
    own = m.M_l * m.s + (0 if law == "seff-voigt" else m.B_l)
    if law.startswith("bic"):
        return own, None
    return own, m.k_des / m.s + (m.b_des if law == "seff-voigt" else 0)


def force_map(control: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """:math:`F_{ext} = a(s)X_l + h(s)X_{lr}` of a law ``control`` = U(s) linear in
    :data:`~sea_codegen.derive.laplace.X_m`, :data:`~sea_codegen.derive.laplace.X_l`,
    :data:`~sea_codegen.derive.laplace.F` and :data:`X_lr` (plant (1), X_m eliminated).

    Returns ``(a, h)``, cancelled; the load-port impedance is :math:`I(s) = -a/s`.
    """
    eqs = [e.subs(U, control) for e in plant_equations()]
    tf = transfer_2x2(eqs, [X_m, F], [X_l, X_lr])
    return tf[F, X_l], tf[F, X_lr]


def solve_feedforward(law0: sp.Expr, own: sp.Expr, Z: sp.Expr | None,
                      degree: int = 4) -> sp.Expr:
    """The polynomial :math:`R(s)` (degree <= ``degree``) for which ``law0`` +
    :math:`R(s)X_{lr}` renders :math:`-F = I_o sX_l + Z s(X_l - X_{lr})`.

    ``law0`` may already hold :data:`X_lr` (a law on the error); ``Z`` None takes the rendered
    part of ``law0`` itself, :math:`Z = I_0(s) - I_o(s)`.

    Raises
    ------
    ArithmeticError
        If ``law0`` does not render :math:`I_o + Z` at :math:`X_{lr} = 0`, or no polynomial
        of that degree renders the identity (both are checked, not assumed).
    """
    rho = sp.symbols(f"rho0:{degree + 1}")
    R = sum((r * m.s**i for i, r in enumerate(rho)), sp.Integer(0))
    a, h = force_map(law0 + R * X_lr)
    if Z is None:
        Z = cancel_sum([-a / m.s, -own])
    elif not is_zero([a, (own + Z) * m.s]):
        raise ArithmeticError("the law does not render I_o + Z at X_lr = 0")
    eqs = sp.Poly(sp.expand(sp.numer(sp.together(h - Z * m.s))), m.s).all_coeffs()
    sol = sp.solve(eqs, rho, dict=True)
    if len(sol) != 1 or any(r not in sol[0] for r in rho):
        raise ArithmeticError(f"no unique feedforward polynomial: {sol}")
    return sp.expand(R.subs(sol[0]))


def coefficients(R: sp.Expr, n: int) -> list[sp.Expr]:
    """The first ``n`` coefficients of the polynomial ``R`` in s, factored (the gains on
    :math:`x_{lr}, \\dot x_{lr}, \\dots`)."""
    poly = sp.Poly(R, m.s)
    if poly.degree() >= n:
        raise ValueError(f"R has degree {poly.degree()}, more than {n - 1} derivatives")
    return [sp.factor(poly.coeff_monomial(m.s**i)) for i in range(n)]


@dataclass(frozen=True)
class SeffReference:
    """The SEFF law with a reference, :math:`u = -K_e x_e + K_r r`.

    Attributes
    ----------
    R : sympy.Expr
        The feedforward polynomial :math:`R(s)`, :math:`U \\mathrel{+}= R(s)X_{lr}`.
    K_r : sympy.ImmutableMatrix
        Its coefficients (1 × n_r), the gains on :math:`r` = :data:`REFERENCE` ``[:n_r]``
        [N/m, N s/m, N s²/m (, N s³/m)].
    reference : tuple of str
        Names of :math:`r`.
    """

    R: sp.Expr
    K_r: sp.ImmutableMatrix
    reference: tuple[str, ...]


@cache
def seff_feedforward(voigt: bool = False) -> SeffReference:
    """Solve the SEFF reference gains (spring (15) or Voigt (17) feedback kept).

    The feedforward is :math:`R(s) = Z(s)s\\,D(s)/k` with :math:`D(s)` the motor mode of the
    loop, :math:`M_m s^2 + (B_m + D)s + (k + P)` for the spring: the reference force
    reaches the load through the spring and the closed motor loop, whose mode the
    feedforward inverts. Spring: 2 derivatives; Voigt (:math:`b_{des}s` more): 3.
    """
    der = seff.derive_voigt() if voigt else seff.derive_spring()
    own, Z = split("seff-voigt" if voigt else "seff-spring")
    R = solve_feedforward(seff._law(der.gains), own, Z)
    n_r = sp.Poly(R, m.s).degree() + 1
    return SeffReference(R=R, K_r=sp.ImmutableMatrix([coefficients(R, n_r)]),
                         reference=REFERENCE[:n_r])


def time_derivative(expr: sp.Expr) -> sp.Expr:
    """d/dt of an expression in :data:`ref_syms` (each symbol becomes the next)."""
    nxt = (*ref_syms[1:], _SNAP)
    return sp.expand(sum((sp.diff(expr, a) * b for a, b in zip(ref_syms, nxt, strict=True)),
                         sp.Integer(0)))


k_env, b_env = sp.symbols("k_env b_env", nonnegative=True)
"""A spring-damper between the load and the ground [N/m, N s/m]:
:math:`F_{ext} = (k_{env}/s + b_{env})\\,sX_l`."""


def contact_tracking(law: TrackingCase = "seff-spring") -> sp.Expr:
    """:math:`X_l/X_{lr}` of the target rendered exactly against the environment
    :math:`k_{env}, b_{env}`: from :math:`-F_{ext} = I_o sX_l + Z s(X_l - X_{lr})` and
    :math:`F_{ext} = (k_{env}/s + b_{env}) sX_l`,

    .. math:: \\frac{X_l}{X_{lr}} = \\frac{Z}{I_o + Z + k_{env}/s + b_{env}}

    (:func:`split`; BIC's rendered part is its law's, so ``law`` is a SEFF law here: the
    desired spring or Voigt body), one rational function of s."""
    own, Z = split(law)
    if Z is None:
        raise ValueError("contact_tracking: give a SEFF law (BIC's Z is what (9) renders)")
    return sp.cancel(Z / (own + Z + k_env / m.s + b_env))


def seff_reference_state(voigt: bool = False) -> tuple[sp.Matrix, sp.Expr]:
    """The plant's motion when the load follows the reference exactly, from (1).

    With :math:`x_l = x_{lr}` the target leaves :math:`f_{ext} = -i_o(x_{lr})` (the own
    part: :math:`M_l\\ddot x_{lr} + B_l\\dot x_{lr}`, Voigt :math:`M_l\\ddot x_{lr}`); (1)
    gives the spring force, the motor position and the motor force of that motion.

    Returns
    -------
    (x_e,ref, u_ref)
        The state :math:`[\\dot x_m, x_m, \\dot x_l, x_l, f_{ext}(, \\dot f_{ext})]` and the
        motor force of that motion, in :data:`ref_syms`. The law
        :math:`u = u_{ref} - K_e(x_e - x_{e,ref})` renders the target.
    """
    x, xd, xdd = ref_syms[:3]
    f_ext = -(m.M_l * xdd + (0 if voigt else m.B_l * xd))
    eqs = m.equations_of_motion()
    load = eqs[2].subs({m.xl_dd: xdd, m.xl_d: xd, m.f_ext: f_ext, m.a_g: 0})
    f_s = sp.solve(load, m.f_s)[0]
    x_m = sp.solve(eqs[1].subs({m.f_s: f_s, m.xl: x}), m.xm)[0]
    xm_d = time_derivative(x_m)
    motor = eqs[0].subs({m.f_s: f_s, m.xm_dd: time_derivative(xm_d), m.xm_d: xm_d,
                         m.a_g: 0})
    u_ref = sp.expand(sp.solve(motor, m.f_m)[0])
    state = [xm_d, x_m, xd, x, f_ext] + ([time_derivative(f_ext)] if voigt else [])
    return sp.Matrix([sp.expand(v) for v in state]), u_ref


def reference_state_gains(voigt: bool = False) -> sp.Matrix:
    """:math:`K_r` read off :math:`K_e x_{e,ref} + u_{ref}` (the second route to
    :func:`seff_feedforward`; equal entrywise)."""
    der = seff.derive_voigt() if voigt else seff.derive_spring()
    x_ref, u_ref = seff_reference_state(voigt)
    total = sp.expand((sp.Matrix(der.gains) * x_ref)[0] + u_ref)
    n_r = len(seff_feedforward(voigt).reference)
    return sp.Matrix([[sp.factor(total.coeff(v)) for v in ref_syms[:n_r]]])


# ======================================================================================
# BIC / BIC-AF
# ======================================================================================


def bic_law_on_error(target: bic.Target = "spring", filtered: bool = False) -> sp.Expr:
    """The BIC / BIC-AF law with the reference where the law has :math:`x_l`.

    :math:`U = c_{ref}f_{ref} + c_s f_s + C(\\delta)(f_{ref} - f_s) - a_f u_{ff}(e)`,
    :math:`f_{ref} = -(k_{des} + b_{des}\\delta)e`, :math:`e = X_l - X_{lr}`,
    :math:`f_s = k(X_m - X_l)`; the switches :data:`SWITCHES` symbolic; :math:`\\delta = s`
    (ideal, Sec. 3) or :math:`s/(\\tau s + 1)` (``filtered``, the generated step).
    :math:`u_{ff}` is the derived (12)/(13) with every derivative a :math:`\\delta`.
    """
    c_ref, c_s, a_f = SWITCHES
    d = m.s / (tau * m.s + 1) if filtered else m.s
    e = X_l - X_lr
    b_des = m.b_des if target == "voigt" else 0
    ff = bic.feedforward_time_domain(target)
    f_s = m.k * (X_m - X_l)
    f_ref = -(m.k_des + b_des * d) * e
    C = m.Lambda_P + m.Lambda_D * d
    u_ff = sum((c * d**i for i, c in enumerate(ff.values())), sp.Integer(0)) * e
    return c_ref * f_ref + c_s * f_s + C * (f_ref - f_s) - a_f * u_ff


@cache
def bic_feedforward(target: bic.Target = "spring", filtered: bool = False) -> sp.Expr:
    """:math:`R(s)` of BIC / BIC-AF on the error (:func:`bic_law_on_error`): solved,
    :math:`M_m s^2 + B_m s` for every switch setting, target and filter. The spring force
    is unchanged when motor and load both move by :math:`x_{lr}`, so the law on :math:`e`
    leaves only the motor's own :math:`M_m\\ddot x_{lr} + B_m\\dot x_{lr}` to supply."""
    return solve_feedforward(bic_law_on_error(target, filtered), *split("bic-spring"),
                             degree=3)


def bic_reference_polynomial(target: bic.Target = "spring") -> sp.Expr:
    """Everything the (ideal) BIC / BIC-AF law applies to :math:`X_{lr}`: the terms on the
    error and :math:`R(s)`, a polynomial in s (its degree: the derivatives needed)."""
    law = bic_law_on_error(target) + bic_feedforward(target) * X_lr
    return sp.expand(sp.diff(law, X_lr))


def bic_reference_gain_expressions() -> tuple[list[sp.Symbol], sp.Matrix]:
    """Gains :math:`K_r` on :data:`BIC_REFERENCE_SIGNALS` (u += K_r ρ) of the run-time law
    :func:`sea_codegen.derive.bic.run_time_law`: the reference enters as
    :math:`e = x_l - x_{lr}` through the load encoder's filters, and :math:`R(s)`
    (:func:`bic_feedforward`, filtered) on the exact :math:`\\dot x_{lr}, \\ddot x_{lr}`.
    Arguments: :data:`sea_codegen.derive.bic.BIC_TUNING`."""
    args, gains = _bic_reference_gain_expressions()
    return list(args), sp.Matrix(gains)


@cache
def _bic_reference_gain_expressions() -> tuple[tuple[sp.Symbol, ...], sp.ImmutableMatrix]:
    rho = sp.symbols("rho0:6", real=True)
    args, _, u = bic.run_time_law(sp.Matrix(rho[:4]))
    motor = coefficients(bic_feedforward("voigt", filtered=True), 3)
    u = u + motor[0] * rho[0] + motor[1] * rho[4] + motor[2] * rho[5]
    return tuple(args), sp.ImmutableMatrix([[sp.expand(sp.diff(u, r_)) for r_ in rho]])


# ======================================================================================
# What is left when derivatives are dropped or estimated
# ======================================================================================


@cache
def truncation_error(R: sp.Expr, keep: int) -> sp.Expr:
    """Relative error of the rendered reference term, :math:`\\varepsilon(s) =
    (R - \\tilde R)/R`, when only :math:`x_{lr}` and its first ``keep - 1`` derivatives
    are fed (:math:`\\tilde R` = the first ``keep`` terms of R).

    The reference reaches :math:`F_{ext}` through :math:`T(s)R(s)` (the law's feedback
    fixes T), so :math:`-F = I_o sX_l + Zs(X_l - (1 - \\varepsilon)X_{lr})`: the virtual
    spring's end sits at :math:`(1 - \\varepsilon(s))x_{lr}` instead of :math:`x_{lr}`.
    """
    poly = sp.Poly(R, m.s)
    kept = sum((poly.coeff_monomial(m.s**i) * m.s**i for i in range(keep)), sp.Integer(0))
    return sp.factor(sp.cancel((R - kept) / R))


@cache
def filter_error(R: sp.Expr) -> sp.Expr:
    """:math:`\\varepsilon(s)` when every derivative of :math:`x_{lr}` is estimated by the
    filtered derivative :math:`(s/(\\tau s + 1))^n` (the BIC encoders' filters) instead of
    being given: :math:`(R(s) - R(s/(\\tau s + 1)))/R(s)`."""
    return sp.factor(sp.cancel((R - R.subs(m.s, m.s / (tau * m.s + 1))) / R))
