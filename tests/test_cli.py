"""Tests of the ``sea-codegen`` command line (:mod:`sea_codegen.cli`).

Three groups:

* parsing and error reporting, which never reaches the gains or report modules;
* the plumbing of ``gains`` / ``derive`` with a stand-in module put in ``sys.modules``
  (always, whether or not the real one exists), to check what the CLI passes and prints;
* ``gains`` end to end with the real :mod:`sea_codegen.numeric.gains` (no stand-in).
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import types
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

from sea_codegen.cli import main
from sea_codegen.cli.types import Amount, parse_damping, parse_real, parse_stiffness
from sea_codegen.errors import GainError, SeaCodegenError
from sea_codegen.numeric import baked
from sea_codegen.params import SeaParams

SIM = SeaParams.preset("simulation")  # k = 3858 N/m, B_l = 4.933 N s/m
SPRING_STATE = ("xdot_m", "x_m", "xdot_l", "x_l", "f_ext")
VOIGT_STATE = (*SPRING_STATE, "fdot_ext")
GAIN_UNIT = {
    "xdot_m": "N s/m",
    "x_m": "N/m",
    "xdot_l": "N s/m",
    "x_l": "N/m",
    "f_ext": "1",
    "fdot_ext": "s",
}
BASE = ["gains", "--params", "simulation", "--P", "4000", "--D", "60"]


def _single_error_line(err: str) -> str:
    """Assert ``err`` is exactly one ``sea-codegen: error:`` line and return it."""
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("sea-codegen: error: "), err
    return lines[0]


# ---------------------------------------------------------------------------------------
# Value parsing
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("7716", 7716.0),
        ("7716.5", 7716.5),
        ("1e4", 1e4),
        ("2k", 2 * 3858.0),
        ("0.5k", 0.5 * 3858.0),
        ("k", 3858.0),
        ("2 k", 2 * 3858.0),
        ("2*k", 2 * 3858.0),
        (" 1.5k ", 1.5 * 3858.0),
    ],
)
def test_parse_stiffness(text: str, expected: float) -> None:
    assert parse_stiffness(text).resolve(SIM) == pytest.approx(expected, rel=1e-15)


def test_parse_stiffness_relative_uses_the_given_params() -> None:
    amount = parse_stiffness("2k")
    assert amount == Amount(2.0, "k")
    assert amount.resolve(SeaParams.preset("experiment")) == 2 * 5299.0
    assert parse_stiffness("7716") == Amount(7716.0, None)


@pytest.mark.parametrize(
    ("text", "expected"),
    [("9.866", 9.866), ("0", 0.0), ("2Bl", 2 * 4.933), ("0.5Bl", 0.5 * 4.933), ("Bl", 4.933)],
)
def test_parse_damping(text: str, expected: float) -> None:
    assert parse_damping(text).resolve(SIM) == pytest.approx(expected, rel=1e-15)


def test_parse_damping_b_l_spelling() -> None:
    assert parse_damping("2B_l") == Amount(2.0, "B_l")


@pytest.mark.parametrize(
    "text", ["abc", "", "0", "-5", "0k", "-2k", "nan", "inf", "-inf", "nank", "infk", "2x", "kk"]
)
def test_parse_stiffness_rejects(text: str) -> None:
    with pytest.raises(argparse.ArgumentTypeError, match=re.escape("2k, 0.5k, k")):
        parse_stiffness(text)


@pytest.mark.parametrize("text", ["abc", "-1", "-0.5Bl", "nan", "inf", "2k", "Bll"])
def test_parse_damping_rejects(text: str) -> None:
    with pytest.raises(argparse.ArgumentTypeError, match=re.escape("2Bl, 0.5Bl, Bl")):
        parse_damping(text)


@pytest.mark.parametrize(("text", "expected"), [("4000", 4000.0), ("-12.5", -12.5), ("0", 0.0)])
def test_parse_real(text: str, expected: float) -> None:
    assert parse_real(text) == expected


@pytest.mark.parametrize("text", ["abc", "nan", "inf", "-inf", "1k"])
def test_parse_real_rejects(text: str) -> None:
    with pytest.raises(argparse.ArgumentTypeError):
        parse_real(text)


# ---------------------------------------------------------------------------------------
# Errors: exit code 2, one line on stderr, nothing on stdout
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("extra", "mentions"),
    [
        (["--k-des", "abc"], "--k-des"),
        (["--k-des", "0"], "--k-des"),
        (["--k-des=-7716"], "--k-des"),
        (["--k-des=-2k"], "--k-des"),
        (["--k-des", "nan"], "--k-des"),
        (["--k-des", "inf"], "--k-des"),
        (["--k-des", "1e308k"], "--k-des"),
        (["--k-des", "2k", "--b-des=-1"], "--b-des"),
        (["--k-des", "2k", "--b-des", "nan"], "--b-des"),
        (["--k-des", "2k", "--b-des", "2k"], "--b-des"),
        (["--k-des", "2k", "--P", "nan"], "--P"),
        (["--k-des", "2k", "--D", "inf"], "--D"),
        (["--k-des", "2k", "--D", "sixty"], "--D"),
        (["--k-des", "-2k"], "--k-des"),
        ([], "--k-des"),
        (["--k-des", "2k", "--frobnicate"], "--frobnicate"),
    ],
)
def test_gains_bad_arguments(
    capsys: pytest.CaptureFixture[str], extra: list[str], mentions: str
) -> None:
    assert main([*BASE, *extra]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert mentions in _single_error_line(err)


def test_gains_refuses_a_tuning_whose_sampled_loop_is_unstable(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Issue 30: the command refuses what the generated step's _gains refuses (the sampled
    loop at the design's Ts), in one line naming the radius; 13 kN/m is printed."""
    argv = ["gains", "--params", "simulation", "--P", "4000", "--D", "60", "--k-des"]
    assert main([*argv, "20000"]) == 2
    line = _single_error_line(capsys.readouterr().err)
    assert "sampled loop" in line and "spectral radius 1.0038006" in line
    assert main([*argv, "13000"]) == 0


def test_negative_value_without_equals_sign_explains_the_fix(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main([*BASE, "--k-des", "-2k"]) == 2
    assert "--P=-100" in _single_error_line(capsys.readouterr().err)


@pytest.mark.parametrize(
    ("spec", "mentions"),
    [("simulaton", "neither a preset"), ("missing.toml", "does not exist")],
)
def test_gains_bad_params(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    spec: str,
    mentions: str,
) -> None:
    monkeypatch.chdir(tmp_path)
    argv = ["gains", "--params", spec, "--k-des", "2k", "--P", "4000", "--D", "60"]
    assert main(argv) == 2
    assert mentions in _single_error_line(capsys.readouterr().err)


def test_gains_bad_toml_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "rig.toml"
    path.write_text("[sea]\nMm = 1.0\nB_m = 0\nM_l = 1\nB_l = 0\nk = 1\n", encoding="utf-8")
    argv = ["gains", "--params", str(path), "--k-des", "2k", "--P", "4000", "--D", "60"]
    assert main(argv) == 2
    line = _single_error_line(capsys.readouterr().err)
    assert "Mm" in line and str(path) in line


def test_no_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    line = _single_error_line(capsys.readouterr().err)
    from sea_codegen.cli import COMMANDS

    names = [c.__name__.rsplit(".", 1)[1].replace("_", "-") for c in COMMANDS]
    assert len(names) == 12
    for name in names:  # the message names every command
        assert name in line, name


def test_unknown_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["frobnicate"]) == 2
    assert "frobnicate" in _single_error_line(capsys.readouterr().err)


def test_error_from_the_library_is_one_line(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def unstable(*args: Any, **kwargs: Any) -> Any:
        raise GainError("P = -4000 N/m gives an unstable loop:\n  choose P > -k")

    _install_gains(monkeypatch, unstable)
    assert main(["gains", "--params", "simulation", "--k-des", "2k", "--P=-4000", "--D", "60"]) == 2
    line = _single_error_line(capsys.readouterr().err)
    assert line == "sea-codegen: error: P = -4000 N/m gives an unstable loop: choose P > -k"


def test_process_exit_code_and_no_traceback() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "sea_codegen.cli", *BASE, "--k-des", "abc"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert "--k-des" in _single_error_line(proc.stderr)


def test_console_script_is_declared() -> None:
    scripts = {ep.name: ep.value for ep in entry_points(group="console_scripts")}
    assert scripts.get("sea-codegen") == "sea_codegen.cli:run"


def test_console_script_exits_with_mains_code(monkeypatch: pytest.MonkeyPatch,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    import gc

    from sea_codegen.cli import run

    for argv, code in ((["sea-codegen", "--version"], 0), (["sea-codegen", "nope"], 2)):
        monkeypatch.setattr(sys, "argv", argv)
        try:
            with pytest.raises(SystemExit) as exc:
                run()
        finally:
            gc.unfreeze()  # run() freezes the heap for the shutdown that follows it
        assert exc.value.code == code
    assert "sea-codegen" in capsys.readouterr().out


# ---------------------------------------------------------------------------------------
# --help
# ---------------------------------------------------------------------------------------
def test_main_help(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for text in ("derive", "gains", "N/m", "N s/m", "kg", "example"):
        assert text in out


def test_gains_help(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["gains", "--help"]) == 0
    out = capsys.readouterr().out
    for text in ("N/m", "N s/m", "2k", "0.5Bl", "u = -K @ x_e", "fdot_ext", "--json", "example"):
        assert text in out
    assert "sea-codegen gains --params simulation --k-des 2k --P 4000 --D 60" in out


@pytest.mark.parametrize("command", ["tune", "simulate", "impedance", "robustness"])
def test_help_speaks_both_kinds_units(command: str) -> None:
    """The options are parsed before the actuator's kind is known: an option's help with a
    unit gives the rotary joint's beside the linear one (issue 28), and no linear unit
    alone (the external force's [N] is followed by the torque's [N m])."""
    import argparse

    from sea_codegen.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    helps = " ".join(" ".join(str(a.help).split()) for a in sub.choices[command]._actions)
    assert "N/m (N m/rad for a rotary joint)" in helps
    if command != "robustness":
        assert "N s/m (N m s/rad for a rotary joint)" in helps
    if command in ("tune", "simulate"):
        assert "[N (N m for a rotary joint)]" in helps
        assert "[m (rad for a rotary joint)]" in helps
    rest = helps.replace("f_ext(t) [N] (a rotary joint's torque tau_ext(t) [N m])", "")
    rest = rest.replace("f_ext [N] (tau_ext [N m])", "").replace(
        "x_lr [m] (a rotary joint's theta_lr [rad])", "")
    for alone in ("[N]", "[m]", "[N/m]", "[N s/m]", "in N)", "in N/m and"):
        assert alone not in rest, alone


def test_derive_help(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["derive", "--help"]) == 0
    out = capsys.readouterr().out
    for text in ("--out", "derivations", "N/m", "example"):
        assert text in out


# ---------------------------------------------------------------------------------------
# Plumbing, with stand-in modules
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _StandInGains:
    law: str
    state: tuple[str, ...]
    K: npt.NDArray[np.float64]
    k_des: float
    b_des: float | None
    params: SeaParams
    reference: tuple[str, ...] = ("x_lr", "xdot_lr", "xddot_lr")
    K_r: npt.NDArray[np.float64] = field(default_factory=lambda: np.array([7.0, 8.0, 9.0]))

    def as_json_dict(self) -> dict[str, Any]:
        return {
            "law": self.law,
            "state": list(self.state),
            "K": [float(v) for v in self.K],
            "k_des": self.k_des,
            "b_des": self.b_des,
            "params": self.params.as_dict(),
            "convention": "u = -K @ x_e",
        }


@dataclass
class _Calls:
    args: list[tuple[SeaParams, float, float, float, float | None]] = field(default_factory=list)


def _install_gains(monkeypatch: pytest.MonkeyPatch, func: Callable[..., Any]) -> None:
    module = types.ModuleType("sea_codegen.numeric.gains")
    module.seff_gains = func  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "sea_codegen.numeric.gains", module)


@pytest.fixture
def stand_in_gains(monkeypatch: pytest.MonkeyPatch) -> _Calls:
    calls = _Calls()

    def seff_gains(
        params: SeaParams, k_des: float, P: float, D: float, b_des: float | None = None,
        Ts: float | None = None,
    ) -> _StandInGains:
        calls.args.append((params, k_des, P, D, b_des))
        state = SPRING_STATE if b_des is None else VOIGT_STATE
        K = np.arange(1.0, len(state) + 1.0)
        law = "seff-spring" if b_des is None else "seff-voigt"
        return _StandInGains(law, state, K, k_des, b_des, params)

    _install_gains(monkeypatch, seff_gains)
    return calls


@pytest.mark.parametrize(
    ("k_text", "k_des"), [("2k", 7716.0), ("0.5k", 1929.0), ("k", 3858.0), ("7716", 7716.0)]
)
def test_gains_passes_resolved_values(
    capsys: pytest.CaptureFixture[str], stand_in_gains: _Calls, k_text: str, k_des: float
) -> None:
    assert main([*BASE, "--k-des", k_text, "--json"]) == 0
    assert stand_in_gains.args == [(SIM, k_des, 4000.0, 60.0, None)]
    out, err = capsys.readouterr()
    assert err == ""
    assert len(out.splitlines()) == 1
    assert json.loads(out)["k_des"] == k_des


@pytest.mark.parametrize(
    ("b_text", "b_des"), [("2Bl", 2 * 4.933), ("0.5Bl", 0.5 * 4.933), ("Bl", 4.933), ("0", 0.0)]
)
def test_gains_passes_b_des(stand_in_gains: _Calls, b_text: str, b_des: float) -> None:
    assert main([*BASE, "--k-des", "2k", "--b-des", b_text, "--json"]) == 0
    (call,) = stand_in_gains.args
    assert call[4] == pytest.approx(b_des, rel=1e-15)


def test_gains_relative_values_use_the_toml_file(stand_in_gains: _Calls, tmp_path: Path) -> None:
    path = tmp_path / "rig.toml"
    path.write_text("[sea]\nM_m = 2\nB_m = 1\nM_l = 0.5\nB_l = 3\nk = 1000\n", encoding="utf-8")
    argv = ["gains", "--params", str(path), "--k-des", "2k", "--b-des", "Bl"]
    assert main([*argv, "--P", "1", "--D=-0.5", "--json"]) == 0
    assert stand_in_gains.args == [(SeaParams(2, 1, 0.5, 3, 1000), 2000.0, 1.0, -0.5, 3.0)]


@pytest.mark.parametrize("b_text", [None, "2Bl"])
def test_gains_table(
    capsys: pytest.CaptureFixture[str], stand_in_gains: _Calls, b_text: str | None
) -> None:
    extra = [] if b_text is None else ["--b-des", b_text]
    assert main([*BASE, "--k-des", "2k", *extra]) == 0
    out = capsys.readouterr().out
    assert "u = -K @ x_e" in out
    law = "seff-spring" if b_text is None else "seff-voigt"
    assert f"law:        {law}" in out
    state = SPRING_STATE if b_text is None else VOIGT_STATE
    for i, name in enumerate(state):
        (row,) = [ln for ln in out.splitlines() if ln.split()[:1] == [name]]
        assert row.split()[2] == f"{i + 1:g}"
        assert row.rstrip().endswith(GAIN_UNIT[name])
    assert "k_des = 7716 N/m" in out
    assert ("b_des = none" in out) == (b_text is None)
    for line in ("M_m  = 1.793 kg", "B_l  = 4.933 N s/m", "k    = 3858 N/m"):
        assert line in out


def test_derive_with_stand_in_report(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    seen: list[Path] = []

    def write_derivations(out_dir: Path, progress: Callable[[str], None]) -> list[Path]:
        seen.append(out_dir)
        progress("deriving (15)")
        out_dir.mkdir(parents=True, exist_ok=True)
        path = out_dir / "seff.md"
        path.write_text("# SEFF\n", encoding="utf-8")
        return [path]

    module = types.ModuleType("sea_codegen.errata.writer")
    module.write_derivations = write_derivations  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "sea_codegen.errata.writer", module)

    out_dir = tmp_path / "deriv"
    assert main(["derive", "--out", str(out_dir)]) == 0
    assert seen == [out_dir]
    out, err = capsys.readouterr()
    assert "deriving (15)" in err
    assert str(out_dir / "seff.md") in out.splitlines()
    assert out.splitlines()[-1].startswith(f"wrote 1 file(s) to {out_dir} in ")
    assert out.splitlines()[-1].endswith(" s")


def test_derive_formulas_writes_the_gain_module(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from sea_codegen.derive import formulas

    def write_derivations(out_dir: Path, progress: Callable[[str], None],
                          meanwhile: Callable[[], list[Path]]) -> list[Path]:
        return meanwhile()  # the modules while the second process derives

    module = types.ModuleType("sea_codegen.errata.writer")
    module.write_derivations = write_derivations  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "sea_codegen.errata.writer", module)
    package = tmp_path / "pkg"
    (package / "gen").mkdir(parents=True)
    assert main(["derive", "--out", str(tmp_path / "d"), "--formulas", str(package)]) == 0
    out, err = capsys.readouterr()
    for mod in formulas.MODULES:
        path = package / mod.path
        assert path.read_text(encoding="utf-8") == (
            formulas.PACKAGE / mod.path).read_text(encoding="utf-8")
        assert str(path) in out.splitlines()
    assert "formula modules" in err
    assert out.splitlines()[-1].startswith("wrote 0 file(s) to ")
    assert f" and {len(formulas.MODULES)} elsewhere in " in out.splitlines()[-1]
    # a --formulas folder that is not a package folder is refused before any work
    assert main(["derive", "--out", str(tmp_path / "d"), "--formulas",
                 str(tmp_path / "missing")]) == 2
    assert "--formulas" in capsys.readouterr().err


def test_derive_default_out_dir(monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[Path] = []

    def write_derivations(out_dir: Path, progress: Callable[[str], None]) -> list[Path]:
        seen.append(out_dir)
        return []

    module = types.ModuleType("sea_codegen.errata.writer")
    module.write_derivations = write_derivations  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "sea_codegen.errata.writer", module)
    assert main(["derive"]) == 0
    assert seen == [Path("derivations")]


@pytest.mark.parametrize(
    "exc", [SeaCodegenError("derivation (15) does not match"), PermissionError("denied")]
)
def test_derive_errors_are_one_line(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, exc: Exception
) -> None:
    def write_derivations(out_dir: Path, progress: Callable[[str], None]) -> list[Path]:
        raise exc

    module = types.ModuleType("sea_codegen.errata.writer")
    module.write_derivations = write_derivations  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "sea_codegen.errata.writer", module)
    assert main(["derive", "--out", "somewhere"]) == 2
    _single_error_line(capsys.readouterr().err)


# ---------------------------------------------------------------------------------------
# End to end with the real sea_codegen.numeric.gains (no stand-in)
# ---------------------------------------------------------------------------------------
def _gains_json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict[str, Any]:
    assert main([*argv, "--json"]) == 0
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    lines = out.splitlines()
    assert len(lines) == 1, out
    data = json.loads(lines[0])
    assert isinstance(data, dict)
    return data


def _rendered_impedance(
    params: SeaParams, K: list[float], omega: npt.NDArray[np.float64]
) -> npt.NDArray[np.complex128]:
    """Impedance -F_ext / (s X_l) at the load port of model (2) under u = -K @ x_e.

    ``x_e = [xdot_m, x_m, xdot_l, x_l, f_ext(, fdot_ext)]``; ``f_ext`` is the input, so
    ``fdot_ext = s f_ext``. Written here from (1), independently of the package.
    """
    Mm, Bm, Ml, Bl, k = (params.M_m, params.B_m, params.M_l, params.B_l, params.k)
    A = np.array(
        [
            [-Bm / Mm, -k / Mm, 0.0, k / Mm],
            [1.0, 0.0, 0.0, 0.0],
            [0.0, k / Ml, -Bl / Ml, -k / Ml],
            [0.0, 0.0, 1.0, 0.0],
        ]
    )
    B = np.array([1.0 / Mm, 0.0, 0.0, 0.0])
    B_f = np.array([0.0, 0.0, -1.0 / Ml, 0.0])
    Kx = np.asarray(K[:4])
    K_f = K[4]
    K_df = K[5] if len(K) > 5 else 0.0
    result = np.empty(omega.shape, dtype=np.complex128)
    for i, w in enumerate(omega):
        s = 1j * w
        x = np.linalg.solve(s * np.eye(4) - A + np.outer(B, Kx), B_f - B * (K_f + K_df * s))
        result[i] = -1.0 / x[2]
    return result


OMEGA = np.logspace(-1, 3, 13)  # rad/s


def test_real_gains_json_shape(capsys: pytest.CaptureFixture[str]) -> None:
    data = _gains_json(capsys, [*BASE, "--k-des", "2k"])
    assert set(data) == {"law", "state", "K", "reference", "K_r", "k_des", "b_des", "params",
                         "convention", "reference_convention"}
    assert data["law"] == "seff-spring"
    # the reference gains are the ones the simulation and the C use
    from sea_codegen.design import Controller, Design

    d = Design(SIM, Controller("seff-spring", 7716.0, P=4000.0, D=60.0))
    assert data["K"] + data["K_r"] == list(baked.all_gains(d))
    assert data["state"] == list(SPRING_STATE)
    assert len(data["K"]) == len(SPRING_STATE)
    assert all(isinstance(v, float) for v in data["K"])
    assert data["k_des"] == 7716.0
    assert data["b_des"] is None
    assert data["params"] == SIM.as_dict()
    assert data["convention"] == "u = -K @ x_e"


def test_real_gains_json_voigt_shape(capsys: pytest.CaptureFixture[str]) -> None:
    data = _gains_json(capsys, [*BASE, "--k-des", "2k", "--b-des", "2Bl"])
    assert data["law"] == "seff-voigt"
    assert data["state"] == list(VOIGT_STATE)
    assert len(data["K"]) == len(VOIGT_STATE)
    assert data["b_des"] == pytest.approx(2 * 4.933, rel=1e-15)


@pytest.mark.parametrize("k_text", ["0.5k", "k", "2k"])
def test_real_gains_render_the_spring(capsys: pytest.CaptureFixture[str], k_text: str) -> None:
    """Sec. 3.3: I_res(s) = k_des/s + M_l s + B_l at the load port."""
    data = _gains_json(capsys, [*BASE, "--k-des", k_text])
    s = 1j * OMEGA
    expected = data["k_des"] / s + SIM.M_l * s + SIM.B_l
    actual = _rendered_impedance(SIM, data["K"], OMEGA)
    np.testing.assert_allclose(actual, expected, rtol=1e-8)


@pytest.mark.parametrize(("k_text", "b_text"), [("0.5k", "0.5Bl"), ("2k", "2Bl"),
                                                ("2k", "0.4Bl")])
def test_real_gains_render_the_voigt_model(
    capsys: pytest.CaptureFixture[str], k_text: str, b_text: str
) -> None:
    """(17): the load damping B_l is replaced by b_des, I_res(s) = k_des/s + b_des + M_l s.

    (Every extra term of (17) has the factor (B_l - b_des), so b_des = B_l gives the spring.
    At 2k the command refuses b_des below 1.83 N s/m, b_des = 0 among them: the sampled
    loop is unstable, issue 30.)
    """
    data = _gains_json(capsys, [*BASE, "--k-des", k_text, "--b-des", b_text])
    s = 1j * OMEGA
    expected = data["k_des"] / s + data["b_des"] + SIM.M_l * s
    actual = _rendered_impedance(SIM, data["K"], OMEGA)
    np.testing.assert_allclose(actual, expected, rtol=1e-8)


def test_real_voigt_with_b_des_equal_to_b_l_is_the_spring(
    capsys: pytest.CaptureFixture[str],
) -> None:
    spring = _gains_json(capsys, [*BASE, "--k-des", "2k"])
    voigt = _gains_json(capsys, [*BASE, "--k-des", "2k", "--b-des", "Bl"])
    np.testing.assert_allclose(voigt["K"], [*spring["K"], 0.0], rtol=1e-12, atol=1e-12)


def test_real_gains_table(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*BASE, "--k-des", "2k"]) == 0
    out = capsys.readouterr().out
    assert "seff-spring" in out and "u = -K @ x_e" in out
    for name in SPRING_STATE:
        (row,) = [ln for ln in out.splitlines() if ln.split()[:1] == [name]]
        assert row.rstrip().endswith(GAIN_UNIT[name])


def test_real_gains_unstable_tuning_is_a_one_line_error(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """D < -B_m puts lambda_1,2 of Sec. 3.3 in the right half plane."""
    argv = ["gains", "--params", "simulation", "--k-des", "2k", "--P", "4000", "--D=-100"]
    assert main(argv) == 2
    _single_error_line(capsys.readouterr().err)


# --- generate ----------------------------------------------------------------------------


def test_generate_writes_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Into a folder of the user's: the generated files replace stale generated ones, and
    the user's own files (other names) are left as they are."""
    (tmp_path / "main.c").write_text("int main(void) { return 0; }\n")
    (tmp_path / "bic.c").write_text("/* Generated by sea_codegen.codegen.emit "
                                    "(`sea-codegen generate` / `make generate`) old */\n")
    assert main(["generate", "--out", str(tmp_path)]) == 0
    names = sorted(p.name for p in tmp_path.iterdir())
    assert "seff_spring_f32_api.h" in names and "bic_api.c" in names
    assert "wrote" in capsys.readouterr().out
    assert (tmp_path / "main.c").read_text() == "int main(void) { return 0; }\n"
    assert "old */" not in (tmp_path / "bic.c").read_text()


@pytest.mark.parametrize("name", ["bic.c", "seff_spring_f32_api.h"])
def test_generate_never_replaces_a_users_file(
    name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A hand-written file of a name generate writes (a step's file; sea_design.h:
    test_emit) is refused in one line before anything is written (it was overwritten
    silently)."""
    mine = tmp_path / name
    mine.write_text("/* my own */\n")
    assert main(["generate", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()  # the progress, then one line
    assert [line for line in err if not line.startswith("[")] == err[-1:]
    assert f"{name} exists and was not written by sea-codegen generate" in err[-1]
    assert mine.read_text() == "/* my own */\n"
    assert [p.name for p in tmp_path.iterdir()] == [name]


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["generate", "--Ts", "1"], "too slow"),
        (["generate", "--Ts=-0.001"], "must be > 0"),
        (["generate", "--Ts", "nan"], "finite"),
        (["generate", "--params", "nosuch.toml"], "does not exist"),
    ],
)
def test_generate_bad_input(
    argv: list[str], match: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and match in err, err


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    """``--version`` prints the installed version, the one ``sea_codegen.__version__`` and
    the design files' provenance give (pyproject.toml and the package must agree)."""
    import sea_codegen

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"sea-codegen {sea_codegen.__version__}"


def test_help_loads_no_sympy_or_scipy() -> None:
    """``sea-codegen --help`` (importing the CLI) loads neither SymPy, SciPy nor CasADi: a
    command imports what it needs when it runs."""
    import subprocess

    code = ("import sys, sea_codegen.cli as c; c.main(['--help']); "
            "print(sorted(m for m in ('sympy', 'scipy', 'casadi', 'control') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True).stdout
    assert out.strip().splitlines()[-1] == "[]"


def test_gains_of_a_rotary_joint_in_its_units(capsys: pytest.CaptureFixture[str]) -> None:
    """The gains table and its JSON of a rotary joint: the joint's state names and units,
    its parameters in its names; the numbers those of the same numbers as linear."""
    from sea_codegen.cli import main
    from sea_codegen.numeric.gains import seff_gains

    joint = Path(__file__).resolve().parent.parent / "examples" / "my_joint.toml"
    argv = ["gains", "--params", str(joint), "--k-des", "k", "--P", "100", "--D", "10"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    for text in ("convention: u = -K @ x_e   (u = tau_m [N m])",
                 "  omega_m    [rad/s]", "N m s/rad", "  tau_ext    [N m]",
                 "  theta_lr   [rad]", "  alpha_lr   [rad/s2]",
                 "k_des = 2300 N m/rad", "  J_m  = 0.51904 kg m^2"):
        assert text in out, (text, out)
    assert "N/m" not in out.replace("N m/rad", "")
    assert main([*argv, "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["kind"] == "rotary" and list(r["params"]) == ["J_m", "b_m", "J_l", "b_l", "k"]
    p = SeaParams.from_toml(joint)
    same = seff_gains(SeaParams(**p.as_dict()), p.k, 100.0, 10.0)
    assert r["K"] == [float(v) for v in same.K]


def test_params_without_a_drive_says_the_drives_limit_is_dropped(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """--design JOINT (its [drive]: u_max = 72.48 N m) --params SEA_ONLY (an identified
    joint): the drive and its torque limit go with the [sea] they replace; a warning says
    so (it was silent: tune --out then wrote a design without u_max), none with --u-max
    or when the new actuator has a drive."""
    joint = Path(__file__).resolve().parent.parent / "examples" / "my_joint.toml"
    sea = tmp_path / "identified.toml"
    p = SeaParams.from_toml(joint)
    sea.write_text('[sea]\nkind = "rotary"\n' + "".join(
        f"{n} = {v!r}\n" for n, v in p.named().items()))
    base = ["simulate", "--design", str(joint), "--k-des", "k", "--P", "100", "--D", "10",
            "--duration", "0.05"]
    assert main([*base, "--params", str(sea)]) == 0
    captured = capsys.readouterr()
    assert ("warning: --params replaces the design's [sea] and its [drive]: the drive's limit "
            "u_max = 72.48 N m is dropped with it (no force limit now); give --u-max 72.48 "
            "to keep it") in captured.err
    assert "at the limit" not in captured.out
    for quiet in ([*base, "--params", str(sea), "--u-max", "72.48"],
                  [*base, "--params", str(joint)]):
        assert main(quiet) == 0
        captured = capsys.readouterr()
        assert "[drive]" not in captured.err and "at the limit u_max = 72.48 N m" in captured.out
