"""Variable impedance: change ``k_des`` at run time through the generated C step.

The committed ``generated/seff_spring`` step (built for the paper's ``simulation`` preset,
Table 1) runs a 1 kHz closed loop on the two-mass plant (1). Every window (2 s by default)
the commanded stiffness steps ``0.5k → 2k → k``: the new gains are computed with the
generated ``seff_spring_gains`` function (C, via cffi) into the spare of two gain buffers
between two ticks, then the buffers are swapped, the pattern of ``docs/embedding.md``
("Changing k_des at run time"). ``P`` and ``D`` stay fixed: the tuning rule of
:func:`sea_codegen.analysis.tuning.tuned` for the stiffest command, checked stable
(spectral radius of the sampled loop < 1) for every commanded ``k_des``.

The plant is simulated here with the pieces of :mod:`sea_codegen.sim.run`: the exact ZOH
matrices at 0.1 ms sub-steps (:func:`sea_codegen.plant.held_over_sample`), the load
acceleration of (1) (``load_acceleration``), 0.1 µm encoder quantisation and accelerometer
noise of variance 0.006 m²/s⁴ as in Sec. 6. The external force is a slow sine (5 N,
0.5 Hz). In each window the rendered stiffness is identified by least squares
(``sim.fit_impedance`` on that window of the run) and printed next to the command.

Run ``python examples/variable_impedance.py --help``.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from sea_codegen.analysis.tuning import tuned
from sea_codegen.codegen.cbuild import load_step
from sea_codegen.design import Controller, Design
from sea_codegen.params import SeaParams
from sea_codegen.plant import held_over_sample
from sea_codegen.sim import run as sim
from sea_codegen.sim.loop import spectral_radius

SCHEDULE: tuple[float, ...] = (0.5, 2.0, 1.0)
"""Commanded ``k_des / k``, one entry per window."""


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Parse the command line.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    argparse.Namespace
    """
    ap = argparse.ArgumentParser(
        description="Step k_des 0.5k -> 2k -> k at run time through the generated "
                    "seff_spring C step (simulation preset) and identify the rendered "
                    "stiffness in each window.")
    ap.add_argument("--duration", type=float, default=6.0,
                    help="total simulated time [s], split into 3 equal windows (default 6)")
    ap.add_argument("--amplitude", type=float, default=5.0, help="external force [N]")
    ap.add_argument("--freq", type=float, default=0.5, help="external force frequency [Hz]")
    ap.add_argument("--seed", type=int, default=0, help="accelerometer-noise seed")
    ap.add_argument("--plot", type=Path, default=None, metavar="FILE.png",
                    help="also plot f_ext against x_l per window")
    return ap.parse_args(argv)


def fixed_tuning(params: SeaParams, k_des_values: Sequence[float]) -> tuple[float, float,
                                                                             float]:
    """One (P, D) for every commanded stiffness, checked stable.

    Parameters
    ----------
    params : SeaParams
        The actuator.
    k_des_values : sequence of float
        Commanded stiffnesses [N/m].

    Returns
    -------
    P : float
        [N/m], the tuning rule's choice for the stiffest command.
    D : float
        [N s/m].
    rho : float
        Largest spectral radius of the sampled loop over the commands (< 1: stable).

    Raises
    ------
    RuntimeError
        If the loop is unstable for one of the commands.
    """
    ctrl = tuned("seff-spring", params, max(k_des_values)).require_controller()
    P, D = ctrl.P, ctrl.D
    assert P is not None and D is not None
    rho = max(spectral_radius(Design(params, Controller("seff-spring", k, None, P, D)))
              for k in k_des_values)
    if rho >= 1.0:
        raise RuntimeError(f"P = {P:g}, D = {D:g} is unstable (rho = {rho:.4f})")
    return P, D, rho


def run(params: SeaParams, k_schedule: Sequence[float], window: float, P: float, D: float,
        amplitude: float = 5.0, freq: float = 0.5, seed: int = 0, Ts: float = 1e-3,
        substeps: int = 10) -> tuple[sim.SimResult, int]:
    """Closed loop with the generated C step and run-time gain swaps.

    Parameters
    ----------
    params : SeaParams
        The plant (must be the parameters baked into ``generated/seff_spring``).
    k_schedule : sequence of float
        ``k_des`` [N/m] of each window.
    window : float
        Window length [s].
    P, D : float
        Fixed motor-mode tuning [N/m], [N s/m].
    amplitude, freq : float
        External force ``amplitude sin(2 pi freq t)`` [N], [Hz].
    seed : int
        Accelerometer-noise seed.
    Ts : float
        Controller sample time [s] (the generated step's).
    substeps : int
        Plant sub-steps per sample.

    Returns
    -------
    SimResult
        The run (true plant states at the controller instants).
    int
        Number of gain swaps performed.
    """
    step = load_step("seff_spring")  # double variant of the committed generated C
    n_win = round(window / Ts)
    n = n_win * len(k_schedule)
    PhiS, Gu, Gf = held_over_sample(params, Ts, substeps)
    t = np.arange(n, dtype=np.float64) * Ts

    def force(tt: np.ndarray) -> np.ndarray:
        return np.asarray(amplitude * np.sin(2 * math.pi * freq * tt))

    f_sub = force((t[:, None] + (np.arange(substeps)[None, :] + 0.5) * (Ts / substeps))
                  .ravel()).reshape(n, substeps)
    F = f_sub @ Gf
    f_now = force(t)
    noise = np.random.default_rng(seed).normal(0.0, math.sqrt(0.006), n)
    q = 1e-7  # encoder quantisation [m]

    # two gain buffers; ``active`` is what the "interrupt" (the step call) reads
    buffers = [np.zeros(step.n), np.zeros(step.n)]
    buffers[0][:] = step.gains([k_schedule[0], P, D])
    active = 0
    swaps = 0
    x = np.zeros(4)
    xs, us = np.zeros((n, 4)), np.zeros(n)
    status, ys = np.zeros(n, dtype=np.int64), np.zeros((n, 2))
    for i in range(n):
        if i > 0 and i % n_win == 0:  # between two ticks: main-loop work, then swap
            spare = 1 - active
            buffers[spare][:] = step.gains([k_schedule[i // n_win], P, D])
            active = spare  # the atomic pointer store of the firmware
            swaps += 1
        xs[i] = x
        a_l = float(sim.load_acceleration(params, x[None, :], f_now[i:i + 1])[0]) + noise[i]
        y = (q * round(x[1] / q), a_l)
        status[i], u, _ = step.step(y, buffers[active], math.inf)
        ys[i], us[i] = y, u
        x = PhiS @ x + Gu * u + F[i]
    res = sim.SimResult(t=t, x=xs, xdd_l=sim.load_acceleration(params, xs, f_now), f_ext=f_now,
                        u=us, status=status, y=ys)
    return res, swaps


def window_slice(res: sim.SimResult, start: int, stop: int) -> sim.SimResult:
    """The ticks ``start:stop`` of a run as a :class:`~sea_codegen.sim.run.SimResult`.

    Parameters
    ----------
    res : SimResult
    start, stop : int
        Tick indices.

    Returns
    -------
    SimResult
    """
    s = slice(start, stop)
    return sim.SimResult(t=res.t[s], x=res.x[s], xdd_l=res.xdd_l[s], f_ext=res.f_ext[s],
                         u=res.u[s], status=res.status[s], y=res.y[s])


def plot(path: Path, windows: Sequence[sim.SimResult], k_cmd: Sequence[float],
         k_id: Sequence[float]) -> None:
    """Draw ``f_ext`` against ``x_l`` per window (matplotlib, Agg) into ``path``.

    Parameters
    ----------
    path : Path
        PNG file.
    windows : sequence of SimResult
    k_cmd, k_id : sequence of float
        Commanded and identified stiffness [N/m] of each window.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.5))
    for w, kc, ki in zip(windows, k_cmd, k_id, strict=True):
        line, = ax.plot(w.x[:, 3] * 1e3, w.f_ext, lw=1,
                        label=f"k_des = {kc:.0f} N/m (identified {ki:.0f})")
        xl = np.array([w.x[:, 3].min(), w.x[:, 3].max()])
        ax.plot(xl * 1e3, -kc * xl, "--", color=line.get_color(), lw=0.8)
    ax.set_xlabel("x_l [mm]")
    ax.set_ylabel("f_ext [N]")
    ax.set_title("Variable stiffness through the generated C (dashed: -k_des x_l)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Run the example and print the report.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit code: 0 when every tick was OK and the loop stayed bounded.
    """
    args = parse_args(argv)
    start = time.perf_counter()
    params = SeaParams.preset("simulation")  # what generated/seff_spring is built for
    k_cmd = [f * params.k for f in SCHEDULE]
    window = args.duration / len(SCHEDULE)
    P, D, rho = fixed_tuning(params, k_cmd)
    print(f"actuator: simulation preset (Table 1), k = {params.k:g} N/m; "
          f"step: generated/seff_spring (C)")
    print(f"tuning (fixed): P = {P:.6g} N/m, D = {D:.6g} N s/m; largest spectral radius "
          f"over the commands {rho:.4f} (< 1: stable)")
    print(f"external force: {args.amplitude:g} N sine at {args.freq:g} Hz; "
          f"windows of {window:g} s")
    res, swaps = run(params, k_cmd, window, P, D, args.amplitude, args.freq, args.seed)
    if not res.stable:
        print("closed loop UNSTABLE or a step returned a non-zero status")
        return 1
    n_win = len(res.t) // len(SCHEDULE)
    windows = [window_slice(res, j * n_win, (j + 1) * n_win) for j in range(len(SCHEDULE))]
    print(f"{'window':>12s}  {'k_des':>9s}  {'identified k':>12s}  {'error':>7s}")
    k_id = []
    for j, (w, kc) in enumerate(zip(windows, k_cmd, strict=True)):
        ident = sim.fit_impedance(w)
        k_id.append(ident.k)
        label = "k" if SCHEDULE[j] == 1.0 else f"{SCHEDULE[j]:g}k"
        print(f"{w.t[0]:5.1f}-{w.t[-1] + 1e-3:4.1f} s  {kc:7.1f} N/m  {ident.k:8.1f} N/m  "
              f"{100 * (ident.k - kc) / kc:+6.2f} %   ({label})")
    print(f"{swaps} gain swaps, all {len(res.t)} ticks status 0, max |x_l| = "
          f"{np.max(np.abs(res.x[:, 3])) * 1e3:.3g} mm, max |u| = {np.max(np.abs(res.u)):.3g} N")
    if args.plot is not None:
        plot(args.plot, windows, k_cmd, k_id)
        print(f"wrote {args.plot}")
    print(f"({time.perf_counter() - start:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
