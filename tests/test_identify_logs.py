"""Bad logs for ``sea-codegen identify`` (:mod:`sea_codegen.analysis.identify.log`, the checks of
:mod:`sea_codegen.analysis.identify.spectra`): one test per case. A log that cannot be used is
refused with one line saying why; a usable one gives warnings, and the fit works around the
problem (nothing silently wrong)."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from sea_codegen.analysis.identify.actuator import identify_file
from sea_codegen.analysis.identify.checks import (
    MAX_REL_STDERR,
    check_spring,
    refuse_unidentifiable,
)
from sea_codegen.analysis.identify.log import clipped, parse_columns, read_log
from sea_codegen.cli import main
from sea_codegen.errors import IdentificationError
from sea_codegen.sim.signals import multisine
from tests._idlogs import SIM, open_loop, read_columns, write_log, write_run

Array = np.ndarray


@pytest.fixture(scope="module")
def base(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Array]:
    """The columns of a 6 s run of the recommended experiment (simulate's log format)."""
    path = write_run(tmp_path_factory.mktemp("idlogs") / "base.csv", SIM, duration=6.0)
    return read_columns(path)


def variant(tmp_path: Path, base: dict[str, Array],
            change: Callable[[dict[str, Array]], None] | None = None,
            units: dict[str, str] | None = None, name: str = "log.csv") -> Path:
    cols = {k: v.copy() for k, v in base.items()}
    if change is not None:
        change(cols)
    return write_log(tmp_path / name, cols, units)


def refused(path: Path, *words: str, columns: dict[str, str] | None = None,
            fit: bool = False) -> str:
    with pytest.raises(IdentificationError) as info:
        if fit:
            identify_file(path, columns)
        else:
            read_log(path, columns)
    message = str(info.value)
    assert "\n" not in message
    for w in words:
        assert w in message, message
    return message


# ---------------------------------------------------------------------------------------
# Columns and the file
# ---------------------------------------------------------------------------------------
def test_missing_column(tmp_path: Path, base: dict[str, Array],
                        capsys: pytest.CaptureFixture[str]) -> None:
    path = variant(tmp_path, base, lambda c: c.pop("a_l"))
    refused(path, "missing column(s) a_l", "--columns")
    assert main(["identify", "--log", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("sea-codegen: error: ") and "a_l" in err


def test_other_header_names_through_columns(tmp_path: Path, base: dict[str, Array]) -> None:
    def rename(c: dict[str, Array]) -> None:
        c["motor_force"], c["enc0"], c["acc1"] = c.pop("u"), c.pop("x_m_enc"), c.pop("a_l")
        c.pop("x_m")

    path = variant(tmp_path, base, rename, units={"motor_force": "N", "enc0": "m",
                                                  "acc1": "m/s^2"})
    refused(path, "missing column(s) u, x_m;")  # (x_l is a load-side sensor: no a_l needed)
    log = read_log(path, parse_columns("u=motor_force,x_m=enc0,a_l=acc1"))
    assert log.columns == {"t": "t", "u": "motor_force", "x_m": "enc0", "a_l": "acc1",
                           "x_l": "x_l", "xdot_l": "xdot_l", "f_ext": "f_ext"}
    # (no x_m_enc: x_l is an encoder, xdot_l a velocity sensor, issue 28's gyroscope)
    assert np.array_equal(log.outputs["x_m"], base["x_m_enc"])
    refused(path, "no column 'enc9'", columns={"x_m": "enc9"})
    for text, word in (("u", "QUANTITY=HEADER"), ("v=motor_force", "unknown quantity"),
                       ("u=a,u=b", "mapped twice")):
        with pytest.raises(IdentificationError, match=word):
            parse_columns(text)


def test_unreadable_rows(tmp_path: Path) -> None:
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    refused(empty, "empty file")
    refused(tmp_path / "none.csv", "does not exist")
    rows = ["t [s],u [N],x_m [m],a_l [m/s^2]"] + [f"{i * 1e-3!r},0,0,0" for i in range(5)]
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join([*rows[:3], "0.002,1,x,0", *rows[4:]]) + "\n")
    refused(bad, "line 4", "'x' is not a number")
    bad.write_text("\n".join([*rows[:3], "0.002,1,0", *rows[4:]]) + "\n")
    refused(bad, "line 4 has 3 fields, the header 4")


# ---------------------------------------------------------------------------------------
# Time
# ---------------------------------------------------------------------------------------
def test_t_not_increasing(tmp_path: Path, base: dict[str, Array]) -> None:
    def swap(c: dict[str, Array]) -> None:
        c["t"][[100, 101]] = c["t"][[101, 100]]

    refused(variant(tmp_path, base, swap), "t must increase strictly", "line 103")


def test_t_not_uniform(tmp_path: Path, base: dict[str, Array]) -> None:
    def drop(c: dict[str, Array]) -> None:
        for k in c:
            c[k] = np.delete(c[k], np.arange(2000, 2005))

    refused(variant(tmp_path, base, drop), "t is not uniform", "before line 2002",
            "resample")


def test_t_jitter_warns(tmp_path: Path, base: dict[str, Array]) -> None:
    def jitter(c: dict[str, Array]) -> None:
        c["t"] = c["t"] + np.random.default_rng(0).uniform(-1e-7, 1e-7, len(c["t"]))

    log = read_log(variant(tmp_path, base, jitter))
    assert any(w.startswith("t jitters by up to") for w in log.warnings)
    assert log.Ts == pytest.approx(1e-3, rel=1e-6)


def test_t_in_milliseconds(tmp_path: Path, base: dict[str, Array]) -> None:
    def ms(c: dict[str, Array]) -> None:
        c["t"] = 1000 * c["t"]

    refused(variant(tmp_path, base, ms), "t must be in seconds")


# ---------------------------------------------------------------------------------------
# NaN rows, length
# ---------------------------------------------------------------------------------------
def test_nan_rows_in_the_motor_force(tmp_path: Path, base: dict[str, Array]) -> None:
    def nan(c: dict[str, Array]) -> None:
        c["u"][[4500, 4501, 4502]] = np.nan

    log = read_log(variant(tmp_path, base, nan))
    assert log.n == 4500 and log.first_line == 2
    assert any("3 row(s) with NaN or inf in u" in w and "longest finite stretch, lines "
               "2-4501" in w for w in log.warnings)


def test_nan_samples_of_the_outputs_are_left_out(tmp_path: Path, base: dict[str, Array]
                                                 ) -> None:
    def nan(c: dict[str, Array]) -> None:
        c["a_l"][1000:1050] = np.nan
        c["x_m_enc"][3000:3020] = np.inf

    path = variant(tmp_path, base, nan)
    log = read_log(path)
    assert "50 sample(s) of a_l are NaN or inf: left out of the fit" in log.warnings
    assert "20 sample(s) of x_m are NaN or inf: left out of the fit" in log.warnings
    assert int(np.sum(np.isnan(log.outputs["a_l"]))) == 50
    assert int(np.sum(np.isnan(log.outputs["x_m"]))) == 20
    assert log.n == 6000  # the inputs are whole: nothing cut
    # the fit with such samples left out: tests/test_identify.py (the damaged log)


def test_too_many_nan_samples(tmp_path: Path, base: dict[str, Array]) -> None:
    def nan(c: dict[str, Array]) -> None:
        c["a_l"][::3] = np.nan

    refused(variant(tmp_path, base, nan), "samples of a_l are NaN, inf or clipped")


def test_too_short(tmp_path: Path, base: dict[str, Array]) -> None:
    def cut(n: int) -> Callable[[dict[str, Array]], None]:
        def f(c: dict[str, Array]) -> None:
            for k in c:
                c[k] = c[k][:n]
        return f

    refused(variant(tmp_path, base, cut(800)), "too short: 800 sample(s)")
    refused(variant(tmp_path, base, cut(1500)), "too short: 1500 usable sample(s) over 1.5 s")

    def nan_early(c: dict[str, Array]) -> None:
        c["u"][1200] = np.nan
        c["u"][2500] = np.nan  # the longest finite stretch is 1.5 s

    cols = {k: v[:4000] for k, v in base.items()}
    refused(variant(tmp_path, cols, nan_early), "too short")


# ---------------------------------------------------------------------------------------
# Saturated and clipped signals
# ---------------------------------------------------------------------------------------
def test_saturated_motor_force_warns(tmp_path: Path, base: dict[str, Array]) -> None:
    rail = 0.7 * float(np.max(np.abs(base["u"])))

    def sat(c: dict[str, Array]) -> None:
        c["u"] = np.clip(c["u"], -rail, rail)

    log = read_log(variant(tmp_path, base, sat))
    assert any(w.startswith("u sits at") and "saturated" in w for w in log.warnings)


def test_clipped_encoder_samples_are_left_out(tmp_path: Path, base: dict[str, Array]) -> None:
    top = float(np.quantile(base["x_m_enc"], 0.97))

    def clip(c: dict[str, Array]) -> None:
        c["x_m_enc"] = np.minimum(c["x_m_enc"], top)

    log = read_log(variant(tmp_path, base, clip))
    n_top = int(np.sum(base["x_m_enc"] >= top))
    assert any(w.startswith("x_m is clipped at") for w in log.warnings)
    assert int(np.sum(np.isnan(log.outputs["x_m"]))) == n_top
    # a quantised signal's own extremes are not a rail
    mask, rails = clipped(base["x_m_enc"])
    assert not rails and not mask.any()


# ---------------------------------------------------------------------------------------
# Magnitudes that suggest wrong units
# ---------------------------------------------------------------------------------------
def test_header_units_must_be_si(tmp_path: Path, base: dict[str, Array]) -> None:
    refused(variant(tmp_path, base, units={"x_m_enc": "mm"}), "'x_m_enc [mm]' (x_m)",
            "divide by 1000")
    refused(variant(tmp_path, base, units={"a_l": "g"}), "multiply by 9.81")
    refused(variant(tmp_path, base, units={"u": "furlong"}), "unit 'furlong' is not N")
    assert read_log(variant(tmp_path, base, units={"x_m_enc": "rad", "u": "N m"})).n == 6000


def test_encoder_in_counts(tmp_path: Path, base: dict[str, Array]) -> None:
    def counts(c: dict[str, Array]) -> None:
        c["x_m_enc"] = np.round(c["x_m_enc"] / 1e-7)

    refused(variant(tmp_path, base, counts, units={"x_m_enc": ""}), "encoder counts")


def test_encoder_in_mm(tmp_path: Path, base: dict[str, Array]) -> None:
    def mm(c: dict[str, Array]) -> None:
        c["x_m_enc"] = 1000 * c["x_m_enc"]

    message = refused(variant(tmp_path, base, mm, units={"x_m_enc": ""}), "a_l reads 0.001",
                      "check the units", fit=True)
    assert "x_m in mm gives 0.001" in message
    # and the other cause seen (a knee joint under SEFF at 2k with a coarse load encoder:
    # 2.42 at one seed, 1.64 at another, 1.006 with a fine encoder)
    assert "a stiff closed loop that feeds back noisy sensors biases this ratio" in message


def test_accelerometer_in_g(tmp_path: Path, base: dict[str, Array]) -> None:
    def g(c: dict[str, Array]) -> None:
        c["a_l"] = c["a_l"] / 9.81

    refused(variant(tmp_path, base, g, units={"a_l": ""}), "a_l reads 0.1", "check the units",
            fit=True)


def test_outputs_the_model_cannot_explain(tmp_path: Path, base: dict[str, Array]) -> None:
    """An accelerometer channel 40 ms out of step with the others: no parameters explain
    it; refused after the first fit (a scale or sign error is caught before it)."""
    def late(c: dict[str, Array]) -> None:
        c["a_l"] = np.roll(c["a_l"], 40)

    refused(variant(tmp_path, base, late), "the two-mass model does not explain a_l",
            "x its noise", "check the units", fit=True)
    def flipped(c: dict[str, Array]) -> None:
        c["a_l"] = -c["a_l"]

    refused(variant(tmp_path, base, flipped), "a_l reads -1", fit=True)


def test_positions_of_many_metres_warn(tmp_path: Path, base: dict[str, Array]) -> None:
    def far(c: dict[str, Array]) -> None:
        c["x_m_enc"] = c["x_m_enc"] + np.linspace(0.0, 20.0, len(c["t"]))

    log = read_log(variant(tmp_path, base, far))
    assert any("x_m spans" in w and "mm or counts" in w for w in log.warnings)


# ---------------------------------------------------------------------------------------
# Identifiability
# ---------------------------------------------------------------------------------------
def test_load_not_moving(tmp_path: Path, base: dict[str, Array]) -> None:
    def clamp(c: dict[str, Array]) -> None:
        c["a_l"] = np.random.default_rng(1).normal(0.0, math.sqrt(0.006), len(c["t"]))

    refused(variant(tmp_path, base, clamp), "the load does not move", "a_l follows the "
            "inputs", fit=True)


def test_excitation_too_narrow(tmp_path: Path) -> None:
    n = 6000
    t = np.arange(n) * 1e-3
    cols = open_loop(SIM, 2.0 * np.sin(2 * np.pi * 5.0 * t))
    path = write_log(tmp_path / "sine.csv", {k: cols[k] for k in ("t", "u", "x_m", "a_l")})
    refused(path, "excitation too narrow", "5", fit=True)


def test_a_band_far_below_the_spring_or_a_loose_parameter_is_refused() -> None:
    """The checks after the fit (a whole fit that ends in them takes long, as the optimiser
    crawls where the data do not fix the parameters): a band that ends far below the
    spring, and a standard error above half the estimate."""
    theta = np.array([SIM.M_m, SIM.B_m, SIM.M_l, SIM.B_l, SIM.k])
    with pytest.raises(IdentificationError, match="ends far below the spring") as info:
        check_spring(theta, (0.5, 2.0))  # the load mode of SIM is near 14.8 Hz
    assert "near 14.8 Hz" in str(info.value) and "0.5-50 Hz" in str(info.value)
    check_spring(theta, (0.5, 50.0))
    check_spring(theta, (2.0, 5.0))  # the spring shows by 11 % at 5 Hz
    rel = np.array([0.01, 0.8, 0.02, 0.1, 0.01])
    with pytest.raises(IdentificationError, match=r"B_m is not identifiable from this log: its "
                       r"standard error is 80 % of the estimate 2\.008 N s/m"):
        refuse_unidentifiable(theta, rel, (1.0, 3.0), MAX_REL_STDERR)
    refuse_unidentifiable(theta, rel / 2, (1.0, 3.0), MAX_REL_STDERR)


def test_unmodelled_dynamics_warn(tmp_path: Path) -> None:
    """A further, lightly damped mode in the accelerometer's signal (a structural
    resonance the two-mass model lacks): the residuals are correlated, and it says so."""
    import scipy.signal

    n = 4000
    u = multisine(3.0, 1.0, 50.0, n * 1e-3, seed=6)(np.arange(n) * 1e-3)
    cols = open_loop(SIM, u, seed=4)
    b, a = scipy.signal.iirpeak(80.0, 8.0, fs=1000.0)
    cols["a_l"] = cols["a_l"] + 0.3 * scipy.signal.lfilter(b, a, u)
    path = write_log(tmp_path / "mode.csv", {k: cols[k] for k in ("t", "u", "x_m", "a_l")})
    r = identify_file(path)
    assert any(w.startswith("the residuals of a_l are correlated") for w in r.warnings), \
        r.warnings


# ---------------------------------------------------------------------------------------
# A rotary joint's log: theta_m [rad], alpha_l [rad/s^2], u [N m]
# ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def joint_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from sea_codegen.kinds import ROTARY
    from sea_codegen.params import SeaParams

    joint = SeaParams.from_values(SIM.as_dict(), ROTARY)  # the same numbers, as a joint
    return write_run(tmp_path_factory.mktemp("joint") / "joint.csv", joint, duration=6.0)


def test_rotary_log_is_read_in_the_joints_names(joint_log: Path) -> None:
    from sea_codegen.kinds import LINEAR, ROTARY

    header = joint_log.read_text(encoding="utf-8").splitlines()[0]
    assert header.startswith("t [s],tau_ext [N m],theta_m [rad],")
    log = read_log(joint_log)
    assert log.kind is ROTARY  # found from the header
    assert log.columns == {"t": "t", "u": "u", "x_m": "theta_m_enc", "a_l": "alpha_l",
                           "f_ext": "tau_ext"}
    assert any("theta_m: read theta_m_enc (the encoder)" in n for n in log.notes)
    # the linear kind asked for explicitly does not find the joint's columns
    with pytest.raises(IdentificationError, match=r"missing column\(s\) x_m, a_l or x_l or "
                       r"tau_s or xdot_l or a_t; .* A log needs t \[s\], u \[N\], x_m \[m\] and "
                       r"a load-side sensor: a_l \[m/s\^2\] or x_l \[m\] or tau_s \[N\] or "
                       r"xdot_l \[m/s\] or a_t \[m/s\^2\]"):
        read_log(joint_log, kind=LINEAR)
    assert parse_columns("theta_m=enc0,alpha_l=acc1") == {"x_m": "enc0", "a_l": "acc1"}


@pytest.mark.parametrize(("old", "new", "words"), [
    ("theta_m_enc [rad]", "theta_m_enc [m]", "column 'theta_m_enc [m]' (theta_m): unit 'm' "
     "is not rad"),
    ("theta_m_enc [rad]", "theta_m_enc [deg]", "is in degrees (multiply by pi/180 for rad)"),
    ("u [N m]", "u [N]", "column 'u [N]' (u): unit 'N' is not N m"),
    ("alpha_l [rad/s^2]", "alpha_l [m/s^2]", "unit 'm/s^2' is not rad/s^2"),
])
def test_rotary_log_wants_rotary_units(joint_log: Path, tmp_path: Path, old: str, new: str,
                                       words: str) -> None:
    text = joint_log.read_text(encoding="utf-8")
    path = tmp_path / "bad.csv"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    refused(path, words)


def test_rotary_log_identifies_a_rotary_joint(joint_log: Path, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "joint.toml"
    assert main(["identify", "--log", str(joint_log), "--out", str(out)]) == 0
    text, _ = capsys.readouterr()
    assert "  J_m     [kg m^2]" in text and "  theta_m [rad]" in text
    assert "fitted along: constant motor torque [N m]" in text
    written = out.read_text(encoding="utf-8")
    assert 'kind = "rotary"' in written and "# N m/rad, ±" in written
    from sea_codegen.params import SeaParams

    p = SeaParams.from_toml(out)
    assert p.kind.name == "rotary"
    for name, value in SIM.as_dict().items():
        assert getattr(p, name) == pytest.approx(value, rel=0.02)


def _rotary_variant(joint_log: Path, tmp_path: Path, name: str, radius: float = 0.3,
                    theta_g: float = -1.2, g: float = 9.81) -> Path:
    """The joint's log with alpha_l replaced by a real accelerometer's a_t at ``radius``
    (gravity at the true load angle, theta_g) and the true omega_l with a gyroscope's noise
    as omega_gyro."""
    cols = read_columns(joint_log)
    alpha, theta = cols.pop("alpha_l"), cols["theta_l"]
    cols["a_t"] = radius * alpha + g * np.cos(theta - theta_g)
    rng = np.random.default_rng(5)  # a gyroscope's 2 mrad/s of white noise
    cols["omega_gyro"] = cols.pop("omega_l") + rng.normal(0.0, 2e-3, len(theta))
    units = {"t": "s", "tau_ext": "N m", "theta_m": "rad", "theta_l": "rad", "u": "N m",
             "theta_m_enc": "rad", "tau_ext_hat": "N m", "a_t": "m/s^2", "omega_gyro": "rad/s"}
    return write_log(tmp_path / name, cols, {n: units.get(n, "") for n in cols})


def test_a_rotary_log_with_a_tangential_accelerometer_and_a_gyro(
        joint_log: Path, tmp_path: Path) -> None:
    """Issue 28: a_t with the accelerometer's radius is read as alpha_l, its gravity term
    removed at the motor angle (no load encoder logged), and identifies the joint as
    alpha_l does; a gyroscope's column (omega_l, here mapped) is fitted as well; a_t
    without the radius is refused, and the simulator's true omega_l is not a gyroscope."""
    from sea_codegen.sensors import AccelMount

    path = _rotary_variant(joint_log, tmp_path, "at.csv")
    refused(path, "a_t (a rotary joint's accelerometer at a radius) needs its radius")
    mount = AccelMount(0.3, 9.81, -1.2)
    log = read_log(path, accel=mount)
    assert log.kind.name == "rotary" and "a_l" in log.outputs and "xdot_l" not in log.outputs
    assert any("motor angle (no theta_l logged)" in n for n in log.notes)
    alpha = read_columns(joint_log)["alpha_l"]
    # the motor angle is off by the deflection: g d / r, within 0.1 rad/s^2 here
    assert np.max(np.abs(log.outputs["a_l"] - alpha)) < 0.1
    assert np.max(np.abs(log.outputs["a_l"] - alpha)) > 1e-6
    both = read_log(path, {"xdot_l": "omega_gyro"}, accel=mount)
    assert set(both.outputs) == {"x_m", "a_l", "xdot_l"}
    assert any("simulator's true load velocity" in n for n in read_log(joint_log).notes)


def test_a_rotary_log_with_a_t_and_a_gyro_identifies_the_joint(
        joint_log: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """identify --accel-radius (and the gyroscope's column mapped): the joint within 2 %."""
    from sea_codegen.params import SeaParams

    path = _rotary_variant(joint_log, tmp_path, "at.csv")
    out = tmp_path / "joint.toml"
    assert main(["identify", "--log", str(path), "--accel-radius", "0.3", "--gravity-angle",
                 "-1.2", "--accel-gravity", "9.81", "--columns", "xdot_l=omega_gyro",
                 "--out", str(out)]) == 0
    text, _ = capsys.readouterr()
    assert "omega_l" in text and "a_t: read as alpha_l" in text
    p = SeaParams.from_toml(out)
    for name, value in SIM.as_dict().items():
        assert getattr(p, name) == pytest.approx(value, rel=0.02)
    assert main(["identify", "--log", str(path), "--accel-radius", "0"]) == 2
    assert "accel_radius must be > 0" in capsys.readouterr().err
