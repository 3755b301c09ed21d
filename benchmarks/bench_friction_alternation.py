"""Why ``identify --estimate coulomb_m`` refuses friction benches (docs/hardware.md, "How
far to trust the intervals"): the friction's alternation measured on one of
bench_identify.py's random benches at its true values.
Run: ``.venv/bin/python benchmarks/bench_friction_alternation.py [--bench 2]``.

The fit (:func:`sea_codegen.analysis.identify.friction.fit_with_friction`) alternates
between the model's own friction at the current estimate (:func:`~sea_codegen.analysis.
identify.friction.karnopp_profile`, which starts from the nuisances: initial state and
constant motor force) and Levenberg-Marquardt steps of the linear model with that friction
held. The script prints, at the bench's true values (x_m's and a_l's residual RMS in
multiples of their noise, the weights the fit starts from):

1. the friction of the logged velocity's sign; the model's own after rounds of the
   plain friction-nuisance iteration (no parameter moved); the same fixed point by Anderson
   acceleration over the nuisances (does the model fit the log at all?);
2. the model's own friction (the fixed point) with M_m off by 1e-4 and 1e-3 (how narrow
   is the minimum?);
3. rounds of the alternation itself from M_m 0.1 % and B_m 1 % off (does it come back?),
   without and with an impulse on the motor at each stick episode among the nuisances
   (:attr:`~sea_codegen.analysis.identify.fit.Fit.impulses`, as identify fits now).
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np
import numpy.typing as npt

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # tests/_idlogs.py

from sea_codegen.analysis.identify.actuator import HOLDOUT
from sea_codegen.analysis.identify.fit import Fit, least_squares, noise_levels
from sea_codegen.analysis.identify.friction import karnopp_profile, sign_profile
from sea_codegen.analysis.identify.log import read_log
from sea_codegen.analysis.identify.space import Space
from tests._idlogs import random_actuator, random_bench, write_run

Array = npt.NDArray[np.float64]


def bench_fit(bench: int, where: Path, seed: int = 26) -> tuple[Fit, Array, str]:
    """The fit of bench_identify.py's bench ``bench`` (8 s log, noise weights, the sign's
    friction), its true coordinates and a line describing it."""
    rng = np.random.default_rng(seed)
    for i in range(bench + 1):
        plant, guess = random_actuator(rng)
        hw = random_bench(rng, i % 3 == 2)
    path = write_run(where / f"b{bench}.csv", plant, guess=guess, seed=bench, duration=8.0,
                     hardware=hw)
    log = read_log(path)
    n_fit = log.n - round(HOLDOUT * log.n)
    space = Space(log.Ts, fit_lag=True, fit_coulomb=True,
                  u_scale=float(np.sqrt(np.mean(log.u[:n_fit] ** 2))))
    fit = Fit(log, n_fit, space)
    fit.sigma = noise_levels(fit.Y, fit.valid)
    fit.friction = sign_profile(log.outputs["x_m"], log.Ts)
    lag = 1 / (2 * math.pi * hw.force_bandwidth) if hw.force_bandwidth else None
    x = space.start(np.array([getattr(plant, n) for n in ("M_m", "B_m", "M_l", "B_l", "k")]),
                    hw.delay, lag, hw.coulomb_m)
    return fit, x, f"bench {bench}: {plant}, {hw}"


def rms(fit: Fit, x: Array) -> str:
    """Each output's residual RMS at ``x`` over the noise it is weighted by."""
    res = fit.solve(x)[0]
    return ", ".join(f"{o} {math.sqrt(float(np.mean(res[:, j] ** 2))):.4g}"
                     for j, o in enumerate(fit.names))


def plain(fit: Fit, x: Array, rounds: int) -> None:
    """``rounds`` of the friction-nuisance iteration at ``x``."""
    for _ in range(rounds):
        fit.friction = karnopp_profile(fit, x, fit.solve(x)[1], fit.log.n)


def anderson(fit: Fit, x: Array, profiles: int, memory: int = 5) -> None:
    """The friction-nuisance fixed point at ``x`` by Anderson acceleration over the
    nuisances (scaled by their first step), ``profiles`` friction profiles."""
    beta = fit.solve(x)[1]
    scale: Array | None = None
    F: list[Array] = []
    G: list[Array] = []
    for _ in range(profiles):
        fit.friction = karnopp_profile(fit, x, beta, fit.log.n)
        image = fit.solve(x)[1]
        if scale is None:
            scale = np.maximum(np.abs(image - beta), 1e-15)
        F, G = [*F[-memory:], beta / scale], [*G[-memory:], image / scale]
        beta = image
        if len(F) > 1:
            R = np.column_stack([g - f for f, g in zip(F, G, strict=True)])
            gamma = np.linalg.lstsq(np.diff(R, axis=1), R[:, -1], rcond=None)[0]
            beta = (G[-1] - np.diff(np.column_stack(G), axis=1) @ gamma) * scale


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bench_friction_alternation.py",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--bench", type=int, default=2, help="a friction bench (2)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        fit, truth, what = bench_fit(args.bench, Path(tmp))
    print(what)
    print(f"  at the truth, the sign's friction: {rms(fit, truth)}")
    start = fit.friction
    for rounds in (10, 40):
        fit.friction = start
        plain(fit, truth, rounds)
        print(f"  at the truth, the model's friction after {rounds} plain rounds: "
              f"{rms(fit, truth)}")
    fit.friction = start
    anderson(fit, truth, 20)
    fixed = fit.friction
    print(f"  at the truth, the fixed point by Anderson (20 profiles): {rms(fit, truth)}")
    for rel in (1e-4, 1e-3):
        x = truth.copy()
        x[0] += rel
        fit.friction = fixed
        anderson(fit, x, 12)
        print(f"  M_m off by {rel:g} (relative), the model's friction: {rms(fit, x)}")
    for impulses in (False, True):
        alternate(fit, truth, fixed, impulses)
    return 0


def alternate(fit: Fit, truth: Array, fixed: Array, impulses: bool) -> None:
    """Print three rounds of the alternation from M_m 0.1 % and B_m 1 % off ``truth``,
    from the friction ``fixed`` (with ``impulses``: among the nuisances, and the friction
    by plain rounds, Anderson's nuisances changing in number)."""
    x = truth.copy()
    x[0] += 1e-3
    x[1] += 1e-2
    fit.friction, fit.impulses = fixed, impulses
    for i in range(3):
        if impulses:
            plain(fit, x, 3)
        else:
            anderson(fit, x, 12)
        x = least_squares(fit, x, 2 * (len(x) + 1)).x
        off = ", ".join(f"{n} {d:+.3g}" for n, d in
                        zip(fit.space.names, x - truth, strict=True))
        print(f"  alternation round {i + 1} from M_m +0.1 %, B_m +1 %"
              f"{', impulses at the sticks' if impulses else ''}: {rms(fit, x)}; "
              f"off the truth (logs; delay, loop in Ts): {off}")


if __name__ == "__main__":
    raise SystemExit(main())
