"""The fidelity of a tuning: the rendered impedance of the implemented loop against the
target, over the task band and a box of model errors, with the constraint values the tuner
(:mod:`sea_codegen.analysis.tuning`) checks.

:func:`evaluate` builds the design's controller for every believed parameter set, runs it
on the true plant, and returns the worst relative impedance error over the band, the
largest spectral radius (with an optional gain margin), the smallest :math:`\\Re\\{I\\}` up
to Nyquist and the noise the sensors drive (Lyapunov).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from sea_codegen.analysis.passivity import box_corners
from sea_codegen.derive import law_formulas
from sea_codegen.errors import GainError, SeaCodegenError
from sea_codegen.numeric.design import Design
from sea_codegen.params import SeaParams
from sea_codegen.sim.loop import (
    Loop,
    Sensors,
    assemble_loop,
    loop_impedance,
    loop_radii,
    predict_noise_and_jitter,
)

DEFAULT_BAND_HZ: tuple[float, float] = (0.1, 10.0)
"""The task band [Hz] of the objective."""
RHO_MARGIN = 0.5
"""Default stability margin: every loop mode decays at least this fraction as fast as the
target's load mode (:func:`rho_limit`)."""
_N_BAND = 30
_N_PASSIVE = 90


def f_motor_bounds(Ts: float) -> tuple[float, float]:
    """Search range of the motor-mode natural frequency [Hz]: 1 Hz to 0.3 of the sample
    rate (300 Hz at 1 kHz)."""
    return 1.0, 0.3 / Ts


def target_impedance(design: Design, omegas: np.ndarray) -> np.ndarray:
    """The target :math:`M_l s + b + k_{des}/s` of the design's controller at
    :math:`s = j\\omega` [N s/m], ``b = b_des`` or ``B_l`` for a spring (the SymPy target
    of :func:`sea_codegen.derive.seff.target_impedance`, evaluated)."""
    c = design.require_controller()
    b = design.sea.B_l if c.b_des is None else c.b_des
    fn = law_formulas.target_impedance  # generated from derive.seff.target_impedance
    return np.asarray(fn(design.sea.M_l, c.k_des, b, 1j * np.asarray(omegas, dtype=float)),
                      dtype=np.complex128)


@dataclass(frozen=True)
class Evaluation:
    """One tuning over the box: the objective and the constraint values."""

    error: float
    """Worst relative impedance error over band and box (inf: unstable somewhere)."""
    rho: float
    """Largest spectral radius over the box."""
    re_min: float
    """Smallest Re I(jw) up to Nyquist over the box [N s/m] (-inf: unstable)."""
    u_noise: float
    """RMS motor force from the sensor noises, nominal loop [N] (nan: not computed)."""
    x_noise: float
    """RMS load position the sensor noises drive, nominal loop [m] (nan: not computed)."""


def _band(band_hz: tuple[float, float]) -> np.ndarray:
    return 2 * math.pi * np.logspace(math.log10(band_hz[0]), math.log10(band_hz[1]), _N_BAND)


def _nyquist_grid(Ts: float) -> np.ndarray:
    return np.logspace(-1, math.log10(0.999 * math.pi / Ts), _N_PASSIVE)


@functools.cache
def _grids(band_hz: tuple[float, float], Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """(task band, band + Nyquist grid) [rad/s] of :func:`evaluate`, built once
    (read-only)."""
    wb = _band(band_hz)
    both = np.concatenate([wb, _nyquist_grid(Ts)])
    wb.setflags(write=False)
    both.setflags(write=False)
    return wb, both


@functools.lru_cache(maxsize=64)
def _band_target(M_l: float, k_des: float, b: float, band_hz: tuple[float, float], Ts: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(:math:`I_t`, :math:`|I_t|`) on the task band of :func:`_grids` (read-only; the
    target of every candidate of one tuning, computed once)."""
    wb, _ = _grids(band_hz, Ts)
    target = np.asarray(law_formulas.target_impedance(M_l, k_des, b, 1j * wb),
                        dtype=np.complex128)
    mag = np.abs(target)
    target.setflags(write=False)
    mag.setflags(write=False)
    return target, mag


def rho_limit(design: Design, margin: float = RHO_MARGIN) -> float:
    """The default largest spectral radius of a tuning: ``1 - margin (1 - rho_target)``
    with ``rho_target`` the spectral radius of the target's load mode
    :math:`M_l s^2 + b s + k_{des}` sampled at Ts."""
    c = design.require_controller()
    b = design.sea.B_l if c.b_des is None else c.b_des
    poles = np.roots([design.sea.M_l, b, c.k_des])
    rho_target = float(np.max(np.abs(np.exp(poles * design.Ts))))
    if rho_target >= 1.0:  # an undamped target: no decay to keep a fraction of
        raise GainError(f"the target M_l s^2 + b s + k_des has no damping (b = {b:g} N s/m"
                        f"{', the load damping B_l' if c.b_des is None else ''}), so the "
                        "tuner's stability margin (every mode decaying at least half as fast "
                        "as the target's) is void: give the load damping B_l > 0 (a real load "
                        "has some: identify it), a damped target (b_des > 0), or P and D")
    return 1.0 - margin * (1.0 - min(rho_target, 1.0))


def evaluate(design: Design, believed: Sequence[SeaParams], band_hz: tuple[float, float],
             noise: bool = False, sensors: Sensors | None = None,
             radius: Callable[[Design], float] | None = None,
             gain_margin: float = 1.0) -> Evaluation:
    """Objective and constraints of ``design``'s tuning: its controller built for each
    believed parameter set, on the true plant ``design.sea``. ``radius`` adds the
    spectral radius of another loop of the nominal design (e.g. a loop in contact);
    ``gain_margin`` > 1 adds the nominal loops with the gains scaled by it and by its
    inverse; ``noise`` the noise of the nominal loop (:func:`with_noise`)."""
    ev, loop = evaluate_loop(design, believed, band_hz, sensors, radius, gain_margin)
    return with_noise(ev, loop) if noise else ev


def evaluate_loop(design: Design, believed: Sequence[SeaParams],
                  band_hz: tuple[float, float], sensors: Sensors | None = None,
                  radius: Callable[[Design], float] | None = None,
                  gain_margin: float = 1.0) -> tuple[Evaluation, Loop | None]:
    """:func:`evaluate` without the noise, and the nominal loop (``believed[0]``'s) when
    every loop was stable (None otherwise: then there is no noise to add)."""
    band = (float(band_hz[0]), float(band_hz[1]))
    wb, grid = _grids(band, design.Ts)
    c = design.require_controller()
    # target_impedance(design, wb) and its magnitude
    target, target_mag = _band_target(design.sea.M_l, c.k_des,
                                      design.sea.B_l if c.b_des is None else c.b_des, band,
                                      design.Ts)
    error, rho_max, re_min = 0.0, 0.0, math.inf
    nominal: Loop | None = None
    done: set[SeaParams] = set()
    for i, ctrl in enumerate(believed):
        if ctrl in done:
            # the same parameter set again (box_corners without uncertainty gives the
            # nominal set twice): its loop, radius and impedance are those already taken
            continue
        done.add(ctrl)
        # (the design itself for its own parameters: the same numbers, one copy less)
        candidate = design if ctrl == design.sea else design.replace(sea=ctrl)
        try:
            K = candidate.gains()
            loop = assemble_loop(candidate, plant=design.sea, sensors=sensors, gains=K)
        except SeaCodegenError:
            return Evaluation(math.inf, math.inf, -math.inf, math.nan, math.nan), None
        rho = loop.spectral_radius
        if i == 0 and radius is not None:
            rho = max(rho, radius(candidate))
        if i == 0 and gain_margin > 1.0 and rho < 1.0:
            for r in loop_radii(candidate, design.sea, None,
                                (gain_margin, 1.0 / gain_margin), K):
                rho = max(rho, r)
        rho_max = max(rho_max, rho)
        if rho >= 1.0:
            return Evaluation(math.inf, rho_max, -math.inf, math.nan, math.nan), None
        I = loop_impedance(loop, design.sea, grid)
        error = max(error, float((np.abs(I[:len(wb)] - target) / target_mag).max()))
        re_min = min(re_min, float(I.real.min()))
        if i == 0:
            nominal = loop
    return Evaluation(error, rho_max, re_min, math.nan, math.nan), nominal


def with_noise(ev: Evaluation, nominal: Loop | None) -> Evaluation:
    """``ev`` (of :func:`evaluate_loop`) with the RMS motor force and load jitter the sensor
    noises drive in the ``nominal`` loop (:func:`~sea_codegen.sim.loop.
    predict_noise_and_jitter`); ``ev`` itself without a loop."""
    if nominal is None:
        return ev
    u_noise, _, x_noise = predict_noise_and_jitter(nominal)
    return Evaluation(ev.error, ev.rho, ev.re_min, u_noise, x_noise)


def worst_error(design: Design, uncertainty: dict[str, float] | None = None,
                band_hz: tuple[float, float] = DEFAULT_BAND_HZ) -> float:
    """The objective of a tuned design: worst :math:`|I - I_t|/|I_t|` over band and box."""
    return evaluate(design, box_corners(design.sea, uncertainty or {}), band_hz).error


