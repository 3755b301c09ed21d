"""Table 2 of the paper (Sec. 6) reproduced: five cases, BIC, BIC-AF and SEFF in time.

Each case renders a pure spring (k_des = 0.5k, k, 2k) or a Voigt model (0.5k with
0.5 B_l, 2k with 2 B_l); BIC only for k_des <= k, as the paper. Every run is the design's
actuator, estimator and Ts with the case's controller tuned by the default tuning,
:func:`sea_codegen.analysis.tuning.tuned_design` (fidelity of the rendered impedance,
stable and passive where it can be), simulated over the Sec. 6 chirp with the
generated C in the loop (:func:`sea_codegen.sim.run.simulate`), and identified by least
squares (:func:`sea_codegen.sim.run.fit_impedance`). A row whose controller no tuning makes
stable on the actuator (e.g. BIC-AF at 2k on a stiff, well damped one) is not simulated: it
is reported with its reason (:attr:`Table2Row.reason`), the other rows as before.

The 13 rows are independent: :func:`table2` runs them in up to :func:`default_jobs`
worker processes (``fork``, so a worker starts with this process's imports and caches; one
process where the platform has no ``fork``). Each row is the same computation wherever it
runs, so the table does not depend on the number of processes (``tests/test_table2.py``).
"""

from __future__ import annotations

import dataclasses
import math
import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

import numpy as np

from sea_codegen.analysis.tuning import default_tuning, tuned_design
from sea_codegen.design import BicLaw, Controller, Design
from sea_codegen.errors import GainError, SimulationError
from sea_codegen.laws import BIC, BIC_AF, Law, seff_law
from sea_codegen.params import SeaParams
from sea_codegen.sim.loop import spectral_radius
from sea_codegen.sim.run import (
    Backend,
    Scenario,
    SimResult,
    fit_impedance,
    percent_errors,
    simulate,
)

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
        law = seff_law(b_des is not None)
    else:
        law = BIC if kind == "BIC" else BIC_AF
    return Controller(law=law, k_des=kf * params.k, b_des=b_des, bic_law=bic_law)


@dataclass(frozen=True)
class Table2Row:
    """One row of the reproduced Table 2 (errors in %) and the design that ran; a row that
    could not be tuned has ``reason`` (why), NaN errors and u_rms, ``stable`` False and
    its untuned design."""

    case: str
    controller: str
    k_err_pct: float
    b_err_pct: float
    M_err_pct: float
    stable: bool
    u_rms: float
    design: Design
    reason: str = ""
    """Why no tuning could be simulated ("": the row was tuned and ran)."""

    @property
    def tuned(self) -> bool:
        """True when the row was tuned and simulated."""
        return not self.reason

    def as_json_dict(self) -> dict[str, Any]:
        """The row, with the tuning used (P [N/m], D [N s/m]; for BIC / BIC-AF also
        Λ_P = P/k, Λ_D = D/k [s]); a row not tuned has null numbers and ``"reason"``."""
        c = self.design.require_controller()
        out: dict[str, Any] = {
            "case": self.case, "controller": self.controller, "k_err_pct": self.k_err_pct,
            "b_err_pct": self.b_err_pct, "M_err_pct": self.M_err_pct, "stable": self.stable,
            "u_rms": self.u_rms, "law": c.law.name, "k_des": c.k_des, "b_des": c.b_des,
            "P": c.P, "D": c.D}
        if not c.is_seff and c.P is not None and c.D is not None:
            out["Lambda_P"] = c.P / self.design.sea.k
            out["Lambda_D"] = c.D / self.design.sea.k
        if not self.tuned:  # (a tuned row keeps its bytes: Table 2 as before)
            out = {k: None if isinstance(v, float) and not math.isfinite(v) else v
                   for k, v in out.items()}
            out["reason"] = self.reason
        return out


def _cases() -> list[Case]:
    return [(case, kf, bf, kind) for case, kf, bf in TABLE2_CASES for kind in CONTROLLERS
            if not (kind == "BIC" and kf > 1.0)]


Case = tuple[str, float, float | None, str]
"""(case, k_des / k, b_des / B_l or None, controller) of one row."""


def default_jobs(rows: int = 13) -> int:
    """Worker processes :func:`table2` uses by default: the CPUs this process may run on,
    at most ``rows``; 1 (no workers) where the platform cannot ``fork``."""
    if "fork" not in multiprocessing.get_all_start_methods():
        return 1
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, min(rows, cpus or 1))


def design_cases(design: Design) -> list[Case]:
    """The rows that compare BIC (k_des <= k only), BIC-AF and SEFF at the design's own
    target (its controller's ``k_des`` and ``b_des``), for :func:`table2`'s ``cases``.

    Raises
    ------
    SimulationError
        Without a controller, or for a Voigt target on an actuator with ``B_l = 0`` (the
        cases state b_des as a multiple of B_l).
    """
    c = design.controller
    if c is None:
        raise SimulationError("comparing the controllers needs the design's target: a "
                              "[controller] table or --k-des (and --b-des)")
    p = design.sea
    if c.b_des is not None and c.b_des > 0 and p.B_l == 0:
        raise SimulationError("B_l = 0: a Voigt target cannot be stated as a multiple of it")
    bf = None if c.b_des is None else (c.b_des / p.B_l if p.B_l else 0.0)
    name = f"{c.k_des:g}" + ("" if c.b_des is None else f",{c.b_des:g}")
    return [(name, c.k_des / p.k, bf, kind) for kind in CONTROLLERS
            if not (kind == "BIC" and c.k_des > p.k)]


def table2(design: Design | None = None, seed: int = 0, backend: Backend = "c",
           bic_law: BicLaw = "ff_ref",
           progress: Callable[[str], None] | None = None, jobs: int | None = None,
           cases: Sequence[Case] | None = None
           ) -> tuple[list[Table2Row], dict[str, SimResult]]:
    """Run the five cases of Sec. 6 for BIC (k_des <= k only), BIC-AF and SEFF on
    ``design`` (default: the simulation preset); its controller, if any, gives the BIC
    filter settings, the cases give the laws and targets (``cases``: other rows, e.g.
    :func:`design_cases`).

    ``jobs`` worker processes run the rows (default :func:`default_jobs`; 1: all in this
    process); ``progress`` gets a line as each row is done. A row that cannot be tuned
    stably is returned with its :attr:`~Table2Row.reason` and has no run.

    Raises
    ------
    SimulationError
        If ``jobs`` < 1, or no row at all can be tuned (the actuator's fault: the first
        row's reason).
    """
    base = Design(SeaParams.preset("simulation")) if design is None else design
    cases = _cases() if cases is None else list(cases)
    n_jobs = default_jobs(len(cases)) if jobs is None else jobs
    if n_jobs < 1:
        raise SimulationError(f"jobs must be >= 1, got {jobs!r}")
    done: dict[int, tuple[Table2Row, SimResult | None]] = {}

    def report(i: int) -> None:
        if progress is not None:
            case, _, _, kind = cases[i]
            note = "" if done[i][0].tuned else ": not tunable"
            progress(f"table 2: {case:10s} {kind:6s} ({len(done)}/{len(cases)}){note}")

    if n_jobs == 1 or "fork" not in multiprocessing.get_all_start_methods():
        for i, case in enumerate(cases):
            done[i] = _row(base, seed, backend, bic_law, case)
            report(i)
    else:
        context = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(min(n_jobs, len(cases)), mp_context=context) as pool:
            futures = {pool.submit(_row, base, seed, backend, bic_law, case): i
                       for i, case in enumerate(cases)}
            try:
                for future in as_completed(futures):
                    done[futures[future]] = future.result()
                    report(futures[future])
            except BaseException:
                # a row failed (or Ctrl-C): the rows not started are not run
                pool.shutdown(wait=True, cancel_futures=True)
                raise
    rows = [done[i][0] for i in range(len(cases))]
    if not any(r.tuned for r in rows):
        raise SimulationError(f"no row of Table 2 can be tuned on this actuator: "
                              f"{rows[0].reason}")
    runs = {f"{case}/{kind}": res for i, (case, _, _, kind) in enumerate(cases)
            if (res := done[i][1]) is not None}
    return rows, runs


def _row(base: Design, seed: int, backend: Backend, bic_law: BicLaw, case: Case
         ) -> tuple[Table2Row, SimResult | None]:
    """One row: the case's controller tuned, simulated and identified (not simulated, with
    the reason, when no tuning is stable)."""
    name, kf, bf, kind = case
    p = base.sea
    untuned = base.with_controller(_case(base, kind, kf, bf, bic_law))
    try:
        tuned = tuned_design(untuned)
    except (SimulationError, GainError) as exc:  # no stable tuning: the row says why
        nan = math.nan
        return Table2Row(name, kind, nan, nan, nan, stable=False, u_rms=nan, design=untuned,
                         reason=str(exc)), None
    res = simulate(tuned, Scenario(seed=seed), backend)
    c = tuned.require_controller()
    b_target = p.B_l if c.b_des is None else c.b_des
    ok = res.stable
    errs = percent_errors(fit_impedance(res), c.k_des, b_target, p.M_l) if ok else (
        math.nan, math.nan, math.nan)
    return Table2Row(name, kind, *errs, stable=ok, u_rms=float(np.sqrt(np.mean(res.u**2))),
                     design=tuned), res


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
                    errs.append(percent_errors(fit_impedance(res), ctrl.k_des, b_target, p.M_l))
            if errs:
                a = np.array(errs)
                out[(case, kind)] = {name: (float(a[:, i].min()), float(a[:, i].max()))
                                     for i, name in enumerate(("k", "b", "M"))}
    return out
