"""The Sec. 6 reproduction: Table 2 files, Fig. 4, the rendered impedance of the sampled loop."""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib.figure
import matplotlib.image
import matplotlib.text
import numpy as np
import pytest

from sea_codegen.analysis import figures as fg
from sea_codegen.analysis import reproduce as rp
from sea_codegen.analysis.reproduce import write_reproduction
from sea_codegen.analysis.table2 import TABLE2_CASES, Table2Row, case_controller, table2
from sea_codegen.analysis.tuning import tuned, tuned_design
from sea_codegen.cli import main
from sea_codegen.derive.paper import table2 as paper_table2
from sea_codegen.design import Controller, Design
from sea_codegen.params import FIELDS, SeaParams
from sea_codegen.sim import run as sim
from sea_codegen.sim.loop import Sensors, sampled_impedance

P = SeaParams.preset("simulation")
OTHER = P.scaled(k=1.5)  # not the preset: the paper's Table 2 does not apply
FILES = ("table2.md", "table2.json", "fig4_ellipsoids.png", "bode_impedance.png")
ACTUATORS = ("preset", "other")


@dataclass
class Reproduction:
    """What write_reproduction wrote, the Table 2 it ran and the figures it saved."""

    out: Path
    written: list[Path]
    rows: list[Table2Row]
    runs: dict[str, sim.SimResult]
    figures: dict[str, matplotlib.figure.Figure]


def _reproduce(out: Path, design: Design | None) -> Reproduction:
    """write_reproduction, capturing its table2 and each figure as it is saved."""
    figures: dict[str, matplotlib.figure.Figure] = {}
    ran: list[tuple[list[Table2Row], dict[str, sim.SimResult]]] = []
    save = matplotlib.figure.Figure.savefig

    def capture(fig: matplotlib.figure.Figure, fname: Any, *args: Any, **kwargs: Any) -> Any:
        figures[Path(fname).name] = fig
        return save(fig, fname, *args, **kwargs)

    def run_table2(*args: Any, **kwargs: Any) -> Any:
        ran.append(table2(*args, **kwargs))
        return ran[-1]

    messages: list[str] = []
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(matplotlib.figure.Figure, "savefig", capture)
        mp.setattr(rp, "table2", run_table2)
        written = write_reproduction(out, seed=0, design=design, progress=messages.append)
    assert any("SEFF" in msg for msg in messages)
    assert len(ran) == 1 and set(figures) == {"fig4_ellipsoids.png", "bode_impedance.png"}
    return Reproduction(out, written, *ran[0], figures)


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory: pytest.TempPathFactory) -> Reproduction:
    """The simulation preset (the default design)."""
    return _reproduce(tmp_path_factory.mktemp("results"), None)


@pytest.fixture(scope="module")
def other_reproduction(tmp_path_factory: pytest.TempPathFactory) -> Reproduction:
    """Another actuator (k 1.5 times the preset's), as ``reproduce --design FILE``."""
    return _reproduce(tmp_path_factory.mktemp("other"), Design(OTHER))


@pytest.fixture(params=ACTUATORS)
def any_reproduction(request: pytest.FixtureRequest) -> Reproduction:
    name = "reproduction" if request.param == "preset" else "other_reproduction"
    result: Reproduction = request.getfixturevalue(name)
    return result


def test_writes_the_four_files(any_reproduction: Reproduction) -> None:
    out, written = any_reproduction.out, any_reproduction.written
    assert [p.name for p in written] == list(FILES)
    for name in FILES:
        assert (out / name).is_file() and (out / name).stat().st_size > 0


@pytest.mark.parametrize("name", ["fig4_ellipsoids.png", "bode_impedance.png"])
def test_pngs_are_valid_images(any_reproduction: Reproduction, name: str) -> None:
    img = matplotlib.image.imread(any_reproduction.out / name)
    assert img.ndim == 3 and img.shape[2] in (3, 4)
    assert img.shape[0] > 400 and img.shape[1] > 800
    assert float(np.std(img[..., :3])) > 0.01  # not a blank canvas


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b)


def test_json_rows_match_simulate_table2(reproduction: Reproduction) -> None:
    data = json.loads((reproduction.out / "table2.json").read_text())
    rows, _ = table2(Design(P), seed=0)
    expected = [r.as_json_dict() for r in rows]
    assert len(data["rows"]) == len(expected) == 13
    for got, want in zip(data["rows"], expected, strict=True):
        assert got.keys() == want.keys()
        assert all(_same(got[k], want[k]) for k in want), (got, want)


def _markdown_rows(out: Path) -> list[list[str]]:
    text = (out / "table2.md").read_text()
    table = [line for line in text.splitlines() if line.startswith("| ")]
    return [[c.strip() for c in line.strip("|").split("|")] for line in table]


def test_markdown_has_every_row_next_to_the_paper(reproduction: Reproduction) -> None:
    table = _markdown_rows(reproduction.out)
    data = json.loads((reproduction.out / "table2.json").read_text())
    assert len(table) == 1 + 13
    assert table[0][5:8] == ["paper k %", "paper b %", "paper M %"]
    for row, cells in zip(data["rows"], table[1:], strict=True):
        assert cells[:2] == [row["case"], row["controller"]]
        assert float(cells[2]) == pytest.approx(row["k_err_pct"], abs=0.006)
        ref = paper_table2()[(row["case"], row["controller"])]
        assert [float(c) for c in cells[5:8]] == pytest.approx(list(ref), abs=1e-9)
    text = (reproduction.out / "table2.md").read_text()
    assert fg.actuator_label(P).removeprefix("actuator: ") in text


def test_markdown_of_another_actuator_has_no_paper_numbers(
        other_reproduction: Reproduction) -> None:
    """The paper's Table 2 is for the simulation preset: another actuator's table2.md
    has our numbers and "-" in the paper columns, and says why."""
    out = other_reproduction.out
    text = (out / "table2.md").read_text()
    table = _markdown_rows(out)
    data = json.loads((out / "table2.json").read_text())
    assert len(table) == 1 + len(data["rows"]) == 1 + 13
    for row, cells in zip(data["rows"], table[1:], strict=True):
        assert cells[:2] == [row["case"], row["controller"]]
        assert float(cells[2]) == pytest.approx(row["k_err_pct"], abs=0.006)
        assert cells[5:8] == ["-", "-", "-"]
    assert "paper's Table 2 values only for the simulation preset" in text
    assert fg.actuator_label(OTHER).removeprefix("actuator: ") in text and "k = 5787 N/m" in text


# ---------------------------------------------------------------------------------------
# The figures as written (captured as they are saved), for the preset and another actuator
# ---------------------------------------------------------------------------------------
def _by_gid(fig: matplotlib.figure.Figure, gid: str) -> Any:
    found = [ax for ax in fig.axes if ax.get_gid() == gid]
    assert len(found) == 1, gid
    return found[0]


def _lines(ax: Any, gid: str) -> list[Any]:
    return [line for line in ax.get_lines() if line.get_gid() == gid]


def _texts(fig: matplotlib.figure.Figure) -> list[str]:
    """Every text of ``fig``: suptitle, titles, labels, legends, the note."""
    out = [t.get_text() for t in fig.findobj(matplotlib.text.Text)]
    return [t for t in out if t]


def _gains_in(title: str, kind: str) -> tuple[float, float]:
    """The P, D the line ``"kind: P = ... N/m, D = ... N s/m"`` of ``title`` gives."""
    lines = [line for line in title.splitlines() if line.startswith(f"{kind}: ")]
    assert len(lines) == 1, (kind, title)
    m = re.fullmatch(rf"{re.escape(kind)}: P = (\S+) N/m, D = (\S+) N s/m", lines[0])
    assert m is not None, lines[0]
    return float(m.group(1)), float(m.group(2))


def _rows_of(rep: Reproduction, case: str) -> list[Table2Row]:
    rows = [r for r in rep.rows if r.case == case]
    assert rows
    return rows


def test_bode_draws_the_target_below_every_measured_line(any_reproduction: Reproduction
                                                         ) -> None:
    fig = any_reproduction.figures["bode_impedance.png"]
    for case, _, _ in TABLE2_CASES:
        kinds = [r.controller for r in _rows_of(any_reproduction, case)]
        for part in ("magnitude", "phase"):
            ax = _by_gid(fig, f"{case}/{part}")
            (target,) = _lines(ax, f"{case}/target")
            measured = [line for kind in kinds for line in _lines(ax, f"{case}/{kind}")]
            assert len(measured) == len(kinds)
            assert all(target.get_zorder() < line.get_zorder() for line in measured)
            order = ax.get_lines()
            assert all(order.index(target) < order.index(line) for line in measured)
            assert target.get_linestyle() == "--" and target.get_alpha() < 1.0


def test_bode_names_the_nyquist_frequency(any_reproduction: Reproduction) -> None:
    fig = any_reproduction.figures["bode_impedance.png"]
    assert any_reproduction.rows[0].design.Ts == 1e-3
    for case, _, _ in TABLE2_CASES:
        ax = _by_gid(fig, f"{case}/magnitude")
        legend = [t.get_text() for t in ax.get_legend().get_texts()]
        assert "Nyquist 500 Hz" in legend and "target" in legend
        (nyquist,) = _lines(ax, f"{case}/nyquist")
        assert nyquist.get_label() == "Nyquist 500 Hz"
        assert list(nyquist.get_xdata()) == [500.0, 500.0]


@pytest.mark.parametrize("name", ["bode_impedance.png", "fig4_ellipsoids.png"])
def test_titles_give_each_controllers_P_and_D(any_reproduction: Reproduction,
                                              name: str) -> None:
    fig = any_reproduction.figures[name]
    for case, _, _ in TABLE2_CASES:
        gid = f"{case}/magnitude" if name.startswith("bode") else case
        title = _by_gid(fig, gid).get_title()
        rows = _rows_of(any_reproduction, case)
        assert title.count("P = ") == title.count("D = ") == len(rows)
        for r in rows:
            c = r.design.require_controller()
            assert c.P is not None and c.D is not None
            P_, D_ = _gains_in(title, r.controller)
            assert P_ == pytest.approx(c.P, rel=1e-3, abs=0.5)
            assert D_ == pytest.approx(c.D, rel=1e-3, abs=0.5)


@pytest.mark.parametrize("name", ["bode_impedance.png", "fig4_ellipsoids.png"])
def test_titles_name_the_actuator_without_reprs(any_reproduction: Reproduction,
                                                name: str) -> None:
    fig = any_reproduction.figures[name]
    params = any_reproduction.rows[0].design.sea
    suptitle = fig.get_suptitle()
    assert fg.actuator_label(params) in suptitle
    assert ("preset" in suptitle) == (params == P)
    for text in _texts(fig):
        assert not re.search(r"\b(SeaParams|Design|Controller|Table2Row|dict|mappingproxy)\("
                             r"|\{'|': |object at|\bNone\b|\bnan\b", text), text


def test_the_note_gives_the_actuator_of_the_design(any_reproduction: Reproduction) -> None:
    fig = any_reproduction.figures["fig4_ellipsoids.png"]
    params = any_reproduction.rows[0].design.sea
    note = "\n".join(t.get_text() for t in _by_gid(fig, "note").texts)
    for name in FIELDS:
        assert re.search(rf"^{name} *= {getattr(params, name):g} ", note, re.M), (name, note)


def test_ellipsoid_axes_are_scaled_to_the_data(any_reproduction: Reproduction) -> None:
    """Each panel's limits hold the data with a small margin (at most 1.5 times its
    range), and the desired line spans exactly the data's x range."""
    fig = any_reproduction.figures["fig4_ellipsoids.png"]
    for case, _, _ in TABLE2_CASES:
        ax = _by_gid(fig, case)
        kinds = [r.controller for r in _rows_of(any_reproduction, case)]
        data = [line for kind in kinds for line in _lines(ax, f"{case}/{kind}")]
        assert len(data) == len(kinds)
        x = np.concatenate([line.get_xdata() for line in data])
        f = np.concatenate([line.get_ydata() for line in data])
        for (lo, hi), values in ((ax.get_xlim(), x), (ax.get_ylim(), f)):
            assert lo < np.min(values) and np.max(values) < hi
            assert hi - lo <= 1.5 * (np.max(values) - np.min(values))
        (desired,) = _lines(ax, f"{case}/desired")
        xd = desired.get_xdata()
        assert min(xd) == pytest.approx(np.min(x)) and max(xd) == pytest.approx(np.max(x))


def test_seff_2k_renders_the_target_at_1_hz() -> None:
    design = tuned("seff-spring", P, 2 * P.k)
    w = np.array([2 * np.pi * 1.0])
    ratio = sampled_impedance(design, w)[0] / fg.target_impedance(design, w)[0]
    assert abs(ratio) == pytest.approx(1.0, abs=0.03)
    assert abs(math.degrees(np.angle(ratio))) < 3.0


def test_bic_05k_misses_the_target_near_the_spring_mode() -> None:
    # the data can disagree with the target: BIC at 0.5k cannot render it as SEFF does
    # (the tuner's best: about 10 % off near the spring mode, SEFF within 0.1 %)
    bic = tuned("bic", P, 0.5 * P.k)
    seff = tuned("seff-spring", P, 0.5 * P.k)
    w = 2 * np.pi * np.linspace(6.0, 10.0, 9)

    def worst(design: Design) -> float:
        ratio = sampled_impedance(design, w) / fg.target_impedance(design, w)
        return float(np.max(np.abs(ratio - 1.0)))

    assert worst(bic) > 0.05 > 0.005 > worst(seff)


@pytest.mark.parametrize(("kind", "kf", "bf"), [("SEFF", 2.0, None), ("BIC", 0.5, None),
                                                 ("SEFF", 0.5, 0.5)])
def test_rendered_impedance_equals_the_simulated_sine(kind: str, kf: float,
                                                     bf: float | None) -> None:
    """The analytic loop against the simulation of a 3 Hz sine (ideal sensors, NumPy)."""
    design = tuned_design(Design(P, case_controller(kind, P, kf, bf)))
    fr = 3.0
    scenario = sim.Scenario(duration=4.0,
                            sensors=Sensors(encoder_step=0.0, load_encoder_step=0.0,
                                            accel_variance=0.0),
                            force=lambda t: np.sin(2 * np.pi * fr * t))
    res = sim.simulate(design, scenario, backend="numpy")
    half = len(res.t) // 2  # 2 s = 6 periods of steady state
    e = np.exp(-2j * np.pi * fr * res.t[half:])
    measured = -np.mean(res.f_ext[half:] * e) / np.mean(res.x[half:, 2] * e)
    analytic = sampled_impedance(design, np.array([2 * np.pi * fr]))[0]
    # the simulation takes f_ext at each 0.1 ms sub-step's midpoint (second order: (w h)^2
    # ~ 4e-6), sampled_impedance integrates the sinusoid exactly; the 2 s window of the
    # measurement adds ~1e-5 (leftover transient). Holding each sub-step's first value
    # instead fails this by two orders of magnitude (a delay of h/2).
    assert abs(measured - analytic) < 5e-5 * abs(analytic)


def test_target_impedance_is_the_voigt_model_with_the_load_mass() -> None:
    voigt = Design(P, Controller("seff-voigt", 1000.0, 3.0, 0.0, 0.0))
    T = fg.target_impedance(voigt, np.array([2.0]))[0]
    assert T == pytest.approx(P.M_l * 2j + 3.0 + 1000.0 / 2j)
    spring = Design(P, Controller("seff-spring", 1000.0, None, 0.0, 0.0))
    assert fg.target_impedance(spring, np.array([2.0]))[0].real == pytest.approx(P.B_l)


def test_ellipsoid_figure_labels_an_unstable_run(tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """An unstable run is drawn (its finite part) and labelled "unstable" in its panel's
    legend, without setting the axis limits; a stable one gets the stiffness it
    identifies."""
    n = 50
    x = np.zeros((n, 4))
    x[:, 3] = np.linspace(-1.0, 1.0, n)  # diverging: 1000 mm, before NaN
    x[25:] = np.nan
    bad = sim.SimResult(t=np.arange(n, dtype=np.float64) * 1e-3, x=x, xdd_l=np.zeros(n),
                        f_ext=np.ones(n), u=np.zeros(n), status=np.full(n, -1, dtype=np.int64),
                        y=np.zeros((n, 2)))
    rng = np.random.default_rng(0)
    good_x = np.zeros((n, 4))
    good_x[:, 3], good_x[:, 2] = 1e-3 * rng.normal(size=n), 1e-2 * rng.normal(size=n)
    xdd = 0.1 * rng.normal(size=n)
    good = sim.SimResult(t=np.arange(n, dtype=np.float64) * 1e-3, x=good_x, xdd_l=xdd,
                         f_ext=-(2000.0 * good_x[:, 3] + 5.0 * good_x[:, 2] + 0.4 * xdd),
                         u=np.zeros(n), status=np.zeros(n, dtype=np.int64), y=np.zeros((n, 2)))
    runs = {"k/SEFF": bad, "k/BIC": good}
    labels = fg.ellipsoid_labels(runs, P)
    assert labels["k/SEFF"] == "SEFF: unstable"
    assert labels["k/BIC"] == "BIC: $k_{bic}$ = 2000 N/m"
    assert labels["k/desired"] == f"desired: $k_{{des}}$ = {P.k:.0f} N/m"
    assert "k/BIC-AF" not in labels and "0.5k/SEFF" not in labels
    # the figure draws exactly these legends (captured as it is saved)
    legends: list[list[str]] = []
    save = matplotlib.figure.Figure.savefig

    def capture(fig: Any, *args: Any, **kwargs: Any) -> Any:
        legends.extend([t.get_text() for t in ax.get_legend().get_texts()]
                       for ax in fig.axes if ax.get_legend() is not None)
        return save(fig, *args, **kwargs)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", capture)
    path = fg.ellipsoid_figure(runs, P, tmp_path / "f.png")
    assert matplotlib.image.imread(path).shape[0] > 400
    assert len(legends) == 5  # one per Table-2 case
    assert legends[1] == [labels["k/BIC"], labels["k/SEFF"], labels["k/desired"]]
    assert legends[0] == [labels["0.5k/desired"]]
    # the limits and the desired line are the stable run's (the only one), small margins
    assert fg.X_MARGINS == (0.05, 0.05) and fg.Y_MARGINS == (0.05, 0.25)
    ax = _by_gid(fg.build_ellipsoid_figure(runs, P), "k")
    x_mm = 1e3 * good_x[:, 3]
    lo, hi = float(np.min(x_mm)), float(np.max(x_mm))
    assert ax.get_xlim() == pytest.approx((lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo)))
    f = good.f_ext
    assert ax.get_ylim() == pytest.approx((np.min(f) - 0.05 * np.ptp(f),
                                           np.max(f) + 0.25 * np.ptp(f)))
    (desired,) = _lines(ax, "k/desired")
    assert list(desired.get_xdata()) == pytest.approx([lo, hi])
    assert list(desired.get_ydata()) == pytest.approx([-P.k * lo * 1e-3, -P.k * hi * 1e-3])
    (unstable,) = _lines(ax, "k/SEFF")
    assert len(unstable.get_xdata()) == 25  # its finite part, drawn
    # a panel without runs: the desired line over +-1 mm, default limits
    (empty,) = _lines(_by_gid(fg.build_ellipsoid_figure(runs, P), "2k"), "2k/desired")
    assert list(empty.get_xdata()) == [-1.0, 1.0]


def test_cli_reproduce_rejects_a_file_as_out(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "taken"
    target.write_text("x")
    assert main(["reproduce", "--out", str(target)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("sea-codegen: error: --out")


def test_cli_reproduce_never_replaces_a_users_table(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    """--out DIR holding notes named table2.md (or a table2.json of another's) is refused in
    one line before the run, the file as it was (it was overwritten silently); the files a
    reproduction wrote are replaced."""
    from sea_codegen.analysis import reproduce

    (tmp_path / "table2.md").write_text(reproduce.TITLE + "\n\n| case |\n")
    (tmp_path / "table2.json").write_text('{"rows": []}\n')
    assert reproduce.foreign_files(tmp_path) == []
    for name, text in (("table2.md", "my notes\n"), ("table2.json", '{"mine": 1}\n')):
        keep = (tmp_path / name).read_text()
        (tmp_path / name).write_text(text)
        assert reproduce.foreign_files(tmp_path) == [tmp_path / name]
        assert main(["reproduce", "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"holds {name}, which reproduce did not write" in err[0]
        assert (tmp_path / name).read_text() == text
        (tmp_path / name).write_text(keep)


def test_cli_reproduce_help_has_units_and_an_example(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["reproduce", "--help"]) == 0
    out = capsys.readouterr().out
    assert "N s/m" in out and "sea-codegen reproduce --out results" in out


def test_a_row_not_tuned_is_marked_in_the_markdown_and_left_out_of_the_bode() -> None:
    """A Table-2 row that could not be tuned (no run, P and D unset): table2.md says "not
    tunable" and gives its reason below the table; the Bode figure, which needs a tuning
    (it raised a GainError), leaves the row out and its title says so; so does Fig. 4's."""
    ok = tuned_design(Design(P, case_controller("SEFF", P, 2.0, None)))
    untuned = Design(P, case_controller("BIC-AF", P, 2.0, None))
    nan = math.nan
    why = "BIC-AF cannot render k_des = 7716 N/m stably: no tuning keeps it stable"
    rows = [Table2Row("2k", "BIC-AF", nan, nan, nan, False, nan, untuned, reason=why),
            Table2Row("2k", "SEFF", -0.1, 1.0, 0.5, True, 2.6, ok)]
    md = rp.table2_markdown(rows)
    assert ("| 2k | BIC-AF | n/a | n/a | n/a | 5.97 | 26.43 | -12.10 | n/a | not tunable |"
            in md)
    assert "| 2k | SEFF | -0.10 | 1.00 | 0.50 | -0.62 | -14.00 | -13.21 | 2.600 | yes |" in md
    assert md.endswith(f"\n\n- 2k BIC-AF: not tunable, not simulated: {why}\n")
    mag = _by_gid(fg.build_bode_figure(rows), "2k/magnitude")
    assert _lines(mag, "2k/SEFF") and not _lines(mag, "2k/BIC-AF")
    assert "BIC-AF: not tunable" in mag.get_title()
    ax = _by_gid(fg.build_ellipsoid_figure({}, P, rows), "2k")
    assert "BIC-AF: not tunable" in ax.get_title()


def test_the_markdown_names_a_sensor_set_and_its_loop() -> None:
    """Issue 27: table2.md of a design on another sensor set names the set (and, run on the
    NumPy reference, says so); the paper's set keeps the text of before."""
    from sea_codegen.design import NoiseSpec

    est = NoiseSpec(sensors=("motor_encoder", "load_encoder"))
    d = Design(P, case_controller("SEFF", P, 2.0, None), est)
    rows = [Table2Row("2k", "SEFF", -0.1, 1.0, 0.5, True, 2.6, d)]
    md = rp.table2_markdown(rows, "numpy")
    assert "the NumPy reference of the step in the loop" in md
    assert "SEFF reads the sensors motor encoder + load encoder (y = [x_m_enc [m]" in md
    paper = rp.table2_markdown([Table2Row("2k", "SEFF", -0.1, 1.0, 0.5, True, 2.6,
                                          d.replace(estimator=NoiseSpec()))])
    assert "generated C in the loop." in paper and "SEFF reads" not in paper
