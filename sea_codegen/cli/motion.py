"""The load's motion in ``sea-codegen simulate``: the position reference (``--reference``,
``--ref-amplitude``) the step follows, and the environment (``--environment``) the load
presses on (issue 13; :mod:`sea_codegen.sim.trajectory`, :class:`sea_codegen.sim.loop.
Environment`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from sea_codegen.cli.inputs import InputSpec, read_force_csv
from sea_codegen.errors import CliError, SimulationError
from sea_codegen.kinds import LINEAR, ActuatorKind, unit_help

if TYPE_CHECKING:
    from collections.abc import Callable

    import numpy.typing as npt

    from sea_codegen.sim.trajectory import Trajectory

DEFAULT_REF_AMPLITUDE = 3e-3
"""[m] of the reference chirp, step and sine (3 mm in Sec. 7)."""
REF_STEP_TIME = 0.5
"""[s] when ``--reference step`` starts its move."""
REF_STEP_RISE = 0.2
"""[s]: the minimum-jerk move of ``--reference step`` (a jump would be a jump of the
virtual spring's equilibrium, which the step must not be fed)."""
REF_CHIRP_DURATION = 10.0
"""[s]: the default run with ``--reference chirp`` (the Sec. 7 sweep, 0.2-3 Hz over 10 s;
the sweep spans the run)."""
REFERENCE_HELP = ("the load-position reference x_lr(t) the controller renders its spring "
                  "around (the step's r: x_lr and its derivatives): chirp (Sec. 7: 0.2-3 Hz "
                  "over the run, default 10 s), step (a minimum-jerk move at "
                  f"t = {REF_STEP_TIME:g} s over {REF_STEP_RISE:g} s), sine:F_HZ, or FILE.csv "
                  "with columns t [s] and x_lr [m] (a rotary joint's theta_lr [rad]) (a "
                  "quintic spline; the file must be "
                  "smooth; x_lr holds its last value after it); amplitude --ref-amplitude; "
                  "chirp and sine fade in over 0.5 s; with a reference --input defaults to "
                  "none")
REFERENCE_HINT = ("write chirp, step, sine:F_HZ (e.g. sine:1) or a CSV file with columns "
                   "t, x_lr")
ENVIRONMENT_HELP = ("a spring-damper between the load and the ground, K_ENV,B_ENV in "
                    f"{unit_help('stiffness')} and {unit_help('damping')} (Sec. 7's soft "
                    "environment: 1000,5): the load presses on it "
                    "and f_ext is the contact force (plus --input)")


def reference_trajectory(spec: InputSpec, amplitude: float | None, duration: float,
                         Ts: float, units: ActuatorKind = LINEAR) -> Trajectory:
    """The trajectory ``--reference`` asks for over a run of ``duration`` [s], for an
    actuator of kind ``units``: positions up to its travel (1 m; a rotary joint's
    ``theta_lr`` in rad, up to 10 turns), a file's column named in its names.

    Raises
    ------
    CliError
        For ``--ref-amplitude`` with a file or beyond the travel, a sine at or above the
        Nyquist frequency, or a bad file.
    """
    from sea_codegen.sim import trajectory as tj

    col = units.name_of("x_lr")
    if spec.kind == "csv":
        if amplitude is not None:
            raise CliError("--ref-amplitude does not apply to --reference FILE.csv (the "
                           f"file gives {col} in {units.position}); drop it or scale the file")
        assert spec.path is not None
        hint = REFERENCE_HINT.replace("x_lr", col)
        t, x = read_force_csv(spec.path, (col, units.position), "--reference", hint)
        where = f"--reference {str(spec.path)!r}"
        if float(np.max(np.abs(x))) > units.travel:
            raise CliError(f"{where}: {col} reaches {float(np.max(np.abs(x))):g} "
                           f"{units.position}, more than {units.travel_text}; give {col} in "
                           + ("metres (SI: 3 mm is 0.003)" if units.linear
                              else "rad (a turn is 6.283 rad)"))
        try:
            traj = tj.sampled_reference(t, x, name=where)
        except SimulationError as exc:
            raise CliError(str(exc)) from None
        _check_smooth(traj, t, x, where, units)
        return traj
    a = DEFAULT_REF_AMPLITUDE if amplitude is None else amplitude
    if a > units.travel:
        raise CliError(f"--ref-amplitude {a:g}: the amplitude must be > 0 and at most "
                       f"{units.travel_text} " + ("(SI: 3 mm is 0.003)" if units.linear
                                                  else "(rad: a turn is 6.283)"))
    if spec.kind == "chirp":
        return tj.chirp_reference(amplitude=a, sweep_time=duration, units=units)
    if spec.kind == "step":
        return tj.min_jerk(0.0, a, REF_STEP_TIME, REF_STEP_RISE, units=units)
    assert spec.freq_hz is not None
    if spec.freq_hz >= 0.5 / Ts:
        raise CliError(f"--reference sine:{spec.freq_hz:g} is at or above the Nyquist "
                       f"frequency {0.5 / Ts:g} Hz of Ts = {Ts:g} s; give a lower frequency")
    return tj.sine_reference(spec.freq_hz, amplitude=a, units=units)


SMOOTH_OVERSHOOT = 0.01
"""The largest overshoot of a file's spline beyond its samples' range, as a fraction of
that range: more is the ringing of a jump (a reference must be smooth)."""


def _check_smooth(traj: Trajectory, t: npt.NDArray[np.float64],
                  x: npt.NDArray[np.float64], where: str, units: ActuatorKind = LINEAR
                  ) -> None:
    """Refuse a file whose quintic spline rings: it overshoots the samples' range by more
    than :data:`SMOOTH_OVERSHOOT` of it (a jump, or samples too sparse for the motion)."""
    span = float(np.ptp(x))
    if span == 0.0:
        return
    tq = np.linspace(float(t[0]), float(t[-1]), 8 * t.size)
    xq = traj(tq)[:, 0]
    over = np.maximum(xq - float(np.max(x)), float(np.min(x)) - xq)
    i = int(np.argmax(over))
    if over[i] > SMOOTH_OVERSHOOT * span:
        raise CliError(units.words(
            f"{where} is not smooth: the spline through it overshoots its samples by "
            f"{1e3 * float(over[i]):.3g} {units.milli} near t = {tq[i]:.4g} s (a jump in "
            "x_lr is a jump of the spring's equilibrium); smooth it, e.g. with a "
            "minimum-jerk move over 0.1-0.3 s, or sample it densely"))


def check_reference_moves(reference: Trajectory, duration: float, Ts: float,
                          force: Callable[[npt.NDArray[np.float64]], npt.NDArray[np.float64]]
                          ) -> None:
    """Refuse a run in which neither the reference nor the force moves anything (e.g.
    ``--reference step`` with a run that ends before the step).

    Raises
    ------
    CliError
        When x_lr is constant over the run and the external force is zero throughout.
    """
    t = np.arange(round(duration / Ts), dtype=np.float64) * Ts
    x = reference(t)[:, 0]
    if np.ptp(x) > 0 or np.any(force(t) != 0.0):
        return
    hint = (f"the step's move runs from t = {REF_STEP_TIME:g} to "
            f"{REF_STEP_TIME + REF_STEP_RISE:g} s: give a longer --duration, e.g. 1.5"
            if reference.kind == "min_jerk"
            else "check the file's t column (seconds from 0)")
    raise CliError(f"the reference does not move over the run of {duration:g} s and there "
                   f"is no external force, so nothing happens; {hint}")
