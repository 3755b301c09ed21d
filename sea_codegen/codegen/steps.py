"""The 1 kHz Kalman-filter + SEFF step, defined in SymPy and converted to CasADi functions.

The step uses the *current-estimate* form of the steady-state Kalman filter (see
:class:`sea_codegen.estimator.KalmanGain`): the control of tick k uses the measurement of
tick k, one sample less delay than the predictor form. Per tick:

1. ``update``: :math:`\\hat x_k = \\hat x_k^- + M(y_k - C\\hat x_k^-)`,
   :math:`u_k = -K\\hat x_k`;
2. the caller (the C wrapper) limits :math:`u_k` to :math:`\\pm u_{max}` and applies it;
3. ``predict``: :math:`\\hat x_{k+1}^- = A_d\\hat x_k + B_d u_k^{applied}`, so the estimator is
   fed the force actually applied.

``gains`` evaluates the SEFF gain formulas derived in :mod:`sea_codegen.derive.seff`
(model parameters baked in) so that :math:`k_{des}, P, D` (and :math:`b_{des}`) can change
at run time. Model parameters, :math:`A_d, B_d, C, M` are baked in as constants.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np
import sympy as sp

from sea_codegen import estimator as est
from sea_codegen import model as m
from sea_codegen.codegen.sx import matrix_to_sx, sx_symbols
from sea_codegen.derive import seff
from sea_codegen.params import SeaParams

Law = Literal["seff-spring", "seff-voigt"]


@dataclass(frozen=True)
class StepDesign:
    """Everything baked into one generated step.

    Attributes
    ----------
    name : str
        C prefix, e.g. ``"seff_spring"``.
    law : str
        ``"seff-spring"`` or ``"seff-voigt"``.
    params : SeaParams
        Actuator parameters.
    Ts : float
        Sample time [s].
    noise : NoiseSpec
        Noise specification of the Kalman filter.
    state : tuple of str
        Names of the estimator state (also the order of K).
    outputs : tuple of str
        Names of y: ``("x_m_enc", "a_l")`` [m, m/s²].
    A_d, B_d, C, M : numpy.ndarray
        ZOH model, output matrix and current-estimate Kalman gain.
    """

    name: str
    law: str
    params: SeaParams
    Ts: float
    noise: est.NoiseSpec
    state: tuple[str, ...]
    outputs: tuple[str, ...]
    A_d: np.ndarray
    B_d: np.ndarray
    C: np.ndarray
    M: np.ndarray

    @property
    def n(self) -> int:
        """Number of estimator states (= number of gains)."""
        return len(self.state)

    @property
    def gain_args(self) -> tuple[str, ...]:
        """Run-time arguments of the gain function, in order."""
        return ("k_des", "P", "D", "b_des") if self.law == "seff-voigt" else ("k_des", "P", "D")


def design_step(
    params: SeaParams,
    law: Law = "seff-spring",
    Ts: float = 1e-3,
    noise: est.NoiseSpec | None = None,
) -> StepDesign:
    """Discretise the Kalman-filter model and compute the gain for one step.

    The load accelerometer is used alone without gravity (:math:`y = [x_m^{enc}, a_l]`, the
    setting of Sec. 4 and 6); the force model is of order 0 for the spring law and of order
    1 (:math:`f_{ext}, \\dot f_{ext}` estimated) for the Voigt law.
    """
    noise = est.NoiseSpec() if noise is None else noise
    order: Literal[0, 1] = 1 if law == "seff-voigt" else 0
    nm = est.numeric_model(params, order, "load", "none")
    dm = est.discretize(nm, Ts, noise)
    kg = est.steady_state_kalman(dm)
    name = "seff_voigt" if law == "seff-voigt" else "seff_spring"
    return StepDesign(
        name=name, law=law, params=params, Ts=Ts, noise=noise, state=nm.state,
        outputs=("x_m_enc", "a_l"), A_d=dm.A, B_d=dm.B[:, :1], C=dm.C, M=kg.M,
    )


def _const(a: np.ndarray) -> sp.Matrix:
    """NumPy array → SymPy matrix of exact binary floats (53-bit sp.Float)."""
    return sp.Matrix(a.shape[0], a.shape[1], [sp.Float(float(v), 17) for v in a.ravel()])


def step_expressions(design: StepDesign) -> dict[str, sp.Matrix]:
    """The step as SymPy expressions of the inputs (symbols ``xp*``, ``y*``, ``K*``, ``u``)."""
    n = design.n
    x_pred = sp.Matrix(sp.symbols(f"xp0:{n}", real=True))
    y = sp.Matrix(sp.symbols("y0:2", real=True))
    K = sp.Matrix([sp.symbols(f"K0:{n}", real=True)])
    u_app = sp.Symbol("u_applied", real=True)
    x_post = x_pred + _const(design.M) * (y - _const(design.C) * x_pred)
    u = -(K * x_post)
    x_next = _const(design.A_d) * sp.Matrix(sp.symbols(f"xh0:{n}", real=True)) + _const(
        design.B_d
    ) * sp.Matrix([u_app])
    return {"x_pred": x_pred, "y": y, "K": K, "x_post": x_post, "u": u,
            "u_applied": sp.Matrix([u_app]), "x_hat": sp.Matrix(sp.symbols(f"xh0:{n}",
                                                                             real=True)),
            "x_next": x_next}


def gain_expressions(design: StepDesign) -> tuple[list[sp.Symbol], sp.Matrix]:
    """The derived gain formulas with the model parameters substituted."""
    der = seff.derive_voigt() if design.law == "seff-voigt" else seff.derive_spring()
    subs = m.param_subs(design.params.as_dict())
    args = [m.k_des, m.P, m.D] + ([m.b_des] if design.law == "seff-voigt" else [])
    gains = sp.Matrix(der.gains).subs({k: sp.Float(v, 17) for k, v in subs.items()})
    return args, gains


def build_functions(design: StepDesign, prefix: str | None = None) -> list[ca.Function]:
    """CasADi functions ``<prefix>_update``, ``<prefix>_predict`` and ``<prefix>_gains_eval``.

    ``prefix`` defaults to ``design.name``.
    """
    prefix = design.name if prefix is None else prefix
    e = step_expressions(design)
    syms = [*e["x_pred"], *e["y"], *e["K"], *e["x_hat"], *e["u_applied"]]
    sx = sx_symbols(syms)

    def vec(mat: sp.Matrix) -> ca.SX:
        return ca.vertcat(*[sx[s] for s in mat])

    update = ca.Function(
        f"{prefix}_update",
        [vec(e["x_pred"]), vec(e["y"]), vec(e["K"].T)],
        [matrix_to_sx(e["x_post"], sx), matrix_to_sx(e["u"], sx)],
        ["x_pred", "y", "K"], ["x_post", "u"],
    )
    predict = ca.Function(
        f"{prefix}_predict",
        [vec(e["x_hat"]), vec(e["u_applied"])],
        [matrix_to_sx(e["x_next"], sx)],
        ["x_post", "u_applied"], ["x_pred"],
    )
    args, gains = gain_expressions(design)
    gsx = sx_symbols(args)
    gain_fn = ca.Function(
        f"{prefix}_gains_eval",
        [ca.vertcat(*[gsx[a] for a in args])],
        [matrix_to_sx(gains.T, gsx)],
        ["tuning"], ["K"],
    )
    return [update, predict, gain_fn]
