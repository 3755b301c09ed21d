"""Identify an actuator from a log (``sea-codegen identify``): the five parameters of the
two-mass model (1), with standard errors and the fit quality (docs/identification.md).

The modules, in the order the method uses them:

* :mod:`~sea_codegen.analysis.identify.log` — read a log and check it (:func:`read_log`);
* :mod:`~sea_codegen.analysis.identify.response` — the response of the sampled two-mass
  model the fit drives;
* :mod:`~sea_codegen.analysis.identify.spectra` — Welch spectra, the informative band, the
  checks that the data can identify the actuator, the initial guess;
* :mod:`~sea_codegen.analysis.identify.fit` — the output-error fit and its statistics;
* :mod:`~sea_codegen.analysis.identify.result` — :class:`Identification` and
  :class:`OutputFit`, what an identification returns;
* :mod:`~sea_codegen.analysis.identify.actuator` — :func:`identify_log` and
  :func:`identify_file`, the method from log to result;
* :mod:`~sea_codegen.analysis.identify.figure` — the measured against the fitted responses
  (:func:`fit_figure`).

This package hands on the public names of its modules. The command over it is
:mod:`sea_codegen.cli.identify`: the same thing at two levels, the method here and its
options and printing there. (The impedance a simulated run renders is fitted by
:func:`sea_codegen.sim.run.fit_impedance`, not here.)
"""

from __future__ import annotations

from sea_codegen.analysis.identify.actuator import HOLDOUT, identify_file, identify_log
from sea_codegen.analysis.identify.figure import fit_figure
from sea_codegen.analysis.identify.log import IdLog, parse_columns, read_log
from sea_codegen.analysis.identify.result import Identification, OutputFit

__all__ = ["HOLDOUT", "IdLog", "Identification", "OutputFit", "fit_figure", "identify_file",
           "identify_log", "parse_columns", "read_log"]
