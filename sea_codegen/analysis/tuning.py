"""A gain tuner: SEFF P and D that keep the implemented loop stable and passive over a box
of model errors (``sea-codegen tune``).

The controller (Kalman filter and gains) is built from the parameters it believes; the true
plant may differ by a factor :math:`\\Delta \\in [1 - u, 1 + u]` on each of
:math:`M_m, B_m, M_l, B_l, k` (the Δ of Sec. 5). A candidate (P, D) is accepted when, at
every corner of that box and at the nominal point, the sampled closed loop is stable
(spectral radius < 1) and the rendered impedance of the *implemented* loop
(:func:`sea_codegen.sim.run.sampled_impedance`: 1 kHz controller + Kalman filter on the
continuous plant) has :math:`\\Re\\{I(j\\omega)\\} \\ge 0` on a dense grid up to the Nyquist
frequency. Candidates place the motor mode :math:`M_m s^2 + (B_m + D)s + (k + P)` on a grid
of natural frequencies and damping ratios; the one with the largest passivity margin
(smallest :math:`\\Re\\{I\\}` over box and frequency, N s/m) wins.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from sea_codegen.errors import GainError, SeaCodegenError
from sea_codegen.params import FIELDS, SeaParams
from sea_codegen.sim import run as sim

FREQS_HZ: tuple[float, ...] = tuple(float(f) for f in range(3, 41, 2))
ZETAS: tuple[float, ...] = (0.5, 0.7, 1.0, 1.5, 2.0)


@dataclass(frozen=True)
class TuneResult:
    """Outcome of :func:`tune`.

    Attributes
    ----------
    P, D : float
        Recommended tuning [N/m], [N s/m] (the best candidate even if not accepted).
    k_des : float
        [N/m]
    margin : float
        Smallest :math:`\\Re\\{I(j\\omega)\\}` over the box and frequencies [N s/m].
    stable, passive : bool
        At every point of the box.
    rho_max : float
        Largest spectral radius over the box.
    reason : str
        Why the request cannot be met ("" when it can).
    """

    P: float
    D: float
    k_des: float
    margin: float
    stable: bool
    passive: bool
    rho_max: float
    f_motor_hz: float
    zeta: float
    reason: str

    def as_json_dict(self) -> dict[str, Any]:
        margin = self.margin if math.isfinite(self.margin) else None  # JSON has no -inf
        return {"P": self.P, "D": self.D, "k_des": self.k_des, "margin": margin,
                "stable": self.stable, "passive": self.passive, "rho_max": self.rho_max,
                "f_motor_hz": self.f_motor_hz, "zeta": self.zeta, "reason": self.reason}


def box_corners(params: SeaParams, uncertainty: dict[str, float]) -> list[SeaParams]:
    """The parameter sets the controller may believe: nominal plus every corner."""
    for name, u in uncertainty.items():
        if name not in FIELDS:
            raise GainError(f"unknown parameter {name!r} in the uncertainty; use {FIELDS}")
        if not (0.0 <= u < 1.0):
            raise GainError(f"uncertainty of {name} must be in [0, 100) %, got {100 * u:g} %")
    names = [n for n in FIELDS if uncertainty.get(n, 0.0) > 0]
    out = [params]
    for signs in itertools.product((-1.0, 1.0), repeat=len(names)):
        factors = {n: 1.0 + s * uncertainty[n] for n, s in zip(names, signs, strict=True)}
        if any(getattr(params, n) == 0.0 for n in factors):  # B = 0 stays 0
            factors = {n: f for n, f in factors.items() if getattr(params, n) != 0.0}
        out.append(params.scaled(**factors))
    return out


def evaluate(params: SeaParams, believed: list[SeaParams], k_des: float, P: float, D: float,
             omegas: np.ndarray, Ts: float = 1e-3,
             stop_below: float = -math.inf) -> tuple[float, float]:
    """(max spectral radius, min Re I) over the believed parameter sets (true plant
    ``params``). Unstable points give min Re I = -inf. The search stops early once
    min Re I falls below ``stop_below`` (the candidate cannot win any more)."""
    rho_max, re_min = 0.0, math.inf
    for ctrl in believed:
        spec = sim.ControllerSpec("SEFF", k_des, None, P, D)
        try:
            rho = float(np.max(np.abs(np.linalg.eigvals(
                sim.loop_matrix(spec, ctrl, Ts, plant_params=params)))))
        except SeaCodegenError:
            return math.inf, -math.inf
        rho_max = max(rho_max, rho)
        if rho >= 1.0:
            return rho_max, -math.inf
        re_min = min(re_min, float(np.min(sim.sampled_impedance(
            spec, ctrl, omegas, Ts, plant_params=params).real)))
        if re_min < stop_below:
            return rho_max, re_min
    return rho_max, re_min


def tune(params: SeaParams, k_des: float, uncertainty: dict[str, float], Ts: float = 1e-3,
         n_freq: int = 120, progress: Callable[[str], None] | None = None) -> TuneResult:
    """Recommend SEFF (P, D) for ``k_des`` [N/m] robust to ``uncertainty``
    (``{"k": 0.2, ...}``: relative errors of the controller's parameters)."""
    if not (math.isfinite(k_des) and k_des > 0):
        raise GainError(f"k_des must be finite and > 0 N/m, got {k_des!r}")
    believed = box_corners(params, uncertainty)
    omegas = np.logspace(-1, math.log10(math.pi / Ts), n_freq)
    best: tuple[float, float, float, float, float, float] | None = None
    for i, f in enumerate(FREQS_HZ):
        if progress is not None:
            progress(f"tune: motor mode {f:g} Hz ({i + 1}/{len(FREQS_HZ)}), "
                     f"{len(believed)} parameter sets")
        for z in ZETAS:
            P, D = sim.default_tuning(params, f, z)
            rho, re = evaluate(params, believed, k_des, P, D, omegas, Ts,
                               stop_below=-math.inf if best is None else best[0])
            key = (re, -rho)
            if best is None or key > (best[0], -best[1]):
                best = (re, rho, P, D, f, z)
    assert best is not None
    re, rho, P, D, f, z = best
    stable = rho < 1.0
    passive = stable and re >= 0.0
    reason = ""
    unc = ", ".join(f"{n} ±{100 * u:g} %" for n, u in uncertainty.items() if u > 0) or "none"
    if not stable:
        reason = (f"no motor-mode tuning of {FREQS_HZ[0]:g}-{FREQS_HZ[-1]:g} Hz keeps the "
                  f"1 kHz loop stable for k_des = {k_des:g} N/m with errors {unc}: "
                  "lower k_des or the uncertainty")
    elif not passive:
        reason = (f"stable, but no tuning keeps Re I(jw) >= 0 up to {1 / (2 * Ts):g} Hz for "
                  f"k_des = {k_des:g} N/m with errors {unc}: the best reaches "
                  f"{re:.3g} N s/m; lower k_des or the uncertainty")
    return TuneResult(P=P, D=D, k_des=k_des, margin=re, stable=stable, passive=passive,
                      rho_max=rho, f_motor_hz=f, zeta=z, reason=reason)


def region_figure(params: SeaParams, k_des: float, uncertainty: dict[str, float], path: Any,
                  n: int = 18, Ts: float = 1e-3,
                  progress: Callable[[str], None] | None = None) -> None:
    """PNG of the (P, D) plane: unstable / stable / stable and passive over the box."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    believed = box_corners(params, uncertainty)
    omegas = np.logspace(-1, math.log10(math.pi / Ts), 60)
    Ps = np.linspace(-0.8 * params.k, 30 * params.k, n)
    Ds = np.linspace(-0.5 * params.B_m + 1.0, 400.0, n)
    grid = np.zeros((n, n))
    for i, D in enumerate(Ds):
        if progress is not None:
            progress(f"tune --plot: row {i + 1}/{n}")
        for j, P in enumerate(Ps):
            rho, re = evaluate(params, believed, k_des, float(P), float(D), omegas, Ts)
            grid[i, j] = 0 if rho >= 1 else (2 if re >= 0 else 1)
    fig, ax = plt.subplots(figsize=(6.5, 5))
    cmap = matplotlib.colors.ListedColormap(["#d73027", "#fee08b", "#1a9850"])
    ax.pcolormesh(Ps, Ds, grid, cmap=cmap, vmin=0, vmax=2, shading="nearest")
    ax.set_xlabel("P [N/m]")
    ax.set_ylabel("D [N s/m]")
    ax.set_title(f"SEFF, k_des = {k_des:g} N/m, errors {uncertainty or 'none'}\n"
                 "red: unstable, yellow: stable, green: stable and passive (all of the box)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def best_nominal(kind: sim.ControllerKind, params: SeaParams, k_des: float,
                 omegas: np.ndarray, Ts: float = 1e-3) -> tuple[float, float, float, float]:
    """(min Re I, spectral radius, P, D) of the best motor-mode tuning of the grid for the
    nominal loop (no model error), best = largest min Re I among the stable ones."""
    best = (-math.inf, math.inf, math.nan, math.nan)
    for f in FREQS_HZ:
        for z in ZETAS:
            P, D = sim.default_tuning(params, f, z)
            spec = sim.ControllerSpec(kind, k_des, None, P, D)
            try:
                rho = sim.spectral_radius(spec, params, Ts)
            except SeaCodegenError:
                continue
            if rho >= 1.0:
                continue
            re = float(np.min(sim.sampled_impedance(spec, params, omegas, Ts).real))
            if re > best[0]:
                best = (re, rho, P, D)
    return best


def max_passive_kdes(kind: sim.ControllerKind, params: SeaParams,
                     multiples: tuple[float, ...] = (0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0,
                                                     2.5, 3.0, 4.0, 6.0),
                     Ts: float = 1e-3, n_freq: int = 150) -> tuple[float, list[dict[str, Any]]]:
    """Largest ``k_des`` (a multiple of k from ``multiples``) that ``kind`` renders
    passively in the implemented 1 kHz loop with some tuning of the grid: the loop stable
    and :math:`\\Re\\{I(j\\omega)\\} \\ge 0` on ``n_freq`` frequencies up to Nyquist.

    In continuous time (ideal derivatives, full state) SEFF and BIC-AF render
    :math:`M_l s + B_l + k_{des}/s`, passive for every k_des; this is what sampling, the
    filters and the Kalman filter leave of that. Returns (largest k_des [N/m] or 0, the
    trials).
    """
    omegas = np.logspace(-1, math.log10(math.pi / Ts), n_freq)
    best_k = 0.0
    trials = []
    for mult in multiples:
        re, rho, P, D = best_nominal(kind, params, mult * params.k, omegas, Ts)
        ok = math.isfinite(re) and re >= 0.0
        trials.append({"k_des": mult * params.k, "multiple": mult, "min_re": re, "rho": rho,
                       "P": P, "D": D, "passive": ok})
        if ok:
            best_k = max(best_k, mult * params.k)
    return best_k, trials
