"""The output-error fit of :mod:`sea_codegen.analysis.identify.actuator`: the variable-projection
residuals (:class:`Fit`), the optimiser and its starts, the first noise levels, the
standard errors, the fit quality and its checks.

The residuals of output j at sample k are :math:`(y_{jk} - \\hat y_{jk}(\\theta, \\beta)) /
\\sigma_j`, the model :math:`\\hat y` of :mod:`sea_codegen.analysis.identify.response` driven by the
logged inputs, :math:`\\theta` the logarithms of the five parameters and :math:`\\beta`
the linear nuisances (initial state, constant motor force, output offsets; with
Coulomb friction, an impulse at each stick episode: :attr:`Fit.impulses`), solved for
by least squares at every :math:`\\theta`; samples left out (NaN, clipped) count zero.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.optimize

from sea_codegen.analysis.identify.log import IdLog
from sea_codegen.analysis.identify.response import (
    N_INITIAL,
    impulse_basis,
    response,
    stick_episodes,
)
from sea_codegen.analysis.identify.space import Space
from sea_codegen.errors import IdentificationError

Array = npt.NDArray[np.float64]

VAF_MIN = 50.0
"""[%] the least variance of each output the fitted model must explain (unless the
residuals are at its noise, :func:`check_explained`)."""
HAC_LAGS = 20
"""The Newey-West (Bartlett) lags of the standard errors [samples]."""
PROGRESS_EVERY_S = 5.0
"""[s] the longest silence of a fit that reports progress (:class:`Reporting`)."""


class Fit:
    """The variable-projection residuals of the fitted part.

    ``space`` maps the optimiser's vector to the model (the five parameters and the
    bench's fitted quantities, :class:`~sea_codegen.analysis.identify.space.Space`);
    ``friction`` is the motor friction per sample over its Coulomb level that the model
    takes while the Coulomb friction is fitted (set by
    :func:`sea_codegen.analysis.identify.friction.fit_with_friction`); ``impulses``: with a
    friction, an impulse on the motor at each of its stick episodes among the nuisances
    (set where the Coulomb friction is fitted, :meth:`model`)."""

    def __init__(self, log: IdLog, n_fit: int, space: Space | None = None) -> None:
        self.log, self.n = log, n_fit
        self.space = Space(log.Ts) if space is None else space
        self.friction: Array | None = None
        self.impulses = False
        self.names = list(log.outputs)
        Y = np.column_stack([log.outputs[o][:n_fit] for o in self.names])
        self.valid = np.isfinite(Y)
        self.Y = np.where(self.valid, Y, 0.0)
        self.sigma = np.ones(len(self.names))

    def model(self, x: Array, n: int) -> tuple[Array, Array]:
        """The model's response and nuisance basis over ``n`` samples at ``x`` (with
        ``impulses`` and a friction: an impulse on the motor at each of its stick episodes
        in the fitted part among the nuisances, :func:`~sea_codegen.analysis.identify.
        response.impulse_basis`)."""
        theta, bench = self.space.theta(x), self.space.bench(x, self.friction)
        y, basis = response(theta, self.log.Ts, self.log.u, self.log.f_ext, self.names, n,
                            bench)
        if not self.impulses or self.friction is None:
            return y, basis
        at = stick_episodes(self.friction[:self.n])
        return y, np.concatenate(
            [basis, impulse_basis(theta, self.log.Ts, self.names, n, bench, at)], axis=2)

    def solve(self, x: Array, n: int | None = None) -> tuple[Array, Array, Array]:
        """(weighted residuals (n, n_out), zero where left out; beta; model outputs over
        ``n`` samples (default the fitted part), the nuisances solved on the fitted part)."""
        W = self.valid / self.sigma
        theta = self.space.theta(x)
        try:
            if not np.all((theta > 1e-300) & (theta < 1e300)) or not np.all(np.isfinite(x)):
                raise ZeroDivisionError
            y, basis = self.model(x, self.n)
            ok = bool(np.all(np.isfinite(y)) and np.all(np.isfinite(basis)))
        except (ZeroDivisionError, FloatingPointError, OverflowError, np.linalg.LinAlgError,
                ValueError):  # (a ParameterError is a ValueError)
            ok = False
        if not ok:
            # parameters whose model cannot be run over the log: a large, finite residual
            q = N_INITIAL + 1 + sum(o != "x_m" for o in self.names)
            return (np.where(self.valid, 1e12, 0.0), np.zeros(q),
                    np.full((n or self.n, len(self.names)), np.nan))
        R = (self.Y - y) * W
        Bw = (basis * W[:, :, None]).reshape(-1, basis.shape[2])
        norms = np.linalg.norm(Bw, axis=0)
        norms[norms == 0] = 1.0
        beta = np.linalg.lstsq(Bw / norms, R.ravel(), rcond=None)[0] / norms
        res = R - (Bw @ beta).reshape(R.shape)
        if n is None or n == self.n:
            return res, beta, y + basis @ beta
        y_all, basis_all = self.model(x, n)
        return res, beta, y_all + basis_all @ beta

    def nuisance(self, x: Array, beta: Array) -> dict[str, float]:
        """The fitted constant motor force [N] and output offsets of ``beta`` at ``x``."""
        q = N_INITIAL
        offsets = [o for o in self.names if o != "x_m"]
        return {"u_offset": float(beta[q])} | {f"{o}_offset": float(beta[q + 1 + i])
                                               for i, o in enumerate(offsets)}

    def residuals(self, x: Array) -> Array:
        res = self.solve(x)[0]
        return np.asarray(res[self.valid])

    def reweight(self, x: Array) -> None:
        """Set each output's weight from its residuals at ``x``."""
        res = self.solve(x)[0] * self.sigma
        self.sigma = np.array([math.sqrt(float(np.mean(res[self.valid[:, j], j] ** 2))) or 1.0
                               for j in range(len(self.names))])

    def jacobian(self, x: Array, h: float = 1e-5) -> Array:
        """(n, n_out, len(x)) central differences of the weighted residuals."""
        cols = []
        for i in range(len(x)):
            d = np.zeros_like(x)
            d[i] = h
            cols.append((self.solve(x + d)[0] - self.solve(x - d)[0]) / (2 * h))
        return np.stack(cols, axis=2)



def start(fit: Fit, x0: Array, f_hi: float, noise: Array,
          say: Callable[[str], None], state: dict[str, Array] | None = None) -> Any:
    """The fit from the guess ``x0``; where it stops at its evaluation limit or its
    residuals stay well above the noise (RMS over 2 x), also from short fits from starts
    with the spring mode at 0.5, 1, 2, 4 and 8 x the band's top ``f_hi`` [Hz] and the load
    the guess's share or a quarter of the total mass, keeping the best (a guess from a band
    far from the spring mode can put it where the data have none). An output fitted well
    next to one not at all is refused at once (:func:`check_explained`): no start mends
    units that disagree."""
    sol = least_squares(fit, x0, 200, say)
    if state is not None:  # (for the misfit's evidence, should a check refuse it)
        state["x"] = sol.x
    check_explained(fit, sol.x, noise, early=True)
    m = int(fit.valid.sum())
    if math.sqrt(2 * sol.cost / m) < 2.0 and sol.status != 0:
        return sol
    M_m, B_m, M_l, B_l, _ = fit.space.theta(x0)
    best = sol
    for ratio in (0.5, 1.0, 2.0, 4.0, 8.0):
        for share in (M_l / (M_m + M_l), 0.25):
            Mm, Ml = (M_m + M_l) * (1 - share), (M_m + M_l) * share
            k = (2 * math.pi * ratio * f_hi) ** 2 / (1 / Mm + 1 / Ml)
            x = np.concatenate([np.log([Mm, B_m, Ml, B_l, k]), x0[5:]])
            trial = least_squares(fit, x, 24, say)
            if math.isfinite(trial.cost) and trial.cost < best.cost:
                best = trial
    if best is sol:
        return sol
    say(f"identify: a better start found (cost {best.cost:.6g} against {sol.cost:.6g})")
    return least_squares(fit, best.x, 150, say)



def check_explained(fit: Fit, x: Array, noise: Array, early: bool = False) -> None:
    """Refuse a fit that leaves most of an output unexplained (VAF below
    :data:`VAF_MIN` %) with residuals well above that output's noise (3 x ``noise``, its
    first estimate): the outputs disagree with the model, most often by their units.
    ``early`` (a first fit, which may still be far off): only an output worse than its mean
    (VAF < 0) next to one fitted within 1 %."""
    res, _, yhat = fit.solve(x)
    vafs, rmss = [], []
    for j in range(len(fit.names)):
        ok = fit.valid[:, j]
        vafs.append(quality(np.where(ok, fit.Y[:, j], np.nan), yhat[:, j])[0])
        rmss.append(math.sqrt(float(np.mean((res[ok, j] * fit.sigma[j]) ** 2))))
    limit = 0.0 if early else VAF_MIN
    if early and not max(vafs) > 99.0:
        return
    for o, vaf, rms, sd in zip(fit.names, vafs, rmss, noise, strict=True):
        if not vaf >= limit and not rms <= 3 * sd:
            k = fit.log.kind
            units = ("x_m, x_l in m, not mm or counts; a_l in m/s^2, not g; u in N"
                     if k.linear else "theta_m, theta_l in rad at the joint, not degrees, "
                     "counts or the motor shaft's angle; alpha_l in rad/s^2; u in N m at the "
                     "joint")
            raise IdentificationError(
                f"the two-mass model does not explain {k.name_of(o)} (VAF {vaf:.3g} % on the "
                f"fitted part, residuals {rms / sd:.3g} x its noise): check the units "
                f"({units}), that u is the {k.force_word} applied and that the columns are "
                "the actuator's")



def noise_levels(Y: Array, valid: npt.NDArray[np.bool_]) -> Array:
    """Each output's white noise [its unit] from its fifth differences (variance 252 σ²;
    a smooth signal sampled fast has almost none), robustly (1.4826 × the median absolute
    deviation): the first weights of the fit."""
    out = []
    for j in range(Y.shape[1]):
        d = np.diff(Y[:, j], 5)
        ok = np.convolve(valid[:, j].astype(float), np.ones(6), "valid") == 6
        d = d[ok]
        out.append(1.4826 * float(np.median(np.abs(d - np.median(d)))) / math.sqrt(252.0)
                   if d.size else math.nan)
    return np.array(out)



class Reporting:
    r"""``residuals`` that calls ``say`` with the count of evaluations and the cost
    :math:`\frac{1}{2}\lVert r \rVert^2` at most every ``every_s`` seconds (the long fits
    of a long log then show they are alive)."""

    def __init__(self, residuals: Callable[[Array], Array], say: Callable[[str], None],
                 every_s: float = PROGRESS_EVERY_S) -> None:
        self.residuals, self.say, self.every_s = residuals, say, every_s
        self.evaluations = 0
        self.last = time.perf_counter()

    def __call__(self, x: Array) -> Array:
        r = self.residuals(x)
        self.evaluations += 1
        now = time.perf_counter()
        if now - self.last >= self.every_s:
            self.last = now
            self.say(f"identify: fitting, {self.evaluations} model evaluations, cost "
                     f"{0.5 * float(np.dot(r, r)):.6g}")
        return r


def least_squares(fit: Fit, x0: Array, max_nfev: int,
                  say: Callable[[str], None] | None = None) -> Any:
    """Levenberg-Marquardt from ``x0``; where it strays to a model that cannot be computed,
    a trust-region run kept within a factor of 100 of ``x0``. ``say``: progress lines
    while it runs (:class:`Reporting`)."""
    opts: dict[str, Any] = {"ftol": 1e-10, "xtol": 1e-10, "gtol": 1e-10,
                            "max_nfev": max_nfev}
    residuals = fit.residuals if say is None else Reporting(fit.residuals, say)
    with np.errstate(all="ignore"):
        try:
            sol = scipy.optimize.least_squares(residuals, x0, method="lm", x_scale="jac",
                                               **opts)
            if np.all(np.isfinite(sol.x)) and math.isfinite(sol.cost):
                return sol
        except (np.linalg.LinAlgError, ValueError):
            pass
        span = math.log(100.0)
        return scipy.optimize.least_squares(residuals, x0, method="trf",
                                            bounds=(x0 - span, x0 + span), **opts)



def quick_rel_stderr(sol: Any, fit: Fit) -> Array:
    """Relative standard errors from the optimiser's own Jacobian (white noise)."""
    J = np.asarray(sol.jac)
    dof = max(J.shape[0] - J.shape[1] - 7, 1)
    info = J.T @ J
    if not np.all(np.isfinite(info)) or np.linalg.cond(info) > 1e14:
        return np.full(J.shape[1], np.inf)
    return np.asarray(np.sqrt(np.clip(np.diag(np.linalg.inv(info)), 0.0, None)
                              * 2 * sol.cost / dof))



def covariance(fit: Fit, x: Array) -> tuple[Array, Array]:
    """(cov of log theta, white-noise cov): Gauss-Newton, and Newey-West where larger."""
    J = fit.jacobian(x)
    res = fit.solve(x)[0]
    n_used = int(fit.valid.sum())
    q = fit.solve(x)[1].size
    Jf = J[fit.valid]
    info = Jf.T @ Jf
    if not np.all(np.isfinite(info)) or np.linalg.cond(info) > 1e14:
        raise IdentificationError("the five parameters are not identifiable from this log "
                                  "(singular Fisher information): widen the excitation band")
    inv = np.linalg.inv(info)
    dof = max(n_used - len(x) - q, 1)
    s2 = float(np.sum(res**2)) / dof
    white = s2 * inv
    g = np.einsum("noi,no->ni", J, res)  # the scores per sample
    S = g.T @ g
    for lag in range(1, HAC_LAGS + 1):
        G = g[lag:].T @ g[:-lag]
        S += (1 - lag / (HAC_LAGS + 1)) * (G + G.T)
    hac = inv @ S @ inv * (n_used / dof)
    d_w, d_h = np.sqrt(np.diag(white)), np.sqrt(np.clip(np.diag(hac), 0.0, None))
    scale = np.maximum(d_h / d_w, 1.0)
    return (np.asarray(white * np.outer(scale, scale), dtype=np.float64),
            np.asarray(white, dtype=np.float64))



def quality(y: Array, yhat: Array) -> tuple[float, float]:
    ok = np.isfinite(y)
    e, yv = y[ok] - yhat[ok], y[ok]
    var = float(np.var(yv))
    if var == 0:
        return math.nan, math.nan
    return (100.0 * (1 - float(np.var(e)) / var),
            100.0 * math.sqrt(float(np.mean(e**2)) / var))


__all__ = ["HAC_LAGS", "VAF_MIN", "Fit", "check_explained", "covariance", "least_squares",
           "noise_levels", "quality", "quick_rel_stderr",
           "start"]
