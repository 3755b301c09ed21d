"""How much model error a SEFF design tolerates in the implemented loop, and the design
that tolerates the most (``sea-codegen robustness``, issue 14).

The controller (Kalman filter and gains) believes a parameter set within a box of relative
errors :math:`\\pm\\delta` of the true plant on each of :math:`M_m, B_m, M_l, B_l, k`
independently (:func:`points`: the nominal point, the 32 corners and random draws). A
design is *robust at* :math:`\\delta` when at every point the sampled loop is stable with
the tuner's decay margin (spectral radius <= :func:`~sea_codegen.analysis.fidelity.
rho_limit`) and passive, :math:`\\Re\\{I(j\\omega)\\} \\ge 0` up to Nyquist, and when
without model error it renders the stiffness asked for within 1 % (:func:`stiffness_error`,
0.1 and 1 Hz).

:func:`search` maximises the worst-case margin (the smallest :math:`\\Re I` over the
points and the frequencies, N s/m; a large negative number for an unstable point) over
the motor mode (``f_motor``, ``zeta``, the tuner's coordinates) and, for a family that
allows it, the estimator's noise specification (factors on ``force_psd`` and
``motor_force_psd``): a coarse grid in log coordinates, then bounded Nelder-Mead.
:func:`largest_delta` brackets and bisects :math:`\\delta` and checks the answer at
random draws not used in the search.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from sea_codegen.analysis.fidelity import (
    DEFAULT_BAND_HZ,
    dense_grids,
    f_motor_bounds,
    rho_limit,
    target_impedance,
    verify_loop,
)
from sea_codegen.analysis.tuning.families import (
    FAMILIES,
    SEARCH_DRAWS,
    Candidate,
    Family,
    points,
)
from sea_codegen.design import Controller, Design, Hardware, NoiseSpec
from sea_codegen.errors import GainError, SeaCodegenError
from sea_codegen.laws import SEFF_SPRING
from sea_codegen.numeric.search import minimize_nelder_mead
from sea_codegen.numeric.variants import variant_step
from sea_codegen.params import SeaParams
from sea_codegen.sim.loop import actuated_loop, loop_impedance
from sea_codegen.sim.variant_loop import delayed_variant_loop, variant_loop

STIFFNESS_TOLERANCE = 0.01
"""Largest relative error of the rendered stiffness without model error."""
CHECK_DRAWS = 200
"""Random draws of the second check (other seeds)."""
_UNSTABLE = -1e4
_FILTER_LOG_BOUND = 8.0
"""Bound of the filter factors' logarithms (a factor of e^-8 is a gain of about 0)."""
_N_NYQ = 60
_STIFF_HZ = (0.1, 1.0)


@dataclass(frozen=True)
class Score:
    """A candidate over the points: worst margin and its parts."""

    margin: float
    """min over points of min Re I [N s/m]; :data:`_UNSTABLE`-ish when a point is not
    stable within the limit."""
    rho: float
    """Largest spectral radius over the points evaluated."""
    stiffness_error: float
    """Relative stiffness error without model error."""
    worst: int
    """Index of the point that set the margin."""
    band_error: float = math.nan
    """Worst :math:`|I - I_t|/|I_t|` over the task band without model error (nan: not
    asked for)."""


def _nyquist(Ts: float) -> np.ndarray:
    return np.logspace(-1, math.log10(0.999 * math.pi / Ts), _N_NYQ)


def stiffness_error(I: np.ndarray, omegas: np.ndarray, M_l: float, k_des: float) -> float:
    """Largest :math:`|k_{eff}/k_{des} - 1|` with :math:`k_{eff} = \\omega(M_l\\omega -
    \\Im I(j\\omega))` at ``omegas`` [rad/s] (the spring the impedance ``I`` renders)."""
    k_eff = omegas * (M_l * omegas - I.imag)
    return float(np.max(np.abs(k_eff / k_des - 1.0)))


def score(params: SeaParams, k_des: float, cand: Candidate,
          believed: Sequence[SeaParams], Ts: float, limit: float,
          stop_below: float = -math.inf, first: int = 0,
          band_hz: tuple[float, float] | None = None, dense: bool = False,
          hardware: Sequence[Hardware] = (Hardware(),), declared_delay: float = 0.0
          ) -> Score:
    """Worst-case margin of ``cand`` (its filter and gains built for each believed set,
    on the true plant ``params`` with each true actuator of ``hardware``: its delay and
    force loop, :func:`~sea_codegen.sim.loop.actuated_loop`); the point ``first`` is
    evaluated first and the loop stops once the margin falls below ``stop_below``.
    ``band_hz`` [Hz]: also the nominal band error against the target
    (:attr:`Score.band_error`, 30 frequencies). ``dense``: the margin and the band error
    checked on dense grids with the extremes refined
    (:func:`~sea_codegen.analysis.fidelity.verify_loop`), as :func:`check` does.
    ``declared_delay`` [s]: the delay the design declares, which its step knows
    (:func:`~sea_codegen.sim.variant_loop.delayed_variant_loop`)."""
    P, D = cand.tuning(params)
    wn = _nyquist(Ts)
    ws = 2 * math.pi * np.asarray(_STIFF_HZ)
    wb = (np.zeros(0) if band_hz is None
          else 2 * math.pi * np.logspace(math.log10(band_hz[0]), math.log10(band_hz[1]), 30))
    margin, rho_max, stiff, worst, band = math.inf, 0.0, math.nan, first, math.nan
    order = [first] + [i for i in range(len(believed)) if i != first]
    if first != 0:
        order.remove(0)
        order.insert(1, 0)
    for i in order:
        b = believed[i]
        try:
            step = cand.filter(variant_step(b, cand.variant, Ts, cand.noise, declared_delay))
            K = cand.gains(b, k_des, P, D)
            ideal = variant_loop(step, K, params, Ts)
        except SeaCodegenError:
            return Score(_UNSTABLE * 10, math.inf, math.nan, i)
        for j, hw in enumerate(hardware):
            loop = (actuated_loop(ideal, params, hw) if step.split is None
                    else delayed_variant_loop(step, K, params, hw, ideal))
            rho = loop.spectral_radius
            rho_max = max(rho_max, rho)
            if rho > limit:
                m = _UNSTABLE * (1.0 + min(rho - limit, 10.0) / (1.0 - limit))
            else:
                nominal = i == j == 0
                I = loop_impedance(loop, params, np.concatenate(
                    [ws, wn, wb] if nominal else [ws, wn]))
                m = float(np.min(I[:len(ws) + len(wn)].real))
                checked = None
                if dense:
                    checked = verify_loop(loop, params, k_des, params.B_l,
                                          *dense_grids(band_hz, Ts, params.M_l, k_des))
                    m = min(m, checked.re_min)
                if nominal:
                    stiff = stiffness_error(I[:len(ws)], ws, params.M_l, k_des)
                    if band_hz is not None:
                        band = band_error(I[len(ws) + len(wn):], wb, params, k_des)
                        if checked is not None:
                            band = max(band, checked.error)
            if m < margin:
                margin, worst = m, i
        if margin < stop_below:
            break
    return Score(margin, rho_max, stiff, worst, band)


def band_error(I: np.ndarray, omegas: np.ndarray, params: SeaParams, k_des: float) -> float:
    """Worst :math:`|I - I_t|/|I_t|` at ``omegas`` [rad/s] against the spring target
    :math:`M_l s + B_l + k_{des}/s` (:func:`~sea_codegen.analysis.fidelity.
    target_impedance`, the tuner's objective without model error)."""
    target = target_impedance(Design(params, Controller(SEFF_SPRING, k_des)), omegas)
    return float(np.max(np.abs(I - target) / np.abs(target)))


@dataclass(frozen=True)
class BandFidelity:
    """A requirement on the rendered impedance without model error: the worst
    :math:`|I - I_t|/|I_t|` over ``band_hz`` [Hz] at most ``tolerance`` (0.1 = 10 %), the
    tuner's objective (:func:`~sea_codegen.analysis.fidelity.worst_error`) used as a
    constraint."""

    tolerance: float
    band_hz: tuple[float, float] = DEFAULT_BAND_HZ

    def __post_init__(self) -> None:
        if not (math.isfinite(self.tolerance) and self.tolerance > 0):
            raise GainError(f"the band tolerance must be finite and > 0, got "
                            f"{self.tolerance!r}")
        lo, hi = self.band_hz
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
            raise GainError(f"the band must satisfy 0 < low < high Hz, got {self.band_hz!r}")


def _fidelity_ok(s: Score, fidelity: BandFidelity | None) -> bool:
    ok = math.isfinite(s.stiffness_error) and s.stiffness_error <= STIFFNESS_TOLERANCE
    if fidelity is not None:
        ok = ok and math.isfinite(s.band_error) and s.band_error <= fidelity.tolerance
    return ok


@dataclass(frozen=True)
class SearchResult:
    """The best candidate of a family at one :math:`\\delta`."""

    delta: float
    candidate: Candidate
    score: Score
    evaluations: int
    fidelity: BandFidelity | None = None
    """The band requirement the search was held to (None: the stiffness alone)."""

    @property
    def robust(self) -> bool:
        """Stable and passive at every point, stiffness (and band, when asked for)
        within tolerance."""
        return self.score.margin >= 0.0 and _fidelity_ok(self.score, self.fidelity)


def _bounds(Ts: float, family: Family, filter_size: int = 0) -> list[tuple[float, float]]:
    f_lo, f_hi = f_motor_bounds(Ts)
    b = [(math.log10(f_lo), math.log10(f_hi)), (-1.0, 1.0)]
    if family.tune_noise:
        b += [(-3.0, 3.0), (-3.0, 3.0)]
    if family.free_gains:
        b += [(0.0, 6.0), (-1000.0, 1000.0)]
    if family.free_filter:
        b += [(-_FILTER_LOG_BOUND, _FILTER_LOG_BOUND)] * filter_size
    return b


def _simplex(x0: np.ndarray, bounds: Sequence[tuple[float, float]]) -> np.ndarray:
    """Nelder-Mead's first simplex: a step of 10 % of each range, towards the inside
    (scipy's default, 5 % of the value, is nothing at 0: zeta = 1, a factor of 1)."""
    pts = [np.array(x0, dtype=float)]
    for i, (lo, hi) in enumerate(bounds):
        p = pts[0].copy()
        step = 0.1 * (hi - lo)
        p[i] = p[i] + step if p[i] + step <= hi else p[i] - step
        pts.append(p)
    return np.array(pts)


def _filter_size(params: SeaParams, Ts: float, family: Family, noise: NoiseSpec | None
                 ) -> int:
    return int(variant_step(params, family.variant, Ts, noise).M.size)


def _coordinates(cand: Candidate, family: Family, base: NoiseSpec) -> np.ndarray:
    """The search coordinates of ``cand`` (the inverse of :func:`_candidate`)."""
    x = [math.log10(cand.f_motor_hz), math.log10(cand.zeta)]
    if family.tune_noise:
        order = 1 if family.variant.kind == "ramp" else 0
        x.append(math.log10(cand.noise.force_psd_for(order) / base.force_psd_for(order)))
        if family.variant.kind == "motor-disturbance":
            x.append(math.log10(cand.variant.disturbance_psd / family.variant.disturbance_psd))
        else:
            x.append(math.log10(cand.noise.motor_force_psd / base.motor_force_psd))
    if family.free_gains:
        x += [cand.force_factor, cand.velocity_offset]
    return np.array(x + list(cand.filter_log_factors), dtype=float)


def _candidate(x: Sequence[float] | np.ndarray, base: NoiseSpec, family: Family) -> Candidate:
    noise, variant = base, family.variant
    if family.tune_noise:
        noise = replace(base, force_psd=base.force_psd_for(
            1 if variant.kind == "ramp" else 0) * 10.0 ** x[2])
        if variant.kind == "motor-disturbance":
            variant = replace(variant, disturbance_psd=variant.disturbance_psd * 10.0 ** x[3])
        else:
            noise = replace(noise, motor_force_psd=base.motor_force_psd * 10.0 ** x[3])
    i = 4 if family.tune_noise else 2
    force, velocity = 1.0, 0.0
    if family.free_gains:
        force, velocity = float(x[i]), float(x[i + 1])
        i += 2
    theta = tuple(float(v) for v in x[i:]) if family.free_filter else ()
    return Candidate(float(10.0 ** x[0]), float(10.0 ** x[1]), noise, variant, force,
                     velocity, theta)


def _parts(design: Design, family: Family | None = None
           ) -> tuple[SeaParams, float, NoiseSpec, float]:
    """(the actuator, k_des [N/m], the base noise specification, Ts [s]) of a design with a
    controller: the problem the searches below solve for its k_des (a SEFF spring); the
    base is the design's estimator with the sensors ``family`` adds
    (:meth:`~sea_codegen.analysis.tuning.families.Family.noise`)."""
    base = design.estimator if family is None else family.noise(design.estimator)
    return design.sea, design.require_controller().k_des, base, design.Ts


def _start_grids(bounds: Sequence[tuple[float, float]], family: Family) -> list[np.ndarray]:
    """The grid (per coordinate of :func:`_bounds`) the search starts from: 7 × 5 over the
    motor mode (log10 frequency [Hz], damping), 4 × 4 over the noise factors and 4 × 3 over
    free gains; the noise factors start at 1 when both are searched, and the filter factors
    start at 1."""
    n = (7, 5) + ((4, 4) if family.tune_noise else ()) + ((4, 3) if family.free_gains
                                                           else ())
    if family.tune_noise and family.free_gains:
        n = (7, 5, 1, 1, 4, 3)  # the noise factors start at 1
    n = n + (1,) * (len(bounds) - len(n))  # the filter factors start at 1
    return [np.linspace(lo, hi, k) if k > 1 else np.array([0.5 * (lo + hi)])
            for (lo, hi), k in zip(bounds, n, strict=False)]


def _penalised(s: Score, fidelity: BandFidelity | None) -> float:
    """The search's objective of a scored candidate: its worst-case margin [N s/m], pushed
    below every feasible candidate's where the stiffness error exceeds
    ``STIFFNESS_TOLERANCE`` or (with ``fidelity``) the band error its tolerance, graded by
    how far (both errors are continuous in the design)."""
    value = s.margin
    if not (math.isfinite(s.stiffness_error) and s.stiffness_error <= STIFFNESS_TOLERANCE):
        return min(value, 0.0) - 1e3 * (1.0 + min(
            s.stiffness_error if math.isfinite(s.stiffness_error) else 1.0, 1.0))
    if fidelity is not None and not _fidelity_ok(s, fidelity):
        return min(value, 0.0) - 1e2 * (1.0 + min(
            s.band_error if math.isfinite(s.band_error) else 10.0, 10.0))
    return value


def search(design: Design, delta: float, family: Family,
           draws: int = SEARCH_DRAWS, start: Sequence[float] | np.ndarray | None = None,
           progress: Callable[[str], None] | None = None,
           fidelity: BandFidelity | None = None,
           hardware: Sequence[Hardware] | None = None) -> tuple[SearchResult, np.ndarray]:
    """The candidate of ``family`` with the largest worst-case margin at ``delta``.

    Parameters
    ----------
    design : Design
        The true actuator (and the nominal belief) ``sea``, the desired stiffness of its
        controller ``k_des`` [N/m] (a spring: the families are SEFF seff-spring's), the base
        noise specification ``estimator`` (the noise factors multiply it) and ``Ts`` [s].
    delta : float
        Relative error of each parameter, in [0, 1).
    family : Family
        Estimator variant and whether its noise specification is searched.
    draws : int
        Random draws besides the corners.
    start : sequence of float, optional
        A starting point (log coordinates, e.g. the answer at a smaller delta): the grid
        is skipped.
    progress : callable, optional
        Called with a line of text.
    fidelity : BandFidelity, optional
        Also require the nominal band error within its tolerance.
    hardware : sequence of Hardware, optional
        The true actuators (delay, force loop) every point runs on (default: the
        design's ``hardware`` alone).

    Returns
    -------
    (SearchResult, numpy.ndarray)
        The best candidate and its log coordinates.
    """
    params, k_des, base, Ts = _parts(design, family)
    actuators = (design.hardware,) if hardware is None else tuple(hardware)
    believed = points(params, delta, draws)
    limit = rho_limit(Design(params, Controller(SEFF_SPRING, k_des), base, Ts))
    bounds = _bounds(Ts, family, _filter_size(params, Ts, family, base))
    band_hz = None if fidelity is None else fidelity.band_hz
    count = [0]
    best = [-math.inf]
    hot = [0]

    def objective(x: np.ndarray) -> float:
        count[0] += 1
        x = np.clip(x, [b[0] for b in bounds], [b[1] for b in bounds])
        s = score(params, k_des, _candidate(x, base, family), believed, Ts, limit,
                  stop_below=best[0], first=hot[0], band_hz=band_hz, hardware=actuators,
                  declared_delay=design.hardware.delay)
        value = _penalised(s, fidelity)
        if value > best[0]:
            best[0] = value
        if s.margin < 0:
            hot[0] = s.worst
        return -value

    if start is None:
        grids = _start_grids(bounds, family)
        if progress is not None:
            progress(f"robustness: {family.name} at ±{100 * delta:.3g} %: grid of "
                     f"{math.prod(len(g) for g in grids)} over {len(believed)} points")
        x0 = min((np.array(x) for x in itertools.product(*grids)), key=objective)
    else:
        x0 = np.array(start, dtype=float)
        best[0] = -objective(x0)
    res = minimize_nelder_mead(objective, x0, bounds, xatol=1e-2, fatol=1e-3,
                               maxiter=60 * len(bounds), initial_simplex=_simplex(x0, bounds))
    x = res.x if res.fun < objective(x0) else x0
    cand = _candidate(x, base, family)
    full = score(params, k_des, cand, believed, Ts, limit, band_hz=band_hz,
                 hardware=actuators, declared_delay=design.hardware.delay)
    return SearchResult(delta, cand, full, count[0], fidelity), np.asarray(x, dtype=float)


def check(design: Design, result: SearchResult, draws: int = CHECK_DRAWS,
          seed: int = 12345, hardware: Sequence[Hardware] | None = None) -> Score:
    """The second check: ``result``'s candidate (searched for ``design``, as
    :func:`search`) at the corners and ``draws`` random points of another ``seed`` than the
    search's (and the band error, when the search had a band requirement), on dense
    frequency grids (``score(dense=True)``), on each true actuator of ``hardware``
    (default: the design's)."""
    params, k_des, _, Ts = _parts(design)
    believed = points(params, result.delta, draws, seed)
    limit = rho_limit(Design(params, Controller(SEFF_SPRING, k_des), result.candidate.noise,
                             Ts))
    return score(params, k_des, result.candidate, believed, Ts, limit,
                 band_hz=None if result.fidelity is None else result.fidelity.band_hz,
                 dense=True, hardware=(design.hardware,) if hardware is None else hardware,
                 declared_delay=design.hardware.delay)


LADDER: tuple[float, ...] = (0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5)
"""The uncertainties :func:`largest_delta` climbs before it bisects."""


@dataclass(frozen=True)
class DeltaResult:
    """Outcome of :func:`largest_delta`."""

    family: Family
    k_des: float
    delta: float
    """Largest uncertainty with a robust design found (0: none, even without error)."""
    result: SearchResult | None
    """That design (None when there is none)."""
    checked: Score | None
    """The design at the corners and :data:`CHECK_DRAWS` fresh random draws."""
    failed: SearchResult | None
    """The best design at the first uncertainty that failed (why it fails)."""
    trials: tuple[tuple[float, float], ...]
    """(delta, best worst-case margin [N s/m]) of every search."""

    def as_json_dict(self, params: SeaParams) -> dict[str, Any]:
        """What ``sea-codegen robustness --json`` prints for the actuator ``params``: the
        family, k_des [N/m], the largest delta and the trials; the design found (P [N/m],
        D [N s/m], its motor mode, noise specification, free gains and filter factors) and
        its figures (margin [N s/m], spectral radius, stiffness and band errors, the fresh
        check's margin); where the search failed."""
        out: dict[str, Any] = {"family": self.family.name, "k_des": self.k_des,
                               "delta": self.delta, "trials": [list(t) for t in self.trials]}
        if self.result is not None:
            cand, sc = self.result.candidate, self.result.score
            P, D = cand.tuning(params)
            out.update(P=P, D=D, f_motor_hz=cand.f_motor_hz, zeta=cand.zeta,
                       force_psd=cand.noise.force_psd_for(1 if cand.variant.kind == "ramp"
                                                          else 0),
                       motor_force_psd=cand.noise.motor_force_psd,
                       force_factor=cand.force_factor, velocity_offset=cand.velocity_offset,
                       filter_log_factors=list(cand.filter_log_factors),
                       margin=sc.margin, rho_max=sc.rho, stiffness_error=sc.stiffness_error,
                       band_error=None if math.isnan(sc.band_error) else sc.band_error,
                       checked_margin=None if self.checked is None else self.checked.margin)
        if self.failed is not None:
            out["failed_at"] = self.failed.delta
            out["failed_margin"] = self.failed.score.margin
        return out

    def design(self, base: Design) -> Design | None:
        """``base`` with the design found (its noise specification, a seff-spring
        controller of P, D and the free gains), or None when none tolerates an error."""
        if self.result is None or self.delta <= 0:
            return None
        cand = self.result.candidate
        P, D = cand.tuning(base.sea)
        return base.replace(estimator=cand.noise).with_controller(
            Controller(SEFF_SPRING, self.k_des, P=P, D=D, force_gain=cand.force_factor,
                       velocity_gain=cand.velocity_offset))


def largest_delta(design: Design, family: Family,
                  resolution: float = 0.005, draws: int = SEARCH_DRAWS,
                  ladder: Sequence[float] = LADDER,
                  progress: Callable[[str], None] | None = None,
                  fidelity: BandFidelity | None = None) -> DeltaResult:
    r"""The largest :math:`\delta` at which :func:`search` finds a robust design of
    ``family``: the :data:`LADDER` is climbed (each search starting from the last robust
    design; a failure is searched again from the grid), then the bracket is bisected to
    ``resolution``; the answer is checked at fresh random draws (:func:`check`), and
    :math:`\delta` is lowered while that check fails: by a step of ``resolution``, or to
    the largest smaller :math:`\delta` the search found robust when that is larger.
    ``fidelity``: every design is also held to that band requirement. ``design``: as
    :func:`search` (its actuator, its controller's k_des, its noise specification, Ts).

    Raises
    ------
    GainError
        For a design without a controller, or a bad resolution.
    """
    params, k_des, noise, Ts = _parts(design, family)
    if not (math.isfinite(resolution) and 0 < resolution < 0.5):
        raise GainError(f"resolution must be in (0, 0.5), got {resolution!r}")
    climb = _Climb(design, family, draws, progress, fidelity)
    lo = 0.0
    if family.free_filter:
        # 14 dimensions: a search from the grid is too local; continue from the family
        # without the filter factors, at its largest delta, in steps of the resolution
        first = largest_delta(design, replace(family, free_filter=False), resolution, draws,
                              ladder, progress, fidelity)
        if first.result is None:
            return replace(first, family=family)
        good = replace(first.result, candidate=replace(
            first.result.candidate, filter_log_factors=(0.0,) * _filter_size(params, Ts,
                                                                            family, noise)))
        x_good = _coordinates(good.candidate, family, noise)
        climb.trials.extend(first.trials)
        lo = first.delta
        ladder = tuple(first.delta + resolution * i for i in range(1, int(0.99 / resolution))
                       if first.delta + resolution * i < 1.0)
    else:
        good, x_good = climb.run(0.0, None)
        if not good.robust:
            return DeltaResult(family, k_des, 0.0, None, None, good, tuple(climb.trials))
    (good, x_good, lo), bad = climb.bracket((good, x_good, lo), ladder, resolution)
    lo, good, checked = climb.descend(lo, good, x_good, resolution)
    return DeltaResult(family, k_des, lo, good, checked, bad, tuple(climb.trials))


@dataclass
class _Climb:
    """The state of one :func:`largest_delta`: its problem (the design, the family, the
    draws, the band requirement), the searches made (``trials``) and the designs found
    robust at each delta (``robust_at``)."""

    design: Design
    family: Family
    draws: int
    progress: Callable[[str], None] | None
    fidelity: BandFidelity | None
    trials: list[tuple[float, float]] = field(default_factory=list)
    robust_at: dict[float, tuple[SearchResult, np.ndarray]] = field(default_factory=dict)

    def run(self, delta: float, start: np.ndarray | None) -> tuple[SearchResult, np.ndarray]:
        """The search at ``delta`` from ``start`` (again from the grid when that fails)."""
        r, x = search(self.design, delta, self.family, self.draws, start,
                      progress=self.progress, fidelity=self.fidelity)
        if not r.robust and start is not None:
            r2, x2 = search(self.design, delta, self.family, self.draws, None,
                            progress=self.progress, fidelity=self.fidelity)
            if r2.score.margin > r.score.margin:
                r, x = r2, x2
        self.trials.append((delta, r.score.margin))
        if r.robust:
            self.robust_at[delta] = (r, x)
        if self.progress is not None:
            self.progress(f"robustness: {self.family.name}, ±{100 * delta:.3g} %: worst margin "
                          f"{r.score.margin:.4g} {self.design.sea.kind.damping} "
                          f"({'robust' if r.robust else 'not robust'})")
        return r, x

    def bracket(self, found: tuple[SearchResult, np.ndarray, float], ladder: Sequence[float],
                resolution: float
                ) -> tuple[tuple[SearchResult, np.ndarray, float], SearchResult | None]:
        """Climb ``ladder`` from the robust design ``found`` (result, coordinates, delta)
        to the first failure, then bisect to ``resolution``: the largest robust one, and
        the design of the smallest failure (None: none failed)."""
        good, x_good, lo = found
        bad: SearchResult | None = None
        hi: float | None = None
        for delta in ladder:
            r, x = self.run(delta, x_good)
            if r.robust:
                good, x_good, lo = r, x, delta
            else:
                bad, hi = r, delta
                break
        while hi is not None and hi - lo > resolution:
            mid = 0.5 * (lo + hi)
            r, x = self.run(mid, x_good)
            if r.robust:
                good, x_good, lo = r, x, mid
            else:
                bad, hi = r, mid
        return (good, x_good, lo), bad

    def descend(self, lo: float, good: SearchResult, x_good: np.ndarray, resolution: float
                ) -> tuple[float, SearchResult, Score]:
        """The fresh check of the design at ``lo``, and ``lo`` lowered while it fails: by
        ``resolution``, or to a smaller delta the search already found robust if that is
        larger (its design checked again, not searched for again)."""
        if self.progress is not None and lo > 0:
            self.progress(f"robustness: checking ±{100 * lo:.3g} % at the corners and "
                          f"{CHECK_DRAWS} fresh draws")
        checked = check(self.design, good) if lo > 0 else good.score
        while lo > 0 and (checked.margin < 0 or not _fidelity_ok(checked, self.fidelity)):
            below = [d for d in self.robust_at if d < lo]
            step = max(0.0, lo - resolution)
            if below and max(below) >= step:
                lo = max(below)
                good, x_good = self.robust_at[lo]
            else:
                lo = step
                good, x_good = self.run(lo, x_good)
            checked = check(self.design, good) if lo > 0 else good.score
        return lo, good, checked

__all__ = ["CHECK_DRAWS", "FAMILIES", "LADDER", "SEARCH_DRAWS", "STIFFNESS_TOLERANCE",
           "BandFidelity", "Candidate", "DeltaResult", "Family", "Score", "SearchResult",
           "band_error", "check", "largest_delta", "points", "score", "search",
           "stiffness_error"]
