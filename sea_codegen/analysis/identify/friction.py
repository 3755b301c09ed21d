"""Coulomb friction on the motor in the identification: its signature in a log, and the
friction the fitted model takes while its level ``coulomb_m`` is fitted.

Coulomb friction is not linear, and a linear friction model does not do: where the motor
reverses, it stops and may stick for a while, during which the friction is the force that
holds it, not :math:`\\pm F_c`; an output-error model that takes :math:`-F_c\\,
\\mathrm{sgn}(v_m)` there is wrong by an impulse at every reversal, which the actuator's
free rigid-body mode turns into a drift of hundreds of times the encoder's noise. So:

* :func:`sign_profile` -- :math:`-\\mathrm{sgn}(v_m)` over each sample from the logged
  encoder (a smoothed derivative, linear between samples, the sign change placed where it
  crosses zero): the signature :mod:`sea_codegen.analysis.identify.misfit` looks for in
  the residuals of a fit without friction, and the first friction of a fit with it;
* :func:`karnopp_profile` -- the friction of the fitted model itself: the model (its
  delay, force loop and nuisances) driven by the logged command with Coulomb friction on
  the motor, simulated as ``simulate`` does (:class:`sea_codegen.sim.friction.
  SteppedPlant`, the friction decided at every sub-step, sticking included) where the
  motor is near rest, and a whole sample at a time where it clearly slides;
* :func:`fit_with_friction` -- the fit alternates between the two: the friction of the
  model at the current estimate, then the fit of the linear model with that friction
  (scaled by the fitted ``coulomb_m``), until the friction no longer changes.

Each sample's friction enters the model as its mean and slope over the sample
(:data:`~sea_codegen.analysis.identify.response.FRICTION_COLUMNS`), over the Coulomb level.

Not :mod:`sea_codegen.sim.friction` (the friction the simulation integrates): a namesake
at another level, another thing.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.signal

from sea_codegen.analysis.identify.fit import Fit, least_squares
from sea_codegen.analysis.identify.response import (
    _CUBIC,
    N_INITIAL,
    Bench,
    _stencil,
    drive,
    plant_of,
    sampled,
    shifted,
)
from sea_codegen.design import Hardware
from sea_codegen.sim.friction import SteppedPlant

Array = npt.NDArray[np.float64]

SUBSTEPS = 10
"""The sub-steps of a sample in which the friction is decided (as ``simulate``'s)."""
ROUNDS = 40
"""The most rounds of :func:`fit_with_friction`."""
STEPS = 2
"""The Levenberg-Marquardt iterations (of forward-difference Jacobians) of a round."""
RELAX = 0.5
"""The share of the model's new friction a round of :func:`fit_with_friction` takes."""
SETTLED = 0.05
"""The alternation stops when no fitted coordinate moves by more than this many of its
standard errors."""


def line(pieces: list[tuple[float, float]], Ts: float) -> tuple[float, float]:
    """The mean and slope (:data:`~sea_codegen.analysis.identify.response.
    FRICTION_COLUMNS`) of a force held over consecutive ``pieces`` (length [s], force)
    of a sample ``Ts`` [s]: the least-squares line :math:`a + b\\,(t/T_s - 1/2)`."""
    a = b = t0 = 0.0
    for length, f in pieces:
        s0, s1 = t0 / Ts, (t0 + length) / Ts
        a += f * (s1 - s0)
        b += 12.0 * f * ((s1**2 - s0**2) / 2 - (s1 - s0) / 2)
        t0 += length
    return a, b


def velocity(x_m: Array, Ts: float) -> Array:
    """[m/s] the motor's velocity at the samples from the encoder ``x_m`` [m] (NaN
    samples bridged): a cubic Savitzky-Golay derivative over 9 samples."""
    ok = np.isfinite(x_m)
    idx = np.arange(len(x_m))
    filled = x_m if ok.all() else np.interp(idx, idx[ok], x_m[ok])
    return np.asarray(scipy.signal.savgol_filter(filled, 9, 3, deriv=1, delta=Ts))


def sign_profile(x_m: Array, Ts: float) -> Array:
    """(N, 2) :math:`-\\mathrm{sgn}(v_m)` over each sample as a mean and slope, the
    velocity from :func:`velocity` linear between the samples (its zero placed where it
    crosses)."""
    v = velocity(x_m, Ts)
    va, vb = v, np.append(v[1:], v[-1])
    sa, sb = np.sign(va), np.sign(vb)
    cross = (sa != sb) & (sa != 0) & (sb != 0)
    phi = np.where(cross, va / np.where(cross, va - vb, 1.0), 0.0)
    mean = np.where(cross, -(sa * phi + sb * (1 - phi)), -np.where(sa != 0, sa, sb))
    slope = np.where(cross, 6.0 * (phi - phi**2) * (sa - sb), 0.0)
    return np.column_stack([mean, slope])


def _sub_forces(f: Array | None, n: int) -> Array:
    """(n, SUBSTEPS) the external force [N] at the sub-steps' midpoints (the cubic the
    model takes between samples; zero for a free load)."""
    if f is None:
        return np.zeros((n, SUBSTEPS))
    s = (np.arange(SUBSTEPS) + 0.5) / SUBSTEPS
    coeff = _stencil(f, n) @ _CUBIC.T  # (n, 4): 1, s, s², s³
    return np.asarray(coeff @ np.vstack([s**j for j in range(4)]))


def karnopp_profile(fit: Fit, x: Array, beta: Array, n: int) -> Array:
    """(n, 2) the motor friction of the model at ``x`` over its Coulomb level, per
    sample (mean and slope): the model from its state after the first sample (which the
    fitted initial state and nuisances, ``beta``, fix whatever the command before the log
    was), driven by the logged command and external force, with Coulomb friction of the
    fitted level on the motor (see the module). The first sample keeps the friction the
    fit had (the sign's, before any)."""
    space, log = fit.space, fit.log
    theta = space.theta(x)
    b = space.bench(x)
    level = abs(b.coulomb) or 1e-12  # none: the sign of the model's sliding, for c's column
    plain = Bench(delay=b.delay, lag=b.lag)
    s = sampled(theta, log.Ts, (), plain)
    q = N_INITIAL
    u0 = float(beta[q])
    w = drive(s, plain, log.u, None if log.f_ext is None else _stencil(log.f_ext, n),
              n) + u0 * s.G_u
    before = fit.friction if fit.friction is not None else sign_profile(log.outputs["x_m"],
                                                                        log.Ts)
    x0 = np.zeros(s.Phi.shape[0])  # a force loop's initial force: zero (N_INITIAL)
    x0[:q] = beta[:q]
    x1 = s.Phi @ x0 + w[0] + b.coulomb * (s.G_r @ before[0])
    rest = b.delay - s.shift * log.Ts
    stepped = SteppedPlant(
        plant_of(theta),
        Hardware(delay=min(max(rest, 0.0), log.Ts), coulomb_m=level,
                 force_bandwidth=None if b.lag is None else 1.0 / (2 * math.pi * b.lag)),
        _sub_forces(log.f_ext, n), 0.0, log.Ts)
    u_new, u_old = shifted(log.u, s.shift, n) + u0, shifted(log.u, s.shift + 1, n) + u0
    out = np.empty((n, 2))
    out[0] = before[0]
    out[1:] = _simulate(s.Phi, w, s.G_r[:, 0] * level, x1, stepped, u_new, u_old) / level
    return out


def _simulate(Phi: Array, w: Array, g: Array, x: Array, stepped: SteppedPlant,
              u_new: Array, u_old: Array) -> Array:
    """The friction per sample [N] (mean, slope) of samples 1.. of the state recursion
    ``x+ = Phi x + w_k + friction`` from ``x`` at sample 1: a whole sample with the
    kinetic friction (column ``g`` per unit of :math:`-\\mathrm{sgn}\\,v`) where the
    motor's velocity keeps its sign and stays away from zero, else ``stepped`` (sub-steps,
    sticking)."""
    n = len(w)
    out = np.zeros((n - 1, 2))
    Ts = stepped.Ts
    # a sub-step's friction could stop the motor only near rest: where the parabola
    # through the velocities at the sample before, this one and the next stays above
    # twice the change the friction makes over a whole sample, every sub-step slides
    margin = 2 * abs(g[0]) + 1e-9
    v_before = math.nan
    for k in range(1, n):
        v = x[0]
        if abs(v) > margin:
            sgn = 1.0 if v > 0 else -1.0
            nxt = Phi @ x + w[k] - sgn * g
            if sgn * _least(v_before, v, nxt[0]) > margin:
                v_before, x = v, nxt
                out[k - 1, 0] = -sgn * stepped.hardware.coulomb_m
                continue
        v_before = v
        x = stepped.advance(x, float(u_old[k]), float(u_new[k]), k)
        out[k - 1] = line(stepped.last, Ts)
    return out


def _least(v_before: float, v: float, v_next: float) -> float:
    """The least of the parabola through ``v_before``, ``v``, ``v_next`` (at -1, 0, 1)
    over [0, 1], in the direction of ``v`` (NaN ``v_before``: NaN)."""
    sgn = 1.0 if v > 0 else -1.0
    a = (v_before - 2 * v + v_next) / 2
    b = (v_next - v_before) / 2
    lo = min(sgn * v, sgn * v_next)
    if sgn * a > 0 and 0.0 < -b / (2 * a) < 1.0:
        lo = min(lo, sgn * (v - b * b / (4 * a)))
    return sgn * lo if math.isfinite(a) else math.nan


def fit_with_friction(fit: Fit, sol: Any, say: Callable[[str], None],
                      reweight: bool = False, toward: Array | None = None) -> Any:
    """From the optimiser's result ``sol``, rounds of: the model's friction at the current
    estimate (:func:`karnopp_profile`), then a few Levenberg-Marquardt steps of the linear
    model with it, until no coordinate moves by more than :data:`SETTLED` standard errors
    and the cost by 0.1 % (at most :data:`ROUNDS` rounds); returns the last result. The
    weights: as they are, or with ``reweight`` first from the residuals of each round
    (until they settle within 30 %), or ``toward`` the noise levels given, a quarter of
    the way down each round (x_m's weight grows as its residuals would not let it)."""
    from sea_codegen.analysis.identify.fit import quick_rel_stderr

    for i in range(ROUNDS):
        settled = True
        if reweight:
            old = fit.sigma.copy()
            fit.reweight(sol.x)
            settled = bool(np.allclose(old, fit.sigma, rtol=0.3))
        elif toward is not None:
            fit.sigma = np.maximum(toward, fit.sigma / 4)
            settled = bool(np.all(fit.sigma == toward))
        _, beta, _ = fit.solve(sol.x)
        new_friction = karnopp_profile(fit, sol.x, beta, fit.log.n)
        # half of the step from the friction before: the plain alternation can swing
        # between two frictions (and estimates) for ever; the fixed point is the same
        fit.friction = (new_friction if fit.friction is None or i == 0
                        else RELAX * new_friction + (1 - RELAX) * fit.friction)
        before = 0.5 * float(np.sum(fit.residuals(sol.x) ** 2))
        new = least_squares(fit, sol.x, STEPS * (len(sol.x) + 1), say)
        sd = quick_rel_stderr(new, fit)
        moved = float(np.max(np.abs(new.x - sol.x) / np.where(sd > 0, sd, np.inf)))
        gain = (before - new.cost) / max(new.cost, 1e-300)
        say(f"identify: friction round {i + 1}: cost {new.cost:.6g}, moved {moved:.3g} "
            "standard errors")
        sol = new
        if settled and moved < SETTLED and abs(gain) < 1e-3:
            break
    return sol


def friction_first(fit: Fit, x0: Array, noise: Array, say: Callable[[str], None]
                   ) -> Array:
    """A first estimate with Coulomb friction, from ``x0``: the fit with the friction of
    the logged velocity's sign, then the model's own friction (:func:`fit_with_friction`)
    under weights from the residuals until they settle, then under weights brought down to
    the outputs' ``noise``, then from the residuals again. The weights matter: the sign's
    friction is wrong by an impulse at every reversal, which x_m integrates and a_l does
    not, so the first weights lean on a_l; the model's friction then comes right with the
    masses and k, but the split of the lag between the delay and a force loop, and B_m,
    show in x_m, whose weight, left to its residuals, would stay low. A fitted force loop
    is held at its start while the sign's friction is fitted (its misfit would trade the
    loop for the delay, down to a time constant of zero, where nothing moves it again)."""
    space = fit.space
    held, x = space.holding_lag(x0)
    fit.space = held
    try:
        sol = fit_with_friction(fit, least_squares(fit, x, 40, say), say, reweight=True)
    finally:
        fit.space = space
    sol.x = space.releasing_lag(held, sol.x)
    sol = fit_with_friction(fit, sol, say, toward=noise)
    sol = fit_with_friction(fit, sol, say, reweight=True)
    x1: Array = sol.x
    return x1


__all__ = ["RELAX", "ROUNDS", "SETTLED", "STEPS", "SUBSTEPS", "fit_with_friction", "friction_first",
           "karnopp_profile", "line",
           "sign_profile", "velocity"]
