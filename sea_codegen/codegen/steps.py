"""The 1 kHz Kalman-filter + SEFF step, defined in SymPy and converted to CasADi functions.

The step uses the *current-estimate* form of the steady-state Kalman filter (see
:class:`sea_codegen.estimator.KalmanGain`): the control of tick k uses the measurement of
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
# BIC / BIC-AF: filtered derivatives of the encoders + a run-time-tunable linear law
# =======================================================================================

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


@dataclass(frozen=True)
class BicDesign:
    """The BIC / BIC-AF step: a ZOH-discretised bank of filtered differentiators.

    State z: one filter state for x_m, three chained ones for x_l (derivative orders 1..3).
    Per tick: :math:`\\sigma = C_\\sigma z + D_\\sigma y`, :math:`u = -K_b\\sigma` (limited),
    :math:`z^+ = A_z z + B_z y`, with :math:`y = [x_m^{enc}, x_l^{enc}]` [m].
    """

    name: str
    params: SeaParams
    Ts: float
    cutoff_hz: float
    method: str
    A_z: np.ndarray
    B_z: np.ndarray
    C_sig: np.ndarray
    D_sig: np.ndarray
    z_rest: np.ndarray
    """Filter state at rest for constant encoder readings y: ``z = z_rest @ y`` (n×2)."""

    @property
    def n(self) -> int:
        """Number of filter states."""
        return int(self.A_z.shape[0])


def _differentiator_chain(tau: float, order: int) -> tuple[np.ndarray, ...]:
    """Continuous state space of the chain x → (s/(τs+1))^i x, i = 1..order.

    Each stage :math:`d_i = (d_{i-1} - z_i)/\\tau`, :math:`\\dot z_i = d_i`, with
    :math:`d_0 = x`. Outputs: :math:`[d_1, \\dots, d_{order}]`.
    """
    A = np.zeros((order, order))
    B = np.zeros((order, 1))
    C = np.zeros((order, order))
    D = np.zeros((order, 1))
    # d_i = c_i z + e_i x, built recursively
    c_prev, e_prev = np.zeros(order), 1.0
    for i in range(order):
        c = (c_prev - np.eye(order)[i]) / tau
        e = e_prev / tau
        A[i, :], B[i, 0] = c, e  # z_i' = d_i
        C[i, :], D[i, 0] = c, e
        c_prev, e_prev = c, e
    return A, B, C, D


def design_bic_step(
    params: SeaParams, Ts: float = 1e-3, cutoff_hz: float = 100.0, method: str = "bilinear"
) -> BicDesign:
    """Discretise the filtered differentiators.

    ``method="bilinear"`` (Tustin, the default) differentiates a sampled ramp without
    bias. ``"zoh"`` (the ZOH equivalent, :math:`\frac{1}{\tau}\frac{1 - z^{-1}}{1 -
    e^{-T_s/\tau}z^{-1}}` per stage) treats the samples as a staircase: at 100 Hz and
    1 kHz it overestimates a ramp's slope by 35 % (:math:`(T_s/\tau)/(1 - e^{-T_s/\tau})`)
    and its higher derivatives see the staircase's jumps. Any method of
    :func:`scipy.signal.cont2discrete` is accepted.

    Parameters
    ----------
    params : SeaParams
        Actuator (its k and the BIC-AF feedforward use them at run time via the gains).
    Ts : float
        Sample time [s].
    cutoff_hz : float
        Cut-off of every first-order derivative filter, :math:`1/(2\\pi\\tau)` [Hz]
        (100 Hz in the paper's simulations, 50 Hz in its experiments).
    """
    import scipy.linalg
    import scipy.signal

    tau = 1.0 / (2.0 * np.pi * cutoff_hz)
    Am, Bm, Cm, Dm = _differentiator_chain(tau, 1)
    Al, Bl, Cl, Dl = _differentiator_chain(tau, 3)
    A = scipy.linalg.block_diag(Am, Al)
    B = scipy.linalg.block_diag(Bm, Bl)  # inputs [x_m, x_l]
    n = A.shape[0]
    C = np.zeros((6, n))
    Dc = np.zeros((6, 2))
    Dc[0, 0] = Dc[1, 1] = 1.0
    C[2, :1], Dc[2, 0] = Cm[0], Dm[0, 0]
    C[3:6, 1:], Dc[3:6, 1] = Cl, Dl[:, 0]
    Ad, Bd, Cd, Dd, _ = scipy.signal.cont2discrete((A, B, C, Dc), Ts, method=method)
    z_rest = np.linalg.solve(np.eye(n) - Ad, Bd)
    # Exactly zero in exact arithmetic (stages that differentiate a constant); the solve
    # leaves rounding noise of ~1e-14 there.
    z_rest[np.abs(z_rest) < 1e-9] = 0.0
    z_rest += 0.0  # no negative zeros in the generated constants
    return BicDesign("bic", params, Ts, cutoff_hz, method, Ad, Bd, Cd, Dd, z_rest)


def bic_gain_expressions() -> tuple[list[sp.Symbol], sp.Matrix]:
    """Gains :math:`K_b` on :data:`BIC_SIGNALS` (u = -K_b σ) from the SymPy laws.

    :math:`u = c_{ref} f_{ref} + c_s f_s + \\Lambda_P(f_{ref} - f_s) + \\Lambda_D D(f_{ref} - f_s)
    - a_f u_{ff}`, :math:`f_{ref} = -k_{des}x_l - b_{des}Dx_l`, :math:`f_s = k(x_m - x_l)`,
    :math:`u_{ff}` the Voigt feedforward of :func:`sea_codegen.derive.bic.feedforward_time_domain`
    (it reduces to (12) at :math:`b_{des} = 0`); every D a filtered derivative.
    """
    from sea_codegen.derive import bic

    sig = sp.symbols("sig0:6", real=True)
    xm_, xl_, dxm, dxl, d2xl, d3xl = sig
    lp, ld, kd, bd, fr, ff, af = sp.symbols(" ".join(BIC_TUNING), real=True)
    ffw = bic.feedforward_time_domain("voigt")
    # the derivation uses positive symbols; here the run-time inputs are plain reals
    ffw = {k_: v.subs({m.k_des: kd, m.b_des: bd}) for k_, v in ffw.items()}
    f_s, df_s = m.k * (xm_ - xl_), m.k * (dxm - dxl)
    f_ref, df_ref = -kd * xl_ - bd * dxl, -kd * dxl - bd * d2xl
    u_ff = ffw["x_l"] * xl_ + ffw["xdot_l"] * dxl + ffw["xddot_l"] * d2xl + ffw["xdddot_l"] * d3xl
    u = fr * f_ref + ff * f_s + lp * (f_ref - f_s) + ld * (df_ref - df_s) - af * u_ff
    gains = sp.Matrix([[sp.expand(-sp.diff(u, x)) for x in sig]])
    return [lp, ld, kd, bd, fr, ff, af], gains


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
