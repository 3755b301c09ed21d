"""The baked designs of the committed generated steps (the simulation preset), built once
per test process: the tests of the C against the reference share them."""

from __future__ import annotations

import functools

from sea_codegen.design import Design
from sea_codegen.numeric import baked
from sea_codegen.numeric.steps import BicDesign, StepDesign
from sea_codegen.params import SeaParams


@functools.cache
def seff_design(name: str) -> StepDesign:
    """The design of the generated SEFF step ``name`` (``seff_spring``, ``seff_voigt_f32``,
    ...: Voigt if the name says so), its matrices, gate and counts."""
    return baked.seff_step(Design(SeaParams.preset("simulation")), voigt="voigt" in name)


@functools.cache
def bic_design() -> BicDesign:
    """The design of the generated BIC step (both precisions)."""
    return baked.bic_step(Design(SeaParams.preset("simulation")))
