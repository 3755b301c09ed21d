"""``sea-codegen identify`` on a bench's log (issue 26, item 5): the delay fitted with the
five parameters, the force loop and the motor's Coulomb friction on request
(:mod:`sea_codegen.analysis.identify.space`, ``friction``, ``misfit``), the model against
the plant and ``simulate``'s friction, the issue's three measured cases, the calibration
over random benches, and the command's options and file.

The ideal actuator's round trips and calibration are in tests/test_identify.py.
"""

from __future__ import annotations

import importlib.util
import json
import math
import sys
import time
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from sea_codegen.analysis.identify import friction as fr
from sea_codegen.analysis.identify.actuator import identify_file
from sea_codegen.analysis.identify.response import (
    Bench,
    frequency_response,
    response,
    sampled,
    states,
)
from sea_codegen.cli import main
from sea_codegen.design import Hardware
from sea_codegen.designfile import load_design
from sea_codegen.errors import IdentificationError
from sea_codegen.params import SeaParams
from sea_codegen.plant import actuated_over_sample
from sea_codegen.sim.friction import SteppedPlant
from tests._idlogs import SIM, excitation_run, inside, random_actuator, write_run

NAMES = ("M_m", "B_m", "M_l", "B_l", "k")
ACTUATOR = random_actuator(np.random.default_rng(1))
"""The issue's random actuator (M_m 1.25 kg, B_m 25.3 N s/m, M_l 0.197 kg, B_l 13.1 N s/m,
k 2528 N/m) and the guess its experiment's loop is built from."""
SECONDS = 10.0
"""The logs' length (the issue measured 30 s; a third keeps the tests short)."""


def theta(p: SeaParams) -> list[float]:
    return [getattr(p, n) for n in NAMES]


# ---------------------------------------------------------------------------------------
# The model: delay, force loop, friction
# ---------------------------------------------------------------------------------------
def test_response_with_a_delay_and_a_force_loop_is_the_plants_split_sample() -> None:
    """The fitted model's response with a delay (a whole tick and a part) and a force loop
    against the state recursion of :func:`sea_codegen.plant.actuated_over_sample` (the
    loop's own sample), and its frequency response against a sine run to steady state."""
    p, Ts, n = SIM, 1e-3, 5000
    u = np.random.default_rng(0).normal(size=n)
    lag = 1 / (2 * math.pi * 700.0)
    Phi, G_new, G_old = actuated_over_sample(p, Ts, 0.3e-3, 1 / lag)
    x = np.zeros(5)
    x_m = np.empty(n)
    for k in range(n):  # the command of tick k acts 1.3 ticks later: u[k - 1] is "new"
        x_m[k] = x[1]
        x = Phi @ x + G_new * (u[k - 1] if k >= 1 else u[0]) + G_old * (
            u[k - 2] if k >= 2 else u[0])
    y, basis = response(theta(p), Ts, u, None, ["x_m", "a_l"], bench=Bench(1.3e-3, lag))
    assert np.max(np.abs(y[:, 0] - x_m)) < 1e-12 * np.max(np.abs(x_m))
    assert basis.shape == (n, 2, 6)  # 4 initial states (not the loop's force), u0, a_l's
    X = states(theta(p), Ts, u, None, np.zeros(5), 0.0, bench=Bench(1.3e-3, lag))
    assert np.max(np.abs(X[:, 1] - x_m)) < 1e-12 * np.max(np.abs(x_m))
    f, t = 23.0, np.arange(n) * Ts
    ys, _ = response(theta(p), Ts, np.sin(2 * np.pi * f * t), None, ["x_m"],
                     bench=Bench(1.3e-3, lag))
    G, _ = frequency_response(theta(p), Ts, np.array([f]), ["x_m"], Bench(1.3e-3, lag))
    tail = t > 3.5  # the transient and the rigid-body drift (0.3 s) left aside
    fitted = np.imag(G[0, 0] * np.exp(2j * np.pi * f * t[tail]))
    assert np.ptp(ys[tail, 0] - fitted) < 1e-3 * np.ptp(fitted)
    G0, _ = frequency_response(theta(p), Ts, np.array([f]), ["x_m"])
    # against the ideal actuator's: the phase of the delay, w 1.3 ms, and the loop's lag,
    # atan(w T_c), and the loop's magnitude (to 3e-6 at 23 Hz: the sampling's own share)
    w = 2 * np.pi * f
    assert np.angle(G0[0, 0] / G[0, 0]) == pytest.approx(w * 1.3e-3 + math.atan(w * lag),
                                                         abs=1e-5)
    assert abs(G[0, 0] / G0[0, 0]) == pytest.approx(1 / math.hypot(1, w * lag), abs=1e-5)


def test_the_models_friction_is_simulates() -> None:
    """The fit's friction (:func:`~sea_codegen.analysis.identify.friction.karnopp_profile`'s
    recursion: whole samples where the motor slides, ``simulate``'s sub-steps near rest)
    replays a simulated run with a delay, a force loop and Coulomb friction state for state,
    and the linear model driven by that friction (its mean and slope over each sample)
    gives back x_m to 1e-9 m (the encoder's noise is 3e-8 m)."""
    plant, guess = ACTUATOR
    hw = Hardware(delay=0.3e-3, force_bandwidth=1000.0, coulomb_m=0.3)
    design, res = excitation_run(plant, guess, duration=4.0, hardware=hw)
    lag = 1 / (2 * math.pi * 1000.0)
    bench = Bench(delay=hw.delay, lag=lag)
    s = sampled(theta(plant), design.Ts, (), bench)
    n = len(res.u)
    u_before = np.concatenate([[0.0], res.u])  # the command before the run: zero
    from sea_codegen.analysis.identify.response import drive

    w = drive(s, bench, u_before, None, n + 1)[1:]
    stepped = SteppedPlant(plant, hw, np.zeros((n, fr.SUBSTEPS)), 0.0, design.Ts)
    x1 = stepped.advance(np.zeros(5), 0.0, float(res.u[0]), 0)
    profile = np.vstack([fr.line(stepped.last, design.Ts),
                         fr._simulate(s.Phi, w, s.G_r[:, 0] * 0.3, x1, stepped, res.u,
                                      u_before[:-1])])
    assert 0.5 * n < int(np.sum(profile[:, 0] == np.round(profile[:, 0], 12))), \
        "most samples slide whole"
    y, _ = response(theta(plant), design.Ts, u_before, None, ["x_m"], n + 1,
                    Bench(delay=hw.delay, lag=lag, coulomb=1.0,
                          friction=np.vstack([[0.0, 0.0], profile])))
    assert np.max(np.abs(y[1:, 0] - res.x[:, 1])) < 1e-9
    # the sign of the logged velocity is a poor friction: wrong by an impulse at every
    # reversal, which x_m integrates
    sign = fr.sign_profile(res.x[:, 1], design.Ts)
    y_sign, _ = response(theta(plant), design.Ts, u_before, None, ["x_m"], n + 1,
                         Bench(delay=hw.delay, lag=lag, coulomb=0.3,
                               friction=np.vstack([[0.0, 0.0], sign])))
    assert np.max(np.abs(y_sign[1:, 0] - res.x[:, 1])) > 1e-6


def test_stick_impulses_are_the_response_to_a_friction_at_their_sample() -> None:
    """The stick episodes of a friction profile are the first sample of each run off
    +-1 (runs closer than 4 samples one), and each impulse column is the model's response
    to a unit friction mean over that sample alone (a shifted copy of one response)."""
    from sea_codegen.analysis.identify.response import impulse_basis, stick_episodes

    profile = np.column_stack([np.ones(40), np.zeros(40)])
    profile[[5, 6, 9, 20, 30, 39], 0] = [0.3, -0.2, 0.0, -1.0 + 1e-6, 0.5, 0.1]
    assert stick_episodes(profile).tolist() == [5, 20, 30, 39]
    assert stick_episodes(profile, gap=2).tolist() == [5, 9, 20, 30, 39]
    bench = Bench(delay=0.3e-3, lag=1 / (2 * math.pi * 1000.0))
    at = stick_episodes(profile)
    cols = impulse_basis(theta(SIM), 1e-3, ["x_m", "a_l"], 40, bench, at)
    for c, j in enumerate(at):
        one = np.zeros((40, 2))
        one[j, 0] = 1.0
        y, _ = response(theta(SIM), 1e-3, np.zeros(40), None, ["x_m", "a_l"], 40,
                        Bench(bench.delay, bench.lag, coulomb=1.0, friction=one))
        assert np.max(np.abs(cols[:, :, c] - y)) <= 1e-12 * np.max(np.abs(y)) + 1e-300, j
    assert np.all(cols[:, :, -1] == 0.0)  # (an impulse over the last sample shows nowhere)


def test_line_of_a_force_held_in_pieces() -> None:
    """The mean and slope of a force held in pieces: a step from -1 to +1 at mid-sample is
    the line 0 + 3 (t/Ts - 1/2) (least squares), a constant its own mean."""
    assert fr.line([(0.5e-3, -1.0), (0.5e-3, 1.0)], 1e-3) == pytest.approx((0.0, 3.0))
    assert fr.line([(0.25e-3, 2.0)] * 4, 1e-3) == pytest.approx((2.0, 0.0))
    t = np.arange(200) * 1e-3  # x_m = sin: up until 0.5 pi, then down
    sign = fr.sign_profile(1e-3 * np.sin(2 * np.pi * (t + 0.37e-3) / 0.2), 1e-3)
    assert np.all(sign[10:45, 0] == -1.0) and np.all(sign[55:95, 0] == 1.0)
    turn = int(np.argmax(sign[:, 0] > -1.0))  # against the motion both ways, the sample
    assert turn == 49 and -1.0 < sign[turn, 0] < 1.0 and sign[turn, 1] > 0  # of the turn


# ---------------------------------------------------------------------------------------
# The measured cases (its random actuator, a free load, the recommended
# excitation; 10 s logs instead of 30 s)
# ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, Hardware]]:
    """The issue's logs: Coulomb friction on the motor of 10 % of the RMS motor force, a
    0.4 ms delay of u, a 4 kHz force loop (each alone)."""
    plant, guess = ACTUATOR
    where = tmp_path_factory.mktemp("bench")
    _, ideal = excitation_run(plant, guess, duration=SECONDS)
    u_rms = float(np.sqrt(np.mean(ideal.u ** 2)))
    cases = {"coulomb": Hardware(coulomb_m=0.1 * u_rms), "delay": Hardware(delay=0.4e-3),
             "loop": Hardware(force_bandwidth=4000.0)}
    return {name: (write_run(where / f"{name}.csv", plant, guess=guess, duration=SECONDS,
                             hardware=hw), hw) for name, hw in cases.items()}


def test_coulomb_friction_is_named_not_the_excitation(
        logs: dict[str, tuple[Path, Hardware]]) -> None:
    """Friction of 10 % of the RMS motor force: refused before with "excite a wider band,
    longer or harder"; now refused as friction, its level named, and identified with
    ``--estimate coulomb_m``: every true value inside its interval."""
    path, hw = logs["coulomb"]
    with pytest.raises(IdentificationError) as info:
        identify_file(path)
    message = str(info.value)
    assert message.startswith("the model does not fit this log: Coulomb friction on the "
                              "motor, about "), message
    level = float(message.split("about ")[1].split(" N")[0])
    assert level == pytest.approx(hw.coulomb_m, rel=0.05), message
    assert "--estimate coulomb_m" in message and "excite" not in message
    r = identify_file(path, estimate=("coulomb_m",))
    assert set(r.bench) == {"delay", "coulomb_m"}
    assert all(inside(r, ACTUATOR[0], hw).values()), (inside(r, ACTUATOR[0], hw), r.bench)
    assert r.bench["coulomb_m"] == pytest.approx(hw.coulomb_m, rel=1e-3)
    assert r.hardware().coulomb_m == r.bench["coulomb_m"]


def test_a_delay_of_u_is_fitted(logs: dict[str, tuple[Path, Hardware]]) -> None:
    """A 0.4 ms delay of u: accepted before with B_l -94 % and intervals excluding the
    truth; now the delay is fitted, to 1e-7 s, and B_l comes back within 0.1 % (-0.014 %,
    2.4 standard errors: one log; the intervals' coverage is the calibration's)."""
    path, _ = logs["delay"]
    r = identify_file(path)
    lo, hi = r.interval("delay")
    assert lo <= 0.4e-3 <= hi and hi - lo < 1e-6, (lo, hi)
    plant = ACTUATOR[0]
    for n in NAMES:  # each within 4 standard errors
        assert abs(getattr(r.params, n) - getattr(plant, n)) < 4 * r.stderr[n], n
    assert abs(r.params.B_l / plant.B_l - 1) < 1e-3
    assert r.hardware() == Hardware(delay=r.bench["delay"])


def test_a_fast_force_loop_is_taken_as_a_delay_or_fitted(
        logs: dict[str, tuple[Path, Hardware]]) -> None:
    """A 4 kHz force loop: B_l was -8.7 % with an interval of ±0.5 %. Below the band's
    top the loop's lag is a delay of its time constant, 39.8 us: the fitted delay is that,
    and B_l comes back within 0.1 %. With ``--estimate force_bandwidth`` the loop and the
    delay are fitted apart, each true value inside its interval."""
    path, hw = logs["loop"]
    plant = ACTUATOR[0]
    r = identify_file(path)
    assert r.bench["delay"] == pytest.approx(1 / (2 * math.pi * 4000.0), rel=0.02)
    assert abs(r.params.B_l / plant.B_l - 1) < 1e-3
    both = identify_file(path, estimate=("force_bandwidth",))
    assert all(inside(both, plant, hw).values()), (inside(both, plant, hw), both.bench)


# ---------------------------------------------------------------------------------------
# The command: --estimate, --delay, --force-bandwidth, the [hardware] it writes
# ---------------------------------------------------------------------------------------
def test_cli_fits_the_delay_and_writes_the_benchs_hardware(
        capsys: pytest.CaptureFixture[str], logs: dict[str, tuple[Path, Hardware]],
        tmp_path: Path) -> None:
    """``identify --out`` writes [sea], [sampling] and [hardware] with the fitted delay;
    ``load_design`` reads them back; the report has the delay's row; ``--delay`` gives the
    delay instead (not fitted, "given"); bad options are one line each."""
    path, _ = logs["delay"]
    out = tmp_path / "identified.toml"
    assert main(["identify", "--log", str(path), "--json", "--out", str(out)]) == 0
    r = json.loads(capsys.readouterr().out)
    delay = r["hardware"]["delay"]
    assert delay["unit"] == "s" and delay["interval95"][0] < 0.4e-3 < delay["interval95"][1]
    assert r["given"] == {} and r["fitted"] == [*NAMES, "delay"]
    design = load_design(out)
    assert design.Ts == 1e-3 and design.hardware == Hardware(delay=delay["estimate"])
    assert design.sea.as_dict() == r["params"]
    assert main(["identify", "--log", str(path), "--delay", "0.4ms"]) == 0
    text = capsys.readouterr().out
    assert "  delay = 0.0004 s given (not fitted)" in text
    assert "  delay [s]" not in text and "with delay" not in text
    assert main(["identify", "--log", str(path)]) == 0
    text = capsys.readouterr().out
    assert "\n  delay [s]   " in text and "(output-error fit of model (1) with delay in" in text
    for argv, words in ((["--estimate", "mass"], "unknown 'mass'"),
                        (["--estimate", "force_bandwidth", "--force-bandwidth", "1kHz"],
                         "give one of the two")):
        assert main(["identify", "--log", str(path), *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err, err


def test_a_logged_u_out_of_step_by_a_row(capsys: pytest.CaptureFixture[str],
                                         logs: dict[str, tuple[Path, Hardware]],
                                         tmp_path: Path) -> None:
    """u logged a row early (row k holds the command of tick k + 1): a delay of 1.4 ms,
    fitted and reported, but longer than a tick, so ``--out`` refuses to write it; u
    logged a row late: -0.6 ms, a warning, and the delay written as 0."""
    path, _ = logs["delay"]
    head, *rows = path.read_text(encoding="utf-8").splitlines()
    col = head.split(",").index("u [N]")

    def shifted(by: int) -> Path:
        cells = [r.split(",") for r in rows]
        u = [c[col] for c in cells]
        for i, c in enumerate(cells):
            c[col] = u[min(max(i + by, 0), len(u) - 1)]
        p = tmp_path / f"shift{by}.csv"
        p.write_text("\n".join([head, *(",".join(c) for c in cells)]) + "\n",
                     encoding="utf-8")
        return p

    early = identify_file(shifted(1))
    assert early.bench["delay"] == pytest.approx(1.4e-3, abs=1e-6)
    assert main(["identify", "--log", str(shifted(1)), "--out",
                 str(tmp_path / "x.toml")]) == 2
    err = capsys.readouterr().err
    assert "the delay is 0.0014 s, longer than the log's sample time" in err, err
    assert not (tmp_path / "x.toml").exists()
    late = identify_file(shifted(-1))
    assert late.bench["delay"] == pytest.approx(-0.6e-3, abs=1e-6)
    assert any("delay = -0.0006 s is below zero" in w and "shift u one row" in w
               for w in late.warnings), late.warnings
    assert late.hardware() == Hardware()


def test_params_warns_that_it_reads_sea_only(capsys: pytest.CaptureFixture[str],
                                            tmp_path: Path) -> None:
    """``--params FILE`` takes FILE's [sea] alone: a [hardware] there (identify's file)
    is not silently dropped, a warning names --design."""
    f = tmp_path / "identified.toml"
    f.write_text("[sea]\nM_m = 1.793\nB_m = 2.008\nM_l = 0.445\nB_l = 4.933\nk = 3858.0\n\n"
                 "[hardware]\ndelay = 0.0002\n", encoding="utf-8")
    assert main(["gains", "--params", str(f), "--k-des", "2k", "--P", "4000",
                 "--D", "60"]) == 0
    err = capsys.readouterr().err
    assert f"--params {f} reads its [sea] only: its [hardware] is not taken" in err, err
    assert "--design" in err


# ---------------------------------------------------------------------------------------
# Calibration over random benches
# ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def bench() -> ModuleType:
    """benchmarks/bench_identify.py, whose :func:`calibrate` this file runs small."""
    spec = importlib.util.spec_from_file_location("bench_identify", BENCH)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # (its dataclass looks its module up)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_intervals_are_calibrated_on_benches(capsys: pytest.CaptureFixture[str],
                                             tmp_path: Path, bench: ModuleType) -> None:
    """Random actuators (as tests/test_identify.py's calibration) on random benches: a
    delay of 0-1 ms and a force loop of 300-3000 Hz, both fitted (``--estimate
    force_bandwidth``), and on every third Coulomb friction of 2-15 % of the excitation's
    RMS, fitted too (``coulomb_m``); 8 s logs (benchmarks/bench_identify.py, small). At
    least 85 % of the true values of the benches identified lie inside their 95 %
    intervals, and no estimate wrong by more than WRONG has its truth more than MISS_MAX
    half-widths outside its interval (never a tight interval around a wrong value; before
    the stick impulses bench 8's friction interval was too narrow, its truth 4.2
    half-widths out, around an estimate right to 2.5e-5); every bench is identified, the
    three friction benches included (before the impulses benches 2 and 5 were refused as
    misfits: docs/hardware.md); a refusal would have to be the misfit's."""
    start = time.perf_counter()
    cal = bench.calibrate(CALIBRATION_BENCHES, 8.0, tmp_path)
    with capsys.disabled():
        bench.print_calibration(cal, CALIBRATION_BENCHES, 8.0, time.perf_counter() - start)
    for _, message in cal.refused:
        assert message.startswith("the model"), message  # the misfit's, not the data's
    inside, total = cal.coverage
    assert cal.identified == CALIBRATION_BENCHES and inside >= 0.85 * total
    assert total == 7 * cal.identified + sum(1 for i in range(CALIBRATION_BENCHES)
                                             if i % 3 == 2 and i not in dict(cal.refused))
    assert cal.worst_wrong(WRONG) < MISS_MAX


CALIBRATION_BENCHES = 9
"""The random benches of the calibration (three with friction)."""
MISS_MAX = 3.0
"""The farthest the truth of a wrong estimate may lie outside its 95 % interval, in its
half-widths."""
WRONG = 1e-3
"""An estimate's relative error beyond which it is wrong (the issue's cases: B_l -94 %,
-8.7 % with intervals of ±0.5 %)."""
BENCH = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_identify.py"
