"""One tuning, for fidelity: P, D that make the implemented loop render the impedance the
user asked for (``sea-codegen tune``, and the default tuning of every simulation).

The objective is the rendered impedance of the *implemented* loop
(:func:`sea_codegen.sim.loop.sampled_impedance`: sampled at Ts, with the Kalman filter of
the design's noise specification or the derivative filters of BIC / BIC-AF) against the
target :math:`I_t(s) = M_l s + b + k_{des}/s` (``b = b_des``, or ``B_l`` for a spring):

.. math::

    J = \\max_{\\Delta \\in \\text{box}}\\ \\max_{f \\in \\text{band}}
        \\frac{|I_\\Delta(j2\\pi f) - I_t(j2\\pi f)|}{|I_t(j2\\pi f)|}

over the task band (default 0.1-10 Hz) and over the uncertainty box (the controller built
for every corner of the relative errors, :func:`~sea_codegen.params.box_corners`,
running on the nominal plant), subject to

(a) stability with a margin: spectral radius <= ``rho_max`` at every point of the box;
    by default (:func:`rho_limit`) every mode of the loop must decay at least half as fast
    as the target's own load mode :math:`M_l s^2 + b s + k_{des}` (which the loop renders
    and cannot beat); and a gain margin: the nominal loop stays within that limit with
    every gain scaled by ``gain_margin`` (default 1.25) and by its inverse. Without it the
    objective, nearly flat in the motor mode's frequency, drives the search to the edge of
    stability, where the loop amplifies the encoder's quantisation by orders of magnitude
    and the simulated impedance no longer follows the frequency response;
(b) passivity up to Nyquist over the box, :math:`\\Re\\{I(j\\omega)\\} \\ge 0` (on by
    default; ``passive=False`` drops it);
(c) optionally, noise budgets (:func:`sea_codegen.sim.loop_noise.noise_covariance`, nominal
    loop, the sensors of :class:`~sea_codegen.sim.loop.Sensors`): the RMS motor force from
    the sensor noises <= ``u_noise_max`` [N], the RMS load position they drive (the load's
    jitter) <= ``x_noise_max`` [m]. Both are reported in any case.

Fidelity is nearly flat in the motor mode's frequency while the noise gain grows by orders
of magnitude, so a second stage picks, among the feasible tunings whose objective is
within a slack of the best (``fidelity_slack``), the one with the least RMS motor force
from the sensor noises.

The search variables are the motor mode :math:`M_m s^2 + (B_m + D)s + (k + P)` -- its
natural frequency ``f_motor`` [Hz] and damping ratio ``zeta``, which map one to one onto
(P, D) (:func:`~sea_codegen.numeric.gains.default_tuning`) -- and, as an option, the
estimator's ``force_psd`` (a factor on the design's). A coarse grid in log coordinates
(:func:`~sea_codegen.numeric.search.minimize_on_grid`), then bounded Nelder-Mead from its
best point (:func:`~sea_codegen.numeric.search.minimize_nelder_mead`; both give the
iterates of :mod:`scipy.optimize`'s brute and minimize, bit for bit); the constraints
enter as penalties that exceed any feasible objective, so a feasible design always wins.
An answer within 2 % (in log coordinates) of a search bound is reported
(``on_boundary``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from sea_codegen.analysis.fidelity import (
    DEFAULT_BAND_HZ,
    Evaluation,
    Verified,
    box,
    evaluate,
    evaluate_loop,
    f_motor_bounds,
    rho_limit,
    target_impedance,
    target_resonance,
    verify,
    with_noise,
    worst_error,
)
from sea_codegen.analysis.tuning.fallback import BAND_TOLERANCE, Fallback, free_gains
from sea_codegen.analysis.tuning.outcome import Limits, TuneResult, refusal_reason
from sea_codegen.design import Controller, Design
from sea_codegen.errors import GainError, SimulationError
from sea_codegen.laws import SEFF_SPRING, Law, law_named
from sea_codegen.numeric.gains import default_tuning
from sea_codegen.numeric.search import minimize_nelder_mead, minimize_on_grid
from sea_codegen.params import FIELDS, SeaParams
from sea_codegen.sim.loop import Loop

__all__ = ["DEFAULT_BAND_HZ", "NoiseBudget", "TuneAnswer", "TuneOptions", "TuneResult",
           "Tuner", "default_tuning", "target_impedance", "tune", "tune_request", "tuned",
           "tuned_design", "worst_error"]

FIDELITY_SLACK = 1e-3
"""Default fidelity slack of the noise stage: the quietest design whose objective is within
max(10 % of the best, 0.1 % of |I_t|) of the best one is chosen."""
GAIN_MARGIN = 1.25
"""Default gain margin: the loop stays stable (within the spectral-radius limit) with the
gains scaled by 1.25 and by 1/1.25."""
ZETA_BOUNDS: tuple[float, float] = (0.1, 10.0)
"""Search range of the motor-mode damping ratio."""
PSD_FACTOR_BOUNDS: tuple[float, float] = (1e-3, 1e3)
"""Search range of the factor on the estimator's force_psd (``tune_force_psd``)."""
_GRID = (9, 7, 5)
_INFEASIBLE = 1e3
_EXCHANGES = 3
"""At most this many searches again with the frequencies the dense check adds."""
_MISSED = 1e-2
"""The dense check's error counts as missed above (1 + this) times the grids'."""
_CLUSTER = tuple(1 + 0.005 * i for i in range(-10, 11))
"""The frequencies a missed extreme adds, relative to it (±5 % in steps of 0.5 %)."""
_FLOOR = 1e-4
"""After the dense check found Re I < 0 between the grid points, the grids' least Re I must
be at least this fraction of the penalties' scale (the target's damping b, at least
1e-3 sqrt(k_des M_l))."""


def _controller_for_tuning(design: Design) -> Controller:
    c = design.controller
    if c is None:
        raise GainError("tune needs k_des: give --k-des or a [controller] table")
    if not (math.isfinite(c.k_des) and c.k_des > 0):
        raise GainError(f"k_des must be finite and > 0 {c.actuator.stiffness}, got "
                        f"{c.k_des!r}")
    return c


@dataclass(frozen=True)
class NoiseBudget:
    """The optional noise budgets of a tuning (:func:`sea_codegen.sim.loop.
    noise_covariance`, nominal loop).

    Attributes
    ----------
    u_max : float or None
        Budget of the RMS motor force from the sensor noises [N] (None: none).
    x_max : float or None
        Limit of the load's noise-driven jitter, RMS position [m] (None: none).
    """

    u_max: float | None = None
    x_max: float | None = None


@dataclass(frozen=True)
class TuneOptions:
    """The constraints and knobs of a tuning besides the design, band, box and noise
    budgets (the parameters of :func:`tune` of the same names).

    Attributes
    ----------
    passive : bool
        Require :math:`\\Re\\{I(j\\omega)\\} \\ge 0` [N s/m] up to Nyquist over the box.
    tune_force_psd : bool
        Search the estimator's force_psd too (SEFF).
    rho_max : float or None
        Largest accepted spectral radius, in (0, 1); None: :func:`rho_limit`.
    gain_margin : float
        >= 1: the nominal loop meets the limit with the gains scaled by it and its inverse.
    fidelity_slack : float
        The noise stage's slack on the objective (relative, 0.001 = 0.1 %).
    radius : callable or None
        The spectral radius of another loop of a candidate that must be stable as well.
    progress : callable or None
        Called with a line of text at each stage.
    """

    passive: bool = True
    tune_force_psd: bool = False
    rho_max: float | None = None
    gain_margin: float = GAIN_MARGIN
    fidelity_slack: float = FIDELITY_SLACK
    radius: Callable[[Design], float] | None = None
    progress: Callable[[str], None] | None = None


_Seen = tuple[np.ndarray, float, Evaluation]
_Missed = list[tuple[float, str]]


@dataclass(eq=False)
class Tuner:
    """One tuning problem (see the module) and the state of its search.

    The problem is the typed parts given; :meth:`run` solves it, a method per stage:
    :meth:`grid` (the coarse grid), :meth:`local` (bounded Nelder-Mead, then
    :meth:`quietest`, the noise stage), :meth:`check` (the dense check over the box) and
    :meth:`widen` (the frequencies the check adds to the grids), :meth:`result`; the
    free-gains fallback of ``sea-codegen tune`` is :meth:`fallback`. A Tuner is used for
    one :meth:`run` (its state is the search's).

    Attributes
    ----------
    design : Design
        The actuator (the true plant), estimator and Ts, with a controller whose law and
        target (``k_des`` [N/m], ``b_des`` [N s/m]) are kept; its P, D are ignored.
    band_hz : (float, float)
        Task band [Hz] of the objective, 0 < low < high <= Nyquist.
    uncertainty : dict of str to float
        Relative errors of the controller's parameters (each in [0, 1)).
    noise : NoiseBudget
        The noise budgets [N], [m].
    options : TuneOptions
        The other constraints and knobs.
    evaluations : int
        Objective evaluations so far.
    floor : float
        The least Re I on the grids a passive candidate needs [N s/m] (0, or a margin
        after the dense check found Re I < 0 between the grid points).
    extra : list of float
        Frequencies [rad/s] the grids add: the target's resonance (in the band), then the
        extremes the dense check finds between the grid points.
    """

    design: Design
    band_hz: tuple[float, float] = DEFAULT_BAND_HZ
    uncertainty: dict[str, float] = field(default_factory=dict)
    noise: NoiseBudget = field(default_factory=NoiseBudget)
    options: TuneOptions = field(default_factory=TuneOptions)
    evaluations: int = field(init=False, default=0)
    floor: float = field(init=False, default=0.0)
    extra: list[float] = field(init=False, default_factory=list)

    def __post_init__(self) -> None:
        """Check the request (the order of the messages is the tuner's) and set up the
        search: the box, the limit, the bounds, the memo."""
        o = self.options
        self.controller = c = _controller_for_tuning(self.design)
        self.believed, hardware = box(self.design, self.uncertainty)
        # the true actuators when the box covers the delay or the force loop (None: the
        # design's alone, the loops as without a [hardware] box)
        self.hardware = hardware if len(hardware) > 1 else None
        self.nyq = 0.5 / self.design.Ts
        lo_hz, hi_hz = (float(self.band_hz[0]), float(self.band_hz[1]))
        if not (math.isfinite(lo_hz) and math.isfinite(hi_hz) and 0 < lo_hz < hi_hz <= self.nyq):
            raise GainError(f"band must satisfy 0 < low < high <= {self.nyq:g} Hz (Nyquist), "
                            f"got {lo_hz:g}-{hi_hz:g} Hz")
        self.band_hz = (lo_hz, hi_hz)
        u_max, x_max = self.noise.u_max, self.noise.x_max
        if u_max is not None and not (math.isfinite(u_max) and u_max > 0):
            raise GainError(f"u_noise_max must be finite and > 0 {c.actuator.force}, got "
                            f"{u_max!r}")
        self.x_limit = math.inf if x_max is None else float(x_max)
        if not self.x_limit > 0:
            raise GainError(f"x_noise_max must be > 0 m, got {x_max!r}")
        if not (math.isfinite(o.gain_margin) and o.gain_margin >= 1.0):
            raise GainError(f"gain_margin must be finite and >= 1, got {o.gain_margin!r}")
        self.limit = rho_limit(self.design) if o.rho_max is None else float(o.rho_max)
        if not (0.0 < self.limit < 1.0):
            raise GainError(f"rho_max must be in (0, 1), got {o.rho_max!r}")
        self.search_psd = o.tune_force_psd and c.is_seff
        self.order = c.law.force_order
        self.psd0 = self.design.estimator.force_psd_for(self.order)
        f_lo, f_hi = f_motor_bounds(self.design.Ts)
        self.bounds = [(math.log10(f_lo), math.log10(f_hi)),
                       (math.log10(ZETA_BOUNDS[0]), math.log10(ZETA_BOUNDS[1]))]
        if self.search_psd:
            self.bounds.append((math.log10(PSD_FACTOR_BOUNDS[0]),
                                math.log10(PSD_FACTOR_BOUNDS[1])))
        self.scale = max(self.design.sea.B_l if c.b_des is None else c.b_des,
                         1e-3 * math.sqrt(c.k_des * self.design.sea.M_l))
        self.budgets = u_max is not None or math.isfinite(self.x_limit)
        # the evaluations of this search by point (the same x comes back: brute's best as
        # Nelder-Mead's start, the noise stage's candidates), with the nominal loop for the
        # noise a point evaluated without it may need later (the same numbers as afresh)
        self.memo: dict[bytes, tuple[Evaluation, Loop | None]] = {}
        self.noisy: dict[bytes, Evaluation] = {}
        self.seen: list[_Seen] = []
        w_r = target_resonance(self.design.sea.M_l, c.k_des)
        if 2 * math.pi * lo_hz < w_r < 2 * math.pi * hi_hz:
            self.extra.append(w_r)

    def _progress(self, line: str) -> None:
        if self.options.progress is not None:
            self.options.progress(line)

    def candidate(self, x: Sequence[float] | np.ndarray) -> Design:
        """The design at search point ``x`` (log10 f_motor [Hz], log10 zeta[, log10 of the
        force_psd factor])."""
        d0 = self.design
        P, D = default_tuning(d0.sea, 10.0 ** x[0], 10.0 ** x[1])
        d = d0.with_controller(self.controller.retuned(P, D))
        if self.search_psd:
            d = d.replace(estimator=replace(d0.estimator, force_psd=self.psd0 * 10.0 ** x[2]))
        return d

    def evaluation(self, x: Sequence[float] | np.ndarray, noise: bool) -> Evaluation:
        """The evaluation of ``x`` over the box (from the memo when met before), with the
        sensor noises when ``noise``."""
        key = np.array(x, dtype=float).tobytes()
        if key not in self.memo:
            self.memo[key] = evaluate_loop(self.candidate(x), self.believed, self.band_hz,
                                           radius=self.options.radius,
                                           gain_margin=self.options.gain_margin,
                                           extra=tuple(self.extra), hardware=self.hardware)
        ev, loop = self.memo[key]
        if not noise:
            return ev
        if key not in self.noisy:
            self.noisy[key] = with_noise(ev, loop)
        return self.noisy[key]

    def penalised(self, x: Sequence[float] | np.ndarray, noise: bool | None = None
                  ) -> tuple[float, Evaluation]:
        """(objective with the constraints' penalties, the evaluation) at ``x``; ``noise``
        defaults to whether there are noise budgets. Every call counts and is remembered
        (:attr:`seen`, for the noise stage)."""
        self.evaluations += 1
        ev = self.evaluation(x, self.budgets if noise is None else noise)
        total = self._penalty(ev)
        self.seen.append((np.array(x, dtype=float), total, ev))
        return total, ev

    def _penalty(self, ev: Evaluation) -> float:
        if not math.isfinite(ev.error):
            return 10 * _INFEASIBLE + min(ev.rho, 10.0)
        limit, u_max = self.limit, self.noise.u_max
        penalty = 0.0
        if ev.rho > limit:
            penalty += _INFEASIBLE * (1.0 + (ev.rho - limit) / (1.0 - limit))
        if self.options.passive and ev.re_min < self.floor:
            penalty += _INFEASIBLE * (1.0 + min((self.floor - ev.re_min) / self.scale, 1e3))
        if ev.x_noise > self.x_limit:
            penalty += _INFEASIBLE * (1.0 + min(math.log10(ev.x_noise / self.x_limit), 1e3))
        if u_max is not None and ev.u_noise > u_max:
            penalty += _INFEASIBLE * (1.0 + min(math.log10(ev.u_noise / u_max), 1e3))
        return min(ev.error, _INFEASIBLE - 1.0) + penalty

    def objective(self, x: np.ndarray) -> float:
        """The penalised objective at ``x`` (what the searches minimise)."""
        return self.penalised(x)[0]

    def grid(self) -> np.ndarray:
        """The search stage: the best point of a coarse grid in log coordinates."""
        actuators = ("" if self.hardware is None
                     else f" on {len(self.hardware)} actuators (delay, force loop)")
        self._progress(f"tune: grid of {math.prod(_GRID[:len(self.bounds)])} motor modes, "
                       f"{len(self.believed)} parameter set(s){actuators}")
        ranges = tuple(slice(lo, hi + 1e-12, (hi - lo) / (n - 1))
                       for (lo, hi), n in zip(self.bounds, _GRID, strict=False))
        return minimize_on_grid(self.objective, ranges).x

    def local(self, x0: np.ndarray) -> np.ndarray:
        """The refine stage: bounded Nelder-Mead from ``x0``, then :meth:`quietest`."""
        self._progress("tune: local search (bounded Nelder-Mead)")
        res = minimize_nelder_mead(self.objective, x0, self.bounds, xatol=1e-3, fatol=1e-6,
                                   maxiter=200)
        x = res.x if res.fun <= self.objective(x0) else x0
        total, ev = self.penalised(x)
        if total < _INFEASIBLE and self.options.fidelity_slack > 0:
            x = self.quietest(x, ev)
        return x

    def quietest(self, x: np.ndarray, ev: Evaluation) -> np.ndarray:
        """The noise stage: the quietest design whose fidelity is within the slack of the
        best one ``x`` (the objective is nearly flat where the noise gain grows by orders of
        magnitude)."""
        tol = ev.error + max(0.1 * ev.error, self.options.fidelity_slack)

        def noise(x: np.ndarray) -> float:
            total, e = self.penalised(x, True)
            if total >= _INFEASIBLE:
                return total
            over = max(e.error - tol, 0.0)
            quiet = math.log10(max(e.u_noise, 1e-300))
            return quiet + (_INFEASIBLE * (1.0 + over) if over > 0 else 0.0)

        self._progress(f"tune: the quietest design within {100 * tol:.3g} % (bounded "
                       "Nelder-Mead)")
        near = [s[0] for s in self.seen if s[1] < _INFEASIBLE and s[2].error <= tol]
        x1 = min(near, key=noise) if near else x
        res = minimize_nelder_mead(noise, x1, self.bounds, xatol=1e-3, fatol=1e-4,
                                   maxiter=150)
        return res.x if noise(res.x) < noise(x) else x

    def check(self, x: np.ndarray) -> tuple[Evaluation, Design, Verified, _Missed]:
        """The dense check of ``x`` over the box: (its evaluation with the noises, its
        design, the check, what the grids stepped over: (frequency [Hz], what) pairs)."""
        ev = self.penalised(x, True)[1]
        best = self.candidate(x)
        checked = verify(best, self.believed, self.band_hz, hardware=self.hardware)
        missed = []
        if checked.error > ev.error * (1 + _MISSED):
            missed.append((checked.error_hz, f"an error of {100 * checked.error:.3g} %"))
        if self.options.passive and checked.re_min < 0 <= ev.re_min:
            missed.append((checked.re_min_hz, f"Re I = {checked.re_min:.3g} "
                                              f"{self.design.sea.kind.damping}"))
        return ev, best, checked, missed

    def widen(self, missed: _Missed, ev: Evaluation, checked: Verified) -> None:
        """After the dense check found ``missed`` extremes: their neighbourhoods join the
        grids (the extreme moves with the tuning), a passivity margin is kept on them when
        Re I < 0 was missed, and the search's memo starts afresh."""
        self._progress("tune: the dense check finds " + " and ".join(
            f"{what} at {f:.4g} Hz" for f, what in missed)
            + ", between the grid points: the search again, with it")
        if self.options.passive and checked.re_min < 0 <= ev.re_min:
            # Re I can sit at 0 over a broad band: keep a margin on the grids
            self.floor = _FLOOR * self.scale
        self.extra += [2 * math.pi * f * r for f, _ in missed for r in _CLUSTER]
        self.memo.clear()
        self.noisy.clear()
        self.seen.clear()

    def run(self) -> TuneResult:
        """Solve the problem: the grid, then the local search and the dense check until the
        check finds nothing the grids missed (:meth:`refine`). Where that ends with no
        feasible design after the check added frequencies, the grid runs again with them
        and is refined in turn (the local search starts from the point the first grid
        chose, which the added frequencies can make infeasible far from the feasible
        region: BIC at 1.25k on the simulation preset was refused, best Re I -0.085 N s/m,
        where ``passive-limit`` finds a passive tuning); the second is kept if it is
        accepted, else the first refusal stands."""
        first = self.result(*self.refine(self.grid()))
        if not first.reason or not self.extra:
            return first
        self._progress("tune: the dense check refuses the design near the first grid's "
                       "choice: the grid again, with the frequencies the check added")
        again = self.result(*self.refine(self.grid()))
        return first if again.reason else again

    def refine(self, x: np.ndarray) -> tuple[np.ndarray, Evaluation, Design, Verified]:
        """The local search from ``x`` and the dense check, again while the check finds
        what the grids missed (at most ``_EXCHANGES`` times): (the point, its evaluation,
        its design, its dense check)."""
        for exchange in range(_EXCHANGES + 1):
            x = self.local(x)
            # the grids can step over a narrow extreme: check densely; where the check
            # finds the error or the passivity margin worse, its frequency joins the grids
            # and the local search runs again (at most _EXCHANGES times)
            ev, best, checked, missed = self.check(x)
            if not missed or exchange == _EXCHANGES or not math.isfinite(checked.error):
                break
            self.widen(missed, ev, checked)
        return x, ev, best, checked

    def result(self, x: np.ndarray, ev: Evaluation, best: Design, checked: Verified
               ) -> TuneResult:
        """The :class:`TuneResult` of the point ``x`` found (``ev`` its evaluation,
        ``best`` its design, ``checked`` its dense check)."""
        c, band, passive = self.controller, self.band_hz, self.options.passive
        ev = replace(ev, error=max(ev.error, checked.error),
                     re_min=min(ev.re_min, checked.re_min))
        bc = best.require_controller()
        assert bc.P is not None and bc.D is not None
        stable = ev.rho <= self.limit
        is_passive = stable and ev.re_min >= 0
        limits = Limits(self.limit, passive, self.x_limit, self.noise.u_max)
        reason = refusal_reason(c, self.uncertainty, limits, stable, is_passive, ev,
                                self.nyq, self.design.hardware)
        nominal = ev.error if len(self.believed) == 1 and self.hardware is None else max(
            evaluate(best, self.believed[:1], band, extra=tuple(self.extra)).error,
            verify(best, self.believed[:1], band).error)
        return TuneResult(
            P=bc.P, D=bc.D, k_des=c.k_des, objective=ev.error, nominal_objective=nominal,
            band_hz=band, objective_hz=checked.error_hz, margin=ev.re_min,
            margin_hz=checked.re_min_hz, stable=stable, passive=is_passive,
            passivity_required=passive, rho_max=ev.rho, rho_limit=self.limit,
            u_noise=ev.u_noise, u_noise_max=self.noise.u_max, x_noise=ev.x_noise,
            x_noise_max=self.noise.x_max, gain_margin=self.options.gain_margin,
            f_motor_hz=float(10.0 ** x[0]), zeta=float(10.0 ** x[1]),
            force_psd=best.estimator.force_psd_for(self.order) if c.is_seff else None,
            on_boundary=self.on_boundary(x), evaluations=self.evaluations, reason=reason,
            design=best)

    def on_boundary(self, x: np.ndarray) -> tuple[str, ...]:
        """The search bounds ``x`` is within 2 % (in log coordinates) of."""
        names = ["f_motor", "zeta", "force_psd"]
        edge = []
        for i, (lo, hi) in enumerate(self.bounds):
            tol = 0.02 * (hi - lo)
            if x[i] - lo < tol:
                edge.append(f"{names[i]} lower bound")
            elif hi - x[i] < tol:
                edge.append(f"{names[i]} upper bound")
        return tuple(edge)

    def fallback_applies(self) -> bool:
        """The free-gains fallback runs for a seff-spring request over one uncertainty on
        all five parameters (:mod:`~sea_codegen.analysis.tuning.fallback`; an uncertainty
        of the actuator's delay or force loop besides)."""
        unc = {n: u for n, u in self.uncertainty.items() if n in FIELDS}
        return (self.controller.law is SEFF_SPRING and set(unc) == set(FIELDS)
                and len(set(unc.values())) == 1 and next(iter(unc.values())) > 0)

    def fallback(self, band_tolerance: float = BAND_TOLERANCE) -> Fallback:
        """The fallback ladder: no P, D holds over the box, so search the free gains too
        (:func:`~sea_codegen.analysis.tuning.fallback.free_gains`), the design's
        rendered band held to ``band_tolerance`` (relative, 0.1 = 10 %)."""
        return free_gains(self.design, self.uncertainty, self.band_hz, band_tolerance,
                          self._progress)


def tune(design: Design, uncertainty: dict[str, float] | None = None,
         band_hz: tuple[float, float] = DEFAULT_BAND_HZ, passive: bool = True,
         u_noise_max: float | None = None, x_noise_max: float | None = None,
         tune_force_psd: bool = False, rho_max: float | None = None,
         gain_margin: float = GAIN_MARGIN, fidelity_slack: float = FIDELITY_SLACK,
         radius: Callable[[Design], float] | None = None,
         progress: Callable[[str], None] | None = None) -> TuneResult:
    """Tune the design's controller for the impedance it asks for (see the module): the
    :meth:`Tuner.run` of these parts.

    Parameters
    ----------
    design : Design
        The actuator (the true plant), estimator and Ts, with a controller whose law and
        target (``k_des`` [N/m], ``b_des`` [N s/m]) are kept; its P, D are ignored.
    uncertainty : dict of str to float, optional
        Relative errors of the controller's parameters, e.g. ``{"k": 0.05}`` (each in
        [0, 1)); the objective and constraints hold over every corner of that box.
    band_hz : (float, float)
        Task band [Hz] of the objective, 0 < low < high <= Nyquist.
    passive : bool
        Require :math:`\\Re\\{I(j\\omega)\\} \\ge 0` up to Nyquist over the box.
    u_noise_max : float, optional
        Budget of the RMS motor force from the sensor noises [N].
    x_noise_max : float, optional
        Limit of the load's noise-driven jitter (RMS position) [m].
    tune_force_psd : bool
        Search the estimator's force_psd too (SEFF; a factor in 1e-3..1e3 of the design's).
    rho_max : float, optional
        Largest accepted spectral radius, in (0, 1); default :func:`rho_limit`.
    gain_margin : float
        >= 1: the nominal loop must also meet the limit with the gains scaled by it and by
        its inverse (1: no gain margin).
    fidelity_slack : float
        The noise stage: among the feasible designs whose objective is within
        ``max(0.1 J*, fidelity_slack)`` of the best ``J*``, the one with the smallest RMS
        motor force from the sensor noises is chosen (0: the most faithful, however
        noisy).
    radius : callable, optional
        The spectral radius of another loop of a candidate that must be stable as well
        (e.g. the loop in contact with an environment).
    progress : callable, optional
        Called with a line of text at each stage.

    Returns
    -------
    TuneResult
        The best tuning found, accepted or not (``reason`` says why not).

    Raises
    ------
    GainError
        For an invalid request (no controller, a bad band, budget or limit).
    """
    options = TuneOptions(passive=passive, tune_force_psd=tune_force_psd, rho_max=rho_max,
                          gain_margin=gain_margin, fidelity_slack=fidelity_slack,
                          radius=radius, progress=progress)
    return Tuner(design, band_hz, uncertainty or {}, NoiseBudget(u_noise_max, x_noise_max),
                 options).run()


@dataclass(frozen=True)
class TuneAnswer:
    """The answer of :func:`tune_request`.

    Attributes
    ----------
    result : TuneResult
        The P, D tuner's.
    fallback : Fallback or None
        The free-gains fallback's, when it ran (no P, D held over a uniform box).
    """

    result: TuneResult
    fallback: Fallback | None = None

    @property
    def design(self) -> Design | None:
        """The design the request returns: the tuner's when accepted, else the
        fallback's (None when neither holds)."""
        if self.fallback is not None:
            return self.fallback.best
        return self.result.design if self.result.accepted else None


def tune_request(design: Design, uncertainty: dict[str, float],
                 band_hz: tuple[float, float] = DEFAULT_BAND_HZ,
                 noise: NoiseBudget | None = None, options: TuneOptions | None = None,
                 robust: bool = True, band_tolerance: float = BAND_TOLERANCE) -> TuneAnswer:
    """What ``sea-codegen tune`` computes: :meth:`Tuner.run`, then, when it is refused for a
    seff-spring request over one uncertainty on all five parameters and ``robust``, the
    free-gains fallback (:meth:`Tuner.fallback`, the band held to ``band_tolerance``,
    relative).

    Parameters
    ----------
    design : Design
        The actuator, estimator and Ts with the controller whose target is kept.
    uncertainty : dict of str to float
        Relative errors of the controller's parameters (each in [0, 1)).
    band_hz : (float, float)
        Task band [Hz].
    noise : NoiseBudget, optional
        The noise budgets [N], [m] (default: none).
    options : TuneOptions, optional
        The other constraints and knobs (default :class:`TuneOptions`).
    robust : bool
        Whether the free-gains fallback may run.
    band_tolerance : float
        The fallback's largest worst relative error over the band without model error.

    Returns
    -------
    TuneAnswer
        The tuner's result and the fallback's, if it ran.
    """
    tuner = Tuner(design, band_hz, uncertainty, noise or NoiseBudget(),
                  options or TuneOptions())
    result = tuner.run()
    if result.accepted or not (robust and tuner.fallback_applies()):
        return TuneAnswer(result)
    return TuneAnswer(result, tuner.fallback(band_tolerance))


def tuned_design(design: Design, radius: Callable[[Design], float] | None = None,
                 **options: Any) -> Design:
    """The default tuning of every simulation: :func:`tune` without model errors
    (``options`` pass on), accepted when the loop is stable -- a design that cannot be made
    passive (e.g. BIC-AF at 2k at 1 kHz) is still simulated, with its best tuning.

    Raises
    ------
    SimulationError
        If no tuning gives a stable loop.
    """
    result = tune(design, radius=radius, **options)
    if not result.stable:
        c = result.design.require_controller()
        raise SimulationError(f"{c.kind} cannot render k_des = {result.k_des:g} "
                              f"{c.actuator.stiffness} stably: {result.reason}")
    return result.design


def tuned(law: Law | str, params: SeaParams, k_des: float, b_des: float | None = None,
          **design: Any) -> Design:
    """Shorthand: :func:`tuned_design` of a :class:`~sea_codegen.design.Design`
    for ``params`` with the controller ``law``, ``k_des`` [N/m] (and ``b_des`` [N s/m]);
    ``design`` passes ``estimator``/``Ts`` on, and ``bic_law``/``cutoff_hz``/``filter``/
    ``u_max`` to the controller."""
    ctrl_keys = {"bic_law", "cutoff_hz", "filter", "u_max"}
    ctrl = {k: v for k, v in design.items() if k in ctrl_keys}
    rest = {k: v for k, v in design.items() if k not in ctrl_keys}
    controller = Controller(law=law_named(law), k_des=k_des, b_des=b_des, **ctrl)
    return tuned_design(Design(params, controller, **rest))
