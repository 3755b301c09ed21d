"""The Sec. 6 reproduction: Table 2 files, Fig. 4, the rendered impedance of the sampled loop."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import matplotlib.figure
import matplotlib.image
import numpy as np
import pytest

from sea_codegen.analysis import figures as fg
from sea_codegen.analysis.reproduce import write_reproduction
from sea_codegen.analysis.table2 import case_controller, table2
from sea_codegen.analysis.tuning import tuned, tuned_design
from sea_codegen.cli import main
from sea_codegen.derive.paper import table2 as paper_table2
from sea_codegen.numeric.design import Controller, Design
from sea_codegen.params import SeaParams
from sea_codegen.sim import run as sim
from sea_codegen.sim.loop import Sensors, sampled_impedance

P = SeaParams.preset("simulation")
FILES = ("table2.md", "table2.json", "fig4_ellipsoids.png", "bode_impedance.png")


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Path]]:
    out = tmp_path_factory.mktemp("results")
    messages: list[str] = []
    written = write_reproduction(out, seed=0, progress=messages.append)
    assert any("SEFF" in msg for msg in messages)
    return out, written


def test_writes_the_four_files(reproduction: tuple[Path, list[Path]]) -> None:
    out, written = reproduction
    assert [p.name for p in written] == list(FILES)
    for name in FILES:
        assert (out / name).is_file() and (out / name).stat().st_size > 0


@pytest.mark.parametrize("name", ["fig4_ellipsoids.png", "bode_impedance.png"])
def test_pngs_are_valid_images(reproduction: tuple[Path, list[Path]], name: str) -> None:
    img = matplotlib.image.imread(reproduction[0] / name)
    assert img.ndim == 3 and img.shape[2] in (3, 4)
    assert img.shape[0] > 400 and img.shape[1] > 800
    assert float(np.std(img[..., :3])) > 0.01  # not a blank canvas


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b)


def test_json_rows_match_simulate_table2(reproduction: tuple[Path, list[Path]]) -> None:
    data = json.loads((reproduction[0] / "table2.json").read_text())
    rows, _ = table2(Design(P), seed=0)
    expected = [r.as_json_dict() for r in rows]
    assert len(data["rows"]) == len(expected) == 13
    for got, want in zip(data["rows"], expected, strict=True):
        assert got.keys() == want.keys()
        assert all(_same(got[k], want[k]) for k in want), (got, want)


def test_markdown_has_every_row_next_to_the_paper(
        reproduction: tuple[Path, list[Path]]) -> None:
    text = (reproduction[0] / "table2.md").read_text()
    data = json.loads((reproduction[0] / "table2.json").read_text())
    table = [line for line in text.splitlines() if line.startswith("| ")]
    assert len(table) == 1 + 13
    for row, line in zip(data["rows"], table[1:], strict=True):
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[:2] == [row["case"], row["controller"]]
        assert float(cells[2]) == pytest.approx(row["k_err_pct"], abs=0.006)
        ref = paper_table2()[(row["case"], row["controller"])]
        assert [float(c) for c in cells[5:8]] == pytest.approx(list(ref), abs=1e-9)


def test_seff_2k_renders_the_target_at_1_hz() -> None:
    design = tuned("seff-spring", P, 2 * P.k)
    w = np.array([2 * np.pi * 1.0])
    ratio = sampled_impedance(design, w)[0] / fg.target_impedance(design, w)[0]
    assert abs(ratio) == pytest.approx(1.0, abs=0.03)
    assert abs(math.degrees(np.angle(ratio))) < 3.0


def test_bic_05k_misses_the_target_near_the_spring_mode() -> None:
    # the data can disagree with the target: BIC at 0.5k is 30-40 % off at 8-10 Hz
    design = tuned("bic", P, 0.5 * P.k)
    w = 2 * np.pi * np.array([9.0])
    ratio = sampled_impedance(design, w)[0] / fg.target_impedance(design, w)[0]
    assert abs(abs(ratio) - 1.0) > 0.2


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
    legend; a stable one gets the stiffness it identifies."""
    n = 50
    x = np.zeros((n, 4))
    x[:, 3] = np.linspace(-1e-3, 1e-3, n)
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


def test_cli_reproduce_rejects_a_file_as_out(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "taken"
    target.write_text("x")
    assert main(["reproduce", "--out", str(target)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("sea-codegen: error: --out")


def test_cli_reproduce_help_has_units_and_an_example(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["reproduce", "--help"]) == 0
    out = capsys.readouterr().out
    assert "N s/m" in out and "sea-codegen reproduce --out results" in out
