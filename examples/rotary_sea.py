"""SEFF impedance control of a *rotary* series elastic actuator.

The paper derives SEFF for a linear SEA, but the two-mass model (1) is the same for a
rotary one with every quantity replaced by its rotational counterpart:

==========================  =================  ============================  ============
linear (``SeaParams``)      unit               rotary                        unit
==========================  =================  ============================  ============
``M_m``, ``M_l`` mass       kg                 ``J_m``, ``J_l`` inertia      kg m²
``B_m``, ``B_l`` damping    N s/m              ``b_m``, ``b_l`` damping      N m s/rad
``k`` spring                N/m                ``k_t`` torsional spring      N m/rad
``x`` position              m                  ``θ`` angle                   rad
``f`` force                 N                  ``τ`` torque                  N m
==========================  =================  ============================  ============

So a :class:`~sea_codegen.params.SeaParams` built from the rotary numbers is used
unchanged; its documented units "kg, N s/m, N/m" then read "kg m², N m s/rad, N m/rad",
the gains act on ``[θ̇_m, θ_m, θ̇_l, θ_l, τ_ext]`` and give the motor torque in N m, the
encoder reads rad and the load "accelerometer" an angular acceleration [rad/s²].

The script computes the SEFF gains for ``k_des = 2 k_t``, generates the C of the step for
this actuator (into a temporary folder, or ``--out DIR``), runs a short closed-loop
simulation with the NumPy reference of that step (the committed ``generated/`` C is for the
paper's simulation preset, not for this actuator) and prints the rendered stiffness
identified by least squares.

Run ``python examples/rotary_sea.py --help``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sea_codegen.analysis.tuning import tuned
from sea_codegen.codegen.emit import write_generated
from sea_codegen.numeric.gains import seff_gains
from sea_codegen.numeric.steps import design_step
from sea_codegen.params import SeaParams
from sea_codegen.sim import run as sim
from sea_codegen.sim.signals import chirp_label


@dataclass(frozen=True)
class RotarySea:
    """Parameters of a rotary SEA (two-inertia model).

    Attributes
    ----------
    J_m : float
        Motor-side inertia, reflected through the gearbox [kg m²].
    b_m : float
        Motor-side viscous damping [N m s/rad].
    J_l : float
        Load-side inertia [kg m²].
    b_l : float
        Load-side viscous damping [N m s/rad].
    k_t : float
        Torsional spring stiffness [N m/rad].
    """

    J_m: float = 0.02
    b_m: float = 0.05
    J_l: float = 0.01
    b_l: float = 0.02
    k_t: float = 300.0

    def to_sea_params(self) -> SeaParams:
        """Map onto the linear model: M → J, B → b, k → k_t.

        Returns
        -------
        SeaParams
            Its fields then read kg m², N m s/rad, kg m², N m s/rad and N m/rad.
        """
        return SeaParams(M_m=self.J_m, B_m=self.b_m, M_l=self.J_l, B_l=self.b_l, k=self.k_t)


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
        description="SEFF gains, generated C and a closed-loop check for a rotary SEA "
                    "(k_des = 2 k_t).")
    d = RotarySea()
    ap.add_argument("--J-m", type=float, default=d.J_m, help="motor inertia [kg m^2]")
    ap.add_argument("--b-m", type=float, default=d.b_m, help="motor damping [N m s/rad]")
    ap.add_argument("--J-l", type=float, default=d.J_l, help="load inertia [kg m^2]")
    ap.add_argument("--b-l", type=float, default=d.b_l, help="load damping [N m s/rad]")
    ap.add_argument("--k-t", type=float, default=d.k_t, help="torsional spring [N m/rad]")
    ap.add_argument("--out", type=Path, default=None,
                    help="folder for the generated C (default: a temporary folder, removed)")
    ap.add_argument("--duration", type=float, default=4.0,
                    help="simulated time [s] of the 5 N m chirp test (default 4)")
    ap.add_argument("--seed", type=int, default=0, help="accelerometer-noise seed")
    return ap.parse_args(argv)


def generate_c(params: SeaParams, out: Path) -> list[Path]:
    """Write the C of the SEFF spring step for ``params`` into ``out``.

    Parameters
    ----------
    params : SeaParams
        The actuator (here in rotary units).
    out : Path
        Output folder (created).

    Returns
    -------
    list of Path
        The written files.
    """
    out.mkdir(parents=True, exist_ok=True)
    return list(write_generated(out, [design_step(params, "seff-spring")]))


def main(argv: list[str] | None = None) -> int:
    """Run the example and print the report.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit code: 0 when the loop was stable.
    """
    args = parse_args(argv)
    start = time.perf_counter()
    rot = RotarySea(args.J_m, args.b_m, args.J_l, args.b_l, args.k_t)
    params = rot.to_sea_params()
    k_des = 2.0 * rot.k_t
    print("rotary SEA (SeaParams fields read kg m^2, N m s/rad, N m/rad):")
    print(f"  J_m = {rot.J_m:g} kg m^2   b_m = {rot.b_m:g} N m s/rad")
    print(f"  J_l = {rot.J_l:g} kg m^2   b_l = {rot.b_l:g} N m s/rad")
    print(f"  k_t = {rot.k_t:g} N m/rad   target k_des = 2 k_t = {k_des:g} N m/rad")

    # P, D by the simulation tuning rule (largest stability margin of the sampled loop)
    design = tuned("seff-spring", params, k_des)
    ctrl = design.require_controller()
    assert ctrl.P is not None and ctrl.D is not None
    g = seff_gains(params, k_des, ctrl.P, ctrl.D)
    print(f"tuning: P = {ctrl.P:.6g} N m/rad, D = {ctrl.D:.6g} N m s/rad")
    units = ("N m s/rad", "N m/rad", "N m s/rad", "N m/rad", "1")
    names = ("thetadot_m", "theta_m", "thetadot_l", "theta_l", "tau_ext")
    print("SEFF gains, tau_m = -K @ [thetadot_m, theta_m, thetadot_l, theta_l, tau_ext]:")
    for name, value, unit in zip(names, g.K, units, strict=True):
        print(f"  {name:10s} {value:12.6g} {unit}")

    if args.out is not None:
        files = generate_c(params, args.out)
        print(f"generated C: {len(files)} files in {args.out}")
    else:
        with tempfile.TemporaryDirectory(prefix="rotary_sea_") as tmp:
            files = generate_c(params, Path(tmp))
            print(f"generated C: {len(files)} files ({', '.join(f.name for f in files[:2])}, "
                  "...) in a temporary folder (use --out DIR to keep them)")

    scenario = sim.Scenario(duration=args.duration, seed=args.seed)
    res = sim.simulate(design, scenario, backend="numpy")
    if not res.stable:
        print("closed loop UNSTABLE", file=sys.stderr)
        return 1
    ident = sim.fit_impedance(res)
    err = 100.0 * (ident.k - k_des) / k_des
    label = chirp_label(args.duration).split(" (")[0]  # e.g. chirp 0.5-10.5 Hz
    print(f"closed loop ({args.duration:g} s, 5 N m {label}, NumPy reference): stable, "
          f"max |theta_l| = {np.max(np.abs(res.x[:, 3])) * 1e3:.3g} mrad")
    print(f"identified rendered stiffness: {ident.k:.1f} N m/rad "
          f"(target {k_des:g} N m/rad, error {err:+.2f} %)")
    print(f"identified damping {ident.b:.4g} N m s/rad, inertia {ident.M:.4g} kg m^2")
    print(f"({time.perf_counter() - start:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
