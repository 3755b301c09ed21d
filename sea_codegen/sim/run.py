"""Closed-loop simulation of BIC, BIC-AF and SEFF with the generated C in the loop (Sec. 6).

The plant (1) is integrated exactly between sub-steps: it is ZOH-discretised at the
sub-step ``h = Ts / substeps`` (default 0.1 ms), the motor force held over the sample and
the external force evaluated at every sub-step (at its midpoint). Controllers run at
``Ts`` through the generated C (cffi, the arithmetic the microcontroller runs) or the NumPy
reference.

Sensors (Sec. 6): both encoders quantised (0.1 µm), the load accelerometer with white noise
of variance 0.006 m²/s⁴ per sample (band-limited to the controller's Nyquist frequency).
BIC and BIC-AF get their derivatives from the quantised encoders through the filtered
differentiators of the generated step (100 Hz, Tustin).

Default tuning (:func:`default_tuning`), a stated rule, not trial and error: the motor-side
closed-loop mode :math:`M_m s^2 + (B_m + D)s + (k + P)` is placed at a natural frequency
``f_motor`` (default 8 Hz) with damping ratio ``zeta`` (default 0.7):
:math:`P = M_m\\omega^2 - k`, :math:`D = 2\\zeta M_m\\omega - B_m`. BIC and BIC-AF use the
same mode through :math:`\\Lambda_P = P/k`, :math:`\\Lambda_D = D/k` (the equivalence of Sec.
3.3). The Kalman filter uses :class:`sea_codegen.numeric.estimator.NoiseSpec` defaults.
"""

from __future__ import annotations

import functools
import math
import shutil
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
import scipy.linalg
import sympy as sp

from sea_codegen import model as m
from sea_codegen.errors import SeaCodegenError, SimulationError
from sea_codegen.numeric.gains import seff_gains
from sea_codegen.numeric.steps import BicDesign, StepDesign, design_bic_step, design_step
from sea_codegen.params import SeaParams

Array = npt.NDArray[np.float64]
ControllerKind = Literal["SEFF", "BIC", "BIC-AF"]
BicLaw = Literal["ff_ref", "eq9", "ff_s"]


def chirp(t: Array, f0: float = 0.5, f1: float = 5.5, amplitude: float = 5.0,
          sweep_time: float = 2.0) -> Array:
    """Linear chirp [N]: frequency f0 at t = 0 rising to f1 [Hz] at ``sweep_time`` [s] (and
    on at the same rate after it, as Simulink's chirp block)."""
    rate = (f1 - f0) / sweep_time
    return np.asarray(amplitude * np.sin(2 * np.pi * (f0 * t + 0.5 * rate * t**2)))


@dataclass(frozen=True)
class Scenario:
    """What the plant sees: parameters, duration, sensors, external force.

    Attributes
    ----------
    params : SeaParams
    duration : float
        [s] (4 s in Sec. 6).
    Ts : float
        Controller sample time [s].
    substeps : int
        Plant sub-steps per sample (10: 0.1 ms).
    encoder_step, load_encoder_step : float
        Quantisation of the motor and load encoders [m] (0: ideal encoder).
    accel_variance : float
        Load-accelerometer noise variance [m²/s⁴].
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
    support_accel_variance : float
        Support-accelerometer noise variance [m²/s⁴].
    """

    params: SeaParams
    duration: float = 4.0
    Ts: float = 1e-3
    substeps: int = 10
    encoder_step: float = 1e-7
    load_encoder_step: float = 1e-7
    accel_variance: float = 0.006
    force: Callable[[Array], Array] = field(default=chirp)
    seed: int = 0
    gravity: float = 0.0
    support_accelerometer: bool = False
    support_accel_variance: float = 0.006


@dataclass(frozen=True)
class ControllerSpec:
    """A controller and its tuning.

    ``P`` [N/m] and ``D`` [N s/m] are the SEFF motor-mode tuning; BIC / BIC-AF use
    :math:`\\Lambda_P = P/k`, :math:`\\Lambda_D = D/k`. ``bic_law`` chooses the BIC law:
    ``"ff_ref"`` :math:`f_m = f_{ref} + C(f_{ref} - f_s)` (static stiffness k_des; the law
    Table 2 implies), ``"eq9"`` :math:`f_m = C(f_{ref} - f_s)` (the law of (9)), ``"ff_s"``
    :math:`f_m = f_s + C(f_{ref} - f_s)`.
    """

    kind: ControllerKind
    k_des: float
    b_des: float | None
    P: float
    D: float
    u_max: float = math.inf
    bic_law: BicLaw = "ff_ref"


def default_tuning(params: SeaParams, f_motor: float = 8.0, zeta: float = 0.7) -> tuple[
        float, float]:
    """(P, D) placing the motor mode at ``f_motor`` [Hz] with damping ``zeta`` (see module)."""
    w = 2 * math.pi * f_motor
    return params.M_m * w**2 - params.k, 2 * zeta * params.M_m * w - params.B_m


@dataclass(frozen=True)
class SimResult:
    """Samples at the controller instants (n ticks).

    Attributes
    ----------
    t : (n,) [s]; x : (n, 4) true plant state [ẋ_m, x_m, ẋ_l, x_l]; xdd_l : (n,) true load
    acceleration [m/s²]; f_ext : (n,) [N]; u : (n,) applied motor force [N]; status : (n,)
    step status codes; y : (n, 2) the sensor values the controller read.
    """

    t: Array
    x: Array
    xdd_l: Array
    f_ext: Array
    u: Array
    status: npt.NDArray[np.int64]
    y: Array

    @property
    def stable(self) -> bool:
        """Every tick OK and the state bounded (|x_l| < 1 m)."""
        return bool(np.all(self.status == 0) and np.all(np.isfinite(self.x))
                    and np.max(np.abs(self.x[:, 3])) < 1.0)


@functools.cache
def _gravity_over_sample(params: SeaParams, h: float, substeps: int) -> Array:
    """Contribution of a constant :math:`a_g` = 1 m/s² to the state over one sample."""
    pm = m.plant_model()
    subs = m.param_subs(params.as_dict())
    A = np.array(pm.A.subs(subs), dtype=float)
    Bg = np.array(pm.B_g.subs(subs), dtype=float)
    big = np.zeros((5, 5))
    big[:4, :4], big[:4, 4:] = A, Bg
    return np.asarray(scipy.linalg.expm(big * h * substeps)[:4, 4])


@functools.cache
def _plant_substep(params: SeaParams, h: float, substeps: int) -> tuple[Array, ...]:
    pm = m.plant_model()
    subs = m.param_subs(params.as_dict())
    A = np.array(pm.A.subs(subs), dtype=float)
    B = np.hstack([np.array(pm.B.subs(subs), dtype=float),
                   np.array(pm.B_f.subs(subs), dtype=float)])
    big = np.zeros((6, 6))
    big[:4, :4], big[:4, 4:] = A, B
    E = scipy.linalg.expm(big * h)
    Phi, Gam = E[:4, :4], E[:4, 4:]
    # over one sample with u held: x+ = PhiS x + Gu u + sum_j Phi^(S-1-j) Gf f_j
    powers = [np.linalg.matrix_power(Phi, i) for i in range(substeps + 1)]
    Gu = sum((powers[i] @ Gam[:, :1] for i in range(substeps)), np.zeros((4, 1)))
    Gf = np.stack([powers[substeps - 1 - j] @ Gam[:, 1] for j in range(substeps)])
    return powers[substeps], Gu[:, 0], Gf


@functools.cache
def _acceleration_fn() -> Callable[..., Any]:
    acc_l = m.accelerations()[1].subs(m.a_g, 0)
    fn: Callable[..., Any] = sp.lambdify(
        [*m.PARAM_SYMBOLS, m.xm_d, m.xm, m.xl_d, m.xl, m.f_ext], acc_l, "numpy"
    )
    return fn


def load_acceleration(params: SeaParams, x: Array, f_ext: Array) -> Array:
    """True :math:`\\ddot x_l` [m/s²] from (1) (no gravity) for states ``x`` (n, 4)."""
    p = params.as_dict()
    return np.asarray(_acceleration_fn()(p["M_m"], p["B_m"], p["M_l"], p["B_l"], p["k"],
                                         x[:, 0], x[:, 1], x[:, 2], x[:, 3], f_ext))


@functools.cache
def _seff_design(params: SeaParams, voigt: bool, Ts: float) -> StepDesign:
    return design_step(params, "seff-voigt" if voigt else "seff-spring", Ts)


@functools.cache
def _bic_design(params: SeaParams, Ts: float) -> BicDesign:
    return design_bic_step(params, Ts)


def _bic_tuning(spec: ControllerSpec, params: SeaParams) -> tuple[float, ...]:
    law = {"ff_ref": (1.0, 0.0), "eq9": (0.0, 0.0), "ff_s": (0.0, 1.0)}[spec.bic_law]
    if spec.kind == "BIC-AF":
        law = (0.0, 0.0)  # its u_ff already holds k_des x_l
    return (spec.P / params.k, spec.D / params.k, spec.k_des, spec.b_des or 0.0, *law,
            1.0 if spec.kind == "BIC-AF" else 0.0)


def generated_dir_for(params: SeaParams, Ts: float) -> Path:
    """Folder of generated C for ``params`` and ``Ts``.

    The committed ``generated/`` is built for the simulation preset at 1 ms; for any other
    actuator or sample time the C is generated (CasADi, as ``sea-codegen generate``) into
    the build cache once, keyed by the parameters, and that is what runs.
    """
    from sea_codegen.codegen.cbuild import DEFAULT_GENERATED_DIR, cache_dir

    if params == SeaParams.preset("simulation") and Ts == 1e-3:
        return Path(DEFAULT_GENERATED_DIR)
    import hashlib

    key = hashlib.sha256(repr((params.as_dict(), Ts)).encode()).hexdigest()[:16]
    folder = cache_dir() / "generated" / key
    if not (folder / "bic_f32_api.h").exists():
        import tempfile

        from sea_codegen.codegen.emit import default_designs, write_generated

        folder.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=folder.parent))
        write_generated(tmp, default_designs(params, Ts))
        try:
            tmp.rename(folder)  # atomic: a concurrent process may have won the race
        except OSError:
            shutil.rmtree(tmp, ignore_errors=True)
    return folder


def make_stepper(spec: ControllerSpec, scenario: Scenario, backend: str = "c") -> Any:
    """The controller as an object with ``step(y, K, u_max) -> (status, u, ...)``, its K.

    ``backend="c"`` runs the generated C built for ``scenario.params``
    (:func:`generated_dir_for`)."""
    p, Ts = scenario.params, scenario.Ts
    if spec.kind == "SEFF":
        d = _seff_design(p, spec.b_des is not None, Ts)
        K = seff_gains(p, spec.k_des, spec.P, spec.D, spec.b_des).K
        if backend == "c":
            from sea_codegen.codegen.cbuild import load_step

            return load_step(d.name, generated_dir=generated_dir_for(p, Ts)), K
        from sea_codegen.reference import ReferenceStep

        return ReferenceStep(d), K
    bd = _bic_design(p, Ts)
    tuning = _bic_tuning(spec, p)
    if backend == "c":
        from sea_codegen.codegen.cbuild import load_bic_step

        c = load_bic_step(bd.name, generated_dir=generated_dir_for(p, Ts))
        c.init(0.0, 0.0)
        return c, c.gains(tuning)
    from sea_codegen.reference import BicReference

    r = BicReference(bd)
    r.init(0.0, 0.0)
    return r, r.gains(tuning)


def simulate(spec: ControllerSpec, scenario: Scenario, backend: str = "c") -> SimResult:
    """Run one closed-loop simulation; ``backend`` ``"c"`` (generated C) or ``"numpy"``."""
    if backend not in ("c", "numpy"):
        raise SimulationError(f"backend must be 'c' or 'numpy', got {backend!r}")
    p, Ts, S = scenario.params, scenario.Ts, scenario.substeps
    n = round(scenario.duration / Ts)
    PhiS, Gu, Gf = _plant_substep(p, Ts / S, S)
    t = np.arange(n, dtype=np.float64) * Ts
    # the force over each sub-step is taken at its midpoint (second-order accurate for a
    # continuous force: holding the sub-step's first value would delay it by h/2, which a
    # high-stiffness loop turns into a visible error of the rendered damping)
    f_sub = scenario.force((t[:, None] + (np.arange(S)[None, :] + 0.5) * (Ts / S)).ravel()
                           ).reshape(n, S)
    F = f_sub @ Gf  # (n, 4): the external force's contribution over each sample
    if scenario.gravity != 0.0:
        F = F + scenario.gravity * _gravity_over_sample(p, Ts / S, S)[None, :]
    f_now = scenario.force(t)  # at the sample instants: what the accelerometer feels
    stepper, K = make_stepper(spec, scenario, backend)
    rng = np.random.default_rng(scenario.seed)
    accel_noise = rng.normal(0.0, math.sqrt(scenario.accel_variance), n)
    support_noise = rng.normal(0.0, math.sqrt(scenario.support_accel_variance), n)
    a_g = scenario.gravity
    q_m, q_l = scenario.encoder_step, scenario.load_encoder_step
    acc_fn = _acceleration_fn()
    pv = p.as_dict()
    pargs = (pv["M_m"], pv["B_m"], pv["M_l"], pv["B_l"], pv["k"])
    x = np.zeros(4)
    xs = np.zeros((n, 4))
    us = np.zeros(n)
    status = np.zeros(n, dtype=np.int64)
    ys = np.zeros((n, 2))
    seff = spec.kind == "SEFF"
    for i in range(n):
        xs[i] = x
        xm_enc = q_m * round(x[1] / q_m) if q_m > 0 else x[1]
        if seff:
            # (4): the load accelerometer reads xddot_l + a_g; xddot_l itself holds -a_g
            xdd = float(acc_fn(*pargs, x[0], x[1], x[2], x[3], f_now[i])) - a_g
            a_l = xdd + a_g + accel_noise[i]
            if scenario.support_accelerometer:
                a_l -= a_g + support_noise[i]  # (5): delta a = a_l - a_r
            y = (xm_enc, a_l)
        else:
            y = (xm_enc, q_l * round(x[3] / q_l) if q_l > 0 else x[3])
        out = stepper.step(y, K, spec.u_max)
        status[i], u = out[0], float(out[1])
        ys[i], us[i] = y, u
        x = PhiS @ x + Gu * u + F[i]
        if not np.all(np.abs(x) < 1e6):
            status[i:] = -1
            xs[i + 1:] = np.nan
            break
    return SimResult(t=t, x=xs, xdd_l=load_acceleration(p, xs, f_now) - a_g, f_ext=f_now, u=us,
                     status=status, y=ys)


@dataclass(frozen=True)
class Identified:
    """Rendered impedance from least squares of :math:`f_{ext}` on
    :math:`x_l, \\dot x_l, \\ddot x_l`: :math:`-f_{ext} = k x_l + b\\dot x_l + M\\ddot x_l`."""

    k: float
    b: float
    M: float


def identify(res: SimResult) -> Identified:
    """Least squares over the whole run (true plant states), as Sec. 6 does."""
    A = np.column_stack([res.x[:, 3], res.x[:, 2], res.xdd_l])
    ok = np.all(np.isfinite(A), axis=1)
    theta, *_ = np.linalg.lstsq(A[ok], -res.f_ext[ok], rcond=None)
    return Identified(k=float(theta[0]), b=float(theta[1]), M=float(theta[2]))


def percent_errors(ident: Identified, k_des: float, b_target: float, M_target: float
                   ) -> tuple[float, float, float]:
    """(k, b, M) errors in % of the targets."""
    return (100 * (ident.k - k_des) / k_des, 100 * (ident.b - b_target) / b_target,
            100 * (ident.M - M_target) / M_target)


# ---------------------------------------------------------------------------------------
# Linear sampled-data loop (no limit, no quantisation): stability and the tuning rule
# ---------------------------------------------------------------------------------------


@functools.cache
def _plant_output(params: SeaParams) -> Array:
    subs = m.param_subs(params.as_dict())
    return np.array(m.plant_model().C.subs(subs), dtype=float)


def loop_matrix(spec: ControllerSpec, params: SeaParams, Ts: float = 1e-3,
                plant_params: SeaParams | None = None) -> Array:
    """State matrix of the sampled closed loop on [plant x (4), controller state].

    Plant ZOH-discretised at ``Ts`` (exact for the held motor force), ``f_ext = 0``; the
    controller is the generated step's linear map (estimator + law, or filters + law),
    designed for ``params``. ``plant_params`` (default ``params``) is the true plant: give
    it to study model errors (the controller's model off by the Δ of Sec. 5).
    """
    return _loop(spec, params, Ts, plant_params)[0]


def _loop(spec: ControllerSpec, params: SeaParams, Ts: float,
          plant_params: SeaParams | None) -> tuple[Array, Array, Array]:
    """(loop matrix, input matrix of f_ext per sub-step (S, n), direct f_ext input (n,)).

    The f_ext input of sub-step j of a sample enters the plant through ``Gf[j]``; the
    accelerometer reads f_ext at the sample instant directly (``D_f``), which the SEFF
    estimator passes on: that is the third output.
    """
    truth = params if plant_params is None else plant_params
    PhiS, Gu, Gf = _plant_substep(truth, Ts / 10, 10)
    Gu = Gu[:, None]
    Cp = _plant_output(truth)  # [x_m, xddot_l] with f_ext = 0
    Df = np.array([0.0, -1.0 / truth.M_l])
    if spec.kind == "SEFF":
        d = _seff_design(params, spec.b_des is not None, Ts)
        K = seff_gains(params, spec.k_des, spec.P, spec.D, spec.b_des).K[None, :]
        G = np.eye(d.n) - d.M @ d.C
        H = d.M @ Cp  # x_post = G x_pred + H x
        top = np.hstack([PhiS - Gu @ K @ H, -Gu @ K @ G])
        bot = np.hstack([(d.A_d - d.B_d @ K) @ H, (d.A_d - d.B_d @ K) @ G])
        direct = np.concatenate([-(Gu @ (K @ d.M @ Df)), (d.A_d - d.B_d @ K) @ d.M @ Df])
        Gf_full = np.hstack([Gf, np.zeros((Gf.shape[0], d.n))])
        return np.vstack([top, bot]), Gf_full, direct
    from sea_codegen.reference import BicReference

    bd = _bic_design(params, Ts)
    Kb = BicReference(bd).gains(_bic_tuning(spec, params))[None, :]
    Cy = np.zeros((2, 4))
    Cy[0, 1] = Cy[1, 3] = 1.0
    top = np.hstack([PhiS - Gu @ Kb @ bd.D_sig @ Cy, -Gu @ Kb @ bd.C_sig])
    bot = np.hstack([bd.B_z @ Cy, bd.A_z])
    Gf_full = np.hstack([Gf, np.zeros((Gf.shape[0], bd.n))])
    return np.vstack([top, bot]), Gf_full, np.zeros(4 + bd.n)


@functools.cache
def _continuous_plant(params: SeaParams) -> tuple[Array, Array]:
    subs = m.param_subs(params.as_dict())
    pm = m.plant_model()
    return (np.array(pm.A.subs(subs), dtype=float),
            np.array(pm.B_f.subs(subs), dtype=float)[:, 0])


def sampled_impedance(spec: ControllerSpec, params: SeaParams, omegas: Array,
                      Ts: float = 1e-3, plant_params: SeaParams | None = None) -> Array:
    """Rendered load-port impedance of the implemented loop, :math:`I(j\\omega)` [N s/m].

    Sampled-data response: the continuous plant driven by
    :math:`f_{ext} = F e^{j\\omega t}` (exactly integrated over a sample with the motor
    force held: :math:`\\int_0^{T_s} e^{A(T_s-\\tau)}B_f e^{j\\omega\\tau}d\\tau =
    (j\\omega I - A)^{-1}(e^{j\\omega T_s}I - e^{AT_s})B_f`), the controller (the generated
    step's linear map, which also reads :math:`f_{ext}` through the accelerometer) at
    ``Ts``. The steady state at the sample instants
    :math:`x_k = (e^{j\\omega T_s}I - A_{loop})^{-1} b(\\omega) F e^{j\\omega kT_s}` gives
    :math:`I = -F/\\dot X_l(kT_s)`. Up to the Nyquist frequency :math:`\\pi/T_s`.
    """
    A, _, direct = _loop(spec, params, Ts, plant_params)
    truth = params if plant_params is None else plant_params
    Ac, Bf = _continuous_plant(truth)
    PhiT = scipy.linalg.expm(Ac * Ts)
    w = np.asarray(omegas, dtype=float)
    n = A.shape[0]
    b = np.tile(direct.astype(complex), (len(w), 1))
    eye4 = np.eye(4)[None]
    lhs = 1j * w[:, None, None] * eye4 - Ac[None]
    rhs = (np.exp(1j * w * Ts)[:, None, None] * eye4 - PhiT[None]) @ Bf
    b[:, :4] += np.linalg.solve(lhs, rhs[:, :, None])[:, :, 0]
    M = np.exp(1j * w * Ts)[:, None, None] * np.eye(n)[None] - A[None]
    X = np.linalg.solve(M, b[:, :, None])[:, :, 0]
    return np.asarray(-1.0 / X[:, 2])


def spectral_radius(spec: ControllerSpec, params: SeaParams, Ts: float = 1e-3) -> float:
    """Largest |eigenvalue| of :func:`loop_matrix` (< 1: the sampled loop is stable)."""
    return float(np.max(np.abs(np.linalg.eigvals(loop_matrix(spec, params, Ts)))))


TUNING_GRID_HZ: tuple[float, ...] = tuple(float(f) for f in range(3, 41))
"""Motor-mode frequencies [Hz] the tuning rule searches."""


def tuned_spec(kind: ControllerKind, params: SeaParams, k_des: float,
               b_des: float | None = None, zeta: float = 0.7, Ts: float = 1e-3,
               bic_law: BicLaw = "ff_ref",
               radius: Callable[[ControllerSpec], float] | None = None) -> ControllerSpec:
    """The tuning rule: the motor mode (:func:`default_tuning`) at the frequency of
    :data:`TUNING_GRID_HZ` that gives the sampled loop its smallest spectral radius
    (largest stability margin), damping ``zeta``.

    ``radius`` computes the spectral radius of a candidate's loop (default: the loop of
    :func:`spectral_radius`; :mod:`sea_codegen.analysis.experiments` passes its Sec. 7 loop).

    Raises
    ------
    SimulationError
        If no frequency of the grid gives a stable loop.
    """
    if radius is None:
        def radius(spec: ControllerSpec) -> float:
            return spectral_radius(spec, params, Ts)

    best: tuple[float, ControllerSpec] | None = None
    for f in TUNING_GRID_HZ:
        P, D = default_tuning(params, f, zeta)
        spec = ControllerSpec(kind, k_des, b_des, P, D, bic_law=bic_law)
        try:
            rho = radius(spec)
        except SeaCodegenError:
            continue
        if best is None or rho < best[0]:
            best = (rho, spec)
    if best is None or best[0] >= 1.0:
        raise SimulationError(
            f"{kind} cannot render k_des = {k_des:g} N/m stably with any motor mode of "
            f"{TUNING_GRID_HZ[0]:g}..{TUNING_GRID_HZ[-1]:g} Hz (spectral radius "
            f"{'n/a' if best is None else f'{best[0]:.4f}'})"
        )
    return best[1]


# ---------------------------------------------------------------------------------------
# Table 2
# ---------------------------------------------------------------------------------------

TABLE2_CASES: tuple[tuple[str, float, float | None], ...] = (
    ("0.5k", 0.5, None), ("k", 1.0, None), ("2k", 2.0, None),
    ("0.5k,0.5Bl", 0.5, 0.5), ("2k,2Bl", 2.0, 2.0),
)
"""(case, k_des / k, b_des / B_l or None) of Sec. 6."""
CONTROLLERS: tuple[ControllerKind, ...] = ("BIC", "BIC-AF", "SEFF")


@dataclass(frozen=True)
class Table2Row:
    """One row of the reproduced Table 2 (errors in %)."""

    case: str
    controller: str
    k_err_pct: float
    b_err_pct: float
    M_err_pct: float
    stable: bool
    u_rms: float
    spec: ControllerSpec

    def as_json_dict(self) -> dict[str, Any]:
        return {"case": self.case, "controller": self.controller,
                "k_err_pct": self.k_err_pct, "b_err_pct": self.b_err_pct,
                "M_err_pct": self.M_err_pct, "stable": self.stable, "u_rms": self.u_rms}


def table2(params: SeaParams | None = None, seed: int = 0, backend: str = "c",
           bic_law: BicLaw = "ff_ref",
           progress: Callable[[str], None] | None = None) -> tuple[list[Table2Row],
                                                                   dict[str, SimResult]]:
    """Run the five cases of Sec. 6 for BIC (k_des <= k only), BIC-AF and SEFF."""
    p = SeaParams.preset("simulation") if params is None else params
    scenario = Scenario(p, seed=seed)
    rows: list[Table2Row] = []
    runs: dict[str, SimResult] = {}
    for case, kf, bf in TABLE2_CASES:
        k_des = kf * p.k
        b_des = None if bf is None else bf * p.B_l
        for kind in CONTROLLERS:
            if kind == "BIC" and kf > 1.0:
                continue
            if progress is not None:
                progress(f"table 2: {case:10s} {kind}")
            spec = tuned_spec(kind, p, k_des, b_des, bic_law=bic_law)
            res = simulate(spec, scenario, backend)
            b_target = p.B_l if b_des is None else b_des
            ok = res.stable
            errs = percent_errors(identify(res), k_des, b_target, p.M_l) if ok else (
                math.nan, math.nan, math.nan)
            rows.append(Table2Row(case, kind, *errs, stable=ok,
                                  u_rms=float(np.sqrt(np.mean(res.u**2))), spec=spec))
            runs[f"{case}/{kind}"] = res
    return rows, runs


def tuning_ranges(
    params: SeaParams | None = None,
    freqs_hz: tuple[float, ...] = (3, 4, 6, 8, 12, 16, 24, 32),
    zeta: float = 0.7,
) -> dict[tuple[str, str], dict[str, tuple[float, float]]]:
    """How much the Table-2 errors depend on the tuning: for every case and controller, the
    range (min, max) of the k, b, M errors [%] over the motor-mode frequencies ``freqs_hz``
    whose sampled loop is stable (the paper tuned "by trial and error" and gives no gains).
    """
    p = SeaParams.preset("simulation") if params is None else params
    scenario = Scenario(p)
    out: dict[tuple[str, str], dict[str, tuple[float, float]]] = {}
    for case, kf, bf in TABLE2_CASES:
        k_des, b_des = kf * p.k, None if bf is None else bf * p.B_l
        for kind in CONTROLLERS:
            if kind == "BIC" and kf > 1.0:
                continue
            errs = []
            for f in freqs_hz:
                P, D = default_tuning(p, f, zeta)
                spec = ControllerSpec(kind, k_des, b_des, P, D)
                if spectral_radius(spec, p, scenario.Ts) >= 1.0:
                    continue
                res = simulate(spec, scenario)
                if res.stable:
                    errs.append(percent_errors(identify(res), k_des,
                                               p.B_l if b_des is None else b_des, p.M_l))
            if errs:
                a = np.array(errs)
                out[(case, kind)] = {name: (float(a[:, i].min()), float(a[:, i].max()))
                                     for i, name in enumerate(("k", "b", "M"))}
    return out
