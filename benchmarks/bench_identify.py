"""``sea-codegen identify`` on bench logs (issue 26, item 5; docs/hardware.md): are the 95 %
intervals calibrated when the log holds a delay, a force loop and Coulomb friction?
Run: ``.venv/bin/python benchmarks/bench_identify.py [--benches N] [--seconds S] [--cases]``.

Random actuators (tests/_idlogs.py's ``random_actuator``: log-uniform over M_m 0.5-3 kg,
B_m 1-30 N s/m, M_l 0.15-1 kg, B_l 1-15 N s/m, k 1500-8000 N/m, the experiment's loop
built from a guess within ±10 %) on random benches (``random_bench``: a delay of 0-1 ms, a
first-order force loop of 300-3000 Hz, and on every third bench Coulomb friction on the
motor of 2-15 % of the excitation's RMS), the recommended experiment simulated with the
bench (``simulate``: the split sample, the force loop's state, the friction in sub-steps),
identified with ``--estimate force_bandwidth`` (and ``coulomb_m`` where there is
friction). The script prints, per quantity, how many true values lie inside their 95 %
intervals, how far the worst miss lies outside (in half-widths of its interval: a miss of
a few is chance, of tens a tight interval around a wrong value), and each refusal's first
words (a refusal must be the misfit's: "the model ... does not fit this log").
``--cases`` adds the issue's three logs (its random actuator, 30 s): 10 % friction, a
0.4 ms delay, a 4 kHz force loop, each identified as the command would (the friction
refused, then fitted with ``--estimate coulomb_m``).

tests/test_identify_bench.py runs :func:`calibrate` at a feasible size (9 benches, 8 s).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # tests/_idlogs.py

from sea_codegen.analysis.identify.actuator import identify_file
from sea_codegen.design import Hardware
from sea_codegen.errors import IdentificationError
from sea_codegen.params import FIELDS
from tests._idlogs import (
    excitation_run,
    miss,
    random_actuator,
    random_bench,
    value,
    write_run,
)

QUANTITIES = (*FIELDS, "delay", "force_bandwidth", "coulomb_m")


@dataclass
class Calibration:
    """The outcome of :func:`calibrate`: per quantity the true values inside their
    intervals and the misses (bench, how far outside in half-widths, the estimate's
    relative error), and the refusals (bench, message)."""

    inside: dict[str, int] = field(default_factory=lambda: dict.fromkeys(QUANTITIES, 0))
    total: dict[str, int] = field(default_factory=lambda: dict.fromkeys(QUANTITIES, 0))
    misses: dict[str, list[tuple[int, float, float]]] = field(
        default_factory=lambda: {n: [] for n in QUANTITIES})
    refused: list[tuple[int, str]] = field(default_factory=list)
    identified: int = 0

    @property
    def coverage(self) -> tuple[int, int]:
        """(true values inside their 95 % intervals, true values) over every quantity."""
        return sum(self.inside.values()), sum(self.total.values())

    @property
    def worst_miss(self) -> float:
        """The largest miss, in half-widths of its interval (0 without one)."""
        return max((m for ms in self.misses.values() for _, m, _ in ms), default=0.0)

    def worst_wrong(self, wrong: float) -> float:
        """The largest miss, in half-widths, of an estimate wrong by more than ``wrong``
        (relative): a tight interval around a wrong value (0 without one)."""
        return max((m for ms in self.misses.values() for _, m, e in ms if abs(e) > wrong),
                   default=0.0)


def calibrate(benches: int, seconds: float, where: Path, seed: int = 26, first: int = 0,
              say: Callable[[str], None] = lambda s: None) -> Calibration:
    """Identify ``benches`` random actuators on random benches from ``seconds``-long logs
    written under ``where`` (module docstring), from the ``first``-th of the draws of
    ``seed``; bench ``i`` has friction if ``i % 3 == 2``."""
    rng = np.random.default_rng(seed)
    cal = Calibration()
    for i in range(first + benches):
        plant, guess = random_actuator(rng)
        friction = i % 3 == 2
        hw = random_bench(rng, friction)
        if i < first:
            continue
        path = write_run(where / f"b{i}.csv", plant, guess=guess, seed=i, duration=seconds,
                         hardware=hw)
        try:
            r = identify_file(path, estimate=("force_bandwidth",)
                              + (("coulomb_m",) if friction else ()))
        except IdentificationError as exc:
            cal.refused.append((i, str(exc)))
            say(f"bench {i}: refused: {str(exc)[:100]}")
            continue
        finally:
            path.unlink()
        cal.identified += 1
        for n in (*FIELDS, *r.bench):
            true = value(plant, hw, n)
            m = miss(r, n, true)
            cal.total[n] += 1
            cal.inside[n] += m == 0.0
            if m > 0.0:
                est = r.bench[n] if n in r.bench else getattr(r.params, n)
                cal.misses[n].append((i, m, est / true - 1))
        say(f"bench {i}: {sum(len(v) for v in cal.misses.values())} misses so far")
    return cal


def print_calibration(cal: Calibration, benches: int, seconds: float, took: float,
                      first: int = 0) -> None:
    """The figures of :func:`calibrate`."""
    k, n = cal.coverage
    print(f"bench calibration: benches {first}-{first + benches - 1} (random), {seconds:g} s "
          f"logs, {took:.0f} s")
    print(f"  identified {cal.identified}, refused {len(cal.refused)}; "
          f"{k} of {n} true values inside their 95 % intervals ({100 * k / max(n, 1):.1f} %); "
          f"worst miss {cal.worst_miss:.2f} half-widths outside")
    for q in QUANTITIES:
        if cal.total[q]:
            ms = ", ".join(f"bench {i} by {m:.2f} (error {100 * e:+.2g} %)"
                           for i, m, e in cal.misses[q]) or "-"
            print(f"  {q:16s} {cal.inside[q]:3d} of {cal.total[q]:3d} inside; misses: {ms}")
    for i, message in cal.refused:
        print(f"  refused bench {i}: {message[:160]}")


def issue_cases(seconds: float, where: Path) -> None:
    """Print the issue's three logs as identified (module docstring)."""
    plant, guess = random_actuator(np.random.default_rng(1))
    _, ideal = excitation_run(plant, guess, duration=seconds)
    u_rms = float(np.sqrt(np.mean(ideal.u ** 2)))
    cases = {"Coulomb friction 10 % of u RMS": Hardware(coulomb_m=0.1 * u_rms),
             "delay 0.4 ms": Hardware(delay=0.4e-3),
             "force loop 4 kHz": Hardware(force_bandwidth=4000.0)}
    for name, hw in cases.items():
        path = write_run(where / "case.csv", plant, guess=guess, duration=seconds, hardware=hw)
        print(f"{name} ({seconds:g} s):")
        for estimate in ((), ("coulomb_m",) if hw.coulomb_m else ("force_bandwidth",)):
            try:
                r = identify_file(path, estimate=estimate)
            except IdentificationError as exc:
                print(f"  estimate {estimate or '-'}: refused: {str(exc)[:150]}")
                continue
            lo, hi = r.interval("B_l")
            bench = ", ".join(f"{q} {v:.4g} [{r.interval(q)[0]:.4g}, {r.interval(q)[1]:.4g}]"
                              f" (true {value(plant, hw, q):.4g})" for q, v in r.bench.items())
            print(f"  estimate {estimate or '-'}: B_l {r.params.B_l:.4g} [{lo:.4g}, {hi:.4g}] "
                  f"(true {plant.B_l:.4g}, {100 * (r.params.B_l / plant.B_l - 1):+.2f} %); "
                  f"{bench}")
        path.unlink()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bench_identify.py",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--benches", type=int, default=30, help="random benches (30)")
    parser.add_argument("--seconds", type=float, default=8.0, help="each log's length (8 s)")
    parser.add_argument("--seed", type=int, default=26)
    parser.add_argument("--first", type=int, default=0,
                        help="skip the first N benches of the seed's draws (0)")
    parser.add_argument("--cases", action="store_true", help="the issue's three logs too")
    parser.add_argument("--case-seconds", type=float, default=30.0,
                        help="their length (30 s, as the issue's)")
    parser.add_argument("-v", "--verbose", action="store_true", help="a line per bench")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        if args.cases:
            issue_cases(args.case_seconds, Path(tmp))
        start = time.perf_counter()
        cal = calibrate(args.benches, args.seconds, Path(tmp), args.seed, args.first,
                        say=print if args.verbose else lambda s: None)
        print_calibration(cal, args.benches, args.seconds, time.perf_counter() - start,
                          args.first)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
