"""The generated C of a design, compiled and loaded: what simulations run.

:func:`load_design_step` finds the folder of a design's C
(:func:`sea_codegen.codegen.paths.generated_dir_for`: the committed ``generated/`` for the
paper's design, else a folder of the build cache keyed by what the C bakes in and by the
generator's fingerprint, generated on first use) and compiles and loads its step there
(:mod:`sea_codegen.codegen.cbuild`). The folder and cache-key functions live in
:mod:`sea_codegen.codegen.paths` and are named here too.
"""

from __future__ import annotations

from typing import Literal

from sea_codegen.codegen import cbuild
from sea_codegen.codegen.paths import GENERATOR_PACKAGES as GENERATOR_PACKAGES
from sea_codegen.codegen.paths import fingerprint as fingerprint
from sea_codegen.codegen.paths import generated_dir_for as generated_dir_for
from sea_codegen.codegen.paths import generator_fingerprint as generator_fingerprint
from sea_codegen.codegen.paths import generator_sources as generator_sources
from sea_codegen.codegen.paths import paper_generated_dir as paper_generated_dir
from sea_codegen.design import Design
from sea_codegen.numeric import baked

Precision = Literal["double", "float"]


def load_design_step(design: Design, precision: Precision = "double"
                     ) -> cbuild.CStep | cbuild.CBicStep:
    """The compiled step of ``design``'s controller (SEFF spring or Voigt, or BIC /
    BIC-AF), a fresh state, ``precision`` ``"double"`` or ``"float"`` (the ``_f32``
    variant the microcontroller runs)."""
    c = design.require_controller()
    suffix = "_f32" if precision == "float" else ""
    folder = generated_dir_for(design)
    if c.is_seff:
        return cbuild.load_step(baked.seff_step(design).name + suffix, generated_dir=folder)
    return cbuild.load_bic_step("bic" + suffix, generated_dir=folder)
