"""``sea-codegen simulate``: closed-loop simulation; ``--table2`` reproduces Table 2."""

from __future__ import annotations

import argparse
import json
import time

from sea_codegen.cli.options import (
    PROG,
    add_design_options,
    add_json,
    add_seed,
    design_from_args,
    progress_printer,
)

EPILOG = f"""\
Closed-loop simulation (Sec. 6) with the generated C in the loop: plant (1) at 0.1 ms
sub-steps, controllers at 1 ms, 0.1 um encoders, accelerometer noise 0.006 m^2/s^4, a
5 N chirp 0.5-5.5 Hz over 4 s. --table2 runs the paper's five cases (k_des = 0.5k, k, 2k;
Voigt 0.5k,0.5Bl and 2k,2Bl) for BIC (k_des <= k), BIC-AF and SEFF, identifies k [N/m],
b [N s/m] and M [kg] by least squares, and prints the % errors next to the paper's
Table 2. Tuning: the rule of sea_codegen.sim.run (motor mode placed for the largest
stability margin of the sampled loop).

examples:
  {PROG} simulate --table2
  {PROG} simulate --table2 --json --seed 3
  {PROG} simulate --table2 --bic-law eq9      # BIC as in eq. (9)
  {PROG} simulate --table2 --design examples/my_design.toml
"""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``simulate`` command."""
    p = sub.add_parser("simulate", help="closed-loop simulation; --table2 reproduces Table 2",
                       description="Simulate BIC, BIC-AF and SEFF in closed loop (generated C).",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--table2", action="store_true", required=True,
                   help="run the five cases of the paper's Table 2")
    add_design_options(p, params_default="simulation")
    add_seed(p)
    p.add_argument("--bic-law", choices=("ff_ref", "eq9", "ff_s"), default="ff_ref",
                   help="BIC law: f_ref fed forward (default; what Table 2 implies), "
                   "eq. (9) as printed, or f_s fed forward")
    p.add_argument("--backend", choices=("c", "numpy"), default="c",
                   help="controller arithmetic: generated C (default) or NumPy")
    add_json(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run Table 2 and print it next to the paper's."""
    from sea_codegen.analysis.table2 import table2
    from sea_codegen.derive.paper import table2 as paper_table2
    from sea_codegen.params import SeaParams

    design = design_from_args(args)
    start = time.perf_counter()
    progress = progress_printer(start, quiet=args.json)
    rows, _ = table2(design, seed=args.seed, backend=args.backend, bic_law=args.bic_law,
                     progress=progress)
    if args.json:
        print(json.dumps({"rows": [r.as_json_dict() for r in rows]}))
        return 0
    paper = paper_table2() if design.sea == SeaParams.preset("simulation") else {}
    print(f"{'case':11s} {'controller':10s} {'k err %':>8s} {'b err %':>8s} {'M err %':>8s}"
          f" {'u rms N':>8s}   paper (k, b, M) %")
    for r in rows:
        ref = paper.get((r.case, r.controller))
        ref_txt = "" if ref is None else ", ".join(f"{v:.2f}" for v in ref)
        stab = "" if r.stable else "  UNSTABLE"
        print(f"{r.case:11s} {r.controller:10s} {r.k_err_pct:8.2f} {r.b_err_pct:8.2f} "
              f"{r.M_err_pct:8.2f} {r.u_rms:8.3f}   {ref_txt}{stab}")
    print(f"({len(rows)} runs of 4 s in {time.perf_counter() - start:.1f} s; errors against "
          "k_des, the desired damping (B_l or b_des) and M_l)")
    return 0
