"""Signal generators: the forces a run applies, as functions of time.

The external force of Sec. 6 (:func:`chirp`, a linear chirp, and the text that says what it
sweeps over a run, :func:`chirp_label`), a step and a sine (:func:`step`, :func:`sine`),
and the motor-force excitations of an identification experiment (:func:`multisine`, a
random-phase multisine, and :func:`log_sweep`, a logarithmic sweep;
docs/identification.md). Each factory returns a callable ``t -> f(t)`` [N], vectorised over
t [s], as :class:`sea_codegen.sim.run.Scenario` takes them. The load-position references
(a chirp, a minimum-jerk move) are :mod:`sea_codegen.sim.trajectory`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
Signal = Callable[[Array], Array]
"""A force [N] as a function of time, vectorised over t [s]."""

CHIRP_SWEEP: tuple[float, float, float] = (0.5, 5.5, 2.0)
"""The Sec. 6 chirp's sweep: from f0 [Hz] at t = 0 to f1 [Hz] at sweep_time [s]."""


def chirp(t: Array, f0: float = CHIRP_SWEEP[0], f1: float = CHIRP_SWEEP[1],
          amplitude: float = 5.0, sweep_time: float = CHIRP_SWEEP[2]) -> Array:
    """Linear chirp [N]: frequency f0 at t = 0 rising to f1 [Hz] at ``sweep_time`` [s] (and
    on at the same rate after it, as Simulink's chirp block).

    Parameters
    ----------
    t : array
        Times [s].
    f0, f1 : float
        Frequencies [Hz] at t = 0 and at ``sweep_time``.
    amplitude : float
        [N] (5 N in Sec. 6).
    sweep_time : float
        [s].

    Returns
    -------
    array
        The force [N] at ``t``.
    """
    rate = (f1 - f0) / sweep_time
    return np.asarray(amplitude * np.sin(2 * np.pi * (f0 * t + 0.5 * rate * t**2)))


def chirp_label(duration: float, f0: float = CHIRP_SWEEP[0], f1: float = CHIRP_SWEEP[1],
                sweep_time: float = CHIRP_SWEEP[2]) -> str:
    """What :func:`chirp` applies over a run of ``duration`` [s], e.g. ``"chirp 0.5-10.5 Hz
    (Sec. 6: 0.5-5.5 Hz in 2 s, rising on at 2.5 Hz/s)"`` for 4 s: its instantaneous
    frequency ``f0 + (f1 - f0) t / sweep_time`` [Hz] at t = 0 and at the end of the run
    (``f0``, ``f1`` [Hz] and ``sweep_time`` [s] as :func:`chirp`)."""
    rate = (f1 - f0) / sweep_time
    return (f"chirp {f0:g}-{f0 + rate * duration:.4g} Hz (Sec. 6: {f0:g}-{f1:g} Hz in "
            f"{sweep_time:g} s, rising on at {rate:g} Hz/s)")


def step(amplitude: float, at: float) -> Signal:
    """A force step [N]: 0 before ``at`` [s], ``amplitude`` [N] from it on."""
    return lambda t: np.where(np.asarray(t) >= at, amplitude, 0.0)


def sine(amplitude: float, freq_hz: float) -> Signal:
    """A sine [N] of ``amplitude`` [N] and frequency ``freq_hz`` [Hz], zero phase at t = 0."""
    w = 2 * math.pi * freq_hz
    return lambda t: amplitude * np.sin(w * np.asarray(t))


def multisine(rms: float, f0: float, f1: float, duration: float, seed: int = 0) -> Signal:
    """A random-phase multisine [N]: equal sines at every multiple of 1/``duration`` [Hz] in
    [f0, f1] [Hz], phases uniform from ``seed``, total RMS ``rms`` [N] (peak about 3-4 x
    RMS). Its period is the whole run of ``duration`` [s], so no stretch repeats (a repeated
    trajectory would repeat the encoder's quantisation error too, which then no longer
    averages out)."""
    freqs = np.arange(math.ceil(f0 * duration), math.floor(f1 * duration) + 1) / duration
    freqs = freqs[freqs > 0]
    phases = np.random.default_rng(seed).uniform(0.0, 2 * math.pi, len(freqs))
    a = rms * math.sqrt(2.0 / max(len(freqs), 1))

    def r(t: Array) -> Array:
        t = np.asarray(t, dtype=np.float64)
        out = np.zeros_like(t)
        for f, ph in zip(freqs, phases, strict=True):
            out += np.sin(2 * math.pi * f * t + ph)
        return np.asarray(a * out)

    return r


def log_sweep(amplitude: float, f0: float, f1: float, duration: float) -> Signal:
    """One logarithmic sweep [N] from ``f0`` to ``f1`` [Hz] over ``duration`` [s], of
    ``amplitude`` [N] (its frequency at t is :math:`f_0 (f_1/f_0)^{t/T}`)."""
    rate = math.log(f1 / f0) / duration

    def r(t: Array) -> Array:
        t = np.asarray(t, dtype=np.float64)
        return np.asarray(amplitude * np.sin(2 * math.pi * f0 * np.expm1(rate * t) / rate))

    return r
