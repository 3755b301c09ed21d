"""Every ``sea-codegen`` command with wrong, missing and absurd arguments, as a new user types.

Each must exit with code 2 and print exactly one ``sea-codegen: error:`` line on stderr that
says what to change, never a traceback. All cases fail before any long computation starts.
Also: every subcommand's ``--help`` names its units and shows an example.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from sea_codegen.cli import build_parser, main

GOOD_TOML = "[sea]\nM_m = 1.793\nB_m = 2.008\nM_l = 0.445\nB_l = 4.933\nk = 3858.0\n"
GAINS = ["gains", "--params", "simulation", "--k-des", "k", "--P", "4000", "--D", "60"]


def _with(argv: list[str], option: str, value: str) -> list[str]:
    """Return ``argv`` with the value of ``option`` replaced by ``value``."""
    out = list(argv)
    out[out.index(option) + 1] = value
    return out


@pytest.fixture
def files(tmp_path: Path) -> dict[str, str]:
    """Parameter files with typical mistakes, and an existing plain file."""
    texts = {
        "negative_mass": GOOD_TOML.replace("M_m = 1.793", "M_m = -1.793"),
        "zero_k": GOOD_TOML.replace("k = 3858.0", "k = 0.0"),
        "negative_damping": GOOD_TOML.replace("B_l = 4.933", "B_l = -1.0"),
        "typo_key": GOOD_TOML.replace("M_m = 1.793", "Mm = 1"),
        "missing_key": GOOD_TOML.replace("k = 3858.0\n", ""),
        "no_sea_table": GOOD_TOML.replace("[sea]\n", ""),
        "string_value": GOOD_TOML.replace("M_m = 1.793", 'M_m = "1.793"'),
        "nan_value": GOOD_TOML.replace("M_m = 1.793", "M_m = nan"),
        "broken_toml": "[sea\nM_m = 1\n",
        "tiny_motor_mass": GOOD_TOML.replace("M_m = 1.793", "M_m = 5e-9"),
        "zero_damping": GOOD_TOML.replace("B_m = 2.008", "B_m = 0").replace("B_l = 4.933",
                                                                              "B_l = 0"),
        "no_u_max": GOOD_TOML + ('[controller]\nlaw = "seff-spring"\nk_des = 7716.0\n'
                                 "P = 4000.0\nD = 60.0\n"),
    }
    paths: dict[str, str] = {}
    for name, text in texts.items():
        path = tmp_path / f"{name}.toml"
        path.write_text(text)
        paths[name] = str(path)
    plain = tmp_path / "a_file"
    plain.write_text("not a folder\n")
    paths["plain_file"] = str(plain)
    paths["missing"] = str(tmp_path / "does_not_exist.toml")
    paths["missing_dir"] = str(tmp_path / "no_such_dir")
    paths["dir"] = str(tmp_path)
    return paths


# (argv with {placeholders} for `files`, key phrase of the one-line message)
CASES: list[tuple[list[str], str]] = [
    # parameter files (shared by every command that takes --params)
    (_with(GAINS, "--params", "{negative_mass}"), "M_m must be > 0 kg"),
    (_with(GAINS, "--params", "{zero_k}"), "k must be > 0 N/m"),
    (_with(GAINS, "--params", "{negative_damping}"), "B_l must be >= 0 N s/m"),
    (_with(GAINS, "--params", "{typo_key}"), "unknown key(s) Mm in [sea]; allowed: M_m"),
    (_with(GAINS, "--params", "{missing_key}"), "missing key(s) k in [sea]"),
    (_with(GAINS, "--params", "{no_sea_table}"), "needs a [sea] table with keys"),
    (_with(GAINS, "--params", "{string_value}"), "M_m must be a real number in kg"),
    (_with(GAINS, "--params", "{nan_value}"), "M_m must be finite"),
    (_with(GAINS, "--params", "{broken_toml}"), "not valid TOML"),
    (_with(GAINS, "--params", "{missing}"), "does not exist"),
    (_with(GAINS, "--params", "{dir}"), "cannot read parameter file"),
    (_with(GAINS, "--params", "simulaton"),
     "is neither a preset (experiment, simulation, walkman-2300)"),
    (["generate", "--params", "{typo_key}"], "unknown key(s) Mm"),
    (["simulate", "--table2", "--params", "{negative_mass}"], "M_m must be > 0 kg"),
    (["tune", "--params", "{no_sea_table}", "--k-des", "k"], "needs a [sea] table"),
    (["passive-limit", "--params", "{missing}"], "does not exist"),
    (["impedance", "--params", "simulation", "--k-des", "2k"], "the design has no tuning"),
    (["impedance", "--params", "simulation", "--k-des", "2k", "--P", "4000", "--D", "60",
      "--uncertainty", "120%"], "must be in [0%, 100%)"),
    (["passive-limit", "--params", "nope"], "neither a preset"),
    # non-physical actuators: a time constant far below Ts (a traceback before), an undamped
    # load under the tuner (an internal "rho_max ... got None" before)
    (["simulate", "--params", "{tiny_motor_mass}", "--k-des", "k"],
     "[sea] M_m = 5e-09 kg is too small for B_m = 2.008 N s/m at Ts = 0.001 s"),
    (["passive-limit", "--params", "{tiny_motor_mass}"], "M_m >= 0.0001 kg or B_m <= 0.0001 N s/m"),
    (["simulate", "--table2", "--params", "{tiny_motor_mass}"], "M_m/B_m = 2.49e-09 s"),
    (["tune", "--params", "{zero_damping}", "--k-des", "k"],
     "the target M_l s^2 + b s + k_des has no damping (b = 0 N s/m"),
    (["robustness", "--params", "{zero_damping}", "--k-des", "k"], "give the load damping"),
    # gains: values
    (_with(GAINS, "--k-des", "0"), "must be > 0, got '0'"),
    (_with(GAINS, "--k-des", "-1"), "must be > 0, got '-1'"),
    (_with(GAINS, "--k-des", "0k"), "must be > 0"),
    (_with(GAINS, "--k-des", "2 N/m"), "is not a number; write N/m like 7716 (N m/rad for a "
                                       "rotary joint)"),
    (_with(GAINS, "--k-des", "1e308k"), "is too large"),
    ([*GAINS, "--b-des", "-1Bl"], "write a negative value with '='"),
    ([*GAINS, "--b-des=-1"], "must be >= 0"),
    ([*GAINS, "--b-des", "2kg"], "is not a number; write N s/m like 9.866 (N m s/rad for a "
                                 "rotary joint)"),
    # the message quotes what was typed, not the part before the suffix
    (_with(GAINS, "--k-des", "0.5kk"), "'0.5kk' is not a number"),
    (_with(GAINS, "--k-des", "nank"), "must be finite, got 'nank'"),
    ([*GAINS, "--b-des", "2BlBl"], "'2BlBl' is not a number"),
    (_with(GAINS, "--P", "nan"), "must be finite, got 'nan'"),
    (_with(GAINS, "--P", "inf"), "must be finite"),
    (_with(GAINS, "--D", "abc"), "'abc' is not a number"),
    (_with(GAINS, "--P", "-1e6"), "write a negative value with '='"),
    ([*GAINS[:-4], "--P=-1e6", "--D", "60"], "k + P = -996142 N/m must be > 0 (increase P)"),
    ([*GAINS[:-2], "--D=-1e6"], "must be > 0 (increase D)"),
    (GAINS[:-2], "give both --P and --D"),
    (["gains"], "give the actuator: --params"),
    ([*GAINS, "--frobnicate"], "unrecognized arguments: --frobnicate"),
    # generate
    (["generate", "--Ts", "1"], "too slow for the Kalman filter"),
    (["generate", "--Ts", "0"], "must be > 0 s"),
    (["generate", "--Ts=-0.001"], "must be > 0 s"),
    (["generate", "--Ts", "nan"], "must be finite"),
    (["generate", "--Ts", "1ms"], "write the sample time in seconds like 0.001"),
    (["generate", "--out", "{plain_file}"], "exists and is not a folder"),
    (["generate", "--design", "{no_u_max}", "--out", "{missing_dir}"],
     "[controller] has no u_max: a design generated for firmware (sea_design.h) needs the "
     "drive's force limit; add u_max = <N> to [controller]"),
    # derive
    (["derive", "--out", "{plain_file}"], "exists and is not a folder"),
    # simulate
    (["simulate"], "give the controller: --k-des"),
    (["simulate", "--table2", "--seed", "x"], "'x' is not an integer"),
    (["simulate", "--table2", "--seed=-1"], "must be >= 0"),
    (["simulate", "--table2", "--backend", "gpu"], "invalid choice: 'gpu'"),
    (["simulate", "--table2", "--backend", "qemu"], "--backend qemu runs one SEFF design"),
    (["simulate", "--sec7", "--backend", "qemu"], "--sec7 runs many"),
    (["simulate", "--table2", "--bic-law", "eq99"], "invalid choice: 'eq99'"),
    (["simulate", "--params", "simulation", "--k-des", "k", "--plot", "{dir}/x.txt"],
     "extension '.txt' is not a figure format; give one of"),
    # tune
    (["tune", "--params", "simulation", "--k-des", "k", "--uncertainty", "150%"],
     "must be in [0%, 100%)"),
    (["tune", "--params", "simulation", "--k-des", "k", "--uncertainty", "5"],
     "give a percentage such as 20%"),
    (["tune", "--params", "simulation", "--k-des", "k", "--uncertainty", "kk=5%"],
     "unknown parameter 'kk'"),
    (["tune", "--params", "simulation", "--k-des", "k", "--uncertainty", "k=5%,"],
     "has an empty entry"),
    (["tune", "--params", "simulation", "--k-des", "k", "--uncertainty", "k=five%"],
     "is not a percentage"),
    (["tune", "--params", "simulation", "--uncertainty", "5%"], "give the controller: --k-des"),
    (["tune", "--k-des", "k"], "give the actuator: --params"),
    (["tune", "--params", "simulation", "--k-des", "0"], "must be > 0"),
    (["tune", "--params", "simulation", "--k-des", "k", "--plot", "{missing_dir}/r.png"],
     "does not exist; create it"),
    (["tune", "--params", "simulation", "--k-des", "k", "--plot", "{dir}"], "is a folder"),
    (["tune", "--params", "simulation", "--k-des", "k", "--plot", "{dir}/r.bmpx"],
     "extension '.bmpx' is not a figure format; give one of"),
    (["tune", "--params", "simulation", "--k-des", "k", "--plot", "{dir}/region"],
     "no extension is not a figure format"),
    (["tune", "--params", "simulation", "--k-des", "k", "--band-tolerance", "10"],
     "give a percentage such as 10%"),
    (["tune", "--params", "simulation", "--k-des", "k", "--band-tolerance", "0%"],
     "must be a percentage > 0%"),
    (["tune", "--params", "simulation", "--k-des", "k", "--band-tolerance", "20%",
      "--no-robust"], "which --no-robust turns off"),
    # robustness
    (["robustness", "--params", "simulation"], "required: --k-des"),
    (["robustness", "--params", "simulation", "--k-des", "k", "--band-tolerance", "x%"],
     "'x%' is not a percentage"),
    (["robustness", "--params", "simulation", "--k-des", "k", "--band-tolerance", "5%",
      "--band", "5,1"], "need 0 < LOW < HIGH"),
    (["robustness", "--params", "simulation", "--k-des", "k", "--band-tolerance", "5%",
      "--band", "0.1,2000"], "must end at or below Nyquist, 500 Hz"),
    (["robustness", "--k-des", "k"], "give the actuator: --params"),
    (["robustness", "--params", "simulation", "--k-des", "0"], "must be > 0"),
    (["robustness", "--params", "simulation", "--k-des", "2k", "--family", "magic"],
     "invalid choice: 'magic'"),
    (["robustness", "--params", "simulation", "--k-des", "2k", "--resolution", "0%"],
     "must be in (0%, 50%)"),
    (["robustness", "--params", "simulation", "--k-des", "2k", "--resolution", "1"],
     "give a percentage"),
    (["robustness", "--params", "simulation", "--k-des", "2k", "--draws", "-1"],
     "must be between 0 and 1000000"),
    (["robustness", "--params", "simulation", "--k-des", "2k", "--family",
      "ramp+noise", "--out", "{dir}/d.toml"], "analysis only"),
    # the sensor set (issue 27): refused at design time, with the reason
    (["tune", "--params", "simulation", "--k-des", "k", "--sensors", "load_accel"],
     "[load_accel] alone cannot see the whole state (not observable: x_m and x_l shifted "
     "together"),
    (["tune", "--params", "simulation", "--k-des", "k", "--sensors", "motor_encoder,magic"],
     "unknown sensor 'magic'"),
    (["simulate", "--sensors", "motor_encoder,load_encoder,motor_encoder"],
     "motor_encoder given twice"),
    (["passive-limit", "--sensors", ""], "every sensor set holds motor_encoder"),
    (["robustness", "--params", "simulation", "--k-des", "2k", "--out",
      "{missing_dir}/d.toml"], "does not exist"),
    # model-errors
    (["model-errors", "--draws", "0"], "must be between 10 and 1000000"),
    (["model-errors", "--draws=-5"], "must be between 10 and 1000000"),
    (["model-errors", "--draws", "100000000000"], "must be between 10 and 1000000"),
    (["model-errors", "--draws", "1e4"], "write a count like 10000"),
    (["model-errors", "--seed", "x"], "is not an integer"),
    # reproduce
    (["reproduce", "--out", "{plain_file}"], "exists and is not a folder"),
    (["reproduce", "--seed", "1.5"], "is not an integer"),
    (["reproduce", "--jobs", "0"], "must be >= 1"),
    (["reproduce", "--jobs-of", "2"], "see 'sea-codegen reproduce --help'"),
    # tune, robustness: --out never replaces a file of the user's (one not written by save)
    (["tune", "--params", "simulation", "--k-des", "k", "--out", "{typo_key}"],
     "exists and is not a design sea-codegen wrote"),
    (["robustness", "--params", "simulation", "--k-des", "k", "--out", "{plain_file}"],
     "exists and is not a design sea-codegen wrote"),
    # report
    (["report", "--out", "{dir}"], "is a folder; give a file name"),
    (["report", "--derivations", "{missing_dir}"], "run 'sea-codegen derive' first"),
    (["report", "--out", "{plain_file}/x.html"], "cannot write --out"),
    # identify
    (["identify", "--log", "{missing_dir}/log.csv"], "does not exist"),
    (["identify", "--log", "{missing_dir}/log.csv", "--plot", "{dir}/fit.TXT"],
     "extension '.txt' is not a figure format"),
    # no or unknown command
    ([], "choose a command"),
    (["frobnicate"], "invalid choice: 'frobnicate'"),
]


@pytest.mark.parametrize(("argv", "phrase"), CASES, ids=[" ".join(a) or "<none>" for a, _ in CASES])
def test_bad_input_is_one_line_exit_2(
    argv: list[str], phrase: str, files: dict[str, str], capsys: pytest.CaptureFixture[str]
) -> None:
    argv = [a.format(**files) for a in argv]
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("sea-codegen: error: "), captured.err
    assert phrase in lines[0], lines[0]
    assert captured.out == ""


def _subcommands() -> list[str]:
    parser = build_parser()
    for action in parser._actions:
        choices = getattr(action, "choices", None)
        if isinstance(choices, dict):
            return sorted(choices)
    raise AssertionError("no subcommands")


SUBCOMMANDS = _subcommands()
UNIT_WORDS = ("N/m", "N s/m", " kg", " s ", "SI", "Hz")


def test_every_command_is_covered_by_an_error_case() -> None:
    covered = {argv[0] for argv, _ in CASES if argv}
    assert set(SUBCOMMANDS) <= covered


@pytest.mark.parametrize("command", SUBCOMMANDS)
def test_help_mentions_units_and_an_example(
    command: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([command, "--help"]) == 0
    text = capsys.readouterr().out
    assert any(word in text for word in UNIT_WORDS), text
    assert "example" in text, text
    assert f"sea-codegen {command}" in text.split("example", 1)[1], text


def test_main_help_mentions_units_and_examples(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--help"]) == 0
    text = capsys.readouterr().out
    assert "units: SI" in text
    for command in SUBCOMMANDS:
        if command != "passive-limit":
            assert f"sea-codegen {command}" in text, command


def test_a_closed_pipe_ends_quietly() -> None:
    """`sea-codegen ... | head`: the reader gone before the first write is no traceback."""
    import os
    import subprocess
    import sys

    r, w = os.pipe()
    os.close(r)  # every write to w now fails with EPIPE
    try:
        proc = subprocess.run([sys.executable, "-c", "from sea_codegen.cli import run; run()",
                               "impedance", "--params", "simulation", "--k-des", "2k",
                               "--P", "4000", "--D", "60"], stdout=w, stderr=subprocess.PIPE,
                              text=True, timeout=120, check=False)
    finally:
        os.close(w)
    assert proc.returncode == 1 and proc.stderr == "", proc.stderr
