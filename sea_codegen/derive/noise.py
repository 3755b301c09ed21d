"""Noise sensitivity: transfer functions from each sensor noise to u and to ẋ_l.

* SEFF through the Kalman filter (continuous-time, gain :math:`L` symbolic): motor-encoder
  noise :math:`v_m` and accelerometer noise :math:`v_\\Delta` (:math:`y = [x_m + v_m,
  \\ddot x_l + v_\\Delta]`).
* BIC and BIC-AF through the differentiating filters: motor-encoder noise :math:`v_m` and
  load-encoder noise :math:`v_l`; every derivative of a measured position is the filtered
  derivative :math:`s/(\\tau s + 1)` (first order per derivative, :math:`\\tau = 1/(2\\pi f_c)`).

All transfer functions are with :math:`f_{ext} = 0` (noise only) and no gravity.

The same thing as :mod:`sea_codegen.analysis.noise` one level down: the transfer
functions derived here are predicted and measured there in the sampled loop.
"""

from __future__ import annotations

from functools import cache
from typing import Literal

import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive import bic, kfseff, seff
from sea_codegen.derive.laplace import U, X_l, X_m, plant_equations, transfer_to_load_velocity
from sea_codegen.derive.rational import (
    adjugate_ratios,
    cancel_product,
    cancel_sum,
    transfer_2x2,
)

tau = sp.Symbol("tau", positive=True)
"""Time constant of the derivative filters [s]."""
V_m, V_l, V_a = sp.symbols("V_m V_l V_Delta")
"""Laplace transforms of motor-encoder, load-encoder [m s] and accelerometer [m/s] noise."""


@cache
def _plant_from_input() -> tuple[sp.Expr, sp.Expr]:
    """Open-loop transfer functions X_m/U and X_l/U of (1) (f_ext = 0)."""
    eqs = [e.subs(sp.Symbol("F_ext"), 0) for e in plant_equations()]
    tf = transfer_2x2(eqs, [X_m, X_l], [U])
    return tf[X_m, U], tf[X_l, U]


def _closed_loop(control: sp.Expr, noises: list[sp.Symbol]) -> dict[str, sp.Matrix]:
    """Close the loop U = control(X_m, X_l, noises) around the plant.

    ``control`` is linear in X_m, X_l and the noises:
    :math:`U = H_m X_m + H_l X_l + \\sum_i H_i V_i`, hence
    :math:`U = \\sum_i H_i V_i / (1 - H_m G_m - H_l G_l)`.
    """
    G_m, G_l = _plant_from_input()
    H_m, H_l = sp.diff(control, X_m), sp.diff(control, X_l)
    loop = cancel_sum([sp.Integer(1), -H_m * G_m, -H_l * G_l])
    to_u = sp.Matrix([[cancel_product([sp.diff(control, v)], [loop]) for v in noises]])
    to_v = sp.Matrix([[cancel_product([m.s, G_l, h]) for h in to_u]])
    return {"u": to_u, "xdot_l": to_v}


def filtered_derivative(order: int) -> sp.Expr:
    """:math:`(s/(\\tau s + 1))^n`, the n-th filtered derivative."""
    return (m.s / (tau * m.s + 1)) ** order


def bic_noise(
    controller: Literal["BIC", "BIC-AF"] = "BIC", target: bic.Target = "spring"
) -> dict[str, sp.Matrix]:
    """Noise → (u, ẋ_l) for BIC / BIC-AF with filtered derivatives.

    The law is the one of :mod:`sea_codegen.derive.bic` with measured positions
    :math:`\\tilde X = X + V` and each :math:`s^n` acting on a measurement replaced by the
    filtered derivative. Returns ``{"u": [U/V_m, U/V_l], "xdot_l": [sX_l/V_m, sX_l/V_l]}``.
    """
    Xm_meas = X_m + V_m
    Xl_meas = X_l + V_l
    C = bic.force_pd(tau=tau)
    f_s = m.k * (Xm_meas - Xl_meas)
    kd_term = m.k_des * Xl_meas
    if target == "voigt":
        kd_term += m.b_des * filtered_derivative(1) * Xl_meas
    law = C * (-kd_term - f_s)
    if controller == "BIC-AF":
        ff = bic.feedforward_time_domain(target)
        derivs = ("x_l", "xdot_l", "xddot_l", "xdddot_l")
        law -= sum(
            (ff[name] * filtered_derivative(i) * Xl_meas for i, name in enumerate(derivs)),
            sp.Integer(0),
        )
    return _closed_loop(law, [V_m, V_l])


def seff_noise() -> dict[str, sp.Matrix]:
    """Noise → (u, ẋ_l) for KF-SEFF with a symbolic Kalman gain (continuous time).

    By separation, :math:`E(s) = -(sI - A_e + L C_e)^{-1} L\\,V(s)` and
    :math:`u = -K_e x_e + K_e e`, so

    .. math::

        \\frac{U}{V} = S(s) K_e (sI - A_e + L C_e)^{-1}(-L), \\quad
        \\frac{\\dot X_l}{V} = G_d(s) K_e (sI - A_e + L C_e)^{-1}(-L)

    with :math:`S(s)` the input sensitivity and :math:`G_d(s)` the input-disturbance to
    load-velocity transfer function of the full-state loop (16).
    Returns ``{"u": [U/V_m, U/V_Delta], "xdot_l": [...]}``.
    """
    K = seff.derive_spring().gains
    ed = kfseff.error_dynamics(K)
    M = m.s * sp.eye(5) - ed.A_err
    d = sp.Symbol("d")
    law = seff._law(K) + d
    g_d = transfer_to_load_velocity(law, d)
    sens = _input_sensitivity(K)
    to_u, to_v = adjugate_ratios(M, sp.Matrix(K), -ed.L, [sens, g_d])
    return {"u": to_u, "xdot_l": to_v}


def _input_sensitivity(K: sp.Matrix) -> sp.Expr:
    """u/d for u = -K x + d with the full-state law (f_ext = 0)."""
    d = sp.Symbol("d")
    return _closed_loop(seff._law(K) + d, [d])["u"][0]
