"""Identify the five parameters of the two-mass model (1) from a log: ``sea-codegen
identify``.

The method (docs/identification.md says why):

1. the log is read and checked (:mod:`sea_codegen.analysis.identlog`); the last
   ``holdout`` part (default 25 %) is kept out of the fit, to judge the fit on data it has
   not seen;
2. Welch spectra of the fitted part give the excited band, refuse a log that cannot
   identify the actuator (load or motor not moving, too narrow an excitation, units that
   disagree) and an initial guess from the equation error of (1)
   (:mod:`sea_codegen.analysis.identfreq`);
3. an **output-error fit in the time domain**: the sampled model
   (:mod:`sea_codegen.analysis.identmodel`) is driven by the logged motor force (and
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
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from sea_codegen.analysis.identfit import (
    Fit,
    check_explained,
    check_white_enough,
    correlated,
    covariance,
    least_squares,
    noise_levels,
    quality,
    quick_rel_stderr,
    start,
)
from sea_codegen.analysis.identfreq import informative_bins, initial_guess, spectra
from sea_codegen.analysis.identlog import IdLog, read_log
from sea_codegen.analysis.identmodel import NAMES, OUTPUT_UNITS
from sea_codegen.errors import IdentificationError
from sea_codegen.params import UNITS, SeaParams

Array = npt.NDArray[np.float64]

HOLDOUT = 0.25
"""The fraction of the log, at its end, kept out of the fit."""
Z95 = 1.959963984540054
"""The two-sided 95 % quantile of the normal distribution."""
MAX_REL_STDERR = 0.5
"""A parameter whose standard error exceeds this fraction of its value (95 % interval
reaching zero) is not identifiable from the log: refused."""
SPRING_MIN = 0.1
"""Somewhere in the informative band the load's response to the spring must differ from a
rigid actuator's by this fraction (:func:`_check_spring`)."""
_PLAUSIBLE = {"M_m": (1e-4, 1e4), "B_m": (0.0, 1e6), "M_l": (1e-4, 1e4), "B_l": (0.0, 1e6),
              "k": (1.0, 1e9)}


@dataclass(frozen=True)
class OutputFit:
    """How well the fitted model reproduces one output.

    Attributes
    ----------
    name, unit : str
        ``"x_m"`` [m], ``"a_l"`` [m/s²] or ``"x_l"`` [m].
    noise : float
        [unit] RMS residual on the fitted part (the noise the weights assume).
    vaf_fit, vaf_holdout : float
        [%] variance accounted for, :math:`100(1 - var(y - \\hat y)/var(y))`.
    nrmse_fit, nrmse_holdout : float
        [%] :math:`100\\,rms(y - \\hat y) / rms(y - mean(y))`.
    """

    name: str
    unit: str
    noise: float
    vaf_fit: float
    vaf_holdout: float
    nrmse_fit: float
    nrmse_holdout: float

    def as_json_dict(self) -> dict[str, float | str]:
        return {"unit": self.unit, "noise": self.noise, "vaf_fit": self.vaf_fit,
                "vaf_holdout": self.vaf_holdout, "nrmse_fit": self.nrmse_fit,
                "nrmse_holdout": self.nrmse_holdout}


@dataclass(frozen=True)
class Identification:
    """The result of :func:`identify_log` (SI units throughout).

    Attributes
    ----------
    params : SeaParams
        The estimates.
    stderr : dict of str to float
        Their standard errors (same units); the 95 % interval is ``± 1.96 stderr``.
    initial : dict of str to float
        The initial guess of the equation-error fit.
    correlation : numpy.ndarray
        (5, 5) the estimates' correlation matrix, order :data:`NAMES`.
    outputs : tuple of OutputFit
        The fit quality of each output.
    nuisance : dict of str to float
        The constant motor-side force ``u_offset`` [N] and the offsets of a_l [m/s²]
        and x_l [m] that were fitted along.
    Ts : float
        [s] sample time.
    n_fit, n_holdout : int
        Samples fitted and held out.
    band_hz : (float, float)
        [Hz] the informative band of the fitted part.
    log : str
        The log's path.
    columns : dict of str to str
        The header each quantity was read from.
    notes, warnings : tuple of str
        From reading the log and from the fit.
    """

    params: SeaParams
    stderr: dict[str, float]
    initial: dict[str, float]
    correlation: Array
    outputs: tuple[OutputFit, ...]
    nuisance: dict[str, float]
    Ts: float
    n_fit: int
    n_holdout: int
    band_hz: tuple[float, float]
    log: str
    columns: dict[str, str]
    notes: tuple[str, ...] = ()
    warnings: tuple[str, ...] = field(default=())

    @property
    def theta(self) -> Array:
        """[M_m, B_m, M_l, B_l, k]."""
        return np.array([getattr(self.params, n) for n in NAMES])

    def output(self, name: str) -> OutputFit:
        """The fit of output ``name``."""
        return next(o for o in self.outputs if o.name == name)

    def interval(self, name: str) -> tuple[float, float]:
        """The 95 % interval of parameter ``name``."""
        v, s = float(getattr(self.params, name)), self.stderr[name]
        return v - Z95 * s, v + Z95 * s

    def as_json_dict(self) -> dict[str, Any]:
        """``{"params", "stderr", "interval95", "fit", ...}`` as ``identify --json``."""
        return {
            "params": self.params.as_dict(), "stderr": dict(self.stderr),
            "interval95": {n: list(self.interval(n)) for n in NAMES},
            "fit": {**{o.name: o.as_json_dict() for o in self.outputs},
                    "fit_samples": self.n_fit, "holdout_samples": self.n_holdout},
            "initial": dict(self.initial), "nuisance": dict(self.nuisance),
            "correlation": self.correlation.tolist(), "band_hz": list(self.band_hz),
            "Ts": self.Ts, "log": self.log, "columns": dict(self.columns),
            "notes": list(self.notes), "warnings": list(self.warnings),
        }

    def to_toml(self) -> str:
        """A ``[sea]``-only parameter file of the estimates (floats exact), commented with
        the standard errors; every command takes it (``--params FILE``)."""
        lines = [f"# Identified by sea-codegen identify from {self.log}",
                 f"# ({self.n_fit} samples fitted, {self.n_holdout} held out; "
                 "± is one standard error). SI units.", "[sea]"]
        for n in NAMES:
            text = f"{n} = {float(getattr(self.params, n))!r}"
            lines.append(f"{text:<28s} # {UNITS[n]}, ± {self.stderr[n]:.3g}")
        return "\n".join(lines) + "\n"

    def write(self, path: str | Path) -> Path:
        """Write :meth:`to_toml` to ``path``; return it."""
        out = Path(path)
        out.write_text(self.to_toml(), encoding="utf-8")
        return out


def _check_spring(theta: Array, band: tuple[float, float]) -> None:
    """Refuse a band that ends far below the spring: the load's response to the spring's
    deflection, :math:`k/(k - M_l\\omega^2 + j\\omega B_l)`, must differ from 1 (a rigid
    actuator) by :data:`SPRING_MIN` somewhere in it."""
    _, _, M_l, B_l, k = theta
    w = 2 * np.pi * np.linspace(band[0], band[1], 64)
    dev = float(np.max(np.abs(k / (k - M_l * w**2 + 1j * w * B_l) - 1.0)))
    if dev < SPRING_MIN:
        f_load = math.sqrt(k / M_l) / (2 * math.pi)
        raise IdentificationError(
            f"excitation too narrow: its band {band[0]:.3g}-{band[1]:.3g} Hz ends far below "
            f"the spring (the load mode is near {f_load:.3g} Hz; the load follows the motor "
            f"within {100 * dev:.2g} %), so k and the split of the mass between motor and "
            "load are not in the data; excite up to and above the spring mode, e.g. 0.5-50 "
            "Hz (docs/identification.md)")


def _refuse_unidentifiable(theta: Array, rel: Array, band: tuple[float, float],
                           limit: float) -> None:
    worst = int(np.argmax(rel))
    if rel[worst] > limit:
        raise IdentificationError(
            f"{NAMES[worst]} is not identifiable from this log: its standard error is "
            f"{100 * rel[worst]:.0f} % of the estimate {theta[worst]:.4g} {UNITS[NAMES[worst]]}"
            f" (band {band[0]:.3g}-{band[1]:.3g} Hz); excite a wider band, longer or harder "
            "(docs/identification.md)")


def identify_log(log: IdLog, holdout: float = HOLDOUT,
                 progress: Callable[[str], None] | None = None) -> Identification:
    """Identify M_m, B_m, M_l, B_l, k from a checked log (see the module).

    Parameters
    ----------
    log : IdLog
        From :func:`sea_codegen.analysis.identlog.read_log`.
    holdout : float
        Fraction of the log, at its end, not fitted (0 <= holdout < 0.5).
    progress : callable, optional
        Called with a line of progress text.

    Returns
    -------
    Identification
        The estimates, standard errors and fit quality.

    Raises
    ------
    IdentificationError
        If the log cannot identify the actuator (the message says why).
    """
    say = progress or (lambda _msg: None)
    if not 0.0 <= holdout < 0.5:
        raise IdentificationError(f"holdout must be in [0, 0.5), got {holdout!r}")
    n_fit = log.n - round(holdout * log.n)
    sp = spectra(log, n_fit)
    good = informative_bins(sp, log.Ts)
    band = (float(sp.f[good][0]), float(sp.f[good][-1]))
    guess = initial_guess(sp, log.Ts, good)
    say(f"identify: {log.n} samples at Ts = {log.Ts:g} s, band {band[0]:.3g}-{band[1]:.3g} Hz;"
        " initial guess " + ", ".join(f"{n} = {v:.4g}" for n, v in zip(NAMES, guess,
                                                                       strict=True)))
    fit = Fit(log, n_fit)
    x = np.log(guess)
    sigma = noise_levels(fit.Y, fit.valid)
    if np.all(np.isfinite(sigma)) and np.all(sigma > 0):
        fit.sigma = sigma
    else:
        fit.reweight(x)
    noise0 = fit.sigma.copy()
    sol = start(fit, x, band[1], noise0, say)
    check_explained(fit, sol.x, noise0)
    _check_spring(np.exp(sol.x), band)
    for _ in range(3):  # until the weights settle (30 %: a small loss of efficiency only)
        say(f"identify: output-error fit, cost {sol.cost:.6g} after {sol.nfev} evaluations")
        # a parameter the data do not fix makes the fit crawl (to its evaluation limit,
        # status 0): refuse it now rather than after more passes
        _refuse_unidentifiable(np.exp(sol.x), quick_rel_stderr(sol, fit), band,
                               MAX_REL_STDERR if sol.status == 0 else 2 * MAX_REL_STDERR)
        old = fit.sigma.copy()
        fit.reweight(sol.x)
        if np.allclose(old, fit.sigma, rtol=0.3):
            break
        sol = least_squares(fit, sol.x, 100, say)
    if sol.status == 0:  # stopped at its evaluation limit: let it finish
        sol = least_squares(fit, sol.x, 300, say)
        if sol.status == 0:
            raise IdentificationError(
                f"the fit did not converge (band {band[0]:.3g}-{band[1]:.3g} Hz): the log "
                "does not pin the five parameters down; excite a wider band around the "
                "spring mode, longer or harder (docs/identification.md)")
    x = sol.x
    _check_spring(np.exp(x), band)
    cov, _ = covariance(fit, x)
    theta = np.exp(x)
    se = theta * np.sqrt(np.diag(cov))
    _refuse_unidentifiable(theta, se / theta, band, MAX_REL_STDERR)
    corr = cov / np.sqrt(np.outer(np.diag(cov), np.diag(cov)))
    res, beta, yhat = fit.solve(x, log.n)
    check_white_enough(res, fit, log.Ts)
    warnings = list(log.warnings) + correlated(res, fit)
    outputs = []
    for j, o in enumerate(fit.names):
        y = log.outputs[o]
        vf, nf = quality(y[:n_fit], yhat[:n_fit, j])
        vh, nh = quality(y[n_fit:], yhat[n_fit:, j]) if n_fit < log.n else (math.nan,) * 2
        outputs.append(OutputFit(o, OUTPUT_UNITS[o], float(fit.sigma[j]), vf, vh, nf, nh))
        if nh > max(3 * nf, 5.0):
            warnings.append(f"the model predicts the held-out part of {o} worse than the "
                            f"fitted part (NRMSE {nh:.3g} % against {nf:.3g} %): unmodelled "
                            "dynamics or a change during the log")
    for name, v in zip(NAMES, theta, strict=True):
        lo, hi = _PLAUSIBLE[name]
        if not lo <= v <= hi:
            warnings.append(f"{name} = {v:.4g} {UNITS[name]} is implausible: are u in N and "
                            "x_m in m (not mN, A, mm)?")
    offsets = [o for o in fit.names if o != "x_m"]
    nuisance = {"u_offset": float(beta[4])} | {f"{o}_offset": float(beta[5 + i])
                                                for i, o in enumerate(offsets)}
    return Identification(
        params=SeaParams(**{n: float(v) for n, v in zip(NAMES, theta, strict=True)}),
        stderr={n: float(v) for n, v in zip(NAMES, se, strict=True)},
        initial={n: float(v) for n, v in zip(NAMES, guess, strict=True)},
        correlation=corr, outputs=tuple(outputs), nuisance=nuisance, Ts=log.Ts,
        n_fit=n_fit, n_holdout=log.n - n_fit, band_hz=band, log=log.path,
        columns=dict(log.columns), notes=log.notes, warnings=tuple(warnings))


def identify_file(path: str | Path, columns: Mapping[str, str] | None = None,
                  holdout: float = HOLDOUT,
                  progress: Callable[[str], None] | None = None) -> Identification:
    """:func:`identify_log` of :func:`~sea_codegen.analysis.identlog.read_log` ``(path,
    columns)``."""
    return identify_log(read_log(path, columns), holdout, progress)


__all__ = ["HOLDOUT", "Identification", "OutputFit", "identify_file", "identify_log"]
