"""A gain tuner: SEFF P and D that keep the implemented loop stable and passive over a box
of model errors (``sea-codegen tune``), and the
tuning rule of every simulation (:func:`tuned_design`).

The controller (Kalman filter and gains) is built from the parameters it believes; the true
plant may differ by a factor :math:`\\Delta \\in [1 - u, 1 + u]` on each of
:math:`M_m, B_m, M_l, B_l, k` (the Δ of Sec. 5). A candidate (P, D) is accepted when, at
every corner of that box and at the nominal point, the sampled closed loop is stable
(spectral radius < 1) and the rendered impedance of the *implemented* loop
(:func:`sea_codegen.sim.loop.sampled_impedance`: 1 kHz controller + Kalman filter on the
continuous plant) has :math:`\\Re\\{I(j\\omega)\\} \\ge 0` on a dense grid up to the Nyquist
frequency. Candidates place the motor mode :math:`M_m s^2 + (B_m + D)s + (k + P)` on a grid
of natural frequencies and damping ratios; the one with the largest passivity margin
(smallest :math:`\\Re\\{I\\}` over box and frequency, N s/m) wins.

The tuning rule of the simulations (:func:`tuned_design`), a stated rule, not trial and
error: the motor-side closed-loop mode :math:`M_m s^2 + (B_m + D)s + (k + P)` is placed
(:func:`default_tuning`) at the natural frequency of :data:`TUNING_GRID_HZ` that gives the
sampled loop its smallest spectral radius (largest stability margin), with damping ratio
``zeta`` (default 0.7): :math:`P = M_m\\omega^2 - k`, :math:`D = 2\\zeta M_m\\omega - B_m`.
BIC and BIC-AF use the same mode through :math:`\\Lambda_P = P/k`,
:math:`\\Lambda_D = D/k` (the equivalence of Sec. 3.3).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from sea_codegen.errors import GainError, SeaCodegenError, SimulationError
from sea_codegen.numeric.design import Controller, Design, Law
from sea_codegen.params import FIELDS, SeaParams
from sea_codegen.sim.loop import assemble_loop, sampled_impedance, spectral_radius

FREQS_HZ: tuple[float, ...] = tuple(float(f) for f in range(3, 41, 2))
"""Motor-mode natural frequencies [Hz] :func:`tune` searches."""
ZETAS: tuple[float, ...] = (0.5, 0.7, 1.0, 1.5, 2.0)
"""Motor-mode damping ratios :func:`tune` searches."""
TUNING_GRID_HZ: tuple[float, ...] = tuple(float(f) for f in range(3, 41))
"""Motor-mode frequencies [Hz] the tuning rule of the simulations searches."""


def default_tuning(params: SeaParams, f_motor: float = 8.0, zeta: float = 0.7
                   ) -> tuple[float, float]:
    """(P [N/m], D [N s/m]) placing the motor mode at ``f_motor`` [Hz] with damping
    ``zeta``."""
    w = 2 * math.pi * f_motor
    return params.M_m * w**2 - params.k, 2 * zeta * params.M_m * w - params.B_m


def tuned_design(design: Design, zeta: float = 0.7,
                 radius: Callable[[Design], float] | None = None) -> Design:
    """The tuning rule: ``design`` with its controller's P, D from the motor mode
    (:func:`default_tuning`) at the frequency of :data:`TUNING_GRID_HZ` that gives the
    sampled loop its smallest spectral radius (largest stability margin), damping ``zeta``.

    ``radius`` computes the spectral radius of a candidate (default: the loop of
    :func:`sea_codegen.sim.loop.spectral_radius`; :mod:`sea_codegen.analysis.experiments`
    passes its Sec. 7 loop).

    Raises
    ------
    SimulationError
        If no frequency of the grid gives a stable loop.
    """
    c = design.require_controller()
    measure = spectral_radius if radius is None else radius
    best: tuple[float, Design] | None = None
    for f in TUNING_GRID_HZ:
        candidate = design.with_controller(c.retuned(*default_tuning(design.sea, f, zeta)))
        try:
            rho = measure(candidate)
        except SeaCodegenError:
            continue
        if best is None or rho < best[0]:
            best = (rho, candidate)
    if best is None or best[0] >= 1.0:
        raise SimulationError(
            f"{c.kind} cannot render k_des = {c.k_des:g} N/m stably with any motor mode of "
            f"{TUNING_GRID_HZ[0]:g}..{TUNING_GRID_HZ[-1]:g} Hz (spectral radius "
            f"{'n/a' if best is None else f'{best[0]:.4f}'})"
        )
    return best[1]


def tuned(law: Law, params: SeaParams, k_des: float, b_des: float | None = None,
          zeta: float = 0.7, **design: Any) -> Design:
    """Shorthand: :func:`tuned_design` of a :class:`~sea_codegen.numeric.design.Design`
    for ``params`` with the controller ``law``, ``k_des`` [N/m] (and ``b_des`` [N s/m]);
    ``design`` passes ``estimator``/``Ts`` on, and ``bic_law``/``cutoff_hz``/``filter``
    to the controller."""
    ctrl_keys = {"bic_law", "cutoff_hz", "filter", "u_max"}
    ctrl = {k: v for k, v in design.items() if k in ctrl_keys}
    rest = {k: v for k, v in design.items() if k not in ctrl_keys}
    controller = Controller(law=law, k_des=k_des, b_des=b_des, **ctrl)
    return tuned_design(Design(params, controller, **rest), zeta)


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
    design : Design
        The design with the recommended tuning (P, D) in its controller.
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
    design: Design | None = None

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


def evaluate(design: Design, believed: list[SeaParams], omegas: np.ndarray,
             stop_below: float = -math.inf) -> tuple[float, float]:
    """(max spectral radius, min Re I [N s/m]) of ``design``'s controller built for each
    believed parameter set, on the true plant ``design.sea``. Unstable points give
    min Re I = -inf. The search stops early once min Re I falls below ``stop_below`` (the
    candidate cannot win any more)."""
    rho_max, re_min = 0.0, math.inf
    for ctrl in believed:
        candidate = design.replace(sea=ctrl)
        try:
            rho = assemble_loop(candidate, plant=design.sea).spectral_radius
        except SeaCodegenError:
            return math.inf, -math.inf
        rho_max = max(rho_max, rho)
        if rho >= 1.0:
            return rho_max, -math.inf
        re_min = min(re_min, float(np.min(sampled_impedance(
            candidate, omegas, plant=design.sea).real)))
        if re_min < stop_below:
            return rho_max, re_min
    return rho_max, re_min


def _seff(design: Design, k_des: float | None = None) -> Design:
    """``design`` with a SEFF spring controller of ``k_des`` (default: the design's)."""
    c = design.controller
    if k_des is None:
        if c is None:
            raise GainError("tune needs k_des: give --k-des or a [controller] table")
        k_des = c.k_des
    if not (math.isfinite(k_des) and k_des > 0):
        raise GainError(f"k_des must be finite and > 0 N/m, got {k_des!r}")
    law = c.law if c is not None and c.is_seff else "seff-spring"
    b_des = c.b_des if c is not None and law == "seff-voigt" else None
    return design.with_controller(Controller(law=law, k_des=k_des, b_des=b_des))


def tune(design: Design, uncertainty: dict[str, float], n_freq: int = 120,
         progress: Callable[[str], None] | None = None) -> TuneResult:
    """Recommend SEFF (P, D) for the design's k_des, robust to model errors.

    Every candidate of the motor-mode grid (:data:`FREQS_HZ` × :data:`ZETAS`) is built for
    each corner of the uncertainty box (and the nominal point) and run on the nominal
    plant; the one with the largest passivity margin wins.

    Parameters
    ----------
    design : Design
        The actuator (the true plant), estimator and Ts, with a SEFF controller whose
        ``k_des`` [N/m] is the target (its P, D are ignored); a BIC controller or none is
        replaced by ``seff-spring``.
    uncertainty : dict of str to float
        Relative errors of the controller's parameters, e.g. ``{"k": 0.05, "M_m": 0.05}``
        (each in [0, 1)).
    n_freq : int
        Frequencies of the passivity check, log-spaced from 0.1 rad/s to Nyquist.
    progress : callable, optional
        Called with a line of text per motor-mode frequency.

    Returns
    -------
    TuneResult
        P [N/m], D [N s/m], margin min Re I [N s/m], stability, passivity, the reason when
        the request cannot be met, and ``design`` with the recommended tuning.
    """
    design = _seff(design)
    params, k_des, Ts = design.sea, design.require_controller().k_des, design.Ts
    believed = box_corners(params, uncertainty)
    omegas = np.logspace(-1, math.log10(math.pi / Ts), n_freq)
    best: tuple[float, float, float, float, float, float] | None = None
    for i, f in enumerate(FREQS_HZ):
        if progress is not None:
            progress(f"tune: motor mode {f:g} Hz ({i + 1}/{len(FREQS_HZ)}), "
                     f"{len(believed)} parameter sets")
        for z in ZETAS:
            P, D = default_tuning(params, f, z)
            candidate = design.with_controller(design.require_controller().retuned(P, D))
            rho, re = evaluate(candidate, believed, omegas,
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
                  f"{1e-3 / Ts:g} kHz loop stable for k_des = {k_des:g} N/m with errors {unc}: "
                  "lower k_des or the uncertainty")
    elif not passive:
        reason = (f"stable, but no tuning keeps Re I(jw) >= 0 up to {1 / (2 * Ts):g} Hz for "
                  f"k_des = {k_des:g} N/m with errors {unc}: the best reaches "
                  f"{re:.3g} N s/m; lower k_des or the uncertainty")
    return TuneResult(P=P, D=D, k_des=k_des, margin=re, stable=stable, passive=passive,
                      rho_max=rho, f_motor_hz=f, zeta=z, reason=reason,
                      design=design.with_controller(design.require_controller().retuned(P, D)))


def region_figure(design: Design, uncertainty: dict[str, float], path: Any, n: int = 18,
                  progress: Callable[[str], None] | None = None) -> None:
    """PNG of the (P, D) plane: unstable / stable / stable and passive over the box."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    design = _seff(design)
    params, Ts, k_des = design.sea, design.Ts, design.require_controller().k_des
    believed = box_corners(params, uncertainty)
    omegas = np.logspace(-1, math.log10(math.pi / Ts), 60)
    Ps = np.linspace(-0.8 * params.k, 30 * params.k, n)
    Ds = np.linspace(-0.5 * params.B_m + 1.0, 400.0, n)
    grid = np.zeros((n, n))
    for i, D in enumerate(Ds):
        if progress is not None:
            progress(f"tune --plot: row {i + 1}/{n}")
        for j, P in enumerate(Ps):
            candidate = design.with_controller(
                design.require_controller().retuned(float(P), float(D)))
            rho, re = evaluate(candidate, believed, omegas)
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


def best_nominal(design: Design, omegas: np.ndarray) -> tuple[float, float, float, float]:
    """(min Re I, spectral radius, P, D) of the best motor-mode tuning of the grid for the
    nominal loop of ``design``'s controller (no model error), best = largest min Re I
    among the stable ones."""
    c = design.require_controller()
    best = (-math.inf, math.inf, math.nan, math.nan)
    for f in FREQS_HZ:
        for z in ZETAS:
            P, D = default_tuning(design.sea, f, z)
            candidate = design.with_controller(c.retuned(P, D))
            try:
                rho = spectral_radius(candidate)
            except SeaCodegenError:
                continue
            if rho >= 1.0:
                continue
            re = float(np.min(sampled_impedance(candidate, omegas).real))
            if re > best[0]:
                best = (re, rho, P, D)
    return best


def max_passive_kdes(design: Design, law: Law,
                     multiples: tuple[float, ...] = (0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0,
                                                     2.5, 3.0, 4.0, 6.0),
                     n_freq: int = 150) -> tuple[float, list[dict[str, Any]]]:
    """Largest ``k_des`` (a multiple of k from ``multiples``) that the controller ``law``
    renders passively in the implemented loop of ``design`` (its actuator, estimator, Ts;
    BIC filters of its controller, if any) with some tuning of the grid: the loop stable
    and :math:`\\Re\\{I(j\\omega)\\} \\ge 0` on ``n_freq`` frequencies up to Nyquist.

    In continuous time (ideal derivatives, full state) SEFF and BIC-AF render
    :math:`M_l s + B_l + k_{des}/s`, passive for every k_des; this is what sampling, the
    filters and the Kalman filter leave of that. Returns (largest k_des [N/m] or 0, the
    trials).
    """
    params, Ts = design.sea, design.Ts
    omegas = np.logspace(-1, math.log10(math.pi / Ts), n_freq)
    base = design.controller
    best_k = 0.0
    trials = []
    for mult in multiples:
        k_des = mult * params.k
        ctrl = (Controller(law=law, k_des=k_des) if base is None else
                dataclasses.replace(base, law=law, k_des=k_des, b_des=None, P=None, D=None))
        re, rho, P, D = best_nominal(design.with_controller(ctrl), omegas)
        ok = math.isfinite(re) and re >= 0.0
        trials.append({"k_des": k_des, "multiple": mult, "min_re": re, "rho": rho,
                       "P": P, "D": D, "passive": ok})
        if ok:
            best_k = max(best_k, k_des)
    return best_k, trials
