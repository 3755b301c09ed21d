"""``sea-codegen simulate --reference / --ref-amplitude / --environment``
(:mod:`sea_codegen.cli.motion`): the Sec. 7 run through the command line, the log's x_lr
column, a reference file, and the refusals."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sea_codegen.analysis.traces import read_traces
from sea_codegen.cli import main
from sea_codegen.sim.trajectory import min_jerk

# a fixed tuning (the default tuning is the tuner's business): motor mode at 10 Hz
SEFF_2K = ["simulate", "--law", "seff-spring", "--k-des", "2k", "--P", "3220.6",
           "--D", "223.3"]


def run_json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict[str, Any]:
    code = main([*argv, "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    result: dict[str, Any] = json.loads(out)
    return result


def test_sec7_run_from_the_command_line(capsys: pytest.CaptureFixture[str],
                                        tmp_path: Path) -> None:
    """The experiment preset, the 3 mm chirp reference over 10 s, the soft environment:
    stable, k_des rendered within 1 % between the reference and the load, the tracking
    error the environment's share, the log with x_lr."""
    log = tmp_path / "sec7.csv"
    r = run_json(capsys, ["simulate", "--params", "experiment", "--law", "seff-spring",
                          "--k-des", "2k", "--reference", "chirp", "--environment", "1000,5",
                          "--csv", str(log)])
    assert r["stable"] and r["ticks"] == 10_000  # the chirp's run is 10 s by default
    assert r["input"]["signal"] == "none"  # the reference is the excitation
    assert r["environment"] == {"k_env": 1000.0, "b_env": 5.0}
    assert r["reference"]["signal"] == "chirp" and r["reference"]["amplitude"] == 3e-3
    assert abs(r["error_pct"]["k"]) < 1.0
    share = 1000.0 / (r["k_des"] + 1000.0)
    assert r["tracking"]["rms"] / r["tracking"]["reference_rms"] == pytest.approx(share,
                                                                                  rel=0.1)
    data = read_traces(log)
    assert np.max(np.abs(data["x_lr"])) == pytest.approx(3e-3, rel=0.01)
    # the logged force is the contact's
    np.testing.assert_allclose(data["f_ext"], 1000.0 * data["x_l"] + 5.0 * data["xdot_l"],
                               atol=1e-9)


def test_text_report_names_the_reference_and_the_contact(
        capsys: pytest.CaptureFixture[str]) -> None:
    code = main([*SEFF_2K, "--reference", "step", "--environment", "1000,5",
                 "--duration", "1.5"])
    out, _ = capsys.readouterr()
    assert code == 0
    assert "reference: x_lr = min-jerk 0 -> 3 mm over 0.2 s at 0.5 s" in out
    assert "k_env = 1000 N/m, b_env = 5 N s/m" in out
    assert "tracking: x_l - x_lr rms" in out
    assert "k (x_l - x_lr)" in out


def test_a_reference_file_is_the_same_move(capsys: pytest.CaptureFixture[str],
                                           tmp_path: Path) -> None:
    """--reference FILE.csv (t, x_lr through a quintic spline) of the min-jerk step gives
    the run --reference step gives, to the spline's accuracy."""
    t = np.arange(0.0, 1.5, 1e-3)
    x = min_jerk(0.0, 3e-3, 0.5, 0.2)(t)[:, 0]
    path = tmp_path / "ref.csv"
    rows = "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(t, x, strict=True))
    path.write_text("t [s],x_lr [m]\n" + rows)
    args = [*SEFF_2K, "--environment", "1000,5", "--duration", "1.5"]
    from_file = run_json(capsys, [*args, "--reference", str(path)])
    step = run_json(capsys, [*args, "--reference", "step"])
    assert from_file["reference"]["signal"] == "samples"
    assert from_file["identified"]["k"] == pytest.approx(step["identified"]["k"], rel=1e-3)
    assert from_file["tracking"]["rms"] == pytest.approx(step["tracking"]["rms"], rel=1e-2)


@pytest.mark.parametrize(("extra", "match"), [
    (["--reference", "none"], "drop --reference for none"),
    (["--reference", "wobble"], "columns t, x_lr"),
    (["--reference", "sine:0"], "must be finite and > 0"),
    (["--reference", "sine:600"], "Nyquist"),
    (["--ref-amplitude", "0.01"], "--ref-amplitude needs --reference"),
    (["--reference", "step", "--ref-amplitude", "3"], "at most 1 m"),
    (["--reference", "step", "--ref-amplitude=-1e-3"], "must be > 0"),
    (["--environment", "1000"], "K_ENV,B_ENV"),
    (["--environment", "0,1"], "k_env > 0"),
    (["--environment", "1000,x"], "not a number"),
    (["--environment", "1000,5,3"], "give two values"),
    (["--reference", "missing.csv"], "no such file"),
])
def test_bad_motion_options_are_one_line_exit_2(
        capsys: pytest.CaptureFixture[str], extra: list[str], match: str) -> None:
    code = main([*SEFF_2K, "--duration", "0.3", *extra])
    _, err = capsys.readouterr()
    assert code == 2
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("sea-codegen: error:")
    assert match in lines[0]


def test_a_reference_that_does_not_move_is_refused(
        capsys: pytest.CaptureFixture[str]) -> None:
    """--reference step in a run that ends before the move, without a force: refused."""
    code = main([*SEFF_2K, "--reference", "step", "--duration", "0.3"])
    _, err = capsys.readouterr()
    assert code == 2 and "does not move over the run of 0.3 s" in err
    assert len(err.strip().splitlines()) == 1
    # with a force the run is fine (the reference at rest is a set point)
    assert main([*SEFF_2K, "--reference", "step", "--duration", "0.3", "--input", "chirp",
                 "--json"]) == 0
    capsys.readouterr()


@pytest.mark.parametrize(("header", "scale", "jump", "match"), [
    ("t [s],x_lr [mm]", 1e3, False, r"column x_lr is in \[mm\]"),
    ("t [ms],x_lr [m]", 1.0, False, r"column t is in \[ms\]"),
    ("t [s],x_lr [m]", 1e3, False, "more than 1 m"),
    ("t [s],x_lr [m]", 1.0, True, "is not smooth"),
])
def test_bad_reference_files_are_refused(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                         header: str, scale: float, jump: bool,
                                         match: str) -> None:
    """A reference file in other units, beyond 1 m, or with a jump (its spline rings)."""
    t = np.arange(0.0, 1.5, 1e-3)
    x = (np.where(t > 0.7, 2e-3, 0.0) if jump else min_jerk(0.0, 3e-3, 0.5, 0.2)(t)[:, 0])
    path = tmp_path / "ref.csv"
    rows = "".join(f"{float(a)!r},{float(b) * scale!r}\n"
                   for a, b in zip(t, x, strict=True))
    path.write_text(header + "\n" + rows)
    code = main([*SEFF_2K, "--reference", str(path), "--duration", "1.5"])
    _, err = capsys.readouterr()
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert re.search(match, err), err


def test_table2_refuses_the_motion_options(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["simulate", "--table2", "--environment", "1000,5"])
    _, err = capsys.readouterr()
    assert code == 2 and "--environment" in err


@pytest.mark.slow
def test_sec7_from_the_command_line(capsys: pytest.CaptureFixture[str]) -> None:
    """--sec7: the ten runs (BIC up to k), every one stable and k within 1 %; BIC-AF is
    not passive at 2k, SEFF is."""
    r = run_json(capsys, ["simulate", "--sec7", "--backend", "numpy"])
    rows = {(row["controller"], row["k_multiple"]): row for row in r["rows"]}
    assert len(rows) == 10 and ("BIC", 2.0) not in rows
    assert all(row["stable"] and abs(row["k_err_pct"]) < 1.0 for row in rows.values())
    assert not rows[("BIC-AF", 2.0)]["passive"] and rows[("SEFF", 2.0)]["passive"]


@pytest.mark.parametrize("extra", [["--k-des", "2k"], ["--params", "simulation"],
                                   ["--table2"], ["--reference", "chirp"]])
def test_sec7_refuses_one_design_options(capsys: pytest.CaptureFixture[str],
                                         extra: list[str]) -> None:
    code = main(["simulate", "--sec7", *extra])
    _, err = capsys.readouterr()
    assert code == 2 and "--sec7" in err and len(err.strip().splitlines()) == 1
