"""``sea-codegen passive-limit``: the largest k_des each controller renders passively."""

from __future__ import annotations

import argparse
import math

from sea_codegen.cli.options import PROG, add_design_options, design_from_args
from sea_codegen.laws import BIC, BIC_AF, SEFF_SPRING

EPILOG = f"""\
For each controller and k_des = 0.25k .. 6k, searches the motor-mode tuning grid for a
stable loop (at the design's Ts, 1 kHz by default) whose rendered impedance has
Re I(jw) >= 0 [N s/m] up to the Nyquist frequency (no model error; BIC and BIC-AF with
100 Hz Tustin derivative filters unless the design's controller sets others, SEFF with
its Kalman filter on the design's sensor set, or --sensors). In continuous time SEFF and
BIC-AF are passive for every k_des: their Re I is the load's damping B_l, which pays for
what sampling takes, so the limit is also given with B_l halved and with B_l -> 0
(docs/passivity.md). The design's
[hardware] delay and force loop (or --delay, --force-bandwidth) are in the loop.

examples:
  {PROG} passive-limit --params experiment
  {PROG} passive-limit --sensors motor_encoder,load_accel,load_encoder
"""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``passive-limit`` command."""
    p = sub.add_parser(
        "passive-limit",
        help="largest k_des each controller renders passively in the 1 kHz loop",
        description="Largest k_des that BIC, BIC-AF and SEFF render passively (sampled loop).",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_design_options(p, params_default="simulation")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Print one line per controller, then what of each limit the load's damping buys."""
    from sea_codegen.analysis.passivity import (
        B_L_FACTORS,
        max_passive_kdes,
        with_load_damping,
    )
    from sea_codegen.analysis.tuning.outcome import actuator_text

    design = design_from_args(args)
    params = design.sea
    u = params.kind
    bench = actuator_text(design.hardware)
    if bench:
        print(f"actuator: {bench} (" + (
            "the SEFF step predicts over the delay, BIC / BIC-AF do not model it"
            if design.hardware.delay > 0 and design.hardware.force_bandwidth is None else
            "the controller does not model it" if design.hardware.delay == 0 else
            "the SEFF step predicts over the delay; the force loop no controller models")
              + ")")
    sensors = design.estimator.sensors
    if not sensors.is_paper:
        print(f"sensors: SEFF reads {sensors.label}; BIC and BIC-AF their two encoders")
    print(f"{'controller':10s} {'max passive k_des':>18s}   min Re I(jw) [{u.damping}] per "
          "k_des/k")
    limits = {}
    for law in (BIC, BIC_AF, SEFF_SPRING):
        kind = law.kind
        k_max, trials = max_passive_kdes(design, law)
        limits[kind] = k_max
        detail = "  ".join(
            f"{t['multiple']:g}k:{t['min_re']:.3g}" if math.isfinite(t["min_re"])
            else f"{t['multiple']:g}k:unstable" for t in trials)
        print(f"{kind:10s} {k_max:12.6g} {u.stiffness} ({k_max / params.k:g}k)   {detail}")
    half, zero = B_L_FACTORS
    print(u.words(f"load damping B_l = {params.B_l:.4g} {u.damping}: the limit with B_l "
                  f"x{half:g} and with B_l -> 0 (x{zero:g}), the rest of the actuator as it is"))
    for law in (BIC, BIC_AF, SEFF_SPRING):
        k_half, k_zero = (max_passive_kdes(with_load_damping(design, f), law)[0]
                          for f in B_L_FACTORS)
        share = _share(limits[law.kind], k_zero, params.k)
        print(u.words(f"{law.kind:10s} {k_half / params.k:g}k with B_l x{half:g}, "
                      f"{k_zero / params.k:g}k with B_l -> 0{share}"))
    return 0


def _share(k_max: float, k_zero: float, k: float) -> str:
    """What of the passive stiffness above the spring's ``k`` [N/m] the load's damping
    buys."""
    if k_max <= k:
        return ""
    if k_zero >= k_max:
        return ": none of the limit rests on B_l"
    above = (k_max - max(k_zero, k)) / (k_max - k)
    return f": {100 * above:.3g} % of the passive stiffness above k rests on B_l"
