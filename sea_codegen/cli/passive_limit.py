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
its Kalman filter). In continuous time SEFF and BIC-AF are passive for every k_des.

example:
  {PROG} passive-limit --params experiment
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
    """Print one line per controller."""
    from sea_codegen.analysis.passivity import max_passive_kdes

    design = design_from_args(args)
    params = design.sea
    print(f"{'controller':10s} {'max passive k_des':>18s}   min Re I(jw) [N s/m] per k_des/k")
    for law in (BIC, BIC_AF, SEFF_SPRING):
        kind = law.kind
        k_max, trials = max_passive_kdes(design, law)
        detail = "  ".join(
            f"{t['multiple']:g}k:{t['min_re']:.3g}" if math.isfinite(t["min_re"])
            else f"{t['multiple']:g}k:unstable" for t in trials)
        print(f"{kind:10s} {k_max:12.6g} N/m ({k_max / params.k:g}k)   {detail}")
    return 0
