"""What one generated step bakes in, computed numerically: the Kalman-filter step of SEFF
(:class:`StepDesign`) and the filtered differentiators of BIC / BIC-AF (:class:`BicDesign`).

The symbolic step (SymPy) and its CasADi functions are built from these in
:mod:`sea_codegen.codegen.functions`; the NumPy reference (:mod:`sea_codegen.reference`) runs
them directly.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from sea_codegen.design import DEFAULT_ENCODER_STEP, NoiseSpec, SafetySpec
from sea_codegen.errors import ParameterError
from sea_codegen.gen import law_formulas
from sea_codegen.laws import SEFF_SPRING, Law, law_named
from sea_codegen.numeric import estimator as est
from sea_codegen.numeric import exact
from sea_codegen.numeric.gate import BicGate, GateTerms, bic_gate, seff_gate
from sea_codegen.params import SeaParams
from sea_codegen.plant import numeric_plant


@dataclass(frozen=True)
class StepDesign:
    """Everything baked into one generated step.

    Attributes
    ----------
    name : str
        C prefix, e.g. ``"seff_spring"``.
    law : Law
        :data:`~sea_codegen.laws.SEFF_SPRING` or :data:`~sea_codegen.laws.SEFF_VOIGT`.
    params : SeaParams
        Actuator parameters.
    Ts : float
        Sample time [s].
    noise : NoiseSpec
        Noise specification of the Kalman filter.
    state : tuple of str
        Names of the estimator state (also the order of K).
    outputs : tuple of str
        Names of y, the design's sensor set's (``noise.sensors``): ``("x_m_enc", "a_l")``
        [m, m/s²] for the paper's.
    A_d, B_d, C, M : numpy.ndarray
        ZOH model, output matrix and current-estimate Kalman gain.
    rest : numpy.ndarray
        (n, n_y) the start-up map ``x0 = rest @ y0`` (:func:`rest_map`): the actuator at
        rest as the first readings show it.
    P, R : numpy.ndarray
        The filter's steady-state prior covariance and the measurement covariance (the
        innovation gate's noise term, :attr:`gate`).
    safety : SafetySpec
        The gate's budgets, the saturation and fault counts.
    delay : float
        The delay [s] from the sample to the force acting that the filter's model and
        the step know (the design's ``[hardware] delay``), 0 <= delay <= Ts; 0: the
        paper's step.
    split : DelayedInput
        The sample's input split by ``delay`` (:func:`~sea_codegen.numeric.estimator.
        split_input`): the delay-aware step predicts the state at the instant its force
        acts, :math:`x_\\tau = A_\\tau\\hat x_k + \\Gamma_\\tau u_{k-1}`, computes the force
        from it and advances with :math:`A_d\\hat x_k + B_{old}u_{k-1} + B_{new}u_k`.
    """

    name: str
    law: Law
    params: SeaParams
    Ts: float
    noise: NoiseSpec
    state: tuple[str, ...]
    outputs: tuple[str, ...]
    A_d: np.ndarray
    B_d: np.ndarray
    C: np.ndarray
    M: np.ndarray
    rest: np.ndarray
    P: np.ndarray = field(repr=False)
    R: np.ndarray = field(repr=False)
    safety: SafetySpec = field(default_factory=SafetySpec)
    delay: float = 0.0
    split: est.DelayedInput | None = field(default=None, repr=False)

    @property
    def delayed(self) -> bool:
        """The step knows a delay (``delay > 0``): it predicts, and keeps ``u_prev`` in
        its model."""
        return self.delay > 0.0

    @property
    def full_tick(self) -> bool:
        """The delay is a whole tick (``delay == Ts``): the force computed in tick k acts
        from tick k + 1 on, and the tick's prediction is the next a-priori state."""
        return self.delay == self.Ts

    @property
    def B_new(self) -> np.ndarray:
        """(n, 1) the column of this tick's force over the sample (``B_d`` without a
        delay)."""
        return self.B_d if self.split is None else self.split.B_new[:, :1]

    @property
    def B_old(self) -> np.ndarray:
        """(n, 1) the column of the previous tick's force (0 without a delay)."""
        return np.zeros_like(self.B_d) if self.split is None else self.split.B_old[:, :1]

    @property
    def n(self) -> int:
        """Number of estimator states (= number of gains)."""
        return len(self.state)

    @functools.cached_property
    def gate(self) -> GateTerms:
        """The innovation gate baked into the step (:func:`sea_codegen.numeric.gate.
        seff_gate`; computed once, on first use: about 0.5 s)."""
        return seff_gate(self.A_d, self.B_d, self.C, self.M, self.P, self.R, self.state,
                         self.safety)

    @property
    def n_y(self) -> int:
        """Number of measurements (the length of ``y``, the C's ``N_Y``)."""
        return len(self.outputs)

    @property
    def gain_args(self) -> tuple[str, ...]:
        """Run-time arguments of the gain function, in order."""
        return self.law.tuning

    @property
    def reference(self) -> tuple[str, ...]:
        """Names of the reference input ``r``: ``x_lr`` [m] and the derivatives the law
        needs (:func:`sea_codegen.derive.tracking.seff_feedforward`: 2 for the spring, 3
        for Voigt) [m/s, m/s², m/s³]."""
        return self.law.reference

    @property
    def n_ref(self) -> int:
        """Length of ``r`` (= number of reference gains)."""
        return len(self.reference)


def design_step(
    params: SeaParams,
    law: Law | str = SEFF_SPRING,
    Ts: float = 1e-3,
    noise: NoiseSpec | None = None,
    safety: SafetySpec | None = None,
    delay: float = 0.0,
) -> StepDesign:
    """Discretise the Kalman-filter model and compute the gain for one step.

    The sensors are the noise specification's (``noise.sensors``; the paper's,
    :math:`y = [x_m^{enc}, a_l]` of Sec. 4 and 6, by default), a load accelerometer used
    alone, without gravity; the force model is of order 0 for the spring law and of order
    1 (:math:`f_{ext}, \\dot f_{ext}` estimated) for the Voigt law (``law``: a SEFF
    :class:`~sea_codegen.laws.Law` or its name). Cached: one design gives one object.

    ``delay`` [s] (0 <= delay <= Ts): the force acts that long after the sample
    (:attr:`StepDesign.split`). The Kalman gain does not change with it (the previous
    tick's force is a known input: the covariance recursion is the same).

    Raises
    ------
    ParameterError
        For a law that is no SEFF law.
    """
    the_law = law_named(law)
    if not the_law.estimator:
        raise ParameterError(f"a Kalman-filter step is made for a SEFF law, not for "
                             f"{the_law}: see design_bic_step")
    return _design_step(params, the_law, float(Ts), NoiseSpec() if noise is None else noise,
                        SafetySpec() if safety is None else safety, float(delay))


@functools.cache
def _design_step(params: SeaParams, the_law: Law, Ts: float, noise: NoiseSpec,
                 safety: SafetySpec, delay: float = 0.0) -> StepDesign:
    order: Literal[0, 1] = 1 if the_law.voigt else 0
    nm = est.numeric_model(params, order, "load", "none", noise.sensors)
    dm = est.discretize(nm, Ts, noise)
    kg = est.steady_state_kalman(dm)
    return StepDesign(
        name=the_law.c_prefix, law=the_law, params=params, Ts=Ts, noise=noise, state=nm.state,
        outputs=nm.outputs, A_d=dm.A, B_d=dm.B[:, :1], C=dm.C, M=kg.M,
        rest=rest_map(params, nm.state, dm.C, dm.R), P=kg.P, R=dm.R, safety=safety,
        delay=delay, split=est.split_input(dm, delay) if delay > 0.0 else None,
    )


def rest_map(params: SeaParams, state: tuple[str, ...], C: np.ndarray, R: np.ndarray
             ) -> np.ndarray:
    """The start-up map ``T`` (n × n_y): the estimate ``x0 = T y0`` of the actuator at
    rest that the first readings ``y0`` show.

    At rest the velocities are 0 and the external force holds the load where it is
    (``f_ext`` from the load's row of (2) with zero acceleration: the spring's force);
    ``x_m`` and the deflection :math:`x_m - x_l` are the weighted least-squares fit of the
    readings ``C x0 = y0`` (weights :math:`R^{-1/2}`: with two position sensors the
    encoders' readings count most). A reading that sees nothing at rest (the
    accelerometer) gets a column of 0; a deflection no sensor sees is taken as 0, the
    spring relaxed (the minimum-norm solution: with the motor encoder alone, ``x_l = x_m``,
    ``f_ext = 0``). Entries within
    1e-12 of an integer are that integer (exact in exact arithmetic: the paper's map
    copies ``x_m_enc`` to ``x_m`` and ``x_l``)."""
    p = numeric_plant(params)
    # the rest state per unit of x_m (the load moving with it) and of the spring's
    # deflection d = x_m - x_l (the load alone moving back: x_l = x_m - d)
    S = np.zeros((len(state), 2))
    S[state.index("x_m"), 0] = S[state.index("x_l"), 0] = 1.0
    S[state.index("x_l"), 1] = -1.0
    S[state.index("f_ext"), 1] = p.A[2, 3] / p.B_f[2]  # -A[2, 1:4:2] @ (0, -1) / B_f
    W = np.diag(1.0 / np.sqrt(np.diag(R)))
    T = S @ np.linalg.pinv(W @ C @ S, rcond=1e-9) @ W
    near = np.abs(T - np.round(T)) < 1e-12
    T[near] = np.round(T[near]) + 0.0  # no negative zeros
    return np.asarray(T, dtype=np.float64)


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
    encoder_step: float = DEFAULT_ENCODER_STEP
    """The encoders' quantisation step [m] (the reading check's rounding term)."""
    safety: SafetySpec = field(default_factory=SafetySpec)
    """The reading check's budgets, the saturation and fault counts."""

    @property
    def gate(self) -> BicGate:
        """The constants of the reading check (:func:`sea_codegen.numeric.gate.bic_gate`)."""
        return bic_gate(self.params.M_m, self.params.M_l, self.Ts, self.encoder_step,
                        self.safety)

    @property
    def n(self) -> int:
        """Number of filter states."""
        return int(self.A_z.shape[0])

    @property
    def reference(self) -> tuple[str, ...]:
        """Names of the reference input ``r`` of the BIC / BIC-AF step: ``x_lr`` [m] and
        the exact derivatives the motor feedforward :math:`M_m s^2 + B_m s` needs (the
        filtered ones the step makes itself from ``x_lr``)."""
        return law_formulas.REFERENCE[:3]

    @property
    def n_ref(self) -> int:
        """Length of ``r``."""
        return len(self.reference)

    @property
    def reference_chain(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                       np.ndarray]:
        """The filters of the reference x_lr: the load encoder's chain (the same constants,
        so that the law sees :math:`e = x_l - x_{lr}` through the same filters).

        Returns ``(A_r (3×3), B_r (3,), C_r (3×3), D_r (3,), rest (3,))``: state
        :math:`z_r^+ = A_r z_r + B_r x_{lr}`, filtered derivatives
        :math:`C_r z_r + D_r x_{lr}` (orders 1..3), and the state at rest for a constant
        reference, ``rest * x_lr``."""
        return (self.A_z[1:, 1:], self.B_z[1:, 1], self.C_sig[3:, 1:], self.D_sig[3:, 1],
                self.z_rest[1:, 1])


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


def _cont2discrete(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, dt: float,
                   method: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`scipy.signal.cont2discrete` of a state space: the bilinear (Tustin) and ZOH
    methods written out as SciPy computes them, with the solves and the exponential of
    :mod:`sea_codegen.numeric.exact` (the same doubles on every machine: the generated C
    prints them) and without importing :mod:`scipy.signal` (0.3-0.6 s); other methods
    are SciPy's."""
    if method in ("bilinear", "tustin"):
        alpha = 0.5
        ima = np.eye(a.shape[0]) - alpha * dt * a
        ad = exact.solve(ima, np.eye(a.shape[0]) + (1.0 - alpha) * dt * a)
        bd = exact.solve(ima, dt * b)
        cd = exact.solve(ima.transpose(), c.transpose()).transpose()
        dd = d + alpha * exact.matmul(c, bd)
        return ad, bd, cd, dd
    if method == "zoh":
        em = np.vstack((np.hstack((a, b)),
                        np.hstack((np.zeros((b.shape[1], a.shape[0])),
                                   np.zeros((b.shape[1], b.shape[1]))))))
        ms = exact.expm(dt * em)[:a.shape[0], :]
        return ms[:, 0:a.shape[1]], ms[:, a.shape[1]:], c, d
    import scipy.signal

    ad, bd, cd, dd, _ = scipy.signal.cont2discrete((a, b, c, d), dt, method=method)
    return ad, bd, cd, dd


@functools.cache
def design_bic_step(
    params: SeaParams, Ts: float = 1e-3, cutoff_hz: float = 100.0, method: str = "bilinear",
    encoder_step: float = DEFAULT_ENCODER_STEP, safety: SafetySpec | None = None,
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
    encoder_step : float
        The encoders' step [m] (the reading check's rounding term).
    safety : SafetySpec, optional
        The reading check's budgets and the counts (default :class:`SafetySpec()`).
    """
    import scipy.linalg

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
    Ad, Bd, Cd, Dd = _cont2discrete(A, B, C, Dc, Ts, method)
    z_rest = exact.solve(np.eye(n) - Ad, Bd)
    # Exactly zero in exact arithmetic (stages that differentiate a constant); the solve
    # leaves rounding noise of ~1e-14 there.
    z_rest[np.abs(z_rest) < 1e-9] = 0.0
    z_rest += 0.0  # no negative zeros in the generated constants
    return BicDesign("bic", params, Ts, cutoff_hz, method, Ad, Bd, Cd, Dd, z_rest,
                     float(encoder_step), SafetySpec() if safety is None else safety)
