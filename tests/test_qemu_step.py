"""``simulate(..., backend="qemu")`` / ``sea-codegen simulate --backend qemu``: the design's
float32 firmware on the emulated Cortex-M4F in closed loop with the simulated plant,
compared tick by tick with the host's steps (:mod:`sea_codegen.codegen.qemu_step`;
issue 24, item 12)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sea_codegen import designfile
from sea_codegen.cli import main
from sea_codegen.codegen import qemu_step
from sea_codegen.design import Controller, Design
from sea_codegen.errors import SimulationError
from sea_codegen.numeric import baked
from sea_codegen.params import SeaParams
from sea_codegen.sim.run import Scenario, fit_impedance, simulate, tick_differences

pytestmark = pytest.mark.embedded

SIM = SeaParams.preset("simulation")
FREE = Design(SIM, Controller("seff-spring", 2 * SIM.k, P=7893.13, D=234.0, force_gain=1.5,
                              velocity_gain=-4.8, u_max=1e4))
"""A free-gains design; u_max (a firmware design needs one) far above its forces, so that
the firmware's ramp-in changes none of them."""


def test_the_firmware_of_a_free_gains_design_runs_the_designs_loop(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Every tick OK; the gains the firmware uses are the design's free gains (its
    SEA_DESIGN_K, not the law (15) its <step>_gains computes), in float32; its run is the
    host float32 step's within a few percent of the force and renders the same k."""
    used: list[np.ndarray] = []
    real = qemu_step.QemuStep.__init__

    def spy(self: qemu_step.QemuStep, *a: object, **k: object) -> None:
        real(self, *a, **k)  # type: ignore[arg-type]
        used.append(self.K)

    monkeypatch.setattr(qemu_step.QemuStep, "__init__", spy)
    scenario = Scenario(duration=1.0)
    fw = simulate(FREE, scenario, backend="qemu")
    host = simulate(FREE, scenario, backend="c32")
    assert np.all(fw.status == 0) and len(fw.u) == 1000
    np.testing.assert_array_equal(used[0], baked.all_gains(FREE).astype(np.float32))
    law = baked.all_gains(Design(SIM, Controller("seff-spring", 2 * SIM.k, P=7893.13, D=234.0)))
    assert not np.allclose(used[0], law, rtol=1e-3)
    d = tick_differences(fw, host)
    assert d["ticks"] == 1000 and d["rms_du"] < 0.05 * d["rms_u"], d
    assert fit_impedance(fw).k == pytest.approx(fit_impedance(host).k, rel=5e-3)


def test_tick_differences_of_identical_runs_is_bit_for_bit() -> None:
    run = simulate(FREE, Scenario(duration=0.2), backend="c32")
    d = tick_differences(run, run)
    assert d["first_tick"] is None and d["max_du"] == 0.0 and d["ticks"] == 200


def test_bic_is_refused_with_the_backend_that_runs_it() -> None:
    with pytest.raises(SimulationError, match="use backend 'c' for BIC"):
        simulate(Design(SIM, Controller("bic", SIM.k, P=4000.0, D=60.0)),
                 Scenario(duration=0.1), backend="qemu")


def test_the_command_compares_tick_by_tick(capsys: pytest.CaptureFixture[str],
                                           tmp_path: Path) -> None:
    path = designfile.save(FREE, tmp_path / "free.toml")
    assert main(["simulate", "--design", str(path), "--backend", "qemu", "--duration",
                 "0.5"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[-2].startswith("firmware on QEMU vs host float32 C, 500 ticks: ")
    assert out[-1].startswith("firmware on QEMU vs host double C, 500 ticks: ")


def test_the_delay_aware_firmware_one_tick_late_is_the_host_step() -> None:
    """Issue 26 item 3 on the emulated Cortex-M4F: the firmware of a design that declares
    a whole tick of delay (its step predicts a tick ahead), in closed loop with the plant
    that gets each force one tick late: every tick OK, bit for bit the host's float32
    step, within float32 rounding of the double one and of the NumPy reference, and it
    renders their k (the sampled loop's rendering: tests/test_loop.py)."""
    from sea_codegen.design import Hardware

    late = FREE.replace(hardware=Hardware(delay=1e-3))
    scenario = Scenario(duration=1.0)
    fw = simulate(late, scenario, backend="qemu")
    host = simulate(late, scenario, backend="c32")
    double = simulate(late, scenario, backend="c")
    assert np.all(fw.status == 0) and len(fw.u) == 1000
    d = tick_differences(fw, host)
    assert d["max_du"] == 0.0 and d["max_dx_l"] == 0.0, d
    for other in (double, simulate(late, scenario, backend="numpy")):  # and the reference
        d = tick_differences(fw, other)
        assert d["rms_du"] < 0.05 * d["rms_u"], d
        assert fit_impedance(fw).k == pytest.approx(fit_impedance(other).k, rel=5e-3)


def test_a_two_encoder_design_runs_on_the_emulated_m4f() -> None:
    """The firmware example built on a motor + load encoder design's C (issue 27, item 3:
    y[N_Y] = {x_m_enc, x_l_enc}) in closed loop with the simulated plant and its two
    quantised encoders: every tick OK, the host float32 step's forces (the firmware
    computes its gains in float32, the host takes the float64 ones: 0.03 % RMS, 0.15 % at
    most, of the RMS force) and the same rendered stiffness."""
    from sea_codegen.design import NoiseSpec
    from sea_codegen.laws import SEFF_SPRING
    from sea_codegen.sensors import SensorSet

    two = Design(SIM, Controller(SEFF_SPRING, SIM.k, P=4000.0, D=60.0, u_max=1e4),
                 NoiseSpec(sensors=SensorSet(("motor_encoder", "load_encoder"))))
    scenario = Scenario(duration=0.6)
    fw = simulate(two, scenario, backend="qemu")
    host = simulate(two, scenario, backend="c32")
    assert fw.outputs == ("x_m_enc", "x_l_enc") and np.all(fw.status == 0)
    d = tick_differences(fw, host)
    assert d["ticks"] == 600 and d["rms_du"] < 1e-3 * d["rms_u"], d
    assert d["max_du"] < 5e-3 * d["rms_u"], d
    assert fit_impedance(fw).k == pytest.approx(fit_impedance(host).k, rel=1e-4)
