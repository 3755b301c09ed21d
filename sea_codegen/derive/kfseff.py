"""KF-SEFF (Sec. 4): SEFF on the Kalman-filter estimate, error dynamics (19)–(20).

The Kalman gain is kept symbolic, :math:`L = [L_1; L_2]` split by rows: :math:`L_1` (4×2)
corrects the plant state, :math:`L_2` (1×2) the force estimate. The model is (8) without
gravity (as Sec. 4 assumes), estimation error :math:`e = x_e - \\hat x_e`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive import laplace, seff


def kalman_gain_symbols(n_states: int = 5, n_outputs: int = 2) -> sp.Matrix:
    """Symbolic Kalman gain :math:`L` (n_states × n_outputs), entries ``L_ij``."""
    return sp.Matrix(
        n_states,
        n_outputs,
        lambda i, j: sp.Symbol(f"L_{i + 1}{j + 1}", real=True),
    )


@dataclass(frozen=True)
class ErrorDynamics:
    """Closed loop of SEFF with the estimator, in the coordinates (x_e, e).

    Attributes
    ----------
    A_err : sympy.Matrix
        :math:`\\dot e = A_{err} e` (5×5), compare (19).
    A_true, B_err : sympy.Matrix
        :math:`\\dot x_e = A_{true} x_e + B_{err} e` (5×5 each), compare (20).
    L : sympy.Matrix
        The symbolic Kalman gain.
    """

    A_err: sp.Matrix
    A_true: sp.Matrix
    B_err: sp.Matrix
    L: sp.Matrix


def error_dynamics(gains: sp.Matrix | None = None) -> ErrorDynamics:
    """Derive (19) and the rearranged (20) by substituting :math:`\\hat x_e = x_e - e`.

    Observer: :math:`\\dot{\\hat x}_e = A_e \\hat x_e + B_e u + L(y - C_e \\hat x_e)`,
    truth: :math:`\\dot x_e = A_e x_e + B_e u` (with :math:`\\dot f_{ext} = 0`),
    :math:`y = C_e x_e`, :math:`u = -K_e \\hat x_e`.
    """
    K = seff.derive_spring().gains if gains is None else gains
    aug = m.augmented_model(0, "delta", "none")
    L = kalman_gain_symbols()
    x_e = sp.Matrix(sp.symbols("xe1:6", real=True))
    e = sp.Matrix(sp.symbols("e1:6", real=True))
    x_hat = x_e - e
    u = (-K * x_hat)[0, 0]
    y = aug.C_e * x_e
    x_dot = aug.A_e * x_e + aug.B_e * sp.Matrix([u])
    x_hat_dot = aug.A_e * x_hat + aug.B_e * sp.Matrix([u]) + L * (y - aug.C_e * x_hat)
    e_dot = (x_dot - x_hat_dot).applyfunc(sp.expand)
    return ErrorDynamics(
        A_err=e_dot.jacobian(e),
        A_true=x_dot.applyfunc(sp.expand).jacobian(x_e),
        B_err=x_dot.applyfunc(sp.expand).jacobian(e),
        L=L,
    )


def error_to_load_velocity(gains: sp.Matrix | None = None) -> sp.Matrix:
    """Transfer functions :math:`\\dot X_l(s)/E_i(s)` for each error entry (1×5), Sec. 4.

    With :math:`u = -K_e x_e + K_e e`, each error acts as an input disturbance
    :math:`K_i e_i` of the full-state closed loop (16) (:math:`f_{ext} = 0`).
    """
    K = seff.derive_spring().gains if gains is None else gains
    return sp.Matrix(_error_to_load_velocity(sp.ImmutableMatrix(K)))


@cache
def _error_to_load_velocity(K: sp.ImmutableMatrix) -> sp.ImmutableMatrix:
    """:func:`error_to_load_velocity`, derived once per gain row."""
    d = sp.Symbol("d")
    g_d = laplace.transfer_to_load_velocity(seff._law(K) + d, d)
    return sp.ImmutableMatrix([[sp.factor(K[i] * g_d) for i in range(K.cols)]])
