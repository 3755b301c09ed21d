"""The design object: one TOML file, validated, round-tripping exactly; --design in the CLI."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from sea_codegen import Controller, Design, NoiseSpec, designfile, load_design
from sea_codegen.cli import build_parser, main
from sea_codegen.cli.options import design_from_args
from sea_codegen.design import Hardware
from sea_codegen.errors import EstimatorError, GainError, ParameterError
from sea_codegen.numeric import baked
from sea_codegen.params import SeaParams

SIM = SeaParams.preset("simulation")
SEA = "[sea]\nM_m = 1.793\nB_m = 2.008\nM_l = 0.445\nB_l = 4.933\nk = 3858.0\n"


def _random_design(rng: np.random.Generator) -> Design:
    sea = SeaParams(**{n: float(v * rng.uniform(0.5, 2.0)) for n, v in SIM.as_dict().items()})
    law = str(rng.choice(["seff-spring", "seff-voigt", "bic", "bic-af"]))
    b_des = float(rng.uniform(0, 10)) if law == "seff-voigt" or rng.random() < 0.3 else None
    if law == "seff-spring":
        b_des = None
    ctrl = Controller(law=law, k_des=float(rng.uniform(100, 1e4)), b_des=b_des,  # type: ignore[arg-type]
                      P=float(rng.normal(0, 1e4)) if rng.random() < 0.8 else None,
                      D=float(rng.uniform(0, 500)) if rng.random() < 0.8 else None,
                      u_max=float(rng.uniform(1, 100)) if rng.random() < 0.5 else math.inf,
                      cutoff_hz=float(rng.uniform(10, 400)),
                      filter=str(rng.choice(["bilinear", "zoh"])),
                      bic_law=str(rng.choice(["ff_ref", "eq9", "ff_s"])))  # type: ignore[arg-type]
    sets = [("motor_encoder", "load_accel"), ("motor_encoder",),
            ("spring_torque", "motor_encoder", "load_encoder"),
            ("load_gyro", "motor_encoder", "load_accel")]
    est = NoiseSpec(encoder_step=float(rng.uniform(1e-8, 1e-5)),
                    accel_variance=float(rng.uniform(1e-4, 1e-1)),
                    force_psd=float(rng.uniform(1, 100)) if rng.random() < 0.5 else None,
                    sensors=sets[int(rng.integers(4))],
                    load_encoder_step=float(rng.choice([1e-7, rng.uniform(1e-8, 1e-5)])),
                    torque_variance=float(rng.choice([0.0025, rng.uniform(1e-4, 1.0)])),
                    gyro_variance=float(rng.choice([4e-6, rng.uniform(1e-7, 1e-3)])))
    Ts = float(rng.choice([1e-3, 5e-4, 2e-3 / 3]))
    hardware = Hardware()
    if rng.random() < 0.5:
        hardware = Hardware(delay=float(rng.uniform(0, Ts)),
                            force_bandwidth=float(rng.uniform(100, 5000))
                            if rng.random() < 0.5 else None,
                            coulomb_m=float(rng.uniform(0, 2)) if rng.random() < 0.5 else 0.0,
                            coulomb_l=float(rng.uniform(0, 2)) if rng.random() < 0.3 else 0.0)
    return Design(sea, ctrl if rng.random() < 0.9 else None, est, Ts, hardware)


@pytest.mark.parametrize("seed", range(20))
def test_toml_round_trips_exactly(tmp_path: Path, seed: int) -> None:
    design = _random_design(np.random.default_rng(seed))
    path = designfile.save(design, tmp_path / "d.toml")
    back = load_design(path)
    assert back == design
    assert designfile.dumps(back) == designfile.dumps(design)


def test_a_saved_design_is_known_as_written_here_and_a_users_file_is_not(
        tmp_path: Path) -> None:
    """written_here: what a command's --out may replace (a design save wrote) and what it
    may not (the user's own files, a missing one)."""
    path = designfile.save(Design(SIM), tmp_path / "d.toml")
    assert designfile.written_here(path)
    mine = tmp_path / "mine.toml"
    mine.write_text("# my actuator\n" + path.read_text())
    assert not designfile.written_here(mine)
    assert not designfile.written_here(tmp_path / "missing.toml")
    assert not designfile.written_here(tmp_path)


def test_a_paper_sensor_file_is_written_as_before_and_another_names_its_sensors() -> None:
    paper = designfile.dumps(Design(SIM, estimator=NoiseSpec(torque_variance=0.0025)))
    assert "sensors" not in paper and "load_encoder_step" not in paper
    assert "torque_variance" not in paper
    other = designfile.dumps(Design(SIM, estimator=NoiseSpec(
        sensors=("load_encoder", "motor_encoder"), load_encoder_step=2e-7)))
    assert 'sensors = ["motor_encoder", "load_encoder"]' in other
    assert "load_encoder_step = 2e-07" in other and "torque_variance" not in other
    # a setting off its default is kept even when its sensor is not in the set
    kept = designfile.dumps(Design(SIM, estimator=NoiseSpec(torque_variance=0.5)))
    assert "torque_variance = 0.5" in kept and "sensors" not in kept


def test_sea_only_file_is_a_design_and_a_parameter_file(tmp_path: Path) -> None:
    path = tmp_path / "sea.toml"
    path.write_text(SEA)
    d = load_design(path)
    assert d == Design(SIM)
    assert d.controller is None and d.Ts == 1e-3 and d.estimator == NoiseSpec()
    assert SeaParams.load(str(path)) == SIM
    with pytest.raises(GainError, match=r"no controller.*\[controller\]"):
        baked.gains(d)


SPRING = "[controller]\nlaw = 'seff-spring'\n"
BAD = [
    ("[tuning]\nP = 1.0\n", r"unknown table\(s\) \[tuning\]"),
    (SPRING + "k_des = 1.0\nQ = 3.0\n", r"unknown key\(s\) Q in \[controller\]"),
    ("[controller]\nk_des = 1.0\n", r"missing key law in \[controller\]"),
    ("[controller]\nlaw = 'pid'\nk_des = 1.0\n", r"\[controller\] law must be one of"),
    (SPRING + "k_des = 'stiff'\n", r"\[controller\] k_des must be a number"),
    (SPRING + "k_des = -5.0\n", r"\[controller\] k_des must be > 0"),
    (SPRING + "k_des = nan\n", r"\[controller\] k_des must be finite"),
    (SPRING + "k_des = 1.0\nP = inf\n", r"\[controller\] P must be finite"),
    ("[controller]\nlaw = 'seff-voigt'\nk_des = 1.0\n", r"seff-voigt' needs b_des"),
    (SPRING + "k_des = 1.0\nb_des = 2.0\n", r"drop b_des"),
    ("[controller]\nlaw = 'bic'\nk_des = 1.0\nfilter = 'magic'\n", r"filter must be one of"),
    ("[controller]\nlaw = 'bic'\nk_des = 1.0\nu_max = 0.0\n", r"u_max must be > 0"),
    ("[estimator]\naccel_variance = -1.0\n", r"\[estimator\] accel_variance must be >= 0"),
    ("[estimator]\nencoder_step = true\n", r"\[estimator\] encoder_step must be a number"),
    ("[estimator]\nnoise = 1.0\n", r"unknown key\(s\) noise in \[estimator\]"),
    ("[estimator]\nsensors = 'motor_encoder'\n", r"\[estimator\] sensors must be a list"),
    ("[estimator]\nsensors = ['load_accel']\n",
     r"\[estimator\] sensors \[load_accel\]: every sensor set holds motor_encoder"),
    ("[estimator]\nsensors = ['motor_encoder', 'spring_torque']\ntorque_variance = 0.0\n",
     r"the Kalman filter cannot be built: .* give torque_variance > 0"),
    ("[estimator]\nload_encoder_step = -1e-7\n", r"\[estimator\] load_encoder_step must be"),
    ("[sampling]\nTs = 0.0\n", r"\[sampling\] Ts must be > 0"),
    ("[sampling]\nfs = 1000.0\n", r"unknown key\(s\) fs in \[sampling\]"),
    ("sampling = 3\n", r"sampling must be a table"),
    ("[hardware]\ndelay = 0.002\n", r"\[hardware\] delay = 0.002 s is longer than the sample"),
    ("[hardware]\ndelay = -1e-4\n", r"\[hardware\] delay must be >= 0 s"),
    ("[hardware]\nforce_bandwidth = 0.0\n", r"\[hardware\] force_bandwidth must be > 0 Hz"),
    ("[hardware]\ncoulomb_m = 'some'\n", r"\[hardware\] coulomb_m must be a number"),
    ("[hardware]\ncoulomb_m = 1.0\nstiction_m = 0.5\n", r"stiction_m must be >= 1 N"),
    ("[hardware]\nlag = 1.0\n", r"unknown key\(s\) lag in \[hardware\]"),
]


@pytest.mark.parametrize(("extra", "message"), BAD)
def test_bad_design_is_one_line_naming_the_key(tmp_path: Path, extra: str, message: str,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(SEA + extra if not extra.startswith("sampling =") else extra + SEA)
    if "cannot be built" in message:  # a valid file whose filter is refused at design time
        with pytest.raises(EstimatorError, match=message):
            baked.check_estimator(load_design(path))
    else:
        with pytest.raises(ParameterError, match=message):
            load_design(path)
    assert main(["gains", "--design", str(path), "--k-des", "k", "--P", "1", "--D", "1"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and err.startswith("sea-codegen: error: ")
    assert str(path) in err


def _args(argv: list[str]) -> Design:
    return design_from_args(build_parser().parse_args(argv))


@pytest.mark.parametrize("command", ["gains", "generate", "simulate", "tune", "passive-limit",
                                     "reproduce"])
def test_every_stage_takes_a_design_and_flags_override_it(tmp_path: Path, command: str) -> None:
    design = Design(SIM.scaled(k=1.5), Controller("seff-spring", 5000.0, P=100.0, D=50.0),
                    NoiseSpec(accel_variance=0.001), 5e-4)
    path = designfile.save(design, tmp_path / "mine.toml")
    extra = ["--table2"] if command == "simulate" else []
    assert _args([command, *extra, "--design", str(path)]) == design
    over = _args([command, *extra, "--design", str(path), "--params", "experiment"])
    assert over.sea == SeaParams.preset("experiment")
    assert over.controller == design.controller and over.estimator == design.estimator
    if command != "gains":
        assert _args([command, *extra, "--design", str(path), "--Ts", "0.002"]).Ts == 0.002
        # the sensor set (issue 27): --sensors overrides the design's, keeping its noises
        two = _args([command, *extra, "--design", str(path), "--sensors",
                     "load_encoder,motor_encoder"])
        assert two.estimator.sensors.names == ("motor_encoder", "load_encoder")
        assert two.estimator.accel_variance == 0.001 and two.controller == design.controller


def test_gains_takes_the_controller_from_the_design(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    design = Design(SIM, Controller("seff-voigt", 2 * SIM.k, b_des=9.0, P=4000.0, D=60.0))
    path = designfile.save(design, tmp_path / "d.toml")
    assert main(["gains", "--design", str(path), "--json"]) == 0
    from_file = capsys.readouterr().out
    assert main(["gains", "--params", "simulation", "--k-des", "2k", "--b-des", "9",
                 "--P", "4000", "--D", "60", "--json"]) == 0
    assert capsys.readouterr().out == from_file
    assert main(["gains", "--design", str(path), "--P", "5000", "--D", "60", "--json"]) == 0
    assert capsys.readouterr().out != from_file
    # --P alone is not paired with the file's D (the two were tuned together; issue 24)
    assert main(["gains", "--design", str(path), "--P", "5000", "--json"]) == 2
    assert "--P is given but not --D" in capsys.readouterr().err


def test_generate_bakes_the_design_in_and_names_it(tmp_path: Path) -> None:
    design = Design(SIM.scaled(M_m=1.2), estimator=NoiseSpec(accel_variance=0.002), Ts=5e-4)
    path = designfile.save(design, tmp_path / "mine.toml")
    out = tmp_path / "c"
    assert main(["generate", "--design", str(path), "--out", str(out)]) == 0
    header = (out / "seff_spring_api.h").read_text()
    banner = header.splitlines()[0]
    assert f"from design {path} (" in banner and "accel_variance = 0.002" in banner
    assert "Ts=0.0005 s" in banner and f"M_m={1.2 * SIM.M_m:g}" in banner
    assert "accel_variance = 0.002" in header.split("*/", 1)[1]  # the noise baked in


def test_the_ideal_actuator_writes_no_hardware_table_and_a_real_one_round_trips(
        tmp_path: Path) -> None:
    """Defaults: the ideal actuator, and a design file as before (no [hardware]); what
    departs from it is written and read back."""
    ideal = Design(SIM, Controller("seff-spring", 2 * SIM.k, P=4000.0, D=60.0))
    assert ideal.hardware == Hardware() and ideal.hardware.ideal
    assert "[hardware]" not in designfile.dumps(ideal)
    real = ideal.replace(hardware=Hardware(delay=2e-4, force_bandwidth=800.0))
    text = designfile.dumps(real)
    assert text.endswith("[hardware]\ndelay = 0.0002                   # s\n"
                         "force_bandwidth = 800.0          # Hz\n")
    assert load_design(designfile.save(real, tmp_path / "r.toml")) == real
    assert not real.hardware.linear_ideal and real.hardware.frictionless
    with pytest.raises(ParameterError, match=r"delay = 0\.0002 s is longer than"):
        real.replace(Ts=1e-4)


def test_hardware_options_override_the_file(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    design = Design(SIM, hardware=Hardware(delay=1e-4, force_bandwidth=700.0))
    path = designfile.save(design, tmp_path / "hw.toml")
    assert _args(["tune", "--design", str(path)]).hardware == design.hardware
    assert _args(["tune", "--design", str(path), "--delay", "0.5Ts"]).hardware.delay == 5e-4
    assert _args(["tune", "--design", str(path), "--delay", "300us"]).hardware.delay == 3e-4
    over = _args(["passive-limit", "--design", str(path), "--force-bandwidth", "none"])
    assert over.hardware == Hardware(delay=1e-4)
    assert _args(["simulate", "--params", "simulation", "--force-bandwidth", "1kHz"]
                 ).hardware.force_bandwidth == 1000.0
    assert main(["tune", "--params", "simulation", "--k-des", "k", "--delay", "2ms"]) == 2
    err = capsys.readouterr().err
    assert err == ("sea-codegen: error: --delay 0.002 s is longer than the sample time "
                   "Ts = 0.001 s: give 0 <= delay <= Ts (e.g. --delay Ts)\n")


def test_hardware_corners_are_the_true_actuators_of_a_box() -> None:
    hw = Hardware(delay=8e-4, force_bandwidth=500.0)
    corners = hw.corners({"delay": 0.5, "force_bandwidth": 0.2, "k": 0.1}, Ts=1e-3)
    assert corners[0] == hw and len(corners) == 5
    assert sorted({c.delay for c in corners}) == pytest.approx([4e-4, 8e-4, 1e-3])  # <= Ts
    assert sorted({c.force_bandwidth for c in corners}) == pytest.approx([400, 500, 600])  # type: ignore[type-var]
    assert Hardware().corners({"delay": 0.5, "force_bandwidth": 0.5}) == [Hardware()]
    with pytest.raises(ParameterError, match=r"uncertainty of delay must be in \[0, 100\) %"):
        hw.corners({"delay": 1.0})
    assert hw.scaled(delay=2.0).delay == 1.6e-3
    with pytest.raises(ParameterError, match="unknown hardware field 'coulomb_m'"):
        hw.scaled(coulomb_m=2.0)


def test_uncertainty_option_takes_the_actuators_delay_and_force_loop() -> None:
    from sea_codegen.cli.types import parse_uncertainty

    assert parse_uncertainty("delay=20%") == {"delay": 0.2}
    five = parse_uncertainty("4%")
    assert set(five) == {"M_m", "B_m", "M_l", "B_l", "k"}
    assert parse_uncertainty("4%,force_bandwidth=30%") == five | {"force_bandwidth": 0.3}


# ---------------------------------------------------------------------------------------
# Rotary joints: the file speaks their units, [drive], the drive's torque limit
# ---------------------------------------------------------------------------------------
JOINT = SeaParams.preset("walkman-2300")


@pytest.mark.parametrize("seed", range(6))
def test_rotary_design_round_trips_with_its_drive(tmp_path: Path, seed: int) -> None:
    rng = np.random.default_rng(seed)
    base = _random_design(rng)
    sea = JOINT if seed % 2 else SeaParams.rotary(J_m=0.4, b_m=1.2, J_l=0.1, b_l=0.01,
                                                  k=2300.0)
    c = base.controller
    if c is not None and math.isfinite(c.u_max) and sea.drive is not None:
        c = Controller(law=c.law, k_des=c.k_des, b_des=c.b_des, P=c.P, D=c.D)
    design = Design(sea, c, base.estimator, base.Ts)
    text = designfile.dumps(design)
    path = designfile.save(design, tmp_path / "joint.toml")
    back = load_design(path)
    assert back == design and back.sea.kind.name == "rotary"
    assert designfile.dumps(back) == text
    assert 'kind = "rotary"' in text and "N m/rad" in text and "N/m" not in text
    assert ("[drive]" in text) == (sea.drive is not None)


def test_rotary_comments_and_messages_use_rotary_units(tmp_path: Path) -> None:
    design = Design(JOINT, Controller("seff-spring", k_des=1000.0, P=10.0, D=2.0, u_max=30.0))
    text = designfile.dumps(design)
    assert "k_des = 1000.0                   # N m/rad" in text
    assert "u_max = 30.0                     # N m" in text
    assert "encoder_step = 1e-07             # rad" in text
    assert "motor_force_psd = 1.0000000000000003e-05 # (N m)^2 s" in text
    bad = text.replace("k_des = 1000.0", "k_des = -1.0")
    path = tmp_path / "bad.toml"
    path.write_text(bad)
    with pytest.raises(ParameterError, match=r"\[controller\] k_des must be > 0 N m/rad"):
        load_design(path)


def test_drive_limit_is_the_default_u_max_and_a_ceiling(tmp_path: Path) -> None:
    assert JOINT.drive is not None
    limit = JOINT.drive.u_max  # 80 x 0.0453 N m/A x 20 A
    free = Design(JOINT, Controller("seff-spring", k_des=1000.0))
    assert free.require_controller().u_max == limit
    lower = Design(JOINT, Controller("seff-spring", k_des=1000.0, u_max=0.5 * limit))
    assert lower.require_controller().u_max == 0.5 * limit
    assert Design(JOINT, Controller("seff-spring", k_des=1000.0, u_max=limit)).controller
    with pytest.raises(ParameterError, match=r"u_max = 72.5 N m is more than the drive's "
                                             r"limit 72.48 N m"):
        Design(JOINT, Controller("seff-spring", k_des=1000.0, u_max=72.5))
    # the file leaves u_max to the drive when it is the drive's, and keeps a lower one
    assert "u_max" not in designfile.dumps(free)
    assert "u_max = 36.24" in designfile.dumps(lower)


# --------------------------------------------------------- a mounted accelerometer (issue 28)
def test_a_mounted_accelerometer_is_a_rotary_joints(tmp_path: Path) -> None:
    """accel_radius on a linear actuator is refused (it reads its acceleration); a rotary
    joint's design with it round-trips, accel_variance written in m^2/s^4 and the mount's
    settings only with it; operating_angle alone is refused."""
    joint = SeaParams.preset("walkman-2300")
    with pytest.raises(ParameterError, match="accel_radius is a rotary joint's"):
        Design(SeaParams.preset("simulation"), estimator=NoiseSpec(accel_radius=0.3))
    with pytest.raises(EstimatorError, match="operating_angle is given without accel_radius"):
        NoiseSpec(operating_angle=0.0)
    d = Design(joint, estimator=NoiseSpec(accel_radius=0.25, gravity_angle=-0.5,
                                          operating_angle=-1.5))
    path = designfile.save(d, tmp_path / "j.toml")
    text = path.read_text()
    assert "accel_radius = 0.25" in text and "operating_angle = -1.5" in text
    assert "accel_variance = 0.006           # m^2/s^4" in text
    assert load_design(path) == d
    plain = designfile.dumps(Design(joint))
    assert "accel_gravity" not in plain and "gravity_angle" not in plain
    assert "accel_variance = 0.006           # rad^2/s^4" in plain


def test_generate_takes_a_compensated_mount_and_refuses_a_linearised_one() -> None:
    """The paper's set with the accelerometer at a radius: compensated by the caller (the
    default) its C renders (y[1] is a_t [m/s^2], documented by sensorc); linearised about an
    operating angle it is refused, naming the set and why (no exact re-basing)."""
    from sea_codegen.codegen.emit import check_renderable
    from sea_codegen.errors import BuildError

    joint = SeaParams.rotary(J_l=0.25, b_l=2.0, k=2300.0,
                             drive=SeaParams.preset("walkman-2300").drive)
    ctrl = Controller("seff-spring", 4600.0, P=78824.7, D=148.611)
    check_renderable(baked.seff_step(Design(joint, ctrl, NoiseSpec(accel_radius=0.3))))
    d = Design(joint, ctrl, NoiseSpec(accel_radius=0.3, operating_angle=0.2))
    with pytest.raises(BuildError, match=r"y = \[theta_m_enc \[rad\] motor encoder, a_t "
                       r"\[m/s\^2\] tangential load accelerometer at r = 0.3 m.*linearised "
                       r"about an operating angle"):
        check_renderable(baked.seff_step(d))
