"""The model the identification fits: the two-mass plant (1)/(2) driven by the logged motor
force through the bench's actuator, sampled exactly.

The parameters are :math:`\\theta = [M_m, B_m, M_l, B_l, k]` (SI; :data:`NAMES`), the
state :math:`x = [\\dot x_m, x_m, \\dot x_l, x_l]` of (2) and the outputs are chosen from
``x_m`` [m], ``a_l`` [m/s²] (the load accelerometer, :math:`C_2 x + D_f f_{ext}`, the
second row of (2) plus gravity, (4)), ``x_l`` [m] and ``tau_s`` [N] (a spring torque
sensor, :math:`k(x_m - x_l)`): the rows of the sensors of :mod:`sea_codegen.sensors`,
derived in :func:`sea_codegen.model.sensor_outputs` (``gen/model_formulas``). Between
samples the motor force is held (zero-order hold, as the controller applies it: exact) and
the external force, if logged, is taken as the cubic through its four nearest samples (a
continuous force such as a load cell's: linear interpolation would leave an error of about
(ωTs)²/8, 1 % at 50 Hz and 1 kHz, which the noise of the encoder resolves).

What the bench adds (:class:`Bench`, ``[hardware]`` of a design): the logged command acts
``delay`` [s] after its sample (any real delay: its whole ticks shift the command, the rest
splits the sample exactly, :func:`sea_codegen.plant.actuated_over_sample`), through a
first-order force loop of time constant ``lag`` [s] (a fifth state, the motor force
:math:`f_m`), and a motor-side friction force given sample by sample (its mean and its
slope over each sample, :data:`FRICTION_COLUMNS`; the fit takes it from a simulation of the
model with Coulomb friction, :mod:`sea_codegen.analysis.identify.friction`) acts on the motor
directly. The sampled system is computed mode by mode from the eigen-decomposition of the
continuous state matrix (each mode a first-order recursion run by
:func:`scipy.signal.lfilter`), with a plain state recursion for the rare nearly defective
matrix (a critically damped spring mode).

Beside the model's response to the logged inputs, :func:`response` returns the responses
that are linear nuisances of the fit: the initial state (:data:`N_INITIAL`), a constant
motor-side force (friction offset, the force of gravity: with the free initial state it
also absorbs a constant :math:`a_g`) and a constant offset of each output but ``x_m``
(accelerometer bias, the load encoder's zero).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.linalg
import scipy.signal

from sea_codegen.gen import model_formulas
from sea_codegen.params import SeaParams
from sea_codegen.plant import actuated_over_sample

Array = npt.NDArray[np.float64]
CArray = npt.NDArray[np.complex128]
Theta = Sequence[float] | npt.NDArray[np.float64]
"""[M_m, B_m, M_l, B_l, k] as a sequence or an array."""

NAMES: tuple[str, ...] = ("M_m", "B_m", "M_l", "B_l", "k")
"""The parameters, in the order of :math:`\\theta`."""
OUTPUT_UNITS: dict[str, str] = {"x_m": "m", "a_l": "m/s^2", "x_l": "m", "tau_s": "N",
                                "xdot_l": "m/s"}
"""The outputs the model has, and their units."""
SENSOR_OF: dict[str, str] = {"x_m": "motor_encoder", "a_l": "load_accel",
                             "x_l": "load_encoder", "tau_s": "spring_torque",
                             "xdot_l": "load_gyro"}
"""The sensor (:data:`sea_codegen.sensors.SENSOR_NAMES`) each output is read by."""
FRICTION_COLUMNS: tuple[str, ...] = ("mean", "slope")
"""A friction force over a sample :math:`[t_k, t_k + T_s)` as the model takes it:
:math:`f(t) = a_k + b_k\\,((t - t_k)/T_s - 1/2)` (its mean and slope; the least-squares
line through a force that changes within the sample, e.g. where the motor reverses)."""
_MAX_COND = 1e8
N_INITIAL = 4
"""The initial state's nuisances: :math:`[\\dot x_m, x_m, \\dot x_l, x_l]`. A force loop's
initial force is not among them: it acts for a time constant, like an initial motor
velocity, which is (the two would be all but collinear); it starts at zero."""


@dataclass(frozen=True)
class Bench:
    """Between the logged command and the motor (SI units; the default: the paper's ideal
    actuator, the model as before).

    Attributes
    ----------
    delay : float
        [s] from a sample to the logged command acting; any real value (negative: the
        command acts before the row it is logged in).
    lag : float or None
        [s] the time constant :math:`1/\\omega_c` of a first-order force loop; None: an
        ideal force source.
    coulomb : float
        [N] the scale of ``friction``.
    friction : numpy.ndarray or None
        (N, 2) the motor-side friction per sample over ``coulomb`` (:data:`FRICTION_COLUMNS`,
        positive along :math:`x_m`); None: none.
    """

    delay: float = 0.0
    lag: float | None = None
    coulomb: float = 0.0
    friction: Array | None = None

    @property
    def n_state(self) -> int:
        """4, or 5 with a force loop."""
        return 4 if self.lag is None else 5


IDEAL = Bench()
"""The paper's actuator: no delay, an ideal force source, no Coulomb friction."""


def continuous(theta: Theta, outputs: Sequence[str], lag: float | None = None
               ) -> tuple[Array, Array, Array, Array, Array, Array]:
    """``A`` (n, n), ``B_c`` (n,) the command's column, ``B_m`` (n,) [1/kg] a force on
    the motor, ``B_f`` (n,) [1/kg], ``C`` (n_out, n), ``D_f`` (n_out,) of (2) for ``theta``
    and the named outputs; n = 5 with a force loop of time constant ``lag`` [s] (the state
    :math:`[x, f_m]`, :math:`\\dot f_m = (u - f_m)/lag`), else 4 (``B_c = B_m``)."""
    M_m, B_m, M_l, B_l, k = (float(v) for v in theta)
    A = np.array([[-B_m / M_m, -k / M_m, 0.0, k / M_m], [1.0, 0.0, 0.0, 0.0],
                  [0.0, k / M_l, -B_l / M_l, -k / M_l], [0.0, 0.0, 1.0, 0.0]])
    Bm = np.array([1.0 / M_m, 0.0, 0.0, 0.0])
    B_f = np.array([0.0, 0.0, -1.0 / M_l, 0.0])
    # every sensor's row on [xdot_m, x_m, xdot_l, x_l, f_ext] (f_ext's column: D_f)
    every, _, _ = model_formulas.MEASUREMENT_NAMES[(0, "load", "none")]
    C_all = model_formulas.measurement_0_load_none(M_m, B_m, M_l, B_l, k)[0]
    rows = [C_all[every.index(SENSOR_OF[o])] for o in outputs]
    C = np.array([r[:4] for r in rows], dtype=np.float64).reshape(len(rows), 4)
    D_f = np.array([r[4] for r in rows], dtype=np.float64).reshape(len(rows))
    if lag is None:
        return A, Bm, Bm, B_f, C, D_f
    A5 = np.zeros((5, 5))
    A5[:4, :4], A5[:4, 4], A5[4, 4] = A, Bm, -1.0 / lag
    pad = np.zeros(1)
    B_c = np.zeros(5)
    B_c[4] = 1.0 / lag
    return (A5, B_c, np.concatenate([Bm, pad]), np.concatenate([B_f, pad]),
            np.hstack([C, np.zeros((len(outputs), 1))]), D_f)


_CUBIC = np.array([[0.0, 1.0, 0.0, 0.0], [-1 / 3, -1 / 2, 1.0, -1 / 6],
                   [1 / 2, -1.0, 1 / 2, 0.0], [-1 / 6, 1 / 2, -1 / 2, 1 / 6]])
"""Power-series coefficients (rows: 1, s, s², s³ with s = (t - t_k)/Ts) of the cubic through
``f_{k-1}, f_k, f_{k+1}, f_{k+2}`` (columns)."""


@dataclass(frozen=True)
class Sampled:
    """The model sampled at ``Ts``: :math:`x_{k+1} = \\Phi x_k + G_{new} u_{k-m} + G_{old}
    u_{k-m-1} + G_r [a_k, b_k]^T c + \\sum_{i=0}^{3} G_{f,i} f_{k+i-1}`, :math:`y_k = C x_k
    + D_f f_k` (``m`` the delay's whole ticks, ``G_new``/``G_old`` the split of the rest,
    ``G_r`` (n, 2) the friction's mean and slope columns, ``G_f`` (n, 4) the weights of
    :math:`f_{k-1} .. f_{k+2}`)."""

    Phi: Array
    G_new: Array
    G_old: Array
    shift: int
    G_r: Array
    G_f: Array
    C: Array
    D_f: Array

    @property
    def G_u(self) -> Array:
        """The column of a constant command."""
        return np.asarray(self.G_new + self.G_old)


def plant_of(theta: Theta) -> SeaParams:
    """The actuator of ``theta`` (for the package's plant, :mod:`sea_codegen.plant`)."""
    return SeaParams.from_values({n: float(v) for n, v in zip(NAMES, theta, strict=True)})


def _powers(A: Array, b: Array, Ts: float, order: int) -> Array:
    """(n, order + 1): :math:`\\int_0^{T} e^{A(T - \\tau)} b\\,(\\tau/T)^j d\\tau`, j = 0..order,
    by one matrix exponential (a chain of integrators)."""
    n = A.shape[0]
    big = np.zeros((n + order + 1, n + order + 1))
    big[:n, :n], big[:n, n] = A * Ts, b * Ts
    for j in range(order):
        big[n + j, n + 1 + j] = Ts
    E = scipy.linalg.expm(big)
    return np.column_stack([E[:n, n + j] * math.factorial(j) / Ts**j for j in range(order + 1)])


def sampled(theta: Theta, Ts: float, outputs: Sequence[str], bench: Bench = IDEAL
            ) -> Sampled:
    """Exact discretisation for the command held (and delayed, through the force loop),
    the friction a line over each sample and f_ext the cubic through its four nearest
    samples."""
    A, _, Bm, B_f, C, D_f = continuous(theta, outputs, bench.lag)
    shift = math.floor(bench.delay / Ts)
    rest = min(max(bench.delay - shift * Ts, 0.0), Ts)
    omega_c = None if bench.lag is None else 1.0 / bench.lag
    Phi, G_new, G_old = actuated_over_sample(plant_of(theta), Ts, rest, omega_c)
    P = _powers(A, Bm, Ts, 1)
    return Sampled(Phi=Phi, G_new=G_new, G_old=G_old, shift=shift,
                   G_r=np.column_stack([P[:, 0], P[:, 1] - P[:, 0] / 2]),
                   G_f=_powers(A, B_f, Ts, 3) @ _CUBIC, C=C, D_f=D_f)


def _stencil(f: Array, n: int) -> Array:
    """(n, 4): ``f_{k-1}, f_k, f_{k+1}, f_{k+2}`` for k < n, linearly extrapolated at the
    ends."""
    m = len(f)
    pad = np.concatenate([[2 * f[0] - f[1]], f, [2 * f[-1] - f[-2], 3 * f[-1] - 2 * f[-2]]])
    idx = np.arange(n)[:, None] + np.arange(4)[None, :]
    return np.asarray(pad[np.minimum(idx, m + 2)])


def shifted(u: Array, shift: int, n: int) -> Array:
    """``u[k - shift]`` for k < n, the first (last) value held before (after) the log."""
    idx = np.clip(np.arange(n) - shift, 0, len(u) - 1)
    return np.asarray(u[idx])


def drive(s: Sampled, bench: Bench, u: Array, F: Array | None, n: int) -> Array:
    """(n, n_state) what the inputs add to the state over each sample."""
    d = (np.outer(shifted(u, s.shift, n), s.G_new)
         + np.outer(shifted(u, s.shift + 1, n), s.G_old))
    if F is not None:
        d = d + F @ s.G_f.T
    if bench.friction is not None and bench.coulomb != 0.0:
        d = d + bench.coulomb * (bench.friction[:n] @ s.G_r.T)
    return np.asarray(d)


def response(theta: Theta, Ts: float, u: Array, f: Array | None,
             outputs: Sequence[str], n: int | None = None, bench: Bench = IDEAL
             ) -> tuple[Array, Array]:
    """The outputs of the model over the first ``n`` samples (default all), from rest.

    Parameters
    ----------
    theta : sequence of float
        [M_m kg, B_m N s/m, M_l kg, B_l N s/m, k N/m].
    Ts : float
        [s] the sample time.
    u : numpy.ndarray
        (N,) [N] the logged motor force (command), held over each sample.
    f : numpy.ndarray or None
        (N,) [N] the external force at the samples (a cubic between them); None: zero.
    outputs : sequence of str
        Names from :data:`OUTPUT_UNITS`.
    n : int, optional
        How many samples.
    bench : Bench
        The delay, force loop and friction (default: none).

    Returns
    -------
    y : numpy.ndarray
        (n, n_out) the response to ``u``, ``f`` and the friction from a zero state.
    basis : numpy.ndarray
        (n, n_out, 4 + 1 + n_offsets): the responses to a unit initial state
        (:data:`N_INITIAL`), to a unit constant motor force, and a unit offset of each
        output but ``x_m``.
    """
    n = len(u) if n is None else n
    s = sampled(theta, Ts, outputs, bench)
    nx = s.Phi.shape[0]
    offsets = [o for o in outputs if o != "x_m"]
    basis = np.zeros((n, len(outputs), N_INITIAL + 1 + len(offsets)))
    for j, o in enumerate(offsets):
        basis[:, list(outputs).index(o), N_INITIAL + 1 + j] = 1.0
    F = None if f is None else _stencil(f, n)
    w_in = drive(s, bench, u, F, n)
    lam, V = np.linalg.eig(continuous(theta, outputs, bench.lag)[0])
    if np.linalg.cond(V) > _MAX_COND:
        return _response_loop(s, w_in, F, basis)
    Vi = np.linalg.inv(V)
    x = lam * Ts
    ld = np.exp(x)
    CV = s.C @ V
    w = _mul(w_in, Vi.T)
    wc = Vi @ s.G_u
    z = np.empty((n, nx), dtype=np.complex128)
    zc = np.empty((n, nx), dtype=np.complex128)
    ones = np.ones(n)
    for i in range(nx):
        z[:, i] = scipy.signal.lfilter([0.0, 1.0], [1.0, -ld[i]], w[:, i])
        zc[:, i] = scipy.signal.lfilter([0.0, 1.0], [1.0, -ld[i]], wc[i] * ones)
    y = _mul_real(z, CV.T)
    if F is not None:
        y = y + np.outer(F[:, 1], s.D_f)
    powers = np.exp(np.outer(np.arange(n), x))
    for j in range(len(outputs)):
        basis[:, j, :N_INITIAL] = _mul_real(powers, CV[j][:, None] * Vi[:, :N_INITIAL])
    basis[:, :, N_INITIAL] = _mul_real(zc, CV.T)
    return np.asarray(y, dtype=np.float64), basis


def stick_episodes(friction: Array, gap: int = 3) -> npt.NDArray[np.intp]:
    """The samples at which the motor's friction (``friction``, (n, 2) over its Coulomb
    level, :data:`FRICTION_COLUMNS`) stops sliding: the first of each run of samples whose
    mean is not :math:`\\pm 1` (a reversal or a stick), runs less than ``gap`` samples
    apart taken as one."""
    at = np.flatnonzero(np.abs(friction[:, 0]) < 1.0 - 1e-9)
    if at.size == 0:
        return at
    first: npt.NDArray[np.intp] = at[np.concatenate([[True], np.diff(at) > gap])]
    return first


def impulse_basis(theta: Theta, Ts: float, outputs: Sequence[str], n: int, bench: Bench,
                  at: npt.NDArray[np.intp]) -> Array:
    """(n, n_out, len(at)) the outputs' responses to a unit impulse [N s / Ts] of force on
    the motor over each sample of ``at`` (a unit friction mean over that sample), from
    rest: the nuisances that let a fit take a stick the model's friction has wrong, which
    the free rigid-body mode would otherwise integrate into a drift of x_m."""
    first = np.zeros((n, 2))
    first[0, 0] = 1.0
    h, _ = response(theta, Ts, np.zeros(n), None, outputs, n,
                    Bench(delay=bench.delay, lag=bench.lag, coulomb=1.0, friction=first))
    out = np.zeros((n, len(outputs), len(at)))
    for c, j in enumerate(at):
        out[j:, :, c] = h[:n - j]
    return out


def states(theta: Theta, Ts: float, u: Array, f: Array | None, x0: Array, u0: float,
           n: int | None = None, bench: Bench = IDEAL) -> Array:
    """(n, n_state) the model's state at the samples from ``x0`` with a constant motor
    force ``u0`` [N] added to the command (the nuisances of a fit), by the state
    recursion (for the friction's simulation, :mod:`sea_codegen.analysis.identify.friction`,
    and the tests)."""
    n = len(u) if n is None else n
    s = sampled(theta, Ts, (), bench)
    w = drive(s, bench, u, None if f is None else _stencil(f, n), n) + u0 * s.G_u
    X = np.empty((n, s.Phi.shape[0]))
    x = np.asarray(x0, dtype=np.float64)
    for i in range(n):
        X[i] = x
        x = s.Phi @ x + w[i]
    return X


def _mul(a: Array, b: CArray) -> CArray:
    """``a @ b`` for a real ``a`` (two real products: faster than a complex one)."""
    return np.asarray(a @ b.real + 1j * (a @ b.imag))


def _mul_real(a: CArray, b: CArray) -> Array:
    """The real part of ``a @ b``, by real products."""
    return np.asarray(np.ascontiguousarray(a.real) @ b.real
                      - np.ascontiguousarray(a.imag) @ b.imag)


def _response_loop(s: Sampled, drive_: Array, F: Array | None, basis: Array
                   ) -> tuple[Array, Array]:
    """:func:`response` by the plain state recursion (a nearly defective A)."""
    n, nx = drive_.shape
    q = N_INITIAL
    # the states of: the inputs, x0 = e_1..e_4, the constant force
    X = np.zeros((n, nx, q + 2))
    state = np.zeros((nx, q + 2))
    state[:, 1:q + 1] = np.eye(nx)[:, :q]
    for i in range(n):
        X[i] = state
        state = s.Phi @ state
        state[:, 0] += drive_[i]
        state[:, q + 1] += s.G_u
    Y = np.einsum("oj,njc->noc", s.C, X)
    y = Y[:, :, 0] + (0.0 if F is None else np.outer(F[:, 1], s.D_f))
    basis[:, :, :q + 1] = Y[:, :, 1:]
    return np.asarray(y, dtype=np.float64), basis


def frequency_response(theta: Theta, Ts: float, f_hz: Array,
                       outputs: Sequence[str], bench: Bench = IDEAL
                       ) -> tuple[CArray, CArray]:
    """The sampled model's responses at ``f_hz`` [Hz] from u (held, delayed and through
    the force loop of ``bench``; its friction left out) and from f_ext (the cubic between
    samples) to each output, (n_f, n_out) each (units: output per N)."""
    s = sampled(theta, Ts, outputs, bench)
    z = np.exp(2j * np.pi * np.asarray(f_hz) * Ts)
    Gu = np.empty((len(z), len(outputs)), dtype=np.complex128)
    Gf = np.empty_like(Gu)
    eye = np.eye(s.Phi.shape[0])
    for i, zi in enumerate(z):
        gf = s.G_f @ (zi ** np.arange(-1, 3))
        gu = (s.G_new + s.G_old / zi) * zi ** (-s.shift)
        R = np.linalg.solve(zi * eye - s.Phi, np.column_stack([gu, gf]))
        Gu[i] = s.C @ R[:, 0]
        Gf[i] = s.C @ R[:, 1] + s.D_f
    return Gu, Gf


__all__ = ["FRICTION_COLUMNS", "IDEAL", "NAMES", "N_INITIAL", "OUTPUT_UNITS", "SENSOR_OF", "Bench",
           "Sampled", "continuous", "drive", "frequency_response", "impulse_basis", "plant_of",
           "response", "sampled", "shifted", "states", "stick_episodes"]
