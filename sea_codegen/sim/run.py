"""Closed-loop simulation in time of BIC, BIC-AF and SEFF with the generated C in the loop
(Sec. 6).

The plant (1) is integrated exactly between sub-steps (:func:`sea_codegen.plant.
held_over_sample`): ZOH-discretised at the sub-step ``h = Ts / substeps`` (default
0.1 ms), the motor force held over the sample and the external force evaluated at every
sub-step (at its midpoint). The controller runs at the design's ``Ts`` through the
generated C (cffi, the arithmetic the microcontroller runs; generated for the design at
hand, :func:`sea_codegen.codegen.backend.load_design_step`) or the NumPy reference.

Sensors (:class:`~sea_codegen.sim.loop.Sensors`, Sec. 6): both encoders quantised
(0.1 µm), the load accelerometer with white noise of variance 0.006 m²/s⁴ per sample
(band-limited to the controller's Nyquist frequency), a spring torque sensor with white
noise. The SEFF step reads the sensors of its design's set (``[estimator] sensors``: the
paper's, motor encoder and load accelerometer, by default), in the order of its ``y``.
BIC and BIC-AF get their derivatives from the quantised encoders through the filtered
differentiators of the generated step.
"""

from __future__ import annotations

import math
import shutil
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from sea_codegen.design import Design
from sea_codegen.errors import SimulationError
from sea_codegen.gen import model_formulas
from sea_codegen.laws import Step
from sea_codegen.numeric import baked
from sea_codegen.params import SeaParams
from sea_codegen.plant import actuated_over_sample, held_over_sample, zoh
from sea_codegen.reference import REJECTED
from sea_codegen.sensors import PAPER_SENSORS, TANGENTIAL, SensorSet
from sea_codegen.sim.frames import sensor_rows
from sea_codegen.sim.friction import SteppedPlant
from sea_codegen.sim.loop import Environment, Sensors
from sea_codegen.sim.signals import chirp

Array = npt.NDArray[np.float64]
Backend = Literal["c", "c32", "numpy", "qemu"]


@dataclass(frozen=True)
class Scenario:
    """What the plant sees: the true actuator, duration, sensors, external force.

    Attributes
    ----------
    plant : SeaParams or None
        The true actuator (None: the design's ``sea``, no model error).
    duration : float
        [s] (4 s in Sec. 6).
    substeps : int
        Plant sub-steps per sample (10: 0.1 ms at 1 kHz).
    sensors : Sensors or None
        Encoders and accelerometers (:class:`~sea_codegen.sim.loop.Sensors`; None: those
        the design's estimator describes, :meth:`~sea_codegen.sim.loop.Sensors.of`).
    force : callable
        ``f_ext(t)`` [N], vectorised over t [s].
    seed : int
        Seed of the accelerometer noise.
    gravity : float
        Gravity acceleration :math:`a_g` along the axis [m/s²] (0: horizontal), acting on
        both masses as in (1); the load accelerometer then reads
        :math:`a_l = \\ddot x_l + a_g + v_{al}` (4).
    support_accelerometer : bool
        Mount the support accelerometer (3), :math:`a_r = a_g + v_r`: the SEFF step is fed
        :math:`\\Delta a = a_l - a_r` (5) instead of :math:`a_l`, which removes gravity.
    motor_force : callable or None
        An excitation ``r(t)`` [N] added to the motor force, vectorised over t [s]: at tick
        k the plant gets the step's command plus ``r(t_k)``, held over the sample, and
        :attr:`SimResult.u` records the sum (the applied force). The step's estimator is
        not told (an identification experiment, docs/identification.md). None (default):
        no excitation.
    reference : callable or None
        The load-position reference ``t -> (n, 4)`` array ``[x_lr, ẋ_lr, ẍ_lr, x⃛_lr]``
        [m, m/s, m/s², m/s³] (a :class:`~sea_codegen.sim.trajectory.Trajectory`): at tick k
        the step gets the first ``n_ref`` columns at ``t_k`` as ``r`` and runs with all
        its gains (:meth:`~sea_codegen.numeric.baked.all_gains`). None (default):
        no reference (``r`` NULL, the feedback gains; the step of before the reference).
    environment : Environment or None
        A spring-damper between the load and the ground
        (:class:`~sea_codegen.sim.loop.Environment`): the load presses on it, and
        :math:`f_{ext} = k_{env} x_l + b_{env}\\dot x_l + f(t)` with ``force`` the force
        applied on top. It is folded into the plant's exact discretisation
        (:func:`sea_codegen.plant.held_over_sample`), so the contact is exact between
        ticks; ``SimResult.f_ext`` is the total force at the ticks (what a load cell reads).
        None (default): a free load, :math:`f_{ext} = f(t)`.
    """

    plant: SeaParams | None = None
    duration: float = 4.0
    substeps: int = 10
    sensors: Sensors | None = None
    force: Callable[[Array], Array] = field(default=chirp)
    seed: int = 0
    gravity: float = 0.0
    support_accelerometer: bool = False
    motor_force: Callable[[Array], Array] | None = None
    reference: Callable[[Array], Array] | None = None
    environment: Environment | None = None


@dataclass(frozen=True)
class SimResult:
    """Samples at the controller instants (n ticks).

    Attributes
    ----------
    t : (n,) [s]; x : (n, 4) true plant state [ẋ_m, x_m, ẋ_l, x_l]; xdd_l : (n,) true load
    acceleration [m/s²]; f_ext : (n,) [N]; u : (n,) motor-force command [N]; status : (n,)
    step status codes; y : (n, n_y) the sensor values the controller read (for SEFF those
    of the design's sensor set, ``outputs``: [x_m_enc [m], a_l [m/s²]] for the paper's;
    [x_m_enc, x_l_enc] [m] for BIC / BIC-AF); x_hat : (n, N) or
    None, the SEFF step's a-posteriori estimates ``x_post`` (units of its state
    ``[ẋ_m, x_m, ẋ_l, x_l, f_ext(, ḟ_ext)]``; NaN rows for ticks the step rejected or
    that were not run), None for BIC / BIC-AF; x_lr : (n, 4) or None, the reference
    ``[x_lr, ẋ_lr, ẍ_lr, x⃛_lr]`` [m, m/s, m/s², m/s³] at the ticks (None without one);
    friction : (n,) or None, the energy the friction took over each sample [J] (a design
    with Coulomb friction, ``[hardware]``; NaN for samples not run). ``u`` is the command
    the step gave (plus the excitation): with a delay or a force loop it is not the force
    acting at that instant.
    travel : the largest |x_l| [m] (rotary: [rad]) of a run in range, 1 by default.
    outputs : tuple of str, the names of the columns of ``y``.
    """

    t: Array
    x: Array
    xdd_l: Array
    f_ext: Array
    u: Array
    status: npt.NDArray[np.int64]
    y: Array
    x_hat: Array | None = None
    x_lr: Array | None = None
    friction: Array | None = None
    travel: float = 1.0
    outputs: tuple[str, ...] = ("x_m_enc", "a_l")

    @property
    def stable(self) -> bool:
        """Every tick applied (OK, or SATURATED: the force at its limit for long, still a
        good tick; no rejected tick, no divergence) and the state bounded: |x_l| <
        :attr:`travel` (the actuator kind's, :attr:`~sea_codegen.kinds.ActuatorKind.travel`:
        1 m, or 10 turns of a rotary joint)."""
        return bool(np.all((self.status >= 0) & ((self.status & REJECTED) == 0))
                    and np.all(np.isfinite(self.x)) and np.max(np.abs(self.x[:, 3])) < self.travel)


def load_acceleration(params: SeaParams, x: Array, f_ext: Array) -> Array:
    """True :math:`\\ddot x_l` [m/s²] from (1) (no gravity) for states ``x`` (n, 4)."""
    p = params
    return np.asarray(model_formulas.load_acceleration(
        p.M_m, p.B_m, p.M_l, p.B_l, p.k, x[:, 0], x[:, 1], x[:, 2], x[:, 3], f_ext))


def make_stepper(design: Design, backend: Backend = "c", reference: bool = False
                 ) -> tuple[Step, Array]:
    """The design's controller step, an object with ``step(y, K, u_max, r=None) ->
    (status, u, ...)``, and its gains ``K`` (the feedback gains; with ``reference`` all of
    them, feedback then reference gains, as the C's ``K[N_GAINS]``).

    ``backend="c"`` runs the generated C built for the design (``"c32"`` its float32 step)
    (:func:`sea_codegen.codegen.backend.load_design_step`: the committed ``generated/``
    for the paper's design, else generated into the build cache once), bound to ``K`` and
    the controller's ``u_max`` (:meth:`~sea_codegen.codegen.cwrap.CStep.bind`, the wrapped
    step its ``.c``); ``"numpy"`` the
    NumPy reference (:mod:`sea_codegen.reference`).
    """
    if backend not in ("c", "c32", "numpy"):
        raise SimulationError(f"backend must be 'c', 'c32', 'numpy' or 'qemu', got "
                              f"{backend!r}")
    c = design.require_controller()
    K = baked.all_gains(design) if reference else baked.gains(design)
    if backend in ("c", "c32"):
        from sea_codegen.codegen.backend import load_design_step
        from sea_codegen.codegen.cbuild import CBicStep

        step = load_design_step(design, "float" if backend == "c32" else "double")
        if isinstance(step, CBicStep):
            step.init(0.0, 0.0)
            tuning = c.bic_tuning(design.sea)
            K = step.all_gains(tuning) if reference else step.gains(tuning)
        return step.bind(K, c.u_max), K  # the fast path: K, u_max converted once
    from sea_codegen.reference import BicReference, ReferenceStep

    if c.is_seff:
        return ReferenceStep(baked.seff_step(design)), K
    r = BicReference(baked.bic_step(design))
    r.init(0.0, 0.0)
    return r, K


def tick_differences(a: SimResult, b: SimResult) -> dict[str, Any]:
    """Run ``a`` against run ``b`` of the same scenario, tick by tick: the number of ticks,
    the first tick whose motor force differs (None: bit for bit), max and RMS of
    :math:`|u_a - u_b|` [N], RMS of :math:`u_b` [N] and max :math:`|x_{l,a} - x_{l,b}|` [m]."""
    du = np.abs(a.u - b.u)
    differ = np.flatnonzero(du != 0)
    return {"ticks": len(du), "first_tick": int(differ[0]) if len(differ) else None,
            "max_du": float(du.max()), "rms_du": float(np.sqrt(np.mean(du**2))),
            "rms_u": float(np.sqrt(np.mean(b.u**2))),
            "max_dx_l": float(np.max(np.abs(a.x[:, 3] - b.x[:, 3])))}


def host_differences(design: Design, scenario: Scenario, firmware: SimResult
                     ) -> dict[str, dict[str, Any]]:
    """A firmware run (backend ``"qemu"``) against the same run on the host, tick by tick
    (:func:`tick_differences`): ``{"c32": ..., "c": ...}``, the float32 and the double C."""
    return {name: tick_differences(firmware, simulate(design, scenario, name))
            for name in ("c32", "c")}


def qemu_stepper(design: Design, n_ticks: int, reference: Array | None) -> tuple[Any, Array]:
    """The design's firmware on the emulated Cortex-M4F as the step of ``n_ticks`` ticks
    (:class:`sea_codegen.codegen.qemu_step.QemuStep`, built by ``design_firmware`` into a
    temporary folder, removed when the step closes), and the host's gains (the firmware
    uses its own: read back as ``step.K``).

    Raises
    ------
    SimulationError
        For a BIC design (its firmware takes no telemetry the loop needs yet).
    EmulatorError
        Without the toolchain, or when the firmware build fails.
    """
    import tempfile

    from sea_codegen.codegen.qemu_step import QemuStep, design_firmware, firmware_tuning

    c = design.require_controller()
    if not c.is_seff:
        raise SimulationError("backend 'qemu' runs SEFF designs (seff-spring, seff-voigt); "
                              "use backend 'c' for BIC and BIC-AF")
    K = baked.all_gains(design)
    build = Path(tempfile.mkdtemp(prefix="sea-fw-"))
    try:
        elf = design_firmware(design, build)
        step = QemuStep(elf, firmware_tuning(design), c.u_max, baked.seff_step(design).n, len(K),
                        n_ticks, reference)
    finally:
        shutil.rmtree(build, ignore_errors=True)  # QEMU has loaded the image by now
    return step, (K if reference is not None else baked.gains(design))


def simulate(design: Design, scenario: Scenario | None = None,
             backend: Backend = "c") -> SimResult:
    """Run one closed-loop simulation of ``design``'s controller on the plant (1).

    The run is set up (:func:`set_up_run`: the plant's discretisation, the forces and the
    sensor noise at the ticks, the step), ticked (:func:`run_ticks`) and its samples
    gathered (:func:`gather_result`).

    Parameters
    ----------
    design : Design
        With a tuned controller.
    scenario : Scenario, optional
        What the plant sees (default :class:`Scenario`: the Sec. 6 chirp, sensors).
    backend : {"c", "c32", "numpy", "qemu"}
        Generated C (default; ``"c32"``: its float32 variant, on the host), the NumPy
        reference, or the design's float32 firmware on the emulated Cortex-M4F
        (:func:`qemu_stepper`; SEFF designs).

    Returns
    -------
    SimResult
        The samples at the controller ticks (SI units).

    Raises
    ------
    GainError
        Without a tuned controller, or for an unstable SEFF tuning.
    SimulationError
        For an unknown backend.
    """
    scenario = Scenario() if scenario is None else scenario
    design.require_controller()
    run = set_up_run(design, scenario, backend)
    ticks = run_ticks(run)
    if backend == "qemu":
        run.stepper.close()  # (on an exception the process ends QEMU with its pipes)
    return gather_result(run, ticks)


@dataclass(frozen=True)
class RunSetUp:
    """One run before its first tick (:func:`set_up_run`): what the tick loop reads.

    Attributes
    ----------
    plant : SeaParams
        The simulated actuator.
    t : (n,) array
        The tick instants [s].
    PhiS, Gu : (4, 4), (4,) arrays
        The plant over one sample with the motor force held
        (:func:`sea_codegen.plant.held_over_sample`): state, motor force [N] to state.
        With the design's delay or force loop (``[hardware]``), those of
        :func:`sea_codegen.plant.actuated_over_sample` on the state ``[x, f_m]`` (n_p = 5
        with a force loop): ``Gu`` the column of this tick's command.
    G_old : (n_p,) array or None
        With a delay: the column of the previous tick's command over the sample.
    stepped : SteppedPlant or None
        With friction (``[hardware]`` coulomb_m, coulomb_l, stiction_m): the plant in
        sub-steps with the friction decided at each (:mod:`sea_codegen.sim.friction`),
        which replaces ``PhiS``, ``Gu``, ``G_old`` and ``F``.
    F : (n, n_p) array
        The external force's (and gravity's) contribution to the state over each sample.
    f_now : (n,) array
        The external force [N] at the ticks (the environment's part is added in the loop).
    env_row : (4,) array or None
        The environment's force [N] on the state (None: a free load).
    excite : (n,) array or None
        The motor-force excitation [N] at the ticks.
    x_lr, R : (n, 4), (n, n_ref) arrays or None
        The reference at the ticks, and the columns of it the step gets.
    stepper, K
        The step (``step(y, K, u_max[, r])``) and its gains.
    sensors : Sensors
        The encoders and accelerometers.
    accel_noise, support_noise : (n,) arrays
        The load and support accelerometers' noise [m/s²] at the ticks.
    torque_noise : (n,) array
        The spring torque sensor's noise [N] at the ticks (zeros without one).
    gyro_noise : (n,) array
        The load gyroscope's noise plus its bias [m/s] at the ticks (zeros without one).
    outputs : tuple of str
        The names of the step's readings ``y``, in order.
    rows : (n_y, 4) array
        What each reading sees of the plant state (the linear sensors' rows; the
        accelerometer is computed from (1) with the force at the tick).
    gravity : float
        [m/s²] along the axis.
    support_accelerometer : bool
        The SEFF step is fed :math:`\\Delta a = a_l - a_r` (5).
    seff : bool
        A SEFF controller (its step reads the accelerometer and gives ``x_post``).
    u_max : float
        The controller's force limit [N].
    n_hat : int
        The SEFF step's state size (0 for BIC / BIC-AF).
    sensors_set : SensorSet
        The design's sensor set (a mounted accelerometer's :class:`~sea_codegen.sensors.
        AccelMount` with it).
    """

    plant: SeaParams
    t: Array
    PhiS: Array
    Gu: Array
    G_old: Array | None
    stepped: SteppedPlant | None
    F: Array
    f_now: Array
    env_row: Array | None
    excite: Array | None
    x_lr: Array | None
    R: Array | None
    stepper: Any
    K: Array
    sensors: Sensors
    accel_noise: Array
    support_noise: Array
    torque_noise: Array
    gyro_noise: Array
    outputs: tuple[str, ...]
    rows: Array
    gravity: float
    support_accelerometer: bool
    seff: bool
    u_max: float
    n_hat: int
    sensors_set: SensorSet = PAPER_SENSORS


def set_up_run(design: Design, scenario: Scenario, backend: Backend) -> RunSetUp:
    """The plant's exact discretisation, the forces at the sub-steps and ticks, the
    reference and the excitation at the ticks, the step (:func:`make_stepper` or
    :func:`qemu_stepper`) and the accelerometers' noise of one run (:func:`simulate`)."""
    c = design.require_controller()
    p = design.sea if scenario.plant is None else scenario.plant
    Ts, S = design.Ts, scenario.substeps
    n = round(scenario.duration / Ts)
    env = scenario.environment
    PhiS, Gu, Gf = held_over_sample(p, Ts, S, None if env is None else env.pair)
    t = np.arange(n, dtype=np.float64) * Ts
    # the force over each sub-step is taken at its midpoint (second-order accurate for a
    # continuous force: holding the sub-step's first value would delay it by h/2, which a
    # high-stiffness loop turns into a visible error of the rendered damping)
    f_sub = scenario.force((t[:, None] + (np.arange(S)[None, :] + 0.5) * (Ts / S)).ravel()
                           ).reshape(n, S)
    F = f_sub @ Gf  # (n, 4): the external force's contribution over each sample
    if scenario.gravity != 0.0:
        F = F + scenario.gravity * zoh(p, Ts, ("a_g",))[1][:, 0][None, :]
    G_old = None
    hw = design.hardware
    if not hw.linear_ideal:  # the bench's delay and force loop: the exact split sample
        PhiS, Gu, G_old = actuated_over_sample(p, Ts, hw.delay, hw.omega_c,
                                               None if env is None else env.pair)
        F = np.pad(F, ((0, 0), (0, PhiS.shape[0] - 4)))  # f_ext does not reach f_m
        G_old = G_old if hw.delay > 0 else None
    stepped = None if hw.frictionless else SteppedPlant(
        p, hw, f_sub, scenario.gravity, Ts, None if env is None else env.pair)
    # at the sample instants: what the accelerometer feels (with an environment, its
    # force on the tick's state is added in the loop)
    f_now = np.array(scenario.force(t), dtype=np.float64)
    excite = (None if scenario.motor_force is None
              else np.asarray(scenario.motor_force(t), dtype=np.float64))
    x_lr = None if scenario.reference is None else _reference_samples(scenario.reference, t)
    R = None if x_lr is None else x_lr[:, :baked.n_ref(design)]
    if backend == "qemu":
        stepper, K = qemu_stepper(design, n, R)
    else:
        stepper, K = make_stepper(design, backend, reference=R is not None)
    sensors = Sensors.of(design) if scenario.sensors is None else scenario.sensors
    rng = np.random.default_rng(scenario.seed)
    accel_noise = rng.normal(0.0, math.sqrt(sensors.accel_variance), n)
    support_noise = rng.normal(0.0, math.sqrt(sensors.support_accel_variance), n)
    chosen = design.estimator.sensors
    torque_noise = (rng.normal(0.0, math.sqrt(sensors.torque_variance), n)
                    if c.is_seff and chosen.has("spring_torque") else np.zeros(n))
    gyro_noise = (rng.normal(sensors.gyro_bias, math.sqrt(sensors.gyro_variance), n)
                  if c.is_seff and chosen.has("load_gyro") else np.zeros(n))
    outputs = chosen.outputs if c.is_seff else ("x_m_enc", "x_l_enc")
    return RunSetUp(plant=p, t=t, PhiS=PhiS, Gu=Gu, G_old=G_old, stepped=stepped, F=F,
                    f_now=f_now,
                    env_row=None if env is None else env.row, excite=excite, x_lr=x_lr, R=R,
                    stepper=stepper, K=K, sensors=sensors, accel_noise=accel_noise,
                    support_noise=support_noise, torque_noise=torque_noise,
                    gyro_noise=gyro_noise, outputs=outputs,
                    rows=sensor_rows(p, chosen)[0] if c.is_seff else np.zeros((2, 4)),
                    gravity=scenario.gravity,
                    support_accelerometer=scenario.support_accelerometer, seff=c.is_seff,
                    u_max=c.u_max, n_hat=baked.seff_step(design).n if c.is_seff else 0,
                    sensors_set=chosen)


@dataclass(frozen=True)
class Ticks:
    """What :func:`run_ticks` recorded, one entry per tick run (``m`` of the ``n``).

    Attributes
    ----------
    x, y, u, status : lists
        The plant state before the tick, the sensor values the step read, the applied
        motor force [N] and the step's status.
    f : list of float
        The external force [N] at every tick (of all ``n``; with an environment, its
        contact force included for the ticks run).
    x_hat : (n, n_hat) array or None
        The SEFF step's ``x_post`` (NaN rows for ticks it rejected or that were not run).
    diverged : bool
        The loop stopped at the tick whose state left the bounds (|x| >= 1e6 or NaN).
    """

    x: list[Array]
    y: list[tuple[float, ...]]
    u: list[float]
    status: list[Any]
    f: list[float]
    x_hat: Array | None
    diverged: bool


def run_ticks(run: RunSetUp) -> Ticks:
    """Run the ticks of a set-up run: read the sensors (quantised encoders, accelerometer
    with noise and gravity (4), (5)), step the controller, add the excitation, and advance
    the plant over the sample; stop at a tick whose state leaves the bounds. Its state is
    in locals (Python floats and lists, not NumPy scalars): the loop's speed is its cost."""
    n = run.t.size
    p, sensors, stepper, K, R = run.plant, run.sensors, run.stepper, run.K, run.R
    env_row, excite, PhiS, Gu, G_old = run.env_row, run.excite, run.PhiS, run.Gu, run.G_old
    stepped = run.stepped
    a_g = run.gravity
    q_m, q_l = sensors.encoder_step, sensors.load_encoder_step
    # generated from model.accelerations; called with the state as a list
    acc_fn: Callable[..., Any] = model_formulas.load_acceleration
    pv = p.as_dict()
    pargs = (pv["M_m"], pv["B_m"], pv["M_l"], pv["B_l"], pv["k"])
    x = np.zeros(PhiS.shape[0])  # [x, f_m] with a force loop
    u_prev = 0.0  # the previous tick's command (a delay's first part of the sample)
    seff = run.seff
    u_max = run.u_max
    x_hat = np.full((n, run.n_hat), np.nan) if seff else None
    # the tick's arithmetic on Python floats (the same IEEE operations as on NumPy's
    # scalars, without their overhead): the state as a list, the noises as lists
    xv, a_noise, s_noise = x.tolist(), run.accel_noise.tolist(), run.support_noise.tolist()
    # per tick only Python lists (the same numbers; into the arrays after the loop)
    f_list, F_rows = run.f_now.tolist(), list(run.F)
    x_rows: list[Array] = []
    y_rows: list[tuple[float, ...]] = []
    u_list: list[float] = []
    st_list: list[Any] = []
    support = run.support_accelerometer
    read = None if run.outputs == ("x_m_enc", "a_l") else _reader(run)
    accel = "a_l" in run.outputs or TANGENTIAL in run.outputs
    for i in range(n):
        x_rows.append(x[:4])
        if env_row is not None:
            f_list[i] += float(env_row @ x[:4])
        xm_enc = q_m * round(xv[1] / q_m) if q_m > 0 else xv[1]
        if seff:
            a_l = 0.0
            if accel:
                # (4): the load accelerometer reads xddot_l + a_g; xddot_l holds -a_g
                xdd = float(acc_fn(*pargs, xv[0], xv[1], xv[2], xv[3], f_list[i])) - a_g
                a_l = xdd + a_g + a_noise[i]
                if support:
                    a_l -= a_g + s_noise[i]  # (5): delta a = a_l - a_r
            y: tuple[float, ...] = (xm_enc, a_l) if read is None else read(xm_enc, a_l, xv, i)
        else:
            y = (xm_enc, q_l * round(xv[3] / q_l) if q_l > 0 else xv[3])
        out = stepper.step(y, K, u_max) if R is None else stepper.step(y, K, u_max, R[i])
        u = float(out[1])
        if excite is not None:
            u += float(excite[i])
        st_list.append(out[0])
        y_rows.append(y)
        u_list.append(u)
        if x_hat is not None:
            x_hat[i] = out[2]  # NaN unless the status is 0 (both backends)
        if stepped is not None:  # friction: in sub-steps
            x = stepped.advance(x, u_prev, u, i)
            u_prev = u
        else:
            x = PhiS @ x + Gu * u + F_rows[i]
            if G_old is not None:
                x += G_old * u_prev
                u_prev = u
        xv = x.tolist()
        if not (abs(xv[0]) < 1e6 and abs(xv[1]) < 1e6 and abs(xv[2]) < 1e6
                and abs(xv[3]) < 1e6):  # NaN fails too, as np.all did
            diverged = True
            break
    else:
        diverged = False
    return Ticks(x=x_rows, y=y_rows, u=u_list, status=st_list, f=f_list, x_hat=x_hat,
                 diverged=diverged)


def _reader(run: RunSetUp) -> Callable[[float, float, list[float], int], tuple[float, ...]]:
    """The readings of a SEFF step whose sensors are not the paper's: ``read(x_m_enc, a_l,
    x, i)`` -> ``y`` in the order of ``run.outputs``, the load encoder quantised like the
    motor's (``Sensors.load_encoder_step``), the torque sensor and the gyroscope their row
    of the plant state (the spring's force, the load's velocity) plus their noise (and the
    gyroscope's bias) at tick ``i``."""
    q_l = run.sensors.load_encoder_step
    rows = [r.tolist() for r in run.rows]
    t_noise = run.torque_noise.tolist()
    g_noise = run.gyro_noise.tolist()
    a_noise = run.accel_noise.tolist()

    def dot(row: list[float], x: list[float]) -> float:
        return row[0] * x[0] + row[1] * x[1] + row[2] * x[2] + row[3] * x[3]

    def one(j: int, name: str) -> Callable[[float, float, list[float], int], float]:
        if name == "x_m_enc":
            return lambda xm_enc, a_l, x, i: xm_enc
        if name == "a_l":
            return lambda xm_enc, a_l, x, i: a_l
        if name == "x_l_enc":
            return (lambda xm_enc, a_l, x, i: q_l * round(dot(rows[j], x) / q_l)) if q_l > 0 \
                else (lambda xm_enc, a_l, x, i: dot(rows[j], x))
        if name == "xdot_l_gyro":
            return lambda xm_enc, a_l, x, i: dot(rows[j], x) + g_noise[i]
        if name == TANGENTIAL:
            r, slope = _tangential_terms(run, j)
            return lambda xm_enc, a_l, x, i: (r * (a_l - a_noise[i]) + a_noise[i]
                                              + slope * x[3])
        return lambda xm_enc, a_l, x, i: dot(rows[j], x) + t_noise[i]

    parts = [one(j, name) for j, name in enumerate(run.outputs)]
    return lambda xm_enc, a_l, x, i: tuple(f(xm_enc, a_l, x, i) for f in parts)


def _tangential_terms(run: RunSetUp, j: int) -> tuple[float, float]:
    """(r [m], slope [m/s² per rad]) of the mounted accelerometer, ``y[j]``: the step reads
    ``r a_l + slope x_l`` plus the accelerometer's noise [m/s²] -- the linear model of its
    reading exactly (the gravity term compensated without error, or linearised; what the
    full cosine and a misaligned axis do is :mod:`sea_codegen.sim.link`'s), the slope the
    mounted row's on ``x_l`` less ``r`` times the load accelerometer's."""
    mount = run.sensors_set.accel
    assert mount is not None
    plain = sensor_rows(run.plant, SensorSet(run.sensors_set.names))[0]
    return mount.radius, float(run.rows[j][3] - mount.radius * plain[j][3])


def gather_result(run: RunSetUp, ticks: Ticks) -> SimResult:
    """The samples of a run (:class:`SimResult`) from what its ticks recorded; after a
    divergence the status is -1 from the tick that left the bounds on, the state NaN."""
    n = run.t.size
    xs = np.zeros((n, 4))
    us = np.zeros(n)
    status = np.zeros(n, dtype=np.int64)
    ys = np.zeros((n, len(run.outputs)))
    f_now = run.f_now
    m = len(ticks.u)
    if m:
        xs[:m], ys[:m], us[:m], status[:m] = ticks.x, ticks.y, ticks.u, ticks.status
    if run.env_row is not None:
        f_now[:m] = ticks.f[:m]
    if ticks.diverged:  # from the tick that left the bounds on
        status[m - 1:] = -1
        xs[m:] = np.nan
        if run.env_row is not None:
            f_now[m:] = np.nan
    friction = None
    if run.stepped is not None:  # the friction's work over each sample run
        friction = np.full(n, np.nan)
        done = run.stepped.dissipated[:n]
        friction[:len(done)] = done
    return SimResult(t=run.t, x=xs, xdd_l=load_acceleration(run.plant, xs, f_now) - run.gravity,
                     f_ext=f_now, u=us, status=status, y=ys, x_hat=ticks.x_hat, x_lr=run.x_lr,
                     friction=friction, travel=run.plant.kind.travel,
                     outputs=run.outputs)


def _reference_samples(reference: Callable[[Array], Array], t: Array) -> Array:
    """The reference's (n, 4) samples at ``t``, checked."""
    x_lr = np.asarray(reference(t), dtype=np.float64)
    if x_lr.shape != (t.size, 4):
        raise SimulationError(f"the reference must give (n, 4) samples [x_lr, xdot_lr, "
                              f"xddot_lr, xdddot_lr] for n times, got shape {x_lr.shape}")
    if not np.all(np.isfinite(x_lr)):
        raise SimulationError("the reference has non-finite samples")
    return x_lr


@dataclass(frozen=True)
class Identified:
    """Rendered impedance from least squares of :math:`f_{ext}` on
    :math:`x_l, \\dot x_l, \\ddot x_l`: :math:`-f_{ext} = k x_l + b\\dot x_l + M\\ddot x_l`."""

    k: float
    b: float
    M: float


def fit_impedance(res: SimResult, relative_damping: bool = False) -> Identified:
    """The impedance a run rendered: least squares over the whole run (true plant
    states), as Sec. 6 does.

    Without a reference, :math:`-f_{ext} = k x_l + b\\dot x_l + M\\ddot x_l`. With one
    (``res.x_lr``), the virtual spring sits between the reference and the load
    (:mod:`sea_codegen.derive.tracking`):
    :math:`-f_{ext} = k (x_l - x_{lr}) + b(\\dot x_l - c\\,\\dot x_{lr}) + M\\ddot x_l`,
    with :math:`c = 1` when the rendered damper sits there too (``relative_damping``:
    SEFF Voigt, whose own part :math:`M_l s` has no damper) and :math:`c = 0` when the
    damping is the load's own :math:`B_l` (the spring laws).

    Parameters
    ----------
    res : SimResult
        A run of :func:`simulate`.
    relative_damping : bool
        With a reference: the damping acts on :math:`\\dot x_l - \\dot x_{lr}`.

    Returns
    -------
    Identified
        ``k`` [N/m], ``b`` [N s/m], ``M`` [kg].
    """
    x_l, v_l = res.x[:, 3], res.x[:, 2]
    if res.x_lr is not None:
        x_l = x_l - res.x_lr[:, 0]
        if relative_damping:
            v_l = v_l - res.x_lr[:, 1]
    A = np.column_stack([x_l, v_l, res.xdd_l])
    ok = np.all(np.isfinite(A), axis=1) & np.isfinite(res.f_ext)
    theta, *_ = np.linalg.lstsq(A[ok], -res.f_ext[ok], rcond=None)
    return Identified(k=float(theta[0]), b=float(theta[1]), M=float(theta[2]))


@dataclass(frozen=True)
class PortEnergy:
    r"""The energy through the load port over a run, from its samples at the ticks: the
    power the environment puts in is :math:`P = -f_{ext}\dot x_l` (:math:`f_{ext}` pushes
    against :math:`x_l`, (1)).

    Attributes
    ----------
    into : float
        :math:`T_s\sum P^+` [J]: what the environment put in.
    out : float
        :math:`T_s\sum P^-` [J]: what the actuator gave back.
    least : float
        The least of the running net :math:`T_s\sum_{j \le k} P_j` [J]: below zero the
        port gave out more than it had been given (an active port, from rest).
    """

    into: float
    out: float
    least: float

    @property
    def net(self) -> float:
        """``into - out`` [J]: what the actuator absorbed (>= 0 for a passive port from
        rest)."""
        return self.into - self.out


def port_energy(res: SimResult) -> PortEnergy:
    """:class:`PortEnergy` of a run (the ticks with finite samples)."""
    power = -res.f_ext * res.x[:, 2]
    power = power[np.isfinite(power)]
    Ts = float(res.t[1] - res.t[0]) if res.t.size > 1 else 0.0
    running = np.cumsum(power) * Ts
    return PortEnergy(into=float(Ts * power[power > 0].sum()),
                      out=float(-Ts * power[power < 0].sum()),
                      least=float(min(0.0, running.min())) if running.size else 0.0)


@dataclass(frozen=True)
class Tracking:
    """How the load followed the reference (ticks after ``skip``).

    Attributes
    ----------
    rms : float
        RMS of :math:`x_l - x_{lr}` [m].
    peak : float
        Largest :math:`|x_l - x_{lr}|` [m].
    reference_rms : float
        RMS of :math:`x_{lr}` [m] (the scale of the two above).
    """

    rms: float
    peak: float
    reference_rms: float


def tracking_error(res: SimResult, skip: int = 0) -> Tracking:
    """:math:`x_l - x_{lr}` of a run with a reference, from tick ``skip`` on.

    Raises
    ------
    SimulationError
        For a run without a reference.
    """
    if res.x_lr is None:
        raise SimulationError("tracking_error needs a run with a reference "
                              "(Scenario.reference)")
    e = res.x[skip:, 3] - res.x_lr[skip:, 0]
    ok = np.isfinite(e)
    if not np.any(ok):
        return Tracking(math.nan, math.nan, math.nan)
    return Tracking(rms=float(np.sqrt(np.mean(e[ok]**2))), peak=float(np.max(np.abs(e[ok]))),
                    reference_rms=float(np.sqrt(np.mean(res.x_lr[skip:, 0][ok]**2))))


def percent_errors(ident: Identified, k_des: float, b_target: float, M_target: float
                   ) -> tuple[float, float, float]:
    """(k, b, M) errors in % of the targets."""
    return (100 * (ident.k - k_des) / k_des, 100 * (ident.b - b_target) / b_target,
            100 * (ident.M - M_target) / M_target)
