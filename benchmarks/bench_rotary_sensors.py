"""A rotary joint's real accelerometer and gyroscope, measured against the full nonlinear
reading (issue 28 item 3; run: ``.venv/bin/python benchmarks/bench_rotary_sensors.py``).

The joint is ``examples/my_joint.toml`` (the walkman-2300 drive with a 0.25 kg m^2 link) with
an accelerometer on the link at r = 0.3 m (``[estimator] accel_radius``), the SEFF spring
law at k_des = 2k = 4600 N m/rad (the default tuning), the link's weight m l_c = 0.4 kg m
(gravity torque up to 3.9 N m) and a swing theta_lr = theta_c + A sin(2 pi 0.5 Hz t) with a
5 N m chirp push (:func:`sea_codegen.sim.link.swing`). Printed per case: the rendered
stiffness's error, the RMS and largest error of the step's external-torque estimate, each
for the full reading and for the reading the step's model assumes (``ideal``):

1. the gravity term **compensated** by the caller with the estimated angle, and
   **linearised** about the operating angle, at the hanging pose (theta_c = -90 deg, where
   gravity's tangential part changes fastest) and the horizontal one (theta_c = 0), for
   A = 5, 20, 45 deg;
2. a **misaligned** sensor (its axis turned by 1, 2, 5 deg towards the radial one, which
   reads -r theta_l'^2 + g sin(theta_l - theta_g)), compensated, at A = 5 and 45 deg;
3. a **gyroscope** (``load_gyro``) beside the mounted accelerometer and alone with the
   motor encoder, its bias 0, 0.01, 0.05 rad/s (not estimated), A = 20 deg.

``--quick`` runs the 45 deg rows only. ``tests/test_link.py`` checks the figures
docs/sensors.md quotes at their boundaries.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from pathlib import Path
from typing import Any

from sea_codegen.analysis.tuning import tuned_design
from sea_codegen.design import Controller, Design, NoiseSpec
from sea_codegen.designfile import load_design
from sea_codegen.laws import SEFF_SPRING
from sea_codegen.sensors import SensorSet
from sea_codegen.sim.link import Swing, swing

JOINT = Path(__file__).resolve().parent.parent / "examples" / "my_joint.toml"
RADIUS = 0.3
"""[m] the accelerometer's radius."""
HANGING = -math.pi / 2
"""[rad] the hanging pose (gravity along the link: its tangential part changes fastest)."""


def design(sensors: tuple[str, ...] = ("motor_encoder", "load_accel"),
           operating_angle: float | None = None) -> Design:
    """The joint with the mounted accelerometer (and the ``sensors``), tuned at 2k."""
    base = load_design(JOINT)
    radius = RADIUS if "load_accel" in sensors else None
    est = NoiseSpec(sensors=SensorSet(sensors), accel_radius=radius,
                    operating_angle=operating_angle if radius else None)
    d = dataclasses.replace(base, estimator=est,
                            controller=Controller(SEFF_SPRING, 2 * base.sea.k,
                                                  actuator=base.sea.kind))
    return tuned_design(d)


def case(d: Design, **run: Any) -> dict[str, Any]:
    """One swing, full and ideal reading: the measures of each."""
    out: dict[str, Any] = {k: v for k, v in run.items()}
    for ideal in (False, True):
        r = swing(d, Swing(**run, ideal=ideal))
        tag = "ideal" if ideal else "full"
        out[tag] = {"k_error": r.k_error, "torque_rms": r.torque_rms,
                    "torque_max": r.torque_max, "rejected": r.rejected, "stable": r.stable}
    return out


def rows(quick: bool) -> list[dict[str, Any]]:
    """Every case of the module's list."""
    amps = [45.0] if quick else [5.0, 20.0, 45.0]
    comp = design()
    out = []
    for center in (HANGING, 0.0):
        lin = design(operating_angle=center)
        for a in amps:
            for name, d in (("compensated", comp), ("linearised", lin)):
                out.append({"case": name, **case(d, amplitude=math.radians(a),
                                                 center=center)})
    for beta in ([2.0] if quick else [1.0, 2.0, 5.0]):
        for a in ([45.0] if quick else [5.0, 45.0]):
            out.append({"case": "misaligned", **case(
                comp, amplitude=math.radians(a), center=HANGING,
                misalignment=math.radians(beta))})
    for sensors in (("motor_encoder", "load_accel", "load_gyro"),
                    ("motor_encoder", "load_gyro")):
        d = design(sensors)
        for bias in ([0.05] if quick else [0.0, 0.01, 0.05]):
            out.append({"case": "+".join(s.split("_")[1] for s in sensors), **case(
                d, amplitude=math.radians(20.0), center=HANGING, gyro_bias=bias)})
    return out


def table(results: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table."""
    lines = ["| case | centre | A | misalignment | gyro bias [rad/s] | k error (full / "
             "ideal) | torque error RMS [N m] (full / ideal) | largest [N m] (full / ideal) "
             "|", "|---|---|---|---|---|---|---|---|"]
    for r in results:
        f, i = r["full"], r["ideal"]
        lines.append(
            f"| {r['case']} | {math.degrees(r['center']):.0f} deg | "
            f"±{math.degrees(r['amplitude']):.0f} deg | "
            f"{math.degrees(r.get('misalignment', 0.0)):.0f} deg | "
            f"{r.get('gyro_bias', 0.0):g} | {100 * f['k_error']:+.2f} % / "
            f"{100 * i['k_error']:+.2f} % | {f['torque_rms']:.3f} / {i['torque_rms']:.3f} | "
            f"{f['torque_max']:.3f} / {i['torque_max']:.3f} |"
            + ("" if f["stable"] else " (not stable)"))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Print the table (``--json FILE``: also the numbers)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the 45 deg rows only")
    ap.add_argument("--json", type=Path, default=None, help="write the numbers here")
    args = ap.parse_args(argv)
    results = rows(args.quick)
    print(table(results))
    if args.json is not None:
        args.json.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
