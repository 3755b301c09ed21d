"""Does the model fit the log at all? The residual evidence of a fit
(:mod:`sea_codegen.analysis.identify.actuator`), and the refusal that says the model does
not fit, with that evidence, instead of a refusal that would blame the excitation.

Three tests of the residuals :math:`e` of a fit (weighted, nuisances solved for), each of
which a model that describes the log passes (white measurement noise):

* **whiteness**: the autocorrelation of each output's residuals over the lags
  1..:data:`~sea_codegen.analysis.identify.fit.HAC_LAGS`;
* **cross-correlation with u**: :math:`e_k` against :math:`u_{k-\\ell}`,
  :math:`\\ell` = 1..:data:`~sea_codegen.analysis.identify.fit.HAC_LAGS` (a force the model
  delivers wrongly; in closed loop u depends on the noise of the same and earlier ticks,
  never on later ones, so these lags stay clean);
* **the Coulomb signature**: the share of the residuals' variance that a friction
  :math:`-F_c\\,\\mathrm{sgn}(v_m)` on the motor explains in a short refit
  (:func:`~sea_codegen.analysis.identify.friction.sign_profile`), and its level
  :math:`F_c`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from sea_codegen.analysis.identify.fit import HAC_LAGS, Fit, least_squares
from sea_codegen.analysis.identify.friction import sign_profile
from sea_codegen.errors import IdentificationError

Array = npt.NDArray[np.float64]

MISFIT_AUTOCORR = 0.9
"""The residual autocorrelation (any lag of :data:`HAC_LAGS`) from which a fit is refused
(:func:`check_white_enough`); from 0.1 it is a warning (:func:`correlated`). A 500 Hz log
decimated from a 1 kHz loop gave 1.00 on x_m with every estimate outside its interval
(B_m +594 %); the recommended experiment's logs give none."""
COULOMB_SHARE = 0.5
"""The share of the residuals' variance (weighted by the fit's residuals) the Coulomb
signature must explain for the misfit to be put down to friction on the motor."""
SIGNATURE_EVALUATIONS = 60
"""The model evaluations of the short fit that looks for the Coulomb signature."""
MISFIT_RMS = 3.0
"""Residuals above this many times the noise (any output) are a misfit."""


@dataclass(frozen=True)
class Evidence:
    """What the residuals of a fit say about the model.

    Attributes
    ----------
    autocorrelation : dict of str to (float, int)
        Per output, the residuals' autocorrelation of largest magnitude and its lag.
    cross : dict of str to (float, int)
        Per output, the largest correlation of the residuals with an earlier u and its
        lag [samples].
    rms : dict of str to float
        Per output, the residuals' RMS over the noise the fit started from.
    coulomb_share : float
        The share of the residuals' (weighted) variance the Coulomb signature explains.
    coulomb_level : float
        [N] the motor friction level it implies.
    """

    autocorrelation: dict[str, tuple[float, int]]
    cross: dict[str, tuple[float, int]]
    rms: dict[str, float]
    coulomb_share: float
    coulomb_level: float

    @property
    def white(self) -> bool:
        """No output's residuals correlated by :data:`MISFIT_AUTOCORR` or more."""
        return all(abs(r) < MISFIT_AUTOCORR for r, _ in self.autocorrelation.values())

    @property
    def friction(self) -> bool:
        """The residuals are far above the noise and the Coulomb signature explains
        :data:`COULOMB_SHARE` of them."""
        return (max(self.rms.values(), default=0.0) > MISFIT_RMS
                and self.coulomb_share >= COULOMB_SHARE)

    @property
    def fits(self) -> bool:
        """Neither :attr:`friction` nor residuals correlated from :data:`MISFIT_AUTOCORR`."""
        return self.white and not self.friction

    def describe(self) -> str:
        """The evidence in words, for a refusal."""
        auto = ", ".join(f"{o} {r:.2f} at lag {lag}" for o, (r, lag) in
                         self.autocorrelation.items())
        cross = ", ".join(f"{o} {r:.2f} with u {lag} sample(s) before" for o, (r, lag) in
                          self.cross.items())
        rms = ", ".join(f"{o} {v:.3g}" for o, v in self.rms.items())
        text = f"residuals {rms} x the noise; autocorrelation {auto}; correlation {cross}"
        if self.coulomb_share > 0:
            text += f"; sgn(v_m) explains {100 * self.coulomb_share:.0f} % of them"
        return text


def residual_autocorrelation(res: Array, fit: Fit) -> dict[str, tuple[float, int]]:
    """Per output, the residuals' autocorrelation of largest magnitude over the lags
    1..:data:`HAC_LAGS` and its lag [samples] (outputs with zero residuals left out)."""
    out = {}
    for j, o in enumerate(fit.names):
        e = res[fit.valid[:, j], j]
        e = e - e.mean()
        ee = float(e @ e)
        if ee == 0.0:
            continue
        rho = np.array([float(e[lag:] @ e[:-lag]) / ee for lag in range(1, HAC_LAGS + 1)])
        lag = int(np.argmax(np.abs(rho)))
        out[o] = (float(rho[lag]), lag + 1)
    return out


def cross_correlation(res: Array, fit: Fit) -> dict[str, tuple[float, int]]:
    """Per output, the correlation of largest magnitude of the residuals :math:`e_k` with
    :math:`u_{k-\\ell}`, :math:`\\ell` = 1..:data:`HAC_LAGS`, and its lag."""
    u = fit.log.u[:fit.n] - float(np.mean(fit.log.u[:fit.n]))
    out = {}
    for j, o in enumerate(fit.names):
        e = np.where(fit.valid[:, j], res[:, j], 0.0)
        norm = math.sqrt(float(e @ e) * float(u @ u))
        if norm == 0.0:
            continue
        rho = np.array([float(e[lag:] @ u[:-lag]) / norm for lag in range(1, HAC_LAGS + 1)])
        lag = int(np.argmax(np.abs(rho)))
        out[o] = (float(rho[lag]), lag + 1)
    return out


def coulomb_signature(fit: Fit, x: Array, starts: tuple[Array, ...] = ()
                      ) -> tuple[float, float]:
    """(share of the residuals' variance, level [N]) that a Coulomb friction on the motor
    explains: short fits from ``x`` (and from each of ``starts``, e.g. the initial guess
    where the fit at ``x`` went astray) with :math:`-F_c\\,\\mathrm{sgn}(v_m)`
    (:func:`~sea_codegen.analysis.identify.friction.sign_profile`) added, weighted by the
    residuals of the fit at ``x`` (the sign's friction is wrong at every reversal, which
    x_m integrates: its weight drops); the best counts."""
    if fit.space.fit_coulomb:
        return 0.0, 0.0
    probe = Fit(fit.log, fit.n, dataclasses.replace(fit.space, fit_coulomb=True))
    probe.friction = sign_profile(fit.log.outputs["x_m"], fit.log.Ts)
    probe.sigma = fit.sigma.copy()
    probe.reweight(np.append(x, 0.0))  # (zero friction: the fit's own residuals)
    before = float(np.sum(probe.residuals(np.append(x, 0.0)) ** 2))
    best: Any = None
    for x0 in (x, *starts):
        sol = least_squares(probe, np.append(x0, 0.0), SIGNATURE_EVALUATIONS)
        if math.isfinite(sol.cost) and (best is None or sol.cost < best.cost):
            best = sol
    if best is None or not before > 0:
        return 0.0, 0.0
    share = min(max(1.0 - 2 * float(best.cost) / before, 0.0), 1.0)
    return share, probe.space.values(best.x)["coulomb_m"]


def evidence(fit: Fit, x: Array, noise: Array, starts: tuple[Array, ...] = ()) -> Evidence:
    """The residual :class:`Evidence` of the fit at ``x`` (``noise`` per output: the
    levels the fit started from); the Coulomb signature (:func:`coulomb_signature`, also
    from ``starts``) only where the residuals are above the noise or correlated (it takes
    short fits)."""
    res = fit.solve(x)[0]
    rms = {o: math.sqrt(float(np.mean((res[fit.valid[:, j], j] * fit.sigma[j]) ** 2)))
           / float(noise[j]) for j, o in enumerate(fit.names)}
    auto = residual_autocorrelation(res, fit)
    suspect = (max(rms.values(), default=0.0) > MISFIT_RMS
               or any(abs(r) >= 0.1 for r, _ in auto.values()))
    share, level = coulomb_signature(fit, x, starts) if suspect else (0.0, 0.0)
    return Evidence(auto, cross_correlation(res, fit), rms, share, level)


def friction_refusal(ev: Evidence) -> IdentificationError:
    """The refusal of a fit without friction whose residuals carry its signature."""
    return IdentificationError(
        f"the model does not fit this log: Coulomb friction on the motor, about "
        f"{abs(ev.coulomb_level):.3g} N (the residuals follow sgn(v_m): {ev.describe()}). "
        "Identify with --estimate coulomb_m (the fit then takes the friction along, "
        "docs/identification.md)")


def check_white_enough(ev: Evidence, fit: Fit) -> None:
    """Refuse a fit whose residuals carry the Coulomb signature (the friction is not
    fitted) or are correlated by :data:`MISFIT_AUTOCORR` or more (as good as a
    deterministic misfit: the model does not describe the log, and the standard errors,
    hence the intervals, mean nothing).

    Raises
    ------
    IdentificationError
        Naming the outputs, the evidence, and the usual causes.
    """
    if ev.friction and not fit.space.fit_coulomb:
        raise friction_refusal(ev)
    if ev.white:
        return
    bad = {o: v for o, v in ev.autocorrelation.items() if abs(v[0]) >= MISFIT_AUTOCORR}
    which = ", ".join(f"{o} {rho:.2f} at lag {lag}" for o, (rho, lag) in bad.items())
    raise IdentificationError(
        f"the model does not fit this log: the residuals are correlated ({which}; white "
        f"noise would give about 0), so no estimate or interval could be trusted "
        f"({ev.describe()}). The fit holds u constant over each of the log's samples "
        f"(Ts = {fit.log.Ts:g} s): a log recorded slower than the loop ran (decimated) "
        "breaks that, so log every tick; other causes are friction or backlash, a further "
        "mode, or a force loop slower than the fitted delay can stand for (--estimate "
        "force_bandwidth)")


def correlated(res: Array, fit: Fit) -> list[str]:
    """Warnings for outputs whose residuals are not white (lags 1..:data:`HAC_LAGS`)."""
    out = []
    for o, (rho, lag) in residual_autocorrelation(res, fit).items():
        e_len = int(fit.valid[:, fit.names.index(o)].sum())
        if abs(rho) > max(0.1, 4 / math.sqrt(e_len)):
            out.append(f"the residuals of {o} are correlated (autocorrelation "
                       f"{rho:.2f} at lag {lag}): the model misses part of the "
                       "dynamics (friction, backlash, a further mode, a force loop); the "
                       "standard errors may then be too small")
    return out


def instead(fit: Fit, x: Array | None, noise: Array, exc: IdentificationError,
            blames_data: bool, starts: tuple[Array, ...] = ()) -> IdentificationError:
    """The refusal to raise in place of ``exc`` (a refusal of the fit at ``x``; ``starts``:
    where the fit began): the friction's where the residuals carry its signature and it is
    not fitted; where the refusal blames the excitation (``blames_data``) or the units
    while the friction is fitted, the misfit's, with its evidence, when the residuals are
    not white; else ``exc`` itself."""
    if x is None:
        return exc
    ev = evidence(fit, x, noise, starts)
    if ev.friction and not fit.space.fit_coulomb:
        return friction_refusal(ev)
    if (blames_data or fit.space.fit_coulomb) and not ev.fits:  # (with the friction
        # fitted a misfit is no longer a sign of units: the spectra's check has passed)
        look = ("the friction's fit may have stopped at a wrong friction (a weakly damped "
                "actuator drifts far on a wrong stick), or friction that is not Coulomb's "
                "(stiction, load-side), backlash, a further mode or a decimated log"
                if fit.space.fit_coulomb else "friction (--estimate coulomb_m), backlash, "
                "a further mode or a decimated log")
        with_ = " with Coulomb friction" if fit.space.fit_coulomb else ""
        return IdentificationError(
            f"the model{with_} does not fit this log ({ev.describe()}): its estimates "
            f"cannot be trusted, whatever the excitation; look for {look} "
            "(docs/identification.md)")
    return exc


__all__ = ["COULOMB_SHARE", "MISFIT_AUTOCORR", "MISFIT_RMS", "SIGNATURE_EVALUATIONS", "Evidence",
           "check_white_enough", "correlated", "coulomb_signature", "cross_correlation",
           "evidence", "friction_refusal", "instead", "residual_autocorrelation"]
