"""Passivity of the implemented loop: the largest k_des each controller renders passively
(``sea-codegen passive-limit``).

The controller (Kalman filter and gains) is built from the parameters it believes; the true
plant may differ by a factor :math:`\\Delta \\in [1 - u, 1 + u]` on each of
:math:`M_m, B_m, M_l, B_l, k` (the Δ of Sec. 5): :func:`~sea_codegen.params.box_corners`
lists the believed parameter sets (the box the tuner, :mod:`sea_codegen.analysis.fidelity`,
evaluates a tuning over). :func:`max_passive_kdes` searches
the motor-mode grid (:data:`FREQS_HZ` × :data:`ZETAS`) of
:func:`~sea_codegen.numeric.gains.default_tuning` for the largest passivity margin.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from sea_codegen.analysis.fidelity import DEFAULT_BAND_HZ, verify
from sea_codegen.design import Controller, Design
from sea_codegen.errors import SeaCodegenError
from sea_codegen.laws import Law, law_named
from sea_codegen.numeric.gains import default_tuning
from sea_codegen.sim.loop import sampled_impedance, spectral_radius

FREQS_HZ: tuple[float, ...] = tuple(float(f) for f in range(3, 41, 2))
"""Motor-mode natural frequencies [Hz] of the passive-limit grid."""
ZETAS: tuple[float, ...] = (0.5, 0.7, 1.0, 1.5, 2.0)
"""Motor-mode damping ratios of the passive-limit grid."""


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


def max_passive_kdes(design: Design, law: Law | str,
                     multiples: tuple[float, ...] = (0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0,
                                                     2.5, 3.0, 4.0, 6.0),
                     n_freq: int = 150) -> tuple[float, list[dict[str, Any]]]:
    """Largest ``k_des`` (a multiple of k from ``multiples``) that the controller ``law``
    renders passively in the implemented loop of ``design`` (its actuator, estimator, Ts;
    BIC filters of its controller, if any) with some tuning of the grid: the loop stable
    and :math:`\\Re\\{I(j\\omega)\\} \\ge 0` on ``n_freq`` frequencies up to Nyquist, the
    best tuning's then checked densely (:func:`~sea_codegen.analysis.fidelity.verify`).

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
    the_law = law_named(law)
    for mult in multiples:
        k_des = mult * params.k
        ctrl = (Controller(law=the_law, k_des=k_des) if base is None else
                dataclasses.replace(base, law=the_law, k_des=k_des, b_des=None, P=None, D=None))
        re, rho, P, D = best_nominal(design.with_controller(ctrl), omegas)
        if math.isfinite(re) and re >= 0.0:
            # the grid's answer checked densely, the minimum refined (a dip between the
            # grid's points would make the claim a grid artefact)
            tuned = design.with_controller(ctrl.retuned(P, D))
            re = min(re, verify(tuned, [params], DEFAULT_BAND_HZ).re_min)
        ok = math.isfinite(re) and re >= 0.0
        trials.append({"k_des": k_des, "multiple": mult, "min_re": re, "rho": rho,
                       "P": P, "D": D, "passive": ok})
        if ok:
            best_k = max(best_k, k_des)
    return best_k, trials
