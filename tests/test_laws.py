"""The laws (sea_codegen/laws.py): one place says what each law is, and every layer agrees.

Each property of a :class:`Law` is held against what another layer computes for it on its
own: the state against the Kalman-filter model and the derived gains' state, the tuning
against the C step's gain arguments, the C prefix against the generated files, the kind
against Table 2's columns.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from sea_codegen.design import Controller, Design
from sea_codegen.errors import ParameterError
from sea_codegen.gen import law_formulas
from sea_codegen.laws import (
    BIC,
    BIC_AF,
    LAW_NAMES,
    LAWS,
    SEFF_SPRING,
    SEFF_VOIGT,
    BakedStep,
    Law,
    Step,
    TunableStep,
    law_named,
    seff_law,
)
from sea_codegen.numeric import baked
from sea_codegen.numeric.gains import seff_gains
from sea_codegen.numeric.steps import design_bic_step, design_step
from sea_codegen.params import SeaParams
from sea_codegen.reference import BicReference, ReferenceStep

GENERATED = Path(__file__).resolve().parent.parent / "generated"
SEA = SeaParams.preset("simulation")


def test_the_four_laws_of_the_paper() -> None:
    assert LAW_NAMES == ("seff-spring", "seff-voigt", "bic", "bic-af")
    assert [law.kind for law in LAWS.values()] == ["SEFF", "SEFF", "BIC", "BIC-AF"]
    assert all(law_named(name) is law for name, law in LAWS.items())
    assert law_named(BIC) is BIC
    assert str(SEFF_VOIGT) == "seff-voigt"
    assert seff_law(True) is SEFF_VOIGT and seff_law(False) is SEFF_SPRING


@pytest.mark.parametrize("bad", ["seff", "SEFF-spring", "", 3, None])
def test_a_name_that_is_no_law_is_refused_with_the_list(bad: object) -> None:
    with pytest.raises(ParameterError, match="law must be one of seff-spring, seff-voigt, "
                                             "bic, bic-af"):
        law_named(bad)  # type: ignore[arg-type]


@pytest.mark.parametrize("law", [SEFF_SPRING, SEFF_VOIGT])
def test_seff_state_is_the_filter_state_and_the_gains_state(law: Law) -> None:
    step = design_step(SEA, law)
    assert law.state == step.state
    assert law.state == (law_formulas.VOIGT_STATE if law.voigt else law_formulas.SPRING_STATE)
    g = seff_gains(SEA, 2 * SEA.k, 4000.0, 60.0, SEA.B_l if law.voigt else None)
    assert g.law is law and g.state == law.state and len(g.K) == len(law.state)


def test_bic_laws_have_no_estimator_state() -> None:
    assert BIC.state == () and BIC_AF.state == ()
    assert not BIC.estimator and not BIC_AF.estimator
    assert BIC_AF.acceleration_feedforward and not BIC.acceleration_feedforward


@pytest.mark.parametrize("law", [SEFF_SPRING, SEFF_VOIGT])
def test_tuning_and_prefix_are_those_of_the_generated_step(law: Law) -> None:
    step = design_step(SEA, law.name)
    assert step.law is law and step.name == law.c_prefix and step.gain_args == law.tuning
    header = (GENERATED / f"{law.c_prefix}_api.h").read_text(encoding="utf-8")
    assert f"{law.c_prefix}_step(" in header
    assert f"{law.c_prefix.upper()}_N_TUNING {len(law.tuning)}\n" in header
    assert f"{law.c_prefix.upper()}_N {len(law.state)}\n" in header


def test_bic_prefix_is_the_generated_bic_step() -> None:
    assert BIC.c_prefix == BIC_AF.c_prefix == "bic"
    assert "int bic_step(" in (GENERATED / "bic_api.h").read_text(encoding="utf-8")


def test_design_step_refuses_a_bic_law() -> None:
    with pytest.raises(ParameterError, match="SEFF law, not for bic-af"):
        design_step(SEA, BIC_AF)


def test_a_name_and_its_law_give_one_cached_step() -> None:
    assert design_step(SEA, "seff-voigt") is design_step(SEA, SEFF_VOIGT)


@pytest.mark.parametrize("law", list(LAWS.values()))
def test_controller_reads_a_name_and_keeps_the_law(law: Law) -> None:
    b_des = None if law.b_des == "refused" else SEA.B_l
    c = Controller(law.name, 2 * SEA.k, b_des=b_des)
    assert c.law is law and c.is_seff is law.estimator and c.kind == law.kind
    assert dataclasses.replace(c, k_des=SEA.k).law is law


def test_b_des_follows_the_law() -> None:
    with pytest.raises(ParameterError, match="law 'seff-voigt' needs b_des"):
        Controller(SEFF_VOIGT, SEA.k)
    with pytest.raises(ParameterError, match="law 'seff-spring' renders a pure spring"):
        Controller(SEFF_SPRING, SEA.k, b_des=1.0)
    for law in (BIC, BIC_AF):
        assert Controller(law, SEA.k).b_des is None
        assert Controller(law, SEA.k, b_des=1.0).b_des == 1.0


def test_free_gains_only_where_the_law_allows() -> None:
    assert Controller(SEFF_SPRING, SEA.k, force_gain=0.5).free_gains
    for law in (SEFF_VOIGT, BIC, BIC_AF):
        with pytest.raises(ParameterError, match="options of law 'seff-spring', not of"):
            Controller(law, SEA.k, b_des=1.0, force_gain=0.5)


def test_bic_af_switch_reaches_the_tuning_vector() -> None:
    on = Controller(BIC_AF, SEA.k, P=1.0, D=1.0).bic_tuning(SEA)
    off = Controller(BIC, SEA.k, P=1.0, D=1.0).bic_tuning(SEA)
    assert on[-1] == 1.0 and off[-1] == 0.0


def test_references_are_tunable_steps() -> None:
    seff = ReferenceStep(design_step(SEA, SEFF_SPRING))
    bic = BicReference(design_bic_step(SEA, 1e-3))
    for step in (seff, bic):
        assert isinstance(step, Step) and isinstance(step, TunableStep)
    assert np.array_equal(seff.state(), np.zeros(5))
    seff.x_pred[0] = 1.0
    assert seff.state()[0] == 1.0 and seff.state() is not seff.x_pred


def test_an_object_without_state_is_no_step() -> None:
    class OnlyStep:
        def step(self, y: object, K: object, u_max: float, r: object = None) -> tuple[int]:
            return (0,)

    assert not isinstance(OnlyStep(), Step)


def test_design_gains_follow_the_law() -> None:
    d = Design(SEA, Controller("seff-voigt", 2 * SEA.k, b_des=SEA.B_l, P=4000.0, D=60.0))
    assert len(baked.gains(d)) == len(SEFF_VOIGT.state)
    assert baked.seff_step(d).law is SEFF_VOIGT


def test_a_law_compared_with_a_name_is_refused() -> None:
    with pytest.raises(TypeError, match=r"compare law\.name"):
        _ = SEFF_VOIGT == "seff-voigt"
    with pytest.raises(TypeError, match=r"compare law\.name"):
        _ = "bic" == BIC
    assert SEFF_VOIGT != BIC and SEFF_VOIGT == law_named("seff-voigt")
    assert len({SEFF_SPRING, SEFF_VOIGT, BIC, BIC_AF, law_named("bic")}) == 4


@pytest.mark.parametrize("law", list(LAWS.values()))
def test_reference_is_the_steps(law: Law) -> None:
    step = design_step(SEA, law) if law.estimator else design_bic_step(SEA, 1e-3)
    assert law.reference == step.reference
    header = (GENERATED / f"{law.c_prefix}_api.h").read_text(encoding="utf-8")
    assert f"{law.c_prefix.upper()}_N_REF {len(law.reference)}\n" in header


def test_both_step_designs_are_baked_steps() -> None:
    for d in (design_step(SEA, SEFF_SPRING), design_step(SEA, SEFF_VOIGT),
              design_bic_step(SEA, 1e-3)):
        assert isinstance(d, BakedStep)
        assert d.n_ref == len(d.reference) and d.params == SEA and d.Ts == 1e-3
    assert not isinstance(SEA, BakedStep)


@pytest.mark.parametrize("law", list(LAWS.values()))
def test_gain_formula_is_what_the_gains_evaluate(law: Law) -> None:
    p = list(SEA.as_dict().values())
    if law.estimator:
        b_des = [SEA.B_l] if law.voigt else []
        K = law.gain_formula(*p, 2 * SEA.k, 4000.0, 60.0, *b_des)
        g = seff_gains(SEA, 2 * SEA.k, 4000.0, 60.0, *b_des)
        assert np.array_equal(np.asarray(K, dtype=float), g.K)
    else:
        c = Controller(law, SEA.k, P=4000.0, D=60.0)
        tuning = c.bic_tuning(SEA)
        K = np.asarray(law.gain_formula(*p, *tuning), dtype=float).reshape(-1)
        assert np.array_equal(K, baked.gains(Design(SEA, c)))
