"""Tests of :mod:`sea_codegen.kinds`: the two actuator kinds and their vocabulary."""

from __future__ import annotations

import math

import pytest

from sea_codegen.kinds import KINDS, LINEAR, PARAMETERS, ROTARY, kind_named, unit_help
from sea_codegen.params import UNITS


def test_linear_is_the_papers_vocabulary() -> None:
    assert LINEAR.units == UNITS == {"M_m": "kg", "B_m": "N s/m", "M_l": "kg",
                                     "B_l": "N s/m", "k": "N/m"}
    assert LINEAR.params == PARAMETERS
    text = "least squares -f_ext = k x_l + b xdot_l + M xddot_l; u = f_m [N], a_l, x_m_enc"
    assert LINEAR.words(text) is text  # the identity, not a copy that might differ
    assert LINEAR.travel == 1.0


def test_rotary_units_and_names() -> None:
    assert ROTARY.units == {"M_m": "kg m^2", "B_m": "N m s/rad", "M_l": "kg m^2",
                            "B_l": "N m s/rad", "k": "N m/rad"}
    assert ROTARY.params == ("J_m", "b_m", "J_l", "b_l", "k")
    assert (ROTARY.force, ROTARY.position, ROTARY.velocity, ROTARY.acceleration) == (
        "N m", "rad", "rad/s", "rad/s^2")
    assert ROTARY.travel == pytest.approx(20 * math.pi)  # 10 turns


def test_words_replaces_whole_identifiers_only() -> None:
    text = "-f_ext = k x_l + b xdot_l + M xddot_l (x_lr, xdot_lr; my_x_l, x_l2, a_l)"
    assert ROTARY.words(text) == ("-tau_ext = k theta_l + b omega_l + M alpha_l "
                                  "(theta_lr, omega_lr; my_x_l, x_l2, alpha_l)")
    assert ROTARY.words("f_ext_hat, x_m_enc, M_m, B_l") == "tau_ext_hat, theta_m_enc, J_m, b_l"


def test_state_and_gain_units() -> None:
    assert [LINEAR.state_unit(n) for n in ("xdot_m", "x_m", "f_ext", "fdot_ext")] == [
        "m/s", "m", "N", "N/s"]
    assert [ROTARY.gain_unit(n) for n in ("xdot_l", "x_l", "f_ext", "fdot_ext", "xddot_lr",
                                          "xdddot_lr")] == [
        "N m s/rad", "N m/rad", "1", "s", "kg m^2", "kg m^2 s"]
    assert ROTARY.squared("N m") == "(N m)^2" and LINEAR.squared("N") == "N^2"


def test_kinds_by_name_equal_and_hashable() -> None:
    assert kind_named("rotary") is ROTARY and KINDS["linear"] is LINEAR
    assert LINEAR != ROTARY and {LINEAR: 1, ROTARY: 2}[ROTARY] == 2
    for bad in ("Rotary", "angular", 3):
        with pytest.raises(ValueError, match="kind must be one of 'linear', 'rotary'"):
            kind_named(bad)  # type: ignore[arg-type]


def test_kinds_pickle_and_copy_to_themselves() -> None:
    """A kind (and an actuator carrying one) crosses a process boundary, e.g. to the workers
    of Table 2 or the tuner, as the same kind, and copies deeply."""
    import copy
    import dataclasses
    import pickle

    from sea_codegen.params import SeaParams

    assert pickle.loads(pickle.dumps(ROTARY)) is ROTARY
    joint = SeaParams.preset("walkman-2300")
    assert pickle.loads(pickle.dumps(joint)) == joint
    # and through the dataclass helpers that copy every field (Table 2 rows compare so)
    assert copy.deepcopy(joint) == joint
    assert dataclasses.astuple(joint)[:5] == tuple(joint.as_dict().values())


def test_unit_help_gives_both_kinds() -> None:
    assert unit_help("stiffness") == "N/m (N m/rad for a rotary joint)"
    assert unit_help("force") == "N (N m for a rotary joint)"
    assert unit_help("position") == "m (rad for a rotary joint)"
