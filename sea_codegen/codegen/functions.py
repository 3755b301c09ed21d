"""The 1 kHz Kalman-filter + SEFF step, defined in SymPy and converted to CasADi functions.

The step uses the *current-estimate* form of the steady-state Kalman filter (see
:class:`sea_codegen.numeric.estimator.KalmanGain`): the control of tick k uses the measurement of
tick k, one sample less delay than the predictor form. Per tick:

1. measurement update :math:`\\hat x_k = \\hat x_k^- + M(y_k - C\\hat x_k^-)`;
2. control :math:`u_k = -K\\hat x_k`, limited to :math:`\\pm u_{max}`;
3. time update :math:`\\hat x_{k+1}^- = A_d\\hat x_k + B_d u_k^{applied}`, so the estimator is
   fed the force actually applied.

All three are one CasADi function ``<name>_tick`` (one call per interrupt, the estimate
stays in registers).

``gains`` evaluates the SEFF gain formulas derived in :mod:`sea_codegen.derive.seff`
(model parameters baked in) so that :math:`k_{des}, P, D` (and :math:`b_{des}`) can change
at run time. Model parameters, :math:`A_d, B_d, C, M` are baked in as constants.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import sympy as sp

from sea_codegen import model as m
from sea_codegen.codegen.sx import matrix_to_sx, sx_symbols
from sea_codegen.derive import seff
from sea_codegen.derive.bic import bic_gain_expressions
from sea_codegen.numeric.steps import BicDesign, StepDesign


def _const(a: np.ndarray) -> sp.Matrix:
    """NumPy array → SymPy matrix of exact binary floats (53-bit sp.Float)."""
    return sp.Matrix(a.shape[0], a.shape[1], [sp.Float(float(v), 17) for v in a.ravel()])


def step_expressions(design: StepDesign) -> dict[str, sp.Matrix]:
    """The step as SymPy expressions, in stages.

    Inputs: ``x_pred`` (symbols ``xp*``), ``y`` (``y0, y1``), ``K`` (``K*``), ``u_max``.
    Each stage is written in the symbols of the previous one (``r*`` innovation, ``xh*``
    estimate, ``u``), so that SymPy does not distribute the constant matrices over the
    sums (which would turn :math:`A_d(x + M(y - Cx))` into a dense product of about 1.5
    times the multiplications); :func:`build_functions` chains the stages in CasADi.
    """
    n = design.n
    x_pred = sp.Matrix(sp.symbols(f"xp0:{n}", real=True))
    y = sp.Matrix(sp.symbols("y0:2", real=True))
    K = sp.Matrix([sp.symbols(f"K0:{n}", real=True)])
    u_max = sp.Symbol("u_max", positive=True)
    r = sp.Matrix(sp.symbols("r0:2", real=True))
    x_hat = sp.Matrix(sp.symbols(f"xh0:{n}", real=True))
    u = sp.Symbol("u", real=True)
    return {
        "x_pred": x_pred, "y": y, "K": K, "u_max": sp.Matrix([u_max]),
        # stage 1: innovation r = y - C x_pred
        "r_sym": r, "r": y - _const(design.C) * x_pred,
        # stage 2: measurement update (current estimate)
        "x_hat_sym": x_hat, "x_post": x_pred + _const(design.M) * r,
        # stage 3: control, and its limited value (the raw one is an output too: the limit
        # would turn a NaN or an infinity into +-u_max, so the wrapper tests the raw one)
        "u_raw_sym": sp.Matrix([sp.Symbol("u_raw", real=True)]),
        "u_raw": -(K * x_hat),
        "u_sym": sp.Matrix([u]),
        "u": sp.Matrix([sp.Max(-u_max, sp.Min(sp.Symbol("u_raw", real=True), u_max),
                               evaluate=False)]),
        # stage 4: time update with the applied force
        "x_next": _const(design.A_d) * x_hat + _const(design.B_d) * sp.Matrix([u]),
    }


def gain_expressions(design: StepDesign) -> tuple[list[sp.Symbol], sp.Matrix]:
    """The derived gain formulas with the model parameters substituted."""
    der = seff.derive_voigt() if design.law == "seff-voigt" else seff.derive_spring()
    subs = m.param_subs(design.params.as_dict())
    args = [m.k_des, m.P, m.D] + ([m.b_des] if design.law == "seff-voigt" else [])
    gains = sp.Matrix(der.gains).subs({k: sp.Float(v, 17) for k, v in subs.items()})
    return args, gains


def build_functions(design: StepDesign, prefix: str | None = None) -> list[ca.Function]:
    """CasADi functions ``<prefix>_tick`` and ``<prefix>_gains_eval``.

    ``prefix`` defaults to ``design.name``.
    """
    prefix = design.name if prefix is None else prefix
    e = step_expressions(design)
    syms = [*e["x_pred"], *e["y"], *e["K"], *e["u_max"]]
    sx: dict[sp.Symbol, ca.SX] = sx_symbols(syms)

    def vec(mat: sp.Matrix) -> ca.SX:
        return ca.vertcat(*[sx[s] for s in mat])

    # chain the stages: each intermediate symbol stands for the SX of its stage
    for stage, sym in (("r", "r_sym"), ("x_post", "x_hat_sym"), ("u_raw", "u_raw_sym"),
                       ("u", "u_sym")):
        value = matrix_to_sx(e[stage], sx)
        for i, s in enumerate(e[sym]):
            sx[s] = value[i]
    tick = ca.Function(
        f"{prefix}_tick",
        [vec(e["x_pred"]), vec(e["y"]), vec(e["K"].T), vec(e["u_max"])],
        [vec(e["x_hat_sym"]), vec(e["u_raw_sym"]), vec(e["u_sym"]),
         matrix_to_sx(e["x_next"], sx)],
        ["x_pred", "y", "K", "u_max"], ["x_post", "u_raw", "u", "x_pred_next"],
    )
    args, gains = gain_expressions(design)
    gsx = sx_symbols(args)
    gain_fn = ca.Function(
        f"{prefix}_gains_eval",
        [ca.vertcat(*[gsx[a] for a in args])],
        [matrix_to_sx(gains.T, gsx)],
        ["tuning"], ["K"],
    )
    return [tick, gain_fn]


# =======================================================================================
# BIC / BIC-AF
# =======================================================================================


def build_bic_functions(design: BicDesign, prefix: str | None = None) -> list[ca.Function]:
    """CasADi functions ``<prefix>_update`` (z, y, K_b) → (z⁺, u) and
    ``<prefix>_gains_eval`` (tuning) → K_b."""
    prefix = design.name if prefix is None else prefix
    n = design.n
    z = sp.Matrix(sp.symbols(f"z0:{n}", real=True))
    y = sp.Matrix(sp.symbols("y0:2", real=True))
    Kb = sp.Matrix([sp.symbols("Kb0:6", real=True)])
    sigma = _const(design.C_sig) * z + _const(design.D_sig) * y
    u = -(Kb * sigma)
    z_next = _const(design.A_z) * z + _const(design.B_z) * y
    sx = sx_symbols([*z, *y, *Kb])
    update = ca.Function(
        f"{prefix}_update",
        [ca.vertcat(*[sx[s] for s in z]), ca.vertcat(*[sx[s] for s in y]),
         ca.vertcat(*[sx[s] for s in Kb])],
        [matrix_to_sx(z_next, sx), matrix_to_sx(u, sx)],
        ["z", "y", "K"], ["z_next", "u"],
    )
    args, gains = bic_gain_expressions()
    subs = {k_: sp.Float(v, 17) for k_, v in m.param_subs(design.params.as_dict()).items()}
    gsx = sx_symbols(args)
    gain_fn = ca.Function(
        f"{prefix}_gains_eval", [ca.vertcat(*[gsx[a] for a in args])],
        [matrix_to_sx(gains.subs(subs).T, gsx)], ["tuning"], ["K"],
    )
    return [update, gain_fn]
