"""Noise sensitivity: the RMS motor force caused by the sensor noises, predicted and measured.

:func:`noise_table` -- for each controller and Table-2 case (tuning of
:func:`sea_codegen.analysis.tuning.tuned_design`), the RMS of the motor force ``u`` and of
its tick-to-tick change ``Δu`` caused by the sensor noises, *predicted* from the linear
sampled loop (:func:`sea_codegen.sim.loop.assemble_loop`, ``f_ext = 0``) by a discrete
Lyapunov equation (:func:`predict_noise`), and *measured* in simulation twice:

* ``*_meas``: :func:`sea_codegen.sim.run.simulate` (generated C) with ``f_ext = 0`` and
  quantised encoders (0.1 µm). Quantisation of a signal that barely moves is not white
  noise: the reading sticks, so for BIC / BIC-AF (encoders only, plant at rest) ``u`` is
  exactly 0 and the prediction does not apply. For SEFF the accelerometer noise moves the
  motor by far less than one step too, so the measured values are those of the
  accelerometer noise alone.
* ``*_dith``: :func:`sea_codegen.analysis.experiments.run_in_contact` (NumPy reference
  steps, no contact) with the quantisers replaced by additive uniform white noise of the
  same variance ``q²/12``: the situation the prediction models; the two must agree to
  sampling error.

Noise model of the prediction: motor encoder white, variance ``q²/12`` (q = 0.1 µm); load
encoder the same (BIC / BIC-AF); load accelerometer white, 0.006 m²/s⁴ (SEFF).

The same thing as :mod:`sea_codegen.derive.noise` one level up: the transfer functions
derived there, predicted and measured here in the sampled loop.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from sea_codegen.analysis.experiments import reference_stepper, rms, run_in_contact
from sea_codegen.analysis.table2 import CONTROLLERS, TABLE2_CASES, case_controller
from sea_codegen.analysis.tuning import tuned_design
from sea_codegen.design import Design
from sea_codegen.params import SeaParams
from sea_codegen.sim.loop import Sensors, assemble_loop
from sea_codegen.sim.loop_noise import predict_noise
from sea_codegen.sim.run import Backend, Scenario, simulate


def noise_table(design: Design | None = None, seed: int = 0, duration: float = 10.0,
                transient: float = 1.0,
                cases: Sequence[tuple[str, float, float | None]] = TABLE2_CASES,
                controllers: Sequence[str] = CONTROLLERS,
                backend: Backend = "c") -> list[dict[str, Any]]:
    """Noise-driven RMS of u and Δu [N]: predicted, measured (quantised, :func:`simulate`),
    measured with dither (``*_dith``, :func:`run_in_contact`); see the module docstring.

    Keys: case, controller, u_rms_pred, u_rms_meas, du_rms_pred, du_rms_meas, u_rms_dith,
    du_rms_dith, rho. BIC only for k_des <= k (as Table 2). RMS over the run after
    ``transient`` [s]. ``design`` (default: the simulation preset) gives the actuator,
    estimator and Ts.
    """
    base = Design(SeaParams.preset("simulation")) if design is None else design
    p = base.sea
    sensors = Sensors.of(base)
    var_q = sensors.encoder_step**2 / 12
    rows: list[dict[str, Any]] = []
    skip = round(transient / base.Ts)
    for case, kf, bf in cases:
        for kind in controllers:
            if kind == "BIC" and kf > 1.0:
                continue
            tuned = tuned_design(base.with_controller(case_controller(kind, p, kf, bf)))
            loop = assemble_loop(tuned, sensors=sensors)
            u_pred, du_pred = predict_noise(loop)
            scen = Scenario(duration=duration, force=lambda t: 0.0 * t, seed=seed,
                            sensors=sensors)
            res = simulate(tuned, scen, backend)
            u_q = res.u[skip:]
            stepper, K = reference_stepper(tuned)
            run = run_in_contact(kind, stepper, K, p, duration=duration, Ts=tuned.Ts,
                                 encoder_noise_var=var_q, load_encoder_noise_var=var_q,
                                 accel_variance=sensors.accel_variance if kind == "SEFF"
                                 else 0.0, seed=seed)
            u_d = run.u[skip:]
            rows.append({
                "case": case, "controller": kind, "rho": loop.spectral_radius,
                "u_rms_pred": u_pred, "u_rms_meas": rms(u_q),
                "du_rms_pred": du_pred, "du_rms_meas": rms(np.diff(u_q)),
                "u_rms_dith": rms(u_d), "du_rms_dith": rms(np.diff(u_d)),
            })
    return rows
