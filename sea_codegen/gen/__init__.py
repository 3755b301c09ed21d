"""Generated Python: the derived formulas the numeric layers evaluate, without SymPy.

Every module of this folder except this one is *generated* by
:mod:`sea_codegen.derive.formulas` (``make derive``, or ``sea-codegen derive --formulas
sea_codegen``) from the SymPy derivations, and committed like the C of ``generated/``; do
not edit them by hand. ``tests/test_formulas.py`` regenerates them and compares them byte
for byte (``pytest --update-golden`` rewrites them).

* :mod:`sea_codegen.gen.model_formulas` -- the plant (2), the augmented models (8) and
  their variants, the load's acceleration (1), from :mod:`sea_codegen.model`;
* :mod:`sea_codegen.gen.seff_formulas` -- the SEFF gains (15) and (17), from
  :mod:`sea_codegen.derive.seff`;
* :mod:`sea_codegen.gen.law_formulas` -- the SEFF reference gains and reference motion,
  the BIC / BIC-AF gains and reference gains, the target impedance, and the names of
  states, signals and tunings, from :mod:`sea_codegen.derive.tracking`,
  :mod:`sea_codegen.derive.bic` and :mod:`sea_codegen.derive.seff`.

The folder belongs to the ground layer (beside :mod:`sea_codegen.model` and
:mod:`sea_codegen.params`): the generated modules import nothing of ``sea_codegen`` (only
``typing``), so any layer may evaluate them. All arguments and results are in SI units.
"""
