"""Tuning: the P, D (and, when no P, D holds over a box of model errors, the free gains)
that make the implemented loop render the impedance asked for (``sea-codegen tune``,
``sea-codegen robustness``, and the default tuning of every simulation).

The subpackage, by what each module does:

- :mod:`~sea_codegen.analysis.tuning.tuner`: the fidelity tuner, a
  :class:`~sea_codegen.analysis.tuning.tuner.Tuner` with a method per stage (grid, local
  search, noise stage, dense check, free-gains fallback), :func:`tune`,
  :func:`tuned_design`, :func:`tuned` over it, and :func:`tune_request`, the one call of
  ``sea-codegen tune``;
- :mod:`~sea_codegen.analysis.tuning.outcome`: what one tuning returns
  (:class:`TuneResult`) and the sentence of a refusal;
- :mod:`~sea_codegen.analysis.tuning.fallback`: the free-gains fallback of
  ``sea-codegen tune`` (the robustness search continued from smaller boxes);
- :mod:`~sea_codegen.analysis.tuning.robust` and
  :mod:`~sea_codegen.analysis.tuning.families`: the robustness search (``sea-codegen
  robustness``), its design families and the believed parameter sets of a box;
- :mod:`~sea_codegen.analysis.tuning.region`: the tuner's search region as a picture
  (``tune --plot``; imports Matplotlib when drawn).

This face re-exports the tuner's public names (``sea_codegen.analysis.tuning.tune`` and
the others as before the subpackage).
"""

from __future__ import annotations

from sea_codegen.analysis.fidelity import (
    DEFAULT_BAND_HZ,
    f_motor_bounds,
    target_impedance,
    worst_error,
)
from sea_codegen.analysis.tuning.outcome import Limits, TuneResult, refusal_reason
from sea_codegen.analysis.tuning.tuner import (
    FIDELITY_SLACK,
    GAIN_MARGIN,
    PSD_FACTOR_BOUNDS,
    ZETA_BOUNDS,
    NoiseBudget,
    TuneAnswer,
    TuneOptions,
    Tuner,
    tune,
    tune_request,
    tuned,
    tuned_design,
)
from sea_codegen.numeric.gains import default_tuning
from sea_codegen.params import box_corners

__all__ = ["DEFAULT_BAND_HZ", "FIDELITY_SLACK", "GAIN_MARGIN", "PSD_FACTOR_BOUNDS",
           "ZETA_BOUNDS", "Limits", "NoiseBudget", "TuneAnswer", "TuneOptions", "TuneResult",
           "Tuner", "box_corners", "default_tuning", "f_motor_bounds", "refusal_reason",
           "target_impedance", "tune", "tune_request", "tuned", "tuned_design",
           "worst_error"]
