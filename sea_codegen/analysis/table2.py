"""Table 2 of the paper (Sec. 6) reproduced: five cases, BIC, BIC-AF and SEFF in time.

Each case renders a pure spring (k_des = 0.5k, k, 2k) or a Voigt model (0.5k with
0.5 B_l, 2k with 2 B_l); BIC only for k_des <= k, as the paper. Every run is the design's
actuator, estimator and Ts with the case's controller tuned by the default tuning,
:func:`sea_codegen.analysis.tuning.tuned_design` (fidelity of the rendered impedance,
stable and passive where it can be), simulated over the Sec. 6 chirp with the
generated C in the loop (:func:`sea_codegen.sim.run.simulate`), and identified by least
squares (:func:`sea_codegen.sim.run.identify`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from sea_codegen.analysis.tuning import default_tuning, tuned_design
from sea_codegen.numeric.design import BicLaw, Controller, Design, Law
from sea_codegen.params import SeaParams
from sea_codegen.sim.loop import spectral_radius
from sea_codegen.sim.run import Backend, Scenario, SimResult, identify, percent_errors, simulate

TABLE2_CASES: tuple[tuple[str, float, float | None], ...] = (
    ("0.5k", 0.5, None), ("k", 1.0, None), ("2k", 2.0, None),
    ("0.5k,0.5Bl", 0.5, 0.5), ("2k,2Bl", 2.0, 2.0),
)
"""(case, k_des / k, b_des / B_l or None) of Sec. 6."""
CONTROLLERS: tuple[str, ...] = ("BIC", "BIC-AF", "SEFF")
"""The controllers of Table 2, in its column order."""


def case_controller(kind: str, params: SeaParams, kf: float, bf: float | None,
                    bic_law: BicLaw = "ff_ref") -> Controller:
    """The (untuned) controller of one case: ``kind`` in :data:`CONTROLLERS`, k_des =
    ``kf`` k, b_des = ``bf`` B_l (None: pure spring)."""
    b_des = None if bf is None else bf * params.B_l
    law: Law
    if kind == "SEFF":
        law = "seff-spring" if b_des is None else "seff-voigt"
    else:
        law = "bic" if kind == "BIC" else "bic-af"
    return Controller(law=law, k_des=kf * params.k, b_des=b_des, bic_law=bic_law)


@dataclass(frozen=True)
class Table2Row:
    """One row of the reproduced Table 2 (errors in %) and the design that ran."""

    case: str
    controller: str
    k_err_pct: float
    b_err_pct: float
    M_err_pct: float
    stable: bool
    u_rms: float
    design: Design

    def as_json_dict(self) -> dict[str, Any]:
        """The row, with the tuning used (P [N/m], D [N s/m]; for BIC / BIC-AF also
        Λ_P = P/k, Λ_D = D/k [s])."""
        c = self.design.require_controller()
        out: dict[str, Any] = {
            "case": self.case, "controller": self.controller, "k_err_pct": self.k_err_pct,
            "b_err_pct": self.b_err_pct, "M_err_pct": self.M_err_pct, "stable": self.stable,
            "u_rms": self.u_rms, "law": c.law, "k_des": c.k_des, "b_des": c.b_des,
            "P": c.P, "D": c.D}
        if not c.is_seff and c.P is not None and c.D is not None:
            out["Lambda_P"] = c.P / self.design.sea.k
            out["Lambda_D"] = c.D / self.design.sea.k
        return out


def _cases() -> list[tuple[str, float, float | None, str]]:
    return [(case, kf, bf, kind) for case, kf, bf in TABLE2_CASES for kind in CONTROLLERS
            if not (kind == "BIC" and kf > 1.0)]


def table2(design: Design | None = None, seed: int = 0, backend: Backend = "c",
           bic_law: BicLaw = "ff_ref",
           progress: Callable[[str], None] | None = None
           ) -> tuple[list[Table2Row], dict[str, SimResult]]:
    """Run the five cases of Sec. 6 for BIC (k_des <= k only), BIC-AF and SEFF on
    ``design`` (default: the simulation preset); its controller, if any, gives the BIC
    filter settings, the cases give the laws and targets."""
    base = Design(SeaParams.preset("simulation")) if design is None else design
    p = base.sea
    scenario = Scenario(seed=seed)
    rows: list[Table2Row] = []
    runs: dict[str, SimResult] = {}
    for case, kf, bf, kind in _cases():
        if progress is not None:
            progress(f"table 2: {case:10s} {kind}")
        tuned = tuned_design(base.with_controller(_case(base, kind, kf, bf, bic_law)))
        res = simulate(tuned, scenario, backend)
        c = tuned.require_controller()
        b_target = p.B_l if c.b_des is None else c.b_des
        ok = res.stable
        errs = percent_errors(identify(res), c.k_des, b_target, p.M_l) if ok else (
            math.nan, math.nan, math.nan)
        rows.append(Table2Row(case, kind, *errs, stable=ok,
                              u_rms=float(np.sqrt(np.mean(res.u**2))), design=tuned))
        runs[f"{case}/{kind}"] = res
    return rows, runs


def _case(base: Design, kind: str, kf: float, bf: float | None, bic_law: BicLaw
          ) -> Controller:
    ctrl = case_controller(kind, base.sea, kf, bf, bic_law)
    if base.controller is not None:  # keep the design's BIC filter settings
        ctrl = dataclasses.replace(ctrl, cutoff_hz=base.controller.cutoff_hz,
                                   filter=base.controller.filter)
    return ctrl


def tuning_ranges(
    design: Design | None = None,
    freqs_hz: tuple[float, ...] = (3, 4, 6, 8, 12, 16, 24, 32),
    zeta: float = 0.7,
    cases: tuple[tuple[str, float, float | None], ...] = TABLE2_CASES,
    controllers: tuple[str, ...] = CONTROLLERS,
) -> dict[tuple[str, str], dict[str, tuple[float, float]]]:
    """How much the Table-2 errors depend on the tuning: for every case and controller, the
    range (min, max) of the k, b, M errors [%] over the motor-mode frequencies ``freqs_hz``
    whose sampled loop is stable (the paper tuned "by trial and error" and gives no gains).
    """
    base = Design(SeaParams.preset("simulation")) if design is None else design
    p = base.sea
    out: dict[tuple[str, str], dict[str, tuple[float, float]]] = {}
    for case, kf, bf in cases:
        for kind in controllers:
            if kind == "BIC" and kf > 1.0:
                continue
            ctrl = _case(base, kind, kf, bf, "ff_ref")
            errs = []
            for f in freqs_hz:
                candidate = base.with_controller(ctrl.retuned(*default_tuning(p, f, zeta)))
                if spectral_radius(candidate) >= 1.0:
                    continue
                res = simulate(candidate)
                if res.stable:
                    b_target = p.B_l if ctrl.b_des is None else ctrl.b_des
                    errs.append(percent_errors(identify(res), ctrl.k_des, b_target, p.M_l))
            if errs:
                a = np.array(errs)
                out[(case, kind)] = {name: (float(a[:, i].min()), float(a[:, i].max()))
                                     for i, name in enumerate(("k", "b", "M"))}
    return out
