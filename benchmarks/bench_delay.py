"""What one tick of delay in the motor force does to a SEFF design (docs/embedding.md
"Timing"). Run: ``.venv/bin/python benchmarks/bench_delay.py [--design FILE.toml ...]``.

By default the tools assume the force computed from a tick's measurements acts from that
tick on (zero computation delay, no PWM lag); a design's ``[hardware]`` delay puts it in
the loop (docs/hardware.md). This ad-hoc check, written before that, takes the sampled
loop of :func:`sea_codegen.sim.loop.assemble_loop` and adds one state that holds ``u_k``,
so the plant gets ``u_k`` over ``[t_{k+1}, t_{k+2})``: the tools' loop with ``delay = Ts``
(``tests/test_loop.py`` holds the two to each other, matrix for matrix). The estimator is
left as generated: it is fed the ``u_k`` it computed, as the firmware would be. The
script prints the spectral radius and min Re I (0.1 Hz to Nyquist, 20000 points) with
and without the delay, and with the delay declared (``[hardware] delay = Ts``: the
delay-aware step, which predicts a tick ahead; docs/embedding.md "Timing"). The paper's
design (simulation preset, SEFF spring 2k, P = 4000, D = 60) is always printed.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from sea_codegen.design import Controller, Design, Hardware
from sea_codegen.designfile import load_design
from sea_codegen.params import SeaParams
from sea_codegen.sim.loop import Loop, assemble_loop, loop_impedance, sampled_impedance


def delayed(loop: Loop) -> Loop:
    """``loop`` with the motor force applied one tick late (SEFF loops)."""
    n = loop.A.shape[0]
    Gu, C_u = loop.b_u[:4], loop.C_u[0]
    A = np.zeros((n + 1, n + 1))
    A[:4, :n] = loop.A[:4] - np.outer(Gu, C_u)  # the plant without this tick's force
    A[:4, n] = Gu  # ... and with the force of the tick before
    A[4:n, :n] = loop.A[4:]  # the estimator as generated
    A[n, :n] = C_u  # u_k, applied next tick
    direct = np.concatenate([np.zeros(4), loop.direct[4:], [loop.d_f]])
    return dataclasses.replace(loop, A=A, direct=direct)


def report(name: str, design: Design) -> None:
    """Print the loop's figures without and with the delay."""
    loop = assemble_loop(design)
    f = np.geomspace(0.1, 0.999 * 0.5 / design.Ts, 20000)
    w = 2 * np.pi * f
    late = delayed(loop)
    knows = assemble_loop(design.replace(hardware=Hardware(delay=design.Ts)))
    I0, I1 = loop_impedance(loop, design.sea, w), loop_impedance(late, design.sea, w)
    I2 = loop_impedance(knows, design.sea, w)
    assert np.allclose(I0, sampled_impedance(design, w))  # the rebuilt loop is the tools'
    print(name)
    for label, lp, imp in (("no delay", loop, I0), ("one tick late", late, I1),
                           ("declared", knows, I2)):
        rho = float(np.abs(np.linalg.eigvals(lp.A)).max())
        i = int(np.argmin(imp.real))
        verdict = "unstable" if rho >= 1 else ("passive" if imp.real[i] >= 0 else "not passive")
        print(f"  {label:14s} spectral radius {rho:.7f}, min Re I {imp.real[i]:.4g} N s/m "
              f"at {f[i]:.1f} Hz: {verdict}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bench_delay.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--design", metavar="FILE.toml", action="append", default=[],
                        help="a tuned SEFF design to check as well (repeatable)")
    args = parser.parse_args(argv)
    sim = SeaParams.preset("simulation")
    report("simulation preset, seff-spring 2k, P = 4000, D = 60",
           Design(sim, Controller("seff-spring", 2 * sim.k, P=4000.0, D=60.0)))
    for path in args.design:
        design = load_design(path)
        if not design.require_controller().is_seff:
            parser.error(f"{path}: not a SEFF design")
        report(path, design)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
