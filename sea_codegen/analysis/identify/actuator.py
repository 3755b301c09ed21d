"""Identify the five parameters of the two-mass model (1) from a log: ``sea-codegen
identify``.

The method (docs/identification.md says why):

1. the log is read and checked (:mod:`sea_codegen.analysis.identify.log`); the last
   ``holdout`` part (default 25 %) is kept out of the fit, to judge the fit on data it has
   not seen;
2. Welch spectra of the fitted part give the excited band, refuse a log that cannot
   identify the actuator (load or motor not moving, too narrow an excitation, units that
   disagree) and an initial guess from the equation error of (1)
   (:mod:`sea_codegen.analysis.identify.spectra`);
3. an **output-error fit in the time domain**: the sampled model
   (:mod:`sea_codegen.analysis.identify.response`) is driven by the logged motor force (and
   f_ext) and its outputs x_m and a_l (and x_l) are fitted to the logged ones by
   :func:`scipy.optimize.least_squares` over the logarithms of the five parameters, each
   output weighted by its noise (its fifth differences, then its residuals); the initial
   state, a constant motor-side force and the output offsets enter linearly and are solved
   for at every step (variable projection); more starts where the first fit is poor;
4. standard errors from the Jacobian at the optimum (Gauss-Newton: :math:`s^2(J^TJ)^{-1}`
   in the logarithms, the delta method to SI), with a Newey-West correction for
   correlated residuals, never below the white-noise value;
5. the fit quality of each output (VAF and normalised RMS error) on the fitted and on the
   held-out part (the model run on through the held-out samples, nothing re-fitted);
   refusals of an output the model cannot explain (units), of a band that ends far below
   the spring, of a parameter whose 95 % interval reaches zero and of a fit that does not
   converge; warnings for correlated residuals, a poor held-out fit, implausible values.

The fit itself is :mod:`sea_codegen.analysis.identify.fit`; what it returns,
:class:`~sea_codegen.analysis.identify.result.Identification`, is
:mod:`sea_codegen.analysis.identify.result`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from sea_codegen.analysis.identify.checks import (
    MAX_REL_STDERR,
    check_spring,
    implausible,
    refuse_bench_unidentifiable,
    refuse_unidentifiable,
)
from sea_codegen.analysis.identify.fit import (
    Fit,
    check_explained,
    covariance,
    least_squares,
    noise_levels,
    quality,
    quick_rel_stderr,
    start,
)
from sea_codegen.analysis.identify.friction import (
    fit_with_friction,
    friction_first,
    sign_profile,
)
from sea_codegen.analysis.identify.log import IdLog, read_log, units_for
from sea_codegen.analysis.identify.misfit import (
    check_white_enough,
    correlated,
    evidence,
    instead,
)
from sea_codegen.analysis.identify.response import NAMES
from sea_codegen.analysis.identify.result import Z95, Identification, OutputFit
from sea_codegen.analysis.identify.space import OPTIONAL, Space
from sea_codegen.analysis.identify.spectra import informative_bins, initial_guess, spectra
from sea_codegen.errors import IdentificationError
from sea_codegen.params import SeaParams

Array = npt.NDArray[np.float64]

HOLDOUT = 0.25
"""The fraction of the log, at its end, kept out of the fit."""


def identify_log(log: IdLog, holdout: float = HOLDOUT,
                 progress: Callable[[str], None] | None = None, *,
                 delay: float | None = None, force_bandwidth: float | None = None,
                 estimate: Sequence[str] = ()) -> Identification:
    """Identify M_m, B_m, M_l, B_l, k and the bench's delay (and, on request, its force
    loop and motor friction) from a checked log (see the module).

    Parameters
    ----------
    log : IdLog
        From :func:`sea_codegen.analysis.identify.log.read_log`.
    holdout : float
        Fraction of the log, at its end, not fitted (0 <= holdout < 0.5).
    progress : callable, optional
        Called with a line of progress text.
    delay : float, optional
        [s] the delay from a sample to the logged command acting, if known (measured on
        the bench): then not fitted. Default: fitted.
    force_bandwidth : float, optional
        [Hz] a known first-order force loop (not fitted). Default: an ideal force source,
        unless estimated.
    estimate : sequence of str
        Of :data:`~sea_codegen.analysis.identify.space.OPTIONAL`: ``"force_bandwidth"``
        (the force loop), ``"coulomb_m"`` (Coulomb friction on the motor) fitted too.

    Returns
    -------
    Identification
        The estimates, standard errors and fit quality.

    Raises
    ------
    IdentificationError
        If the log cannot identify the actuator, or the model does not fit it (the
        message says why, with the residuals' evidence).
    """
    say = progress or (lambda _msg: None)
    if not 0.0 <= holdout < 0.5:
        raise IdentificationError(f"holdout must be in [0, 0.5), got {holdout!r}")
    unknown = sorted(set(estimate) - set(OPTIONAL))
    if unknown:
        raise IdentificationError(f"cannot estimate {', '.join(unknown)}: the options are "
                                  f"{', '.join(OPTIONAL)} (the delay always is)")
    n_fit = log.n - round(holdout * log.n)
    sp = spectra(log, n_fit)
    good = informative_bins(sp, log.Ts)
    band = (float(sp.f[good][0]), float(sp.f[good][-1]))
    guess = initial_guess(sp, log.Ts, good)
    say(f"identify: {log.n} samples at Ts = {log.Ts:g} s, band {band[0]:.3g}-{band[1]:.3g} Hz;"
        " initial guess " + ", ".join(f"{log.kind.name_of(n)} = {v:.4g}"
                                      for n, v in zip(NAMES, guess, strict=True)))
    space = Space(log.Ts, delay=delay, force_bandwidth=force_bandwidth,
                  fit_lag="force_bandwidth" in estimate, fit_coulomb="coulomb_m" in estimate,
                  u_scale=float(np.sqrt(np.mean(log.u[:n_fit] ** 2))) or 1.0)
    fit = Fit(log, n_fit, space)
    if space.fit_coulomb:
        fit.friction = sign_profile(log.outputs["x_m"], log.Ts)
        fit.impulses = True
    x = _output_error_fit(fit, space.start(guess, delay or 0.0), band, say)
    return _identification(log, fit, x, guess, band)


def _output_error_fit(fit: Fit, x0: Array, band: tuple[float, float],
                      say: Callable[[str], None]) -> Array:
    """The output-error fit from ``x0`` (:func:`_fit`), its refusals replaced by the
    misfit's where the residuals say the model does not fit
    (:func:`~sea_codegen.analysis.identify.misfit.instead`)."""
    sigma = noise_levels(fit.Y, fit.valid)
    if np.all(np.isfinite(sigma)) and np.all(sigma > 0):
        fit.sigma = sigma
    else:
        fit.reweight(x0)
    noise0 = fit.sigma.copy()
    state: dict[str, Array] = {}
    try:
        return _fit(fit, x0, band, noise0, state, say)
    except IdentificationError as exc:
        raise instead(fit, state.get("x"), noise0, exc,
                      blames_data="check the units" not in str(exc), starts=(x0,)) from None


def _fit(fit: Fit, x0: Array, band: tuple[float, float], noise0: Array,
         state: dict[str, Array], say: Callable[[str], None]) -> Array:
    """The fit: weighted by the noise levels, reweighted until the weights settle (with
    Coulomb friction: its alternation, :func:`~sea_codegen.analysis.identify.friction.
    fit_with_friction`), refused where the data do not pin a quantity down or the fit does
    not converge; returns the fitted coordinates (``state["x"]``: the latest, for the
    misfit's evidence)."""
    if fit.space.fit_coulomb:  # the friction first: without it the residuals are huge
        x0 = friction_first(fit, x0, noise0, say)
    sol = start(fit, x0, band[1], noise0, say, state)
    state["x"] = sol.x
    check_explained(fit, sol.x, noise0)
    check_spring(fit.space.theta(sol.x), band)
    for _ in range(3):  # until the weights settle (30 %: a small loss of efficiency only)
        say(f"identify: output-error fit, cost {sol.cost:.6g} after {sol.nfev} evaluations")
        # a parameter the data do not fix makes the fit crawl (to its evaluation limit,
        # status 0): refuse it now rather than after more passes
        limit = MAX_REL_STDERR if sol.status == 0 else 2 * MAX_REL_STDERR
        refuse_unidentifiable(fit.space.theta(sol.x), quick_rel_stderr(sol, fit), band, limit,
                              fit.log.kind)
        old = fit.sigma.copy()
        fit.reweight(sol.x)
        if np.allclose(old, fit.sigma, rtol=0.3):
            break
        sol = least_squares(fit, sol.x, 100, say)
        state["x"] = sol.x
    if fit.space.fit_coulomb:  # the friction of the final weights' estimate
        sol = fit_with_friction(fit, sol, say)
        state["x"] = sol.x
    if sol.status == 0:  # stopped at its evaluation limit: let it finish
        sol = least_squares(fit, sol.x, 300, say)
        state["x"] = sol.x
        if sol.status == 0:
            raise IdentificationError(
                f"the fit did not converge (band {band[0]:.3g}-{band[1]:.3g} Hz): the log "
                "does not pin the five parameters down; excite a wider band around the "
                "spring mode, longer or harder (docs/identification.md)")
    x: Array = sol.x
    state["x"] = x
    check_spring(fit.space.theta(x), band)
    return x


def _identification(log: IdLog, fit: Fit, x: Array, guess: Array,
                    band: tuple[float, float]) -> Identification:
    """The result of the fit ``x``: estimates, standard errors and correlations (refused
    where a quantity is not pinned down or the model does not fit), the fit quality of
    each output on the fitted and held-out parts, the nuisance offsets, the warnings."""
    n_fit, space = fit.n, fit.space
    noise0 = noise_levels(fit.Y, fit.valid)
    try:
        cov, _ = covariance(fit, x)
        sd = np.sqrt(np.diag(cov))
        theta = space.theta(x)
        refuse_unidentifiable(theta, sd[:len(NAMES)], band, MAX_REL_STDERR, log.kind)
        refuse_bench_unidentifiable(space, x, sd, band)
    except IdentificationError as exc:
        raise instead(fit, x, noise0, exc, blames_data=True) from None
    check_white_enough(evidence(fit, x, noise0), fit)
    corr = cov / np.outer(sd, sd)
    res, beta, yhat = fit.solve(x, log.n)
    warnings = list(log.warnings) + correlated(res, fit)
    outputs = []
    for j, o in enumerate(fit.names):
        y = log.outputs[o]
        vf, nf = quality(y[:n_fit], yhat[:n_fit, j])
        vh, nh = quality(y[n_fit:], yhat[n_fit:, j]) if n_fit < log.n else (math.nan,) * 2
        outputs.append(OutputFit(o, units_for(log.kind)[o], float(fit.sigma[j]), vf, vh, nf,
                                 nh))
        if nh > max(3 * nf, 5.0):
            warnings.append(f"the model predicts the held-out part of {log.kind.name_of(o)} "
                            f"worse than the fitted part (NRMSE {nh:.3g} % against {nf:.3g} "
                            "%): unmodelled dynamics or a change during the log")
    warnings += implausible(theta, log.kind) + _bench_warnings(space, x, sd)
    values, se = space.values(x), space.stderr(x, sd)
    bench = space.bench_names
    given = {n: v for n, v in (("delay", space.delay),
                               ("force_bandwidth", space.force_bandwidth)) if v is not None}
    return Identification(
        params=SeaParams.from_values({n: values[n] for n in NAMES}, log.kind),
        stderr={n: se[n] for n in NAMES},
        initial={n: float(v) for n, v in zip(NAMES, guess, strict=True)},
        correlation=corr, outputs=tuple(outputs), nuisance=fit.nuisance(x, beta), Ts=log.Ts,
        n_fit=n_fit, n_holdout=log.n - n_fit, band_hz=band, log=log.path,
        columns=dict(log.columns), notes=log.notes, warnings=tuple(warnings),
        bench={n: values[n] for n in bench}, bench_stderr={n: se[n] for n in bench},
        bench_interval={n: v for n, v in space.intervals(x, sd, Z95).items() if n in bench},
        given=given, fitted=space.names)


def _bench_warnings(space: Space, x: Array, sd: Array) -> list[str]:
    """A delay or a Coulomb friction below zero by more than its 95 % interval: the
    log's u is not the force that acted when its row says."""
    out = []
    v = space.values(x)
    se = space.stderr(x, sd)
    for n, what in (("delay", "the logged u acts before the row it is in: is each row's "
                     "u the command of the tick before (shift u one row up)?"),
                    ("coulomb_m", "a friction that pushes along the motion: is u the force "
                     "applied, with its sign?")):
        if n in space.bench_names and v[n] + Z95 * se[n] < 0:
            out.append(f"{n} = {v[n]:.3g} {'s' if n == 'delay' else 'N'} is below zero by "
                       f"more than its 95 % interval: {what} (written as 0)")
    return out


def identify_file(path: str | Path, columns: Mapping[str, str] | None = None,
                  holdout: float = HOLDOUT,
                  progress: Callable[[str], None] | None = None,
                  **bench: Any) -> Identification:
    """:func:`identify_log` of :func:`~sea_codegen.analysis.identify.log.read_log` ``(path,
    columns)`` (``bench``: its ``delay``, ``force_bandwidth``, ``estimate``)."""
    return identify_log(read_log(path, columns), holdout, progress, **bench)


__all__ = ["HOLDOUT", "identify_file", "identify_log"]
