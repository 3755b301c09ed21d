"""The outcome of one tuning (:func:`sea_codegen.analysis.tuning.tune`) and, when the
request cannot be met, the sentence that says why and what to change."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

from sea_codegen.analysis.fidelity import Evaluation
from sea_codegen.design import Controller, Design, Hardware

__all__ = ["Limits", "TuneResult", "actuator_text", "bench_clause", "refusal_reason"]


@dataclass(frozen=True)
class TuneResult:
    """Outcome of :func:`tune` (SI units).

    Attributes
    ----------
    P, D : float
        Recommended tuning [N/m], [N s/m] (the best candidate even if not accepted).
    k_des : float
        Target stiffness [N/m].
    objective : float
        Worst relative impedance error over the band and the box (0.01 = 1 %), checked
        densely (:func:`~sea_codegen.analysis.fidelity.verify`).
    nominal_objective : float
        The same without model error (the design on the actuator it was built for).
    band_hz : (float, float)
        The task band [Hz].
    objective_hz : float
        Where the worst error is [Hz] (nan: unstable).
    margin : float
        Smallest :math:`\\Re\\{I(j\\omega)\\}` up to Nyquist over the box [N s/m],
        checked densely.
    margin_hz : float
        Where it is [Hz] (nan: unstable).
    stable : bool
        Spectral radius <= ``rho_limit`` at every point of the box.
    passive : bool
        Stable and margin >= 0.
    passivity_required : bool
        Whether passivity was a constraint (``passive=False`` drops it).
    rho_max, rho_limit : float
        Largest spectral radius over the box, and the accepted limit.
    u_noise : float
        RMS motor force from the sensor noises, nominal loop [N].
    u_noise_max : float or None
        The noise budget [N].
    x_noise, x_noise_max : float
        RMS load position from the sensor noises, and its limit [m] (None: no limit).
    gain_margin : float
        The gain margin required.
    f_motor_hz, zeta : float
        The motor mode of (P, D).
    force_psd : float or None
        The estimator's force_psd of the result (SEFF).
    on_boundary : tuple of str
        Search bounds the answer sits on (empty: an interior optimum).
    evaluations : int
        Objective evaluations (calls: a point met again is taken from the search's memo,
        its nominal loop kept for the noise stage).
    reason : str
        Why the request cannot be met ("" when it can).
    design : Design
        The design with the recommended tuning (and force_psd) in it.
    """

    P: float
    D: float
    k_des: float
    objective: float
    nominal_objective: float
    band_hz: tuple[float, float]
    objective_hz: float
    margin: float
    margin_hz: float
    stable: bool
    passive: bool
    passivity_required: bool
    rho_max: float
    rho_limit: float
    u_noise: float
    u_noise_max: float | None
    x_noise: float
    x_noise_max: float | None
    gain_margin: float
    f_motor_hz: float
    zeta: float
    force_psd: float | None
    on_boundary: tuple[str, ...]
    evaluations: int
    reason: str
    design: Design = field(repr=False)

    @property
    def accepted(self) -> bool:
        """Every constraint holds (stability, passivity if required, noise budget)."""
        return self.reason == ""

    def as_json_dict(self) -> dict[str, Any]:
        def num(v: float | None) -> float | None:
            return None if v is None or not math.isfinite(v) else float(v)

        c = self.design.require_controller()
        out: dict[str, Any] = {
            "P": self.P, "D": self.D, "k_des": self.k_des, "b_des": c.b_des, "law": c.law.name,
            "objective": num(self.objective),
            "nominal_objective": num(self.nominal_objective), "band_hz": list(self.band_hz),
            "objective_hz": num(self.objective_hz), "margin": num(self.margin),
            "margin_hz": num(self.margin_hz), "stable": self.stable, "passive": self.passive,
            "passivity_required": self.passivity_required, "rho_max": num(self.rho_max),
            "rho_limit": self.rho_limit, "u_noise": num(self.u_noise),
            "u_noise_max": self.u_noise_max, "x_noise": num(self.x_noise),
            "x_noise_max": self.x_noise_max, "gain_margin": self.gain_margin,
            "f_motor_hz": self.f_motor_hz,
            "zeta": self.zeta, "force_psd": self.force_psd,
            "on_boundary": list(self.on_boundary), "evaluations": self.evaluations,
            "reason": self.reason,
        }
        if not c.is_seff:
            out["Lambda_P"], out["Lambda_D"] = self.P / self.design.sea.k, \
                self.D / self.design.sea.k
        return out


@dataclass(frozen=True)
class Limits:
    """The constraints of one :func:`tune` request."""

    rho: float
    passive: bool
    x_noise: float
    u_noise: float | None


def actuator_text(hardware: Hardware) -> str:
    """The bench's actuator in words (``"a delay of 0.5 ms and a 500 Hz force loop"``; ""
    for an ideal one)."""
    parts = []
    if hardware.delay > 0:
        parts.append(f"a delay of {1e3 * hardware.delay:g} ms")
    if hardware.force_bandwidth is not None:
        parts.append(f"a {hardware.force_bandwidth:g} Hz force loop")
    return " and ".join(parts)


def bench_clause(hardware: Hardware, seff: bool) -> str:
    """The bench's actuator in words with what the controller makes of it: a SEFF step
    knows a declared delay (it predicts over it: :attr:`~sea_codegen.numeric.steps.
    StepDesign.split`); the force loop, and BIC's delay, no controller models (``"a delay
    of 1 ms the step predicts over and a 500 Hz force loop the controller does not
    model"``; "" for an ideal actuator)."""
    known = (f"a delay of {1e3 * hardware.delay:g} ms the step predicts over"
             if seff and hardware.delay > 0 else "")
    unknown = actuator_text(replace(hardware, delay=0.0) if seff else hardware)
    return " and ".join(p for p in (known, unknown and f"{unknown} the controller does not "
                                    "model") if p)


def refusal_reason(c: Controller, unc: dict[str, float], lim: Limits, stable: bool,
                   is_passive: bool, ev: Evaluation, nyq: float,
                   hardware: Hardware | None = None) -> str:
    """Why the best tuning found does not meet ``lim`` ("" when it does), and what to
    change: the request (law, k_des, b_des, the model errors, the actuator's delay and
    force loop) named as given."""
    k = c.actuator
    errors = ", ".join(f"{k.name_of(n)} ±{100 * u:g} %" for n, u in unc.items() if u > 0)
    target = f"k_des = {c.k_des:g} {k.stiffness}" + (
        "" if c.b_des is None else f", b_des = {c.b_des:g} {k.damping}")
    what = f"{c.kind} for {target}, " + (f"model errors {errors}" if errors
                                          else "no model error")
    bench = "" if hardware is None else bench_clause(hardware, c.is_seff)
    if bench:
        what += f", {bench}"
    lower = "k_des" if c.b_des is None else "k_des or b_des"
    if errors:
        lower += " or the uncertainty"
    if bench:
        lower += (", shorten the delay" if hardware is not None and hardware.delay > 0
                  else "") + (", or a faster force loop"
                              if hardware is not None and hardware.force_bandwidth else "")
    if not stable:
        if not math.isfinite(ev.rho) or ev.rho >= 1:
            return (f"no tuning keeps the sampled loop stable with spectral radius <= "
                    f"{lim.rho:.7f} and its gain margin ({what}; the best is unstable): "
                    f"lower {lower}")
        return (f"no tuning keeps every mode of the loop within the decay margin, spectral "
                f"radius <= {lim.rho:.7f} with its gain margin ({what}): the best is stable "
                f"but slower, spectral radius {ev.rho:.7f}; accept it with --rho-max "
                f"{math.ceil(ev.rho * 1e7) / 1e7:.7f} (tune; rho_max in Python), or lower "
                f"{lower}")
    if lim.passive and not is_passive:
        why = ("; the step predicts the state over the delay, not the external force, which "
               "acts unanswered for that long (docs/embedding.md, Timing)"
               if c.is_seff and hardware is not None and hardware.delay > 0 else "")
        return (f"stable, but no tuning keeps Re I(jw) >= 0 up to {nyq:g} Hz ({what}): the "
                f"best reaches {ev.re_min:.3g} {k.damping}{why}; lower {lower}, or drop the "
                "passivity "
                "requirement (--no-passive)")
    if ev.x_noise > lim.x_noise:
        return (f"no tuning keeps the load's noise-driven jitter <= {lim.x_noise:.3g} "
                f"{k.position} RMS ({what}): the best reaches {ev.x_noise:.3g} {k.position}; "
                "raise --x-noise-max or lower k_des")
    if lim.u_noise is not None and ev.u_noise > lim.u_noise:
        return (f"no tuning keeps the noise-driven u RMS <= {lim.u_noise:g} {k.force} "
                f"({what}): the best reaches {ev.u_noise:.3g} {k.force}; raise the budget or "
                "lower k_des")
    return ""
