"""BIC (Sec. 3.1) and BIC-AF (Sec. 3.2): control laws stated, rendered impedances derived.

Laws (Laplace domain, reference :math:`X_{lr} = 0`):

* BIC: :math:`U = C(s)\\,(F_{ref} - F_s)`, :math:`F_s = k(X_m - X_l)`,
  :math:`F_{ref} = -I_d(s)\\,s X_l`, with :math:`C(s) = \\Lambda_P + \\Lambda_D s`.
  ``feedforward=True`` gives the common variant :math:`U = F_s + C(s)(F_{ref} - F_s)`.
* BIC-AF: the BIC law minus the acceleration feedforward :math:`u_{ff} = U_{ff}(s)\\,s^2 X_l`.

:math:`I_d(s)` is the desired impedance: :math:`k_{des}/s` (spring) or
:math:`k_{des}/s + b_{des}` (Voigt).
"""

from __future__ import annotations

from functools import cache
from typing import Literal

import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive.laplace import X_l, X_m, load_port_impedance

Target = Literal["spring", "voigt"]


def desired_impedance(target: Target = "spring") -> sp.Expr:
    """:math:`I_k(s) = k_{des}/s` or :math:`I_V(s) = k_{des}/s + b_{des}` [N s/m]."""
    if target == "spring":
        return m.k_des / m.s
    return m.k_des / m.s + m.b_des


def force_pd(
    lam_p: sp.Expr = m.Lambda_P, lam_d: sp.Expr = m.Lambda_D, tau: sp.Expr | float = 0
) -> sp.Expr:
    """Force PD controller :math:`C(s) = \\Lambda_P + \\Lambda_D s/(\\tau s + 1)`.

    ``tau = 0`` is the ideal PD of Sec. 3 (filter ignored).
    """
    return lam_p + lam_d * m.s / (tau * m.s + 1)


def motor_dynamics_inverse(with_damping: bool = True) -> sp.Expr:
    """:math:`G_m^{-1}(s) = M_m s + B_m` (or :math:`M_m s` without B_m, Remark 2)."""
    return m.M_m * m.s + (m.B_m if with_damping else 0)


def bic_control(
    target: Target = "spring", C: sp.Expr | None = None, feedforward: bool = False
) -> sp.Expr:
    """BIC motor force U(s) (Laplace), linear in X_m, X_l."""
    C = force_pd() if C is None else C
    f_s = m.k * (X_m - X_l)
    f_ref = -desired_impedance(target) * m.s * X_l
    return (f_s if feedforward else 0) + C * (f_ref - f_s)


def feedforward_tf(target: Target = "spring", with_damping: bool = True) -> sp.Expr:
    """:math:`U_{ff}(s)` of (11), the factor multiplying :math:`\\ddot X_l(s)`.

    .. math:: U_{ff}(s) = \\frac{G_m^{-1}(s)}{s}\\left(\\frac{s I(s)}{k} - 1\\right)
              + \\frac{I(s)}{s}
    """
    Gm_inv = motor_dynamics_inverse(with_damping)
    I_d = desired_impedance(target)
    return Gm_inv / m.s * (m.s * I_d / m.k - 1) + I_d / m.s


def bic_af_control(
    target: Target = "spring", C: sp.Expr | None = None, with_damping: bool = True
) -> sp.Expr:
    """BIC-AF motor force: BIC law minus :math:`u_{ff} = U_{ff}(s) s^2 X_l`."""
    return bic_control(target, C) - feedforward_tf(target, with_damping) * m.s**2 * X_l


def rendered_impedance_bic(target: Target = "spring", feedforward: bool = False) -> sp.Expr:
    """Load-port impedance of BIC, derived (compare (9))."""
    return load_port_impedance(bic_control(target, feedforward=feedforward))


def rendered_impedance_bic_af(target: Target = "spring", with_damping: bool = True) -> sp.Expr:
    """Load-port impedance of BIC-AF, derived (compare (10)–(11), Remark 2)."""
    return load_port_impedance(bic_af_control(target, with_damping=with_damping))


def feedforward_time_domain(target: Target = "spring") -> dict[str, sp.Expr]:
    """Inverse Laplace transform of :math:`u_{ff}(s) = U_{ff}(s) s^2 X_l(s)` ((12), (13)).

    Returns
    -------
    dict
        Coefficient of each derivative of :math:`x_l`: keys ``x_l``, ``xdot_l``,
        ``xddot_l``, ``xdddot_l`` (jerk) [N/m, N s/m, N s²/m, N s³/m]; a fresh dict of
        the one (cached) derivation per target.
    """
    return dict(_feedforward_time_domain(target))


@cache
def _feedforward_time_domain(target: Target) -> tuple[tuple[str, sp.Expr], ...]:
    poly = sp.Poly(sp.cancel(feedforward_tf(target) * m.s**2), m.s)
    names = ("x_l", "xdot_l", "xddot_l", "xdddot_l")
    return tuple((name, sp.factor(poly.coeff_monomial(m.s**i)))
                 for i, name in enumerate(names))


def stiffness_at_dc(impedance: sp.Expr) -> sp.Expr:
    """Rendered static stiffness :math:`\\lim_{s\\to 0} s I(s)` [N/m]."""
    return sp.factor(sp.limit(sp.cancel(m.s * impedance), m.s, 0))


def remark2_spring_port() -> tuple[sp.Expr, sp.Expr]:
    """Remark 2: BIC-AF designed without B_m (spring target), plant with B_m.

    Returns
    -------
    (spring-port impedance, real part of it at s = jω)
        The spring-port impedance is :math:`I(s) - G_l^{-1}(s)`.
    """
    I_res = rendered_impedance_bic_af("spring", with_damping=False)
    spring_port = sp.cancel(I_res - (m.M_l * m.s + m.B_l))
    real = sp.cancel(sp.re(sp.expand_complex(spring_port.subs(m.s, sp.I * m.omega))))
    return spring_port, sp.factor(real)


def bic_af_state_feedback(lam_p: sp.Expr, lam_d: sp.Expr) -> sp.Matrix:
    """BIC-AF (spring, ideal derivatives) written as :math:`u = -K x_e`.

    The load acceleration is replaced by (1),
    :math:`\\ddot x_l = (k(x_m - x_l) - B_l \\dot x_l - f_{ext})/M_l`, so the law becomes a
    feedback of :math:`x_e = [\\dot x_m, x_m, \\dot x_l, x_l, f_{ext}]`.
    """
    xddot_l = (m.k * (m.xm - m.xl) - m.B_l * m.xl_d - m.f_ext) / m.M_l
    f_s = m.k * (m.xm - m.xl)
    f_s_dot = m.k * (m.xm_d - m.xl_d)
    f_ref = -m.k_des * m.xl
    f_ref_dot = -m.k_des * m.xl_d
    ff = feedforward_time_domain("spring")
    u_ff = ff["x_l"] * m.xl + ff["xdot_l"] * m.xl_d + ff["xddot_l"] * xddot_l
    u = lam_p * (f_ref - f_s) + lam_d * (f_ref_dot - f_s_dot) - u_ff
    x_e = [m.xm_d, m.xm, m.xl_d, m.xl, m.f_ext]
    return sp.Matrix([[sp.factor(-sp.diff(u, v)) for v in x_e]])


# ======================================================================================
# The run-time law of the generated BIC / BIC-AF step
# ======================================================================================

BIC_SIGNALS: tuple[str, ...] = (
    "x_m", "x_l", "xdot_m_f", "xdot_l_f", "xddot_l_f", "xdddot_l_f"
)
"""Signals the BIC / BIC-AF law combines: the encoder positions [m] and the filtered
derivatives :math:`(s/(\\tau s + 1))^n x` [m/s^n]."""

BIC_TUNING: tuple[str, ...] = (
    "Lambda_P", "Lambda_D", "k_des", "b_des", "ff_ref", "ff_s", "af"
)
"""Run-time tuning of the BIC step: Λ_P [1], Λ_D [s], k_des [N/m], b_des [N s/m] (0 for the
spring), then three switches (0 or 1):

* ff_ref: feed the force reference forward, :math:`f_m = f_{ref} + C(f_{ref} - f_s)`: the
  static stiffness is then :math:`k_{des}` (the law behind Table 2, where BIC and BIC-AF at
  :math:`k_{des} = k` coincide);
* ff_s: feed the spring force forward, :math:`f_m = f_s + C(f_{ref} - f_s)`;
* af: BIC-AF, subtract the feedforward :math:`u_{ff}` of (12)/(13) (which already holds
  :math:`k_{des}x_l`, so use it with ff_ref = 0).

All three 0 is the law of (9), whose static stiffness is :math:`\\Lambda_P k_{des}/(1 +
\\Lambda_P)`."""



def run_time_law(reference: sp.Matrix | None = None
                 ) -> tuple[list[sp.Symbol], list[sp.Symbol], sp.Expr]:
    """The motor force of the run-time law on :data:`BIC_SIGNALS` (symbols ``sig0..5``).

    :math:`u = c_{ref} f_{ref} + c_s f_s + \\Lambda_P(f_{ref} - f_s) + \\Lambda_D D(f_{ref} - f_s)
    - a_f u_{ff}`, :math:`f_{ref} = -k_{des}e - b_{des}De`, :math:`f_s = k(x_m - x_l)`,
    :math:`u_{ff}` the Voigt feedforward of :func:`sea_codegen.derive.feedforward_time_domain`
    (it reduces to (12) at :math:`b_{des} = 0`) on :math:`e`; every D a filtered derivative.
    :math:`e = x_l` (and its filtered derivatives), less ``reference`` =
    :math:`[x_{lr}, Dx_{lr}, D^2x_{lr}, D^3x_{lr}]` where given
    (:mod:`sea_codegen.derive.tracking`).

    Returns
    -------
    (tuning symbols, signal symbols, u)
        The tuning in :data:`BIC_TUNING` order.
    """
    sig = list(sp.symbols("sig0:6", real=True))
    xm_, xl_, dxm, dxl, d2xl, d3xl = sig
    r = [0, 0, 0, 0] if reference is None else list(reference)
    el, del_, d2el, d3el = xl_ - r[0], dxl - r[1], d2xl - r[2], d3xl - r[3]
    lp, ld, kd, bd, fr, ff, af = sp.symbols(" ".join(BIC_TUNING), real=True)
    ffw = feedforward_time_domain("voigt")
    # the derivation uses positive symbols; here the run-time inputs are plain reals
    ffw = {k_: v.subs({m.k_des: kd, m.b_des: bd}) for k_, v in ffw.items()}
    f_s, df_s = m.k * (xm_ - xl_), m.k * (dxm - dxl)
    f_ref, df_ref = -kd * el - bd * del_, -kd * del_ - bd * d2el
    u_ff = ffw["x_l"] * el + ffw["xdot_l"] * del_ + ffw["xddot_l"] * d2el + ffw["xdddot_l"] * d3el
    u = fr * f_ref + ff * f_s + lp * (f_ref - f_s) + ld * (df_ref - df_s) - af * u_ff
    return [lp, ld, kd, bd, fr, ff, af], sig, u


def bic_gain_expressions() -> tuple[list[sp.Symbol], sp.Matrix]:
    """Gains :math:`K_b` on :data:`BIC_SIGNALS` (u = -K_b σ) from the SymPy law
    :func:`run_time_law`."""
    args, gains = _bic_gain_expressions()
    return list(args), sp.Matrix(gains)


@cache
def _bic_gain_expressions() -> tuple[tuple[sp.Symbol, ...], sp.ImmutableMatrix]:
    args, sig, u = run_time_law()
    return tuple(args), sp.ImmutableMatrix([[sp.expand(-sp.diff(u, x)) for x in sig]])
