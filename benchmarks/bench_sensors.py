"""The sensor-set comparison of docs/sensors.md (issue 27): per preset, k_des and sensor set,
the tolerable uncertainty, the rendered band error at nominal and over ±5 %, the noise in u.

Run: ``.venv/bin/python benchmarks/bench_sensors.py [--presets simulation,experiment]
[--multiples 1,1.5,2,3] [--sets SET;SET;...] [--json OUT.jsonl] [--resume]``
(about an hour on the shared 2-core machine for the full table; ``--json`` appends one
line per cell as it is done, ``--resume`` skips the cells already in it). It prints the
markdown tables of docs/sensors.md (the comparison, then the recommendation: the sets with
the fewest sensors whose tolerable δ reaches ±5, 10, 20 %).

Per cell (the simulation loop, 1 kHz, the design's default noise specification with the
set's sensors, seff-spring):

* ``delta``: the largest uncertainty δ of the five parameters at which a P, D design is
  stable (the tuner's decay margin) and passive at every corner of the box
  (:func:`sea_codegen.analysis.tuning.robust.largest_delta`, family ``paper`` -- P, D
  searched, the noise specification as given -- corners only in the search
  (``draws=0``), resolution 1 %, checked at the corners and 200 fresh draws): what
  ``sea-codegen robustness --family paper --draws 0 --resolution 1% --sensors SET`` prints.
* ``tune ±5 %``: :func:`sea_codegen.analysis.tuning.tune` over the ±5 % box (what
  ``sea-codegen tune --uncertainty 5% --sensors SET`` returns before its free-gains
  fallback): the worst relative error of the rendered impedance against
  :math:`M_l s + B_l + k_{des}/s` over 0.1-10 Hz without model error (``nominal``) and
  over the box (``box``), and the RMS motor force from the sensor noises (``u_noise``,
  N). When no P, D is passive over the box, the same of the nominal tuning (``tune``
  without uncertainty) marked "nominal only" (n/p: not passive even then).

The instruction count per tick is the generated C's (``benchmarks/bench_firmware.py``),
which exists for the paper's set only; its column is left to be filled.

``--torque`` prints the tolerable δ of the torque-sensor sets against the sensor's noise
(``--multiples``; simulation preset). ``--goal DESIGN.toml`` checks a design (that of
``tune --uncertainty 20%``, the goal of issue 27: ``examples/sensors_2k_design.toml``) at
every corner of its ±``--delta`` box, as the tuner's box: the controller built for the
corner, the plant nominal. The analysis
(:func:`sea_codegen.analysis.fidelity.verify`, dense grids: spectral radius against the
tuner's limit, least Re I up to Nyquist) and the time domain (:func:`sea_codegen.sim.run.
simulate`, the NumPy reference of the step, the Sec. 6 chirp of 4 s): stable, the rendered
stiffness fitted, and the least energy taken in at the load port over the run,
:math:`\\min_t \\int_0^t -f_{ext}\\dot x_l\\,dt` (>= 0 for a passive port from rest).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

from sea_codegen.analysis.tuning.robust import FAMILIES, largest_delta
from sea_codegen.analysis.tuning.tuner import tune
from sea_codegen.design import Controller, Design, NoiseSpec
from sea_codegen.errors import SeaCodegenError
from sea_codegen.laws import SEFF_SPRING
from sea_codegen.params import FIELDS, SeaParams
from sea_codegen.sensors import SensorSet

SETS = ("motor_encoder", "motor_encoder,load_accel", "motor_encoder,load_encoder",
        "motor_encoder,spring_torque", "motor_encoder,load_accel,load_encoder",
        "motor_encoder,load_accel,spring_torque")
"""The sensor sets compared (the paper's second)."""
SHORT = {"motor_encoder": "ME", "load_accel": "LA", "load_encoder": "LE",
         "spring_torque": "ST"}


def _tune_figures(design: Design, delta: float) -> dict[str, Any]:
    """The tuner's answer over ±``delta`` (0: none): accepted, nominal and box band
    errors, noise in u [N], margin [N s/m]."""
    box = {f: delta for f in FIELDS} if delta else None
    try:
        r = tune(design, box)
    except SeaCodegenError as exc:
        return {"accepted": False, "reason": str(exc)}
    return {"accepted": bool(r.accepted), "nominal": r.nominal_objective,
            "box": r.objective, "u_noise": r.u_noise, "margin": r.margin,
            "P": r.P, "D": r.D}


def cell(preset: str, multiple: float, sensors: str, **noise: float) -> dict[str, Any]:
    """The figures of one cell (see the module); ``noise``: settings of the
    :class:`~sea_codegen.design.NoiseSpec` other than their defaults."""
    p = SeaParams.preset(preset)
    design = Design(p, Controller(SEFF_SPRING, multiple * p.k),
                    NoiseSpec(sensors=SensorSet.parse(sensors), **noise))
    start = time.perf_counter()
    out: dict[str, Any] = {"preset": preset, "multiple": multiple, "sensors": sensors}
    out["tune5"] = _tune_figures(design, 0.05)
    if not out["tune5"]["accepted"]:
        out["tune0"] = _tune_figures(design, 0.0)
    res = largest_delta(design, FAMILIES["paper"], resolution=0.01, draws=0)
    out["delta"] = res.delta
    out["delta_failed_margin"] = None if res.failed is None else res.failed.score.margin
    out["seconds"] = time.perf_counter() - start
    return out


def _pct(v: float) -> str:
    return f"{100 * v:.3g} %"


def _tune_text(c: dict[str, Any]) -> str:
    t = c["tune5"]
    if t["accepted"]:
        return f"{_pct(t['nominal'])} | {_pct(t['box'])} | {t['u_noise']:.3g}"
    t0 = c.get("tune0", {})
    if t0.get("accepted"):
        return (f"{_pct(t0['nominal'])} | n/p ({t['margin']:.2g}) | {t0['u_noise']:.3g} "
                "(nominal only)")
    return f"n/p ({t0.get('margin', math.nan):.2g}) | n/p | -"


def instruction_counts(presets: list[str], sets: list[str]) -> dict[tuple[str, str], float]:
    """The instructions per tick of the generated float32 SEFF spring step (reference at 0)
    on the emulated Cortex-M4F for each preset and sensor set
    (``bench_firmware.sensor_set_rows``; needs the ARM toolchain and QEMU): the C of a
    design does not depend on k_des (its gains are run-time inputs)."""
    import tempfile

    from bench_firmware import sensor_set_rows

    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i, (preset, sensors) in enumerate((p, s) for p in presets for s in sets):
            work = Path(tmp) / f"c{i}"
            work.mkdir()
            row = sensor_set_rows(work, SensorSet.parse(sensors), SeaParams.preset(preset),
                                  laws=("SEFF spring",))[0]
            out[(preset, sensors)] = row.instructions[0]
    return out


def table(cells: list[dict[str, Any]],
          instructions: dict[tuple[str, str], float] | None = None) -> str:
    """The markdown table of the cells (in their order); ``instructions``: the count of
    each preset and set (:func:`instruction_counts`; None: the column says where)."""
    lines = ["| preset | k_des | sensors | tolerable δ | band error, nominal | "
             "band error, ±5 % | u noise RMS [N] | instructions / tick |",
             "|---|---|---|---|---|---|---|---|"]
    for c in cells:
        names = "+".join(SHORT[n] for n in c["sensors"].split(","))
        delta = (f"{100 * c['delta']:.3g} %" if c["delta"] > 0 else
                 f"0 (n/p: {c['delta_failed_margin']:.2g} N s/m)")
        instr = ("bench_firmware.py --sensors" if instructions is None
                 else f"{instructions[(c['preset'], c['sensors'])]:.0f}")
        lines.append(f"| {c['preset']} | {c['multiple']:g}k | {names} | {delta} | "
                     f"{_tune_text(c)} | {instr} |")
    return "\n".join(lines)


def goal(path: Path, delta: float) -> list[dict[str, Any]]:
    """The design of ``path`` at every corner of its ±``delta`` box (see the module): one
    row per corner."""
    from sea_codegen.analysis.fidelity import DEFAULT_BAND_HZ, rho_limit, verify
    from sea_codegen.designfile import load_design
    from sea_codegen.params import box_corners
    from sea_codegen.sim.loop import spectral_radius
    from sea_codegen.sim.run import Scenario, fit_impedance, port_energy, simulate

    design = load_design(path)
    nominal, k_des = design.sea, design.require_controller().k_des
    limit = rho_limit(design)
    rows = []
    for corner in box_corners(nominal, {f: delta for f in FIELDS})[1:]:
        believed = design.replace(sea=corner)
        v = verify(design, [corner], DEFAULT_BAND_HZ)
        res = simulate(believed, Scenario(plant=nominal), "numpy")
        rows.append({"corner": {f: round(getattr(corner, f) / getattr(nominal, f) - 1, 6)
                                for f in FIELDS},
                     "rho": spectral_radius(believed, nominal), "rho_limit": limit,
                     "re_min": v.re_min, "re_min_hz": v.re_min_hz, "stable": res.stable,
                     "k_err": fit_impedance(res).k / k_des - 1,
                     "energy": port_energy(res).least})
    return rows


def goal_table(rows: list[dict[str, Any]]) -> str:
    """The markdown table of :func:`goal`'s rows, and the summary line."""
    lines = ["| corner (M_m B_m M_l B_l k) | spectral radius | min Re I [N s/m] (at Hz) | "
             "simulated | k fitted | min port energy [J] |", "|---|---|---|---|---|---|"]
    for r in rows:
        signs = " ".join("+" if v > 0 else "-" for v in r["corner"].values())
        lines.append(f"| {signs} | {r['rho']:.7f} | {r['re_min']:.4g} ({r['re_min_hz']:.4g}) "
                     f"| {'stable' if r['stable'] else 'UNSTABLE'} | {100 * r['k_err']:+.2f} % "
                     f"| {r['energy']:.3g} |")
    holds = all(r["rho"] <= r["rho_limit"] and r["re_min"] >= 0 and r["stable"]
                for r in rows)
    lines.append("")
    lines.append(f"{len(rows)} corners: {'all hold' if holds else 'NOT all hold'} (limit "
                 f"{rows[0]['rho_limit']:.7f}); least Re I {min(r['re_min'] for r in rows):.4g} "
                 f"N s/m, least port energy {min(r['energy'] for r in rows):.3g} J")
    return "\n".join(lines)


TORQUE_SIGMAS = (0.05, 0.005, 0.0005, 0.00016)
"""The torque sensor noises [N] of ``--torque`` (the default 0.05 N down to the two 0.1 µm
encoders' deflection noise times k on the simulation preset, k q/√6 = 0.16 mN)."""


def torque_study(multiples: tuple[float, ...]) -> str:
    """``--torque``: the tolerable δ of ME+ST and ME+LA+ST against the torque sensor's noise
    (simulation preset), next to ME+LE's, as a markdown table."""
    sets = ("motor_encoder,spring_torque", "motor_encoder,load_accel,spring_torque")
    lines = ["| k_des | σ_τ [N] | ME+ST | ME+LA+ST |", "|---|---|---|---|"]
    for multiple in multiples:
        for sigma in TORQUE_SIGMAS:
            deltas = [cell("simulation", multiple, s, torque_variance=sigma**2)["delta"]
                      for s in sets]
            print(f"torque {multiple:g}k {sigma:g} N: {deltas}", file=sys.stderr, flush=True)
            lines.append(f"| {multiple:g}k | {sigma:g} | "
                         + " | ".join(f"{100 * d:.3g} %" for d in deltas) + " |")
    return "\n".join(lines)


REQUIRED_DELTAS = (0.05, 0.1, 0.2)
"""The model errors the recommendation table asks for."""


def recommendation(cells: list[dict[str, Any]]) -> str:
    """The markdown table "to render k_des passively under δ model error you need ...": per
    preset, k_des and δ of :data:`REQUIRED_DELTAS`, the sets with the fewest sensors whose
    tolerable δ reaches it (the quietest first, its noise in u), or none."""
    lines = ["| preset | k_des | under ±5 % | under ±10 % | under ±20 % |", "|---|---|---|---|---|"]
    keys = dict.fromkeys((c["preset"], c["multiple"]) for c in cells)
    for preset, multiple in keys:
        mine = [c for c in cells if (c["preset"], c["multiple"]) == (preset, multiple)]
        row = []
        for need in REQUIRED_DELTAS:
            ok = [c for c in mine if c["delta"] >= need - 1e-9]
            if not ok:
                row.append("none of these sets")
                continue
            fewest = min(len(c["sensors"].split(",")) for c in ok)
            best = sorted((c for c in ok if len(c["sensors"].split(",")) == fewest),
                          key=lambda c: c["tune5"].get("u_noise", math.inf))
            row.append(" or ".join("+".join(SHORT[n] for n in c["sensors"].split(","))
                                   + f" ({100 * c['delta']:.3g} %)" for c in best))
        lines.append(f"| {preset} | {multiple:g}k | " + " | ".join(row) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Compute the cells (appending each to ``--json``) and print the table (``--goal``:
    the corners of one design instead)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--presets", default="simulation,experiment")
    ap.add_argument("--multiples", default="1,1.5,2,3")
    ap.add_argument("--sets", default=";".join(SETS))
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--goal", type=Path, default=None)
    ap.add_argument("--delta", type=float, default=0.2)
    ap.add_argument("--torque", action="store_true")
    ap.add_argument("--instructions", action="store_true",
                    help="measure the instructions per tick of each set's C on QEMU (the "
                    "ARM toolchain and QEMU; about 10 s a set and preset)")
    args = ap.parse_args(argv)
    if args.torque:
        print(torque_study(tuple(float(v) for v in args.multiples.split(","))))
        return 0
    if args.goal is not None:
        print(goal_table(goal(args.goal, args.delta)))
        return 0
    done: dict[tuple[str, float, str], dict[str, Any]] = {}
    if args.resume and args.json is not None and args.json.exists():
        for line in args.json.read_text(encoding="utf-8").splitlines():
            c = json.loads(line)
            done[(c["preset"], c["multiple"], c["sensors"])] = c
    cells = []
    for preset in args.presets.split(","):
        for multiple in (float(v) for v in args.multiples.split(",")):
            for sensors in args.sets.split(";"):
                key = (preset, multiple, sensors)
                if key not in done:
                    done[key] = cell(*key)
                    print(f"{preset} {multiple:g}k {sensors}: delta {done[key]['delta']:.3g} "
                          f"({done[key]['seconds']:.0f} s)", file=sys.stderr, flush=True)
                    if args.json is not None:
                        with args.json.open("a", encoding="utf-8") as fh:
                            fh.write(json.dumps(done[key]) + "\n")
                cells.append(done[key])
    counts = (instruction_counts(args.presets.split(","), args.sets.split(";"))
              if args.instructions else None)
    print(table(cells, counts))
    print()
    print(recommendation(cells))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
