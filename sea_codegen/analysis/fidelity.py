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

from sea_codegen.design import HARDWARE_SCALED, Design, Hardware
from sea_codegen.errors import GainError, SeaCodegenError
from sea_codegen.gen import law_formulas
from sea_codegen.numeric import baked
from sea_codegen.params import SeaParams, box_corners
from sea_codegen.sim.loop import (
    Loop,
    Sensors,
    actuated_loop,
    assemble_loop,
    loop_impedance,
    loop_radii,
)
from sea_codegen.sim.loop_noise import predict_noise_and_jitter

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


def _merged(grid: np.ndarray, extra: Sequence[float], lo: float, hi: float) -> np.ndarray:
    """``grid`` with the ``extra`` frequencies inside [lo, hi] added (sorted)."""
    inside = [w for w in extra if lo <= w <= hi]
    return np.unique(np.concatenate([grid, inside])) if inside else grid


@functools.lru_cache(maxsize=64)
def _grids(band_hz: tuple[float, float], Ts: float, extra: tuple[float, ...] = ()
           ) -> tuple[np.ndarray, np.ndarray]:
    """(task band, band + Nyquist grid) [rad/s] of :func:`evaluate`, with the ``extra``
    frequencies [rad/s] of the tuner (in the band, or up to Nyquist), built once
    (read-only)."""
    wb = _band(band_hz)
    wb = _merged(wb, extra, wb[0], wb[-1])
    wn = _nyquist_grid(Ts)
    both = np.concatenate([wb, _merged(wn, extra, wn[0], wn[-1])])
    wb.setflags(write=False)
    both.setflags(write=False)
    return wb, both


@functools.lru_cache(maxsize=64)
def _band_target(M_l: float, k_des: float, b: float, band_hz: tuple[float, float], Ts: float,
                 extra: tuple[float, ...] = ()) -> tuple[np.ndarray, np.ndarray]:
    """(:math:`I_t`, :math:`|I_t|`) on the task band of :func:`_grids` (read-only; the
    target of every candidate of one tuning, computed once)."""
    wb, _ = _grids(band_hz, Ts, extra)
    target = np.asarray(law_formulas.target_impedance(M_l, k_des, b, 1j * wb),
                        dtype=np.complex128)
    mag = np.abs(target)
    target.setflags(write=False)
    mag.setflags(write=False)
    return target, mag


def target_resonance(M_l: float, k_des: float) -> float:
    """The angular frequency [rad/s] where the target's magnitude is least,
    :math:`\\sqrt{k_{des}/M_l}` (``M_l`` [kg], ``k_des`` [N/m]): there :math:`|I_t| = b`,
    and the relative error of a rendered impedance is largest."""
    return math.sqrt(k_des / M_l)


def rho_limit(design: Design, margin: float = RHO_MARGIN) -> float:
    """The default largest spectral radius of a tuning: ``1 - margin (1 - rho_target)``
    with ``rho_target`` the spectral radius of the target's load mode
    :math:`M_l s^2 + b s + k_{des}` sampled at Ts."""
    c = design.require_controller()
    b = design.sea.B_l if c.b_des is None else c.b_des
    poles = np.roots([design.sea.M_l, b, c.k_des])
    rho_target = float(np.max(np.abs(np.exp(poles * design.Ts))))
    if rho_target >= 1.0:  # an undamped target: no decay to keep a fraction of
        u = design.sea.kind
        raise GainError(u.words(f"the target M_l s^2 + b s + k_des has no damping (b = {b:g} "
                        f"{u.damping}{', the load damping B_l' if c.b_des is None else ''}), "
                        "so the "
                        "tuner's stability margin (every mode decaying at least half as fast "
                        "as the target's) is void: give the load damping B_l > 0 (a real load "
                        "has some: identify it), a damped target (b_des > 0), or P and D"))
    return 1.0 - margin * (1.0 - min(rho_target, 1.0))


def split_uncertainty(uncertainty: dict[str, float]) -> tuple[dict[str, float],
                                                             dict[str, float]]:
    """(the five parameters' part, the actuator's part) of a box of relative errors: the
    first for :func:`~sea_codegen.params.box_corners` (the controller's beliefs), the
    second, :data:`~sea_codegen.design.HARDWARE_SCALED`, for
    :meth:`~sea_codegen.design.Hardware.corners` (the true actuator's delay and force
    loop, which today's controller does not model)."""
    sea = {n: u for n, u in uncertainty.items() if n not in HARDWARE_SCALED}
    return sea, {n: u for n, u in uncertainty.items() if n in HARDWARE_SCALED}


def box(design: Design, uncertainty: dict[str, float]
        ) -> tuple[list[SeaParams], list[Hardware]]:
    """The believed parameter sets and the true actuators of ``uncertainty`` around
    ``design`` (:func:`split_uncertainty`): the nominal of each first."""
    sea, hw = split_uncertainty(uncertainty)
    return box_corners(design.sea, sea), design.hardware.corners(hw, design.Ts)


def _loops(candidate: Design, design: Design, hardware: Sequence[Hardware],
           sensors: Sensors | None, gains: np.ndarray | None) -> list[Loop]:
    """The loops of ``candidate``'s controller on the true plant ``design.sea`` with each
    true actuator of ``hardware``: the ideal loop assembled once, then
    :func:`~sea_codegen.sim.loop.actuated_loop` (the ideal actuator: that loop)."""
    if candidate.hardware.delay > 0.0 and candidate.require_controller().is_seff:
        # a step that knows the delay: its loop on each actuator (sim.loop.delay_aware_loop)
        return [assemble_loop(candidate, plant=design.sea, sensors=sensors, gains=gains,
                              hardware=hw) for hw in hardware]
    loop = assemble_loop(candidate, plant=design.sea, sensors=sensors, gains=gains,
                         hardware=Hardware())
    return [actuated_loop(loop, design.sea, hw) for hw in hardware]


def evaluate(design: Design, believed: Sequence[SeaParams], band_hz: tuple[float, float],
             noise: bool = False, sensors: Sensors | None = None,
             radius: Callable[[Design], float] | None = None,
             gain_margin: float = 1.0, extra: tuple[float, ...] = (),
             hardware: Sequence[Hardware] | None = None) -> Evaluation:
    """Objective and constraints of ``design``'s tuning: its controller built for each
    believed parameter set, on the true plant ``design.sea`` with each true actuator of
    ``hardware`` (default: ``design.hardware`` alone; :meth:`~sea_codegen.design.Hardware.
    corners`). ``radius`` adds the spectral radius of another loop of the nominal design
    (e.g. a loop in contact); ``gain_margin`` > 1 adds the nominal loops with the gains
    scaled by it and by its inverse; ``noise`` the noise of the nominal loop
    (:func:`with_noise`); ``extra`` frequencies [rad/s] join the grids."""
    ev, loop = evaluate_loop(design, believed, band_hz, sensors, radius, gain_margin, extra,
                             hardware)
    return with_noise(ev, loop) if noise else ev


def evaluate_loop(design: Design, believed: Sequence[SeaParams],
                  band_hz: tuple[float, float], sensors: Sensors | None = None,
                  radius: Callable[[Design], float] | None = None,
                  gain_margin: float = 1.0, extra: tuple[float, ...] = (),
                  hardware: Sequence[Hardware] | None = None
                  ) -> tuple[Evaluation, Loop | None]:
    """:func:`evaluate` without the noise, and the nominal loop (``believed[0]``'s on
    ``hardware[0]``) when every loop was stable (None otherwise: then there is no noise to
    add). The grids are :data:`_N_BAND` points over the band and :data:`_N_PASSIVE` up to
    Nyquist, with ``extra`` [rad/s]: :func:`verify` checks an answer densely."""
    band = (float(band_hz[0]), float(band_hz[1]))
    wb, grid = _grids(band, design.Ts, extra)
    c = design.require_controller()
    # target_impedance(design, wb) and its magnitude
    target, target_mag = _band_target(design.sea.M_l, c.k_des,
                                      design.sea.B_l if c.b_des is None else c.b_des, band,
                                      design.Ts, extra)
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
            K = baked.gains(candidate)
            loops = ([assemble_loop(candidate, plant=design.sea, sensors=sensors, gains=K)]
                     if hardware is None else _loops(candidate, design, hardware, sensors, K))
        except SeaCodegenError:
            return Evaluation(math.inf, math.inf, -math.inf, math.nan, math.nan), None
        for j, loop in enumerate(loops):
            rho = loop.spectral_radius
            if i == j == 0 and radius is not None:
                rho = max(rho, radius(candidate))
            if i == j == 0 and gain_margin > 1.0 and rho < 1.0:
                for r in loop_radii(candidate, design.sea, None,
                                    (gain_margin, 1.0 / gain_margin), K,
                                    None if hardware is None else hardware[0]):
                    rho = max(rho, r)
            rho_max = max(rho_max, rho)
            if rho >= 1.0:
                return Evaluation(math.inf, rho_max, -math.inf, math.nan, math.nan), None
            I = loop_impedance(loop, design.sea, grid)
            error = max(error, float((np.abs(I[:len(wb)] - target) / target_mag).max()))
            re_min = min(re_min, float(I.real.min()))
            if i == j == 0:
                nominal = loop
    return Evaluation(error, rho_max, re_min, math.nan, math.nan), nominal


_N_CHECK_BAND = 400
_N_CHECK = 1500
_ZOOMS, _ZOOM_POINTS, _MINIMA = 4, 17, 3


@dataclass(frozen=True)
class Verified:
    """A tuning checked on dense grids with the extremes refined (:func:`verify`)."""

    error: float
    """Worst relative impedance error over band and box (inf: unstable somewhere)."""
    error_hz: float
    """Where it is [Hz] (nan: unstable)."""
    re_min: float
    """Smallest Re I(jw) up to Nyquist over the box [N s/m] (-inf: unstable)."""
    re_min_hz: float
    """Where it is [Hz] (nan: unstable)."""


def _least(f: Callable[[np.ndarray], np.ndarray], w: np.ndarray, v: np.ndarray
           ) -> tuple[float, float]:
    """The least value of ``f`` [rad/s -> values] near the smallest local minima of its
    samples ``v`` on the grid ``w``: each bracket zoomed in :data:`_ZOOMS` times."""
    inner = np.flatnonzero((v[1:-1] <= v[:-2]) & (v[1:-1] <= v[2:])) + 1
    starts = np.concatenate([inner, [0, len(v) - 1]])
    best = int(np.argmin(v))
    w_best, v_best = float(w[best]), float(v[best])
    for i in starts[np.argsort(v[starts], kind="stable")[:_MINIMA]]:
        lo, hi = w[max(i - 1, 0)], w[min(i + 1, len(w) - 1)]
        for _ in range(_ZOOMS):
            pts = np.linspace(lo, hi, _ZOOM_POINTS)
            vals = f(pts)
            j = int(np.argmin(vals))
            if vals[j] < v_best:
                w_best, v_best = float(pts[j]), float(vals[j])
            lo, hi = pts[max(j - 1, 0)], pts[min(j + 1, _ZOOM_POINTS - 1)]
    return w_best, v_best


def verify(design: Design, believed: Sequence[SeaParams], band_hz: tuple[float, float],
           sensors: Sensors | None = None, hardware: Sequence[Hardware] | None = None
           ) -> Verified:
    """The objective and the passivity margin of :func:`evaluate`, checked densely.

    The tuner's grids (:data:`_N_BAND` points over the band, :data:`_N_PASSIVE` up to
    Nyquist) can step over a narrow extreme: the target's own resonance
    (:func:`target_resonance`), a lightly damped loop mode. Here each loop is evaluated on
    :data:`_N_CHECK_BAND` log points over the band (and the target's resonance) and
    :data:`_N_CHECK` up to Nyquist, and the smallest local minima of
    :math:`\\Re\\{I\\}` and of :math:`-|I - I_t|/|I_t|` are refined by zooming into their
    brackets, to about 1e-5 of a grid step.

    Parameters
    ----------
    design : Design
        With a tuned controller; ``design.sea`` is the true plant.
    believed : sequence of SeaParams
        The parameter sets the controller is built for (the box).
    band_hz : (float, float)
        The task band [Hz].
    sensors : Sensors, optional
        As :func:`evaluate` (the loop's sensors; default the paper's).
    hardware : sequence of Hardware, optional
        The true actuators (default: ``design.hardware`` alone), as :func:`evaluate`.

    Returns
    -------
    Verified
        The worst error and the least Re I over the box, and where they are.
    """
    c = design.require_controller()
    b = design.sea.B_l if c.b_des is None else c.b_des
    wb, wn = dense_grids(band_hz, design.Ts, design.sea.M_l, c.k_des)
    out = Verified(0.0, math.nan, math.inf, math.nan)
    for ctrl in dict.fromkeys(believed):
        candidate = design if ctrl == design.sea else design.replace(sea=ctrl)
        try:
            loops = ([assemble_loop(candidate, plant=design.sea, sensors=sensors)]
                     if hardware is None else _loops(candidate, design, hardware, sensors,
                                                     None))
        except SeaCodegenError:
            return Verified(math.inf, math.nan, -math.inf, math.nan)
        for loop in loops:
            if loop.spectral_radius >= 1.0:
                return Verified(math.inf, math.nan, -math.inf, math.nan)
            v = verify_loop(loop, design.sea, c.k_des, b, wb, wn)
            out = Verified(*max((out.error, out.error_hz), (v.error, v.error_hz)),
                           *min((out.re_min, out.re_min_hz), (v.re_min, v.re_min_hz)))
    return out


def dense_grids(band_hz: tuple[float, float] | None, Ts: float, M_l: float, k_des: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """(band, up to Nyquist) [rad/s] of :func:`verify`: :data:`_N_CHECK_BAND` log points
    over the band (none for ``band_hz`` None) with the target's resonance
    (:func:`target_resonance` of ``M_l`` [kg], ``k_des`` [N/m]) when inside it, and
    :data:`_N_CHECK` log points from 0.1 rad/s to 0.999 of Nyquist."""
    wn = np.logspace(-1, math.log10(0.999 * math.pi / Ts), _N_CHECK)
    if band_hz is None:
        return np.zeros(0), wn
    lo, hi = 2 * math.pi * float(band_hz[0]), 2 * math.pi * float(band_hz[1])
    wb = _merged(np.logspace(math.log10(lo), math.log10(hi), _N_CHECK_BAND),
                 [target_resonance(M_l, k_des)], lo, hi)
    return wb, wn


def verify_loop(loop: Loop, plant: SeaParams, k_des: float, b: float, wb: np.ndarray,
                wn: np.ndarray) -> Verified:
    """:func:`verify` of one stable loop on ``plant``, against the target
    :math:`M_l s + b + k_{des}/s`, on the grids ``wb`` (band) and ``wn`` (up to Nyquist)
    [rad/s] (:func:`dense_grids`) with the extremes refined (an empty ``wb``: the error is
    nan)."""

    def re(w: np.ndarray) -> np.ndarray:
        return loop_impedance(loop, plant, w).real

    def neg_error(w: np.ndarray) -> np.ndarray:
        target = np.asarray(law_formulas.target_impedance(plant.M_l, k_des, b, 1j * w),
                            dtype=np.complex128)
        return -np.abs(loop_impedance(loop, plant, w) - target) / np.abs(target)

    re_w, re_min = _least(re, wn, re(wn))
    if not wb.size:  # no band: the margin alone
        return Verified(math.nan, math.nan, re_min, re_w / (2 * math.pi))
    error_w, neg = _least(neg_error, wb, neg_error(wb))
    return Verified(-neg, error_w / (2 * math.pi), re_min, re_w / (2 * math.pi))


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
    """The objective of a tuned design: worst :math:`|I - I_t|/|I_t|` over band and box
    (:func:`box`: the actuator's delay and force loop too), on the tuner's grid and
    checked densely (:func:`verify`), the larger."""
    believed, hardware = box(design, uncertainty or {})
    return max(evaluate(design, believed, band_hz, hardware=hardware).error,
               verify(design, believed, band_hz, hardware=hardware).error)
