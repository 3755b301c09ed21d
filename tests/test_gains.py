"""Numeric SEFF gains: they render the target and bad input raises GainError."""

from __future__ import annotations

import numpy as np
import pytest

from sea_codegen import model as m
from sea_codegen.errata.crosscheck import state_feedback_impedance
from sea_codegen.errors import GainError
from sea_codegen.numeric.gains import seff_gains
from sea_codegen.params import SeaParams


@pytest.mark.parametrize("preset", ["simulation", "experiment"])
@pytest.mark.parametrize("kd_factor", [0.5, 1.0, 2.0])
@pytest.mark.parametrize("b_factor", [None, 0.5, 2.0])
def test_gains_render_target(preset: str, kd_factor: float, b_factor: float | None) -> None:
    p = SeaParams.preset(preset)
    kd = kd_factor * p.k
    b = None if b_factor is None else b_factor * p.B_l
    g = seff_gains(p, kd, P=4000.0, D=60.0, b_des=b)
    assert g.law.name == ("seff-spring" if b is None else "seff-voigt")
    point = m.param_subs(p.as_dict())
    w = 1j * np.logspace(-1, 3.5, 25)
    got = state_feedback_impedance(g.K, point, w)
    want = p.M_l * w + (p.B_l if b is None else b) + kd / w
    assert np.max(np.abs(got - want) / np.abs(want)) < 1e-9
    assert np.all(g.poles.real < 0)


def test_json_shape() -> None:
    g = seff_gains(SeaParams.preset("simulation"), 7716.0, 4000.0, 60.0)
    d = g.as_json_dict()
    assert list(d) == ["law", "state", "K", "reference", "K_r", "k_des", "b_des", "params",
                       "convention", "reference_convention"]
    assert d["reference"] == ["x_lr", "xdot_lr", "xddot_lr"] and len(d["K_r"]) == 3
    assert d["state"] == ["xdot_m", "x_m", "xdot_l", "x_l", "f_ext"]
    assert d["b_des"] is None and d["convention"] == "u = -K @ x_e"
    assert len(d["K"]) == 5


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"k_des": 0.0}, "k_des must be > 0"),
        ({"k_des": float("nan")}, "k_des must be finite"),
        ({"P": float("inf")}, "P must be finite"),
        ({"b_des": -1.0}, "b_des must be >= 0"),
        ({"D": -100.0}, "increase D"),
        ({"P": -5000.0}, "increase P"),
    ],
)
def test_bad_input(kwargs: dict[str, float], match: str) -> None:
    args: dict[str, float] = {"k_des": 7716.0, "P": 4000.0, "D": 60.0}
    args.update(kwargs)
    with pytest.raises(GainError, match=match):
        seff_gains(SeaParams.preset("simulation"), **args)  # type: ignore[arg-type]
