"""What a delay and a force loop cost in k_des (docs/hardware.md "What they cost"), from
the command line itself. Run: ``.venv/bin/python benchmarks/bench_hardware.py [--no-tune]``.

For the simulation preset on the ideal actuator, with a delay of 0.25, 0.5 and 1 Ts
(``--delay``) and with a force loop of 2 kHz, 1 kHz and 500 Hz (``--force-bandwidth``), the
script runs ``sea-codegen passive-limit`` (the largest passive k_des of BIC, BIC-AF and
SEFF, no model error) and ``sea-codegen tune --k-des K --uncertainty 4%`` for K = k, 1.5k,
2k (passive over the box with its margin, or the tuner's refusal with the best min Re I it
reached), and prints the rows of the page's table in Markdown. tests/test_bench_hardware.py
holds the page's rows to what this script prints.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import re

from sea_codegen.cli import main as cli

BENCHES: dict[str, tuple[str, ...]] = {
    "ideal": (),
    "delay 0.25 Ts": ("--delay", "0.25Ts"),
    "delay 0.5 Ts": ("--delay", "0.5Ts"),
    "delay 1 Ts": ("--delay", "Ts"),
    "force loop 2 kHz": ("--force-bandwidth", "2000"),
    "force loop 1 kHz": ("--force-bandwidth", "1000"),
    "force loop 500 Hz": ("--force-bandwidth", "500"),
}
"""The benches of the table and their options (the simulation preset, Ts = 1 ms)."""
LAWS = ("BIC", "BIC-AF", "SEFF")
K_DES = ("k", "1.5k", "2k")
LIMIT = re.compile(r"^(BIC|BIC-AF|SEFF) +[\d.]+ N/m \(([^)]+)\)", re.M)
BEST = re.compile(r"the best reaches (-?[\d.e+]+) N s/m")


def run(argv: list[str]) -> tuple[int, str, str]:
    """``sea-codegen ARGV``: exit code, stdout, stderr."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli(argv)
    return code, out.getvalue(), err.getvalue()


def passive_limits(options: tuple[str, ...]) -> dict[str, str]:
    """The largest passive k_des of each law as passive-limit prints it (``2k``)."""
    code, out, err = run(["passive-limit", "--params", "simulation", *options])
    assert code == 0, err
    return dict(LIMIT.findall(out))


def tuned(options: tuple[str, ...], k_des: str) -> str:
    """``tune --k-des K_DES --uncertainty 4%``'s verdict: passive with its margin [N s/m]
    (``free gains``: the gains on xdot_l and f_ext freed as well), or refused with the best
    min Re I the P, D tuner reached."""
    code, out, _ = run(["tune", "--params", "simulation", "--k-des", k_des,
                          "--uncertainty", "4%", *options, "--json"])
    r = json.loads(out)
    if code == 0:
        free = " (free gains)" if "family" in r else ""
        return (f"passive, margin {r['margin']:.3g}{free}" if r["passive"]
                else "not passive")
    best = BEST.search(r["reason"])
    assert code == 2 and best is not None, (code, r["reason"])
    return f"refused: best {float(best.group(1)):.3g}"


def row(name: str, tune: bool = True) -> str:
    """The Markdown row of bench ``name`` (:data:`BENCHES`)."""
    options = BENCHES[name]
    limits = passive_limits(options)
    cells = [name, *(limits[law] for law in LAWS)]
    if tune:
        cells += [tuned(options, k) for k in K_DES]
    return "| " + " | ".join(cells) + " |"


HEADER = ("| actuator | BIC | BIC-AF | SEFF | tune k | tune 1.5k | tune 2k |\n"
          "|---|---|---|---|---|---|---|")
"""The table's head: the passive limits, then tune's verdicts (min Re I in N s/m)."""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bench_hardware.py",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--no-tune", action="store_true", help="the passive limits only")
    args = parser.parse_args(argv)
    print(HEADER if not args.no_tune else "| actuator | BIC | BIC-AF | SEFF |\n|---|---|---|---|")
    for name in BENCHES:
        print(row(name, tune=not args.no_tune), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
