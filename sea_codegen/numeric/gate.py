"""The innovation gate of the generated SEFF step and the physical bounds of the BIC step's
reading check (issue 30): which readings the baked-in model explains.

SEFF (the Kalman filter). A reading is accepted when the innovation of each sensor,
:math:`\\nu_j = y_j - (C\\hat x^-)_j`, is within the bound

.. math::

    g_j = n_\\sigma \\sqrt{S_{jj}} + F_{load}\\, h^{load}_j + F_{motor}\\, h^{motor}_j,
    \\qquad S = C P^- C^T + R,

the noise term (:math:`S` the steady-state innovation covariance of the filter's own
noise model, :math:`n_\\sigma` = ``gate_sigmas``) plus what the model cannot know in
advance and still explains: an unknown step of the external force on the load of up to
:math:`F_{load}` (a push, an impact) and an unknown step of a force on the motor side of
up to :math:`F_{motor}` (friction, cogging, a drive that does not apply the command). The
sensitivities :math:`h_j` are the largest :math:`|\\nu_j|` per newton over the filter's
whole transient after such a step (the estimation error does not depend on the control,
which the filter knows): for a step of :math:`f_{ext}` right after tick 0 the prior error
of tick 1 is :math:`e_1 = A_d e_f` and then :math:`e_{k+1} = A_d(I - MC)e_k`; for a
motor-side step :math:`e_1 = B_d`, :math:`e_{k+1} = A_d(I - MC)e_k + B_d`; :math:`\\nu_k =
Ce_k`. The bound is rounded up to three significant digits (computed with
:mod:`sea_codegen.numeric.exact`: the same on every machine, it is printed into the C).

For the paper's actuator (the default budgets: 100 N on the load, 30 N on the motor,
6 sigma) the encoder bound is 23.9 µm: 0.49 µm of noise, 2.3 µm of the push (an
external-force step moves the motor encoder's innovation by 23 nm/N only: the spring
shields the motor), 21.1 µm of the motor-side force (0.70 µm/N); the 100 µm glitch and the
6.55 mm counter wrap of the issue are far outside. The accelerometer's is 226 m/s²: the
accelerometer *is* the sensor of ``f_ext``, a 100 N push is a 221 m/s² innovation in its
first tick, so only gross accelerometer glitches (and a NaN) can be told from a push.

BIC (no estimator). Each encoder's second difference :math:`\\Delta^2 y_k = y_k - 2y_{k-1}
+ y_{k-2}` is :math:`T_s^2` times a weighted mean of the acceleration over the two ticks,
so :math:`|\\Delta^2 y| \\le T_s^2 \\max|a| + 2q` (``q`` the encoder step: the reading's
rounding, at most :math:`q/2` each, enters with the weights 1, 2, 1). The generated step
tests the constant part first, :math:`T_s^2 F_j / M_j + 2q` (:func:`bic_gate`), and only
when that fails the bound with the forces of the tick before (the applied force and its
change, the measured spring force and its change, the damping).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from decimal import ROUND_CEILING, Decimal
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:  # SymPy only where the BIC bound's expressions are built (not on import:
    import sympy as sp  # the numeric layers evaluate the generated modules alone)

from sea_codegen.design import SafetySpec
from sea_codegen.numeric import exact

Array = npt.NDArray[np.float64]

_MAX_TICKS = 20000
"""Longest transient followed [ticks] (the filter's spectral radius of 0.95-0.96 on the
presets decays it by 1e-9 in ~500)."""
_SIGNIFICANT = 3
"""Significant digits of a printed bound (rounded up)."""


def ceil_significant(value: float, digits: int = _SIGNIFICANT) -> float:
    """``value`` >= 0 rounded up to ``digits`` significant decimal digits (the double
    nearest that decimal)."""
    if value <= 0.0:
        return 0.0
    d = Decimal(value)
    exponent = d.adjusted() - digits + 1
    return float(d.quantize(Decimal(1).scaleb(exponent), rounding=ROUND_CEILING))


@dataclass(frozen=True)
class GateTerms:
    """The parts of the SEFF innovation gate (module docstring), per sensor
    ``(x_m_enc, a_l)``.

    Attributes
    ----------
    sigma : numpy.ndarray
        :math:`\\sqrt{S_{jj}}`, the steady-state innovation's standard deviation [m, m/s²].
    load : numpy.ndarray
        :math:`h^{load}_j`, the largest innovation per newton of a step of the external
        force [m/N, m/s²/N].
    motor : numpy.ndarray
        :math:`h^{motor}_j`, the same for a motor-side force step.
    bound : numpy.ndarray
        :math:`g_j` for the :class:`~sea_codegen.design.SafetySpec` given, rounded up to
        three significant digits [m, m/s²].
    """

    sigma: Array
    load: Array
    motor: Array
    bound: Array


def _transient_peak(F: Array, C: Array, e1: Array, drive: Array | None) -> Array:
    """The largest ``|C e_k|`` per output over ``e_{k+1} = F e_k (+ drive)``."""
    peak = np.zeros(C.shape[0])
    e = e1.reshape(-1, 1)
    d = None if drive is None else drive.reshape(-1, 1)
    for k in range(_MAX_TICKS):
        nu = np.abs(exact.matmul(C, e)[:, 0])
        peak = np.maximum(peak, nu)
        if k > 10 and np.all(nu <= 1e-9 * peak):
            break
        e = exact.matmul(F, e) if d is None else exact.matmul(F, e) + d
    return peak


def seff_gate(A_d: Array, B_d: Array, C: Array, M: Array, P: Array, R: Array,
              state: tuple[str, ...], safety: SafetySpec) -> GateTerms:
    """The innovation gate of a SEFF step (module docstring).

    Parameters
    ----------
    A_d, B_d, C, M : numpy.ndarray
        The step's ZOH model, output matrix and current-estimate Kalman gain.
    P : numpy.ndarray
        The filter's steady-state prior covariance (units of the state squared).
    R : numpy.ndarray
        The measurement covariance [m², (m/s²)²].
    state : tuple of str
        Names of the state (``f_ext`` is the one a push steps).
    safety : SafetySpec
        The budgets and the width of the noise term.

    Returns
    -------
    GateTerms
    """
    n = len(state)
    F = exact.matmul(A_d, np.eye(n) - exact.matmul(M, C))
    S = exact.matmul(C, P, C.T) + R
    sigma = np.sqrt(np.diag(S))
    load = _transient_peak(F, C, A_d[:, state.index("f_ext")], None)
    motor = _transient_peak(F, C, B_d[:, 0], B_d[:, 0])
    raw = (safety.gate_sigmas * sigma + safety.gate_load_force * load
           + safety.gate_motor_force * motor)
    bound = np.array([ceil_significant(float(v)) for v in raw])
    return GateTerms(sigma=sigma, load=load, motor=motor, bound=bound)


@dataclass(frozen=True)
class BicGate:
    """The constants of the BIC step's reading check (module docstring), per encoder
    ``(x_m_enc, x_l_enc)``.

    Attributes
    ----------
    per_newton : numpy.ndarray
        :math:`T_s^2/M_j` [m/N]: the second difference per newton on the mass.
    budget : numpy.ndarray
        The force budgets :math:`F_{motor}`, :math:`F_{load}` [N].
    quantisation : float
        :math:`2q` [m], the second difference of the readings' rounding at most.
    bound : numpy.ndarray
        The constant part :math:`T_s^2 F_j/M_j + 2q`, rounded up to three significant
        digits [m]: the first, cheap test (the full bound is never smaller).
    """

    per_newton: Array
    budget: Array
    quantisation: float
    bound: Array


def bic_gate(M_m: float, M_l: float, Ts: float, encoder_step: float,
             safety: SafetySpec) -> BicGate:
    """The BIC reading check's constants for the masses ``M_m``, ``M_l`` [kg], ``Ts`` [s]
    and the encoder step [m]."""
    per_newton = np.array([Ts * Ts / M_m, Ts * Ts / M_l])
    budget = np.array([safety.gate_motor_force, safety.gate_load_force])
    quantisation = 2.0 * encoder_step
    bound = np.array([ceil_significant(float(v))
                      for v in per_newton * budget + quantisation])
    return BicGate(per_newton=per_newton, budget=budget, quantisation=quantisation,
                   bound=bound)


BIC_HISTORY: tuple[str, ...] = ("u1", "u2", "y1_m", "y1_l", "d_m", "d_l")
"""The symbols of the BIC check's full bound: the forces of the last two ticks ``u1``,
``u2`` [N], the last readings ``y1_m``, ``y1_l`` [m] and their last first differences
``d_m``, ``d_l`` [m]."""


def _bic_bounds(gate: BicGate, k: float, B_m: float, B_l: float, Ts: float,
                hist: Sequence[Any], absf: Callable[[Any], Any],
                num: Callable[[float], Any]) -> tuple[Any, Any]:
    """The bounds of :func:`bic_bound_expressions` in the history ``hist`` (the values or
    the symbols of :data:`BIC_HISTORY`), with ``absf`` the absolute value and ``num`` the
    constants of the arithmetic (one formula for SymPy and for floats)."""
    u1, u2, y1m, y1l, dm, dl = hist
    spring = num(k) * (absf(y1m - y1l) + 2 * absf(dm) + 2 * absf(dl))
    rounding = num(8.0 * 2.0**-24)
    pn = [num(float(v)) for v in gate.per_newton]
    g = [num(float(v)) for v in gate.bound]
    motor = absf(u1) + absf(u1 - u2) + spring + num(2.0 * B_m / Ts) * absf(dm)
    load = spring + num(2.0 * B_l / Ts) * absf(dl)
    return (g[0] + pn[0] * motor + rounding * absf(y1m),
            g[1] + pn[1] * load + rounding * absf(y1l))


def bic_bound_expressions(gate: BicGate, k: float, B_m: float, B_l: float, Ts: float
                          ) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Expr, sp.Expr]]:
    """The full bound of the BIC reading check on the second differences of the motor and
    the load encoder [m], in the symbols :data:`BIC_HISTORY` (one source for the C,
    :func:`sea_codegen.codegen.functions.build_bic_functions`, and the NumPy reference).

    :math:`T_s^2/M_j` times the forces on the mass over the last two ticks, bounded from
    the tick before: the applied force at most :math:`|u_1| + |u_1 - u_2|` (the larger of
    the two ticks' forces), the spring :math:`k(|\\delta| + 2|d_m| + 2|d_l|)` (the
    deflection :math:`\\delta = y_{1,m} - y_{1,l}` and its change over a tick either way),
    the damping :math:`2(B/T_s)|d|` and the budget; plus the constant part
    (:attr:`BicGate.bound`: the budget and :math:`2q`) and the float32 rounding of the
    readings and of the differences, :math:`8 \\cdot 2^{-24}|y_1|` (also in the double
    step, so that the two decide alike).
    """
    import sympy as sp

    syms = tuple(sp.symbols(" ".join(BIC_HISTORY), real=True))
    return syms, _bic_bounds(gate, k, B_m, B_l, Ts, syms, sp.Abs,
                             lambda v: sp.Float(v, 17))


def bic_bound(gate: BicGate, k: float, B_m: float, B_l: float, Ts: float,
              hist: Sequence[float]) -> tuple[float, float]:
    """The full bounds of :func:`bic_bound_expressions` [m] at the history ``hist`` (the
    values of :data:`BIC_HISTORY`, [N] and [m]) in double arithmetic, without SymPy (the
    NumPy reference's)."""
    lo, hi = _bic_bounds(gate, k, B_m, B_l, Ts, [float(v) for v in hist], abs, float)
    return float(lo), float(hi)
