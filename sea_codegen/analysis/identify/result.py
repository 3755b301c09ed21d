"""The result of an identification (:mod:`sea_codegen.analysis.identify.actuator`): the
estimates with their standard errors, the fit quality of each output, and the parameter
file written from them. A module of its own so that the fit and the figure can both name
the result without importing each other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from sea_codegen.analysis.identify.response import NAMES
from sea_codegen.analysis.identify.space import BENCH_UNITS
from sea_codegen.design import Hardware
from sea_codegen.errors import IdentificationError, ParameterError
from sea_codegen.params import SeaParams

Array = npt.NDArray[np.float64]

Z95 = 1.959963984540054
"""The two-sided 95 % quantile of the normal distribution."""


@dataclass(frozen=True)
class OutputFit:
    """How well the fitted model reproduces one output.

    Attributes
    ----------
    name, unit : str
        ``"x_m"`` [m], ``"a_l"`` [m/s²] or ``"x_l"`` [m].
    noise : float
        [unit] RMS residual on the fitted part (the noise the weights assume).
    vaf_fit, vaf_holdout : float
        [%] variance accounted for, :math:`100(1 - var(y - \\hat y)/var(y))`.
    nrmse_fit, nrmse_holdout : float
        [%] :math:`100\\,rms(y - \\hat y) / rms(y - mean(y))`.
    """

    name: str
    unit: str
    noise: float
    vaf_fit: float
    vaf_holdout: float
    nrmse_fit: float
    nrmse_holdout: float

    def as_json_dict(self) -> dict[str, float | str]:
        return {"unit": self.unit, "noise": self.noise, "vaf_fit": self.vaf_fit,
                "vaf_holdout": self.vaf_holdout, "nrmse_fit": self.nrmse_fit,
                "nrmse_holdout": self.nrmse_holdout}


@dataclass(frozen=True)
class Identification:
    """The result of :func:`~sea_codegen.analysis.identify.actuator.identify_log` (SI units
    throughout).

    Attributes
    ----------
    params : SeaParams
        The estimates.
    stderr : dict of str to float
        Their standard errors (same units); the 95 % interval is ``± 1.96 stderr``.
    initial : dict of str to float
        The initial guess of the equation-error fit.
    correlation : numpy.ndarray
        The estimates' correlation matrix, order ``fitted``.
    outputs : tuple of OutputFit
        The fit quality of each output.
    nuisance : dict of str to float
        The constant motor-side force ``u_offset`` [N] and the offsets of a_l [m/s²]
        and x_l [m] that were fitted along.
    Ts : float
        [s] sample time.
    n_fit, n_holdout : int
        Samples fitted and held out.
    band_hz : (float, float)
        [Hz] the informative band of the fitted part.
    log : str
        The log's path.
    columns : dict of str to str
        The header each quantity was read from.
    notes, warnings : tuple of str
        From reading the log and from the fit.
    bench, bench_stderr : dict of str to float
        The bench's fitted quantities (``delay`` [s], ``force_bandwidth`` [Hz],
        ``coulomb_m`` [N]: :data:`~sea_codegen.analysis.identify.space.BENCH_NAMES`) and
        their standard errors.
    bench_interval : dict of str to (float, float)
        Their 95 % intervals (the force loop's from its time constant's logarithm).
    given : dict of str to float
        The bench's quantities given, not fitted (``delay`` [s], ``force_bandwidth`` [Hz]).
    fitted : tuple of str
        Every fitted quantity, in the order of ``correlation``.
    """

    params: SeaParams
    stderr: dict[str, float]
    initial: dict[str, float]
    correlation: Array
    outputs: tuple[OutputFit, ...]
    nuisance: dict[str, float]
    Ts: float
    n_fit: int
    n_holdout: int
    band_hz: tuple[float, float]
    log: str
    columns: dict[str, str]
    notes: tuple[str, ...] = ()
    warnings: tuple[str, ...] = field(default=())
    bench: dict[str, float] = field(default_factory=dict)
    bench_stderr: dict[str, float] = field(default_factory=dict)
    bench_interval: dict[str, tuple[float, float]] = field(default_factory=dict)
    given: dict[str, float] = field(default_factory=dict)
    fitted: tuple[str, ...] = NAMES

    @property
    def theta(self) -> Array:
        """[M_m, B_m, M_l, B_l, k]."""
        return np.array([getattr(self.params, n) for n in NAMES])

    def output(self, name: str) -> OutputFit:
        """The fit of output ``name``."""
        return next(o for o in self.outputs if o.name == name)

    def interval(self, name: str) -> tuple[float, float]:
        """The 95 % interval of parameter ``name`` (one of the five or of :attr:`bench`)."""
        if name in self.bench_interval:
            return self.bench_interval[name]
        v, s = float(getattr(self.params, name)), self.stderr[name]
        return v - Z95 * s, v + Z95 * s

    def bench_unit(self, name: str) -> str:
        """The unit of a bench quantity (a rotary joint's friction in N m)."""
        return self.params.kind.force if name == "coulomb_m" else BENCH_UNITS[name]

    def hardware(self) -> Hardware:
        """The ``[hardware]`` of the estimates and the given values: the delay and the
        Coulomb friction clipped at zero (an estimate below it is zero within its
        interval, or a warning said otherwise).

        Raises
        ------
        IdentificationError
            For a delay longer than the log's sample time (the tools model up to one
            tick).
        """
        value = {**self.given, **self.bench}
        delay = max(value.get("delay", 0.0), 0.0)
        if delay > self.Ts:
            raise IdentificationError(
                f"the delay is {delay:.3g} s, longer than the log's sample time Ts = "
                f"{self.Ts:g} s: the tools model a delay of up to one tick (docs/hardware.md); "
                "a firmware that writes its force more than a tick late needs a shorter path")
        bandwidth = value.get("force_bandwidth")
        if bandwidth is not None and not math.isfinite(bandwidth):
            bandwidth = None  # a time constant of zero: an ideal force source
        try:
            return Hardware(delay=delay, force_bandwidth=bandwidth,
                            coulomb_m=max(value.get("coulomb_m", 0.0), 0.0))
        except ParameterError as exc:  # a force loop at 0 or infinite Hz
            raise IdentificationError(f"cannot write [hardware]: {exc}") from None

    def as_json_dict(self) -> dict[str, Any]:
        """``{"params", "stderr", "interval95", "fit", ...}`` as ``identify --json``; a
        rotary joint's in its names (``J_m``, ``theta_m``, ...) and with ``"kind":
        "rotary"``, every value in its units."""
        k = self.params.kind
        nm = k.name_of
        return {
            **({} if k.linear else {"kind": k.name}),
            "params": self.params.named(), "stderr": {nm(n): v for n, v in self.stderr.items()},
            "interval95": {nm(n): list(self.interval(n)) for n in NAMES},
            "fit": {**{nm(o.name): o.as_json_dict() for o in self.outputs},
                    "fit_samples": self.n_fit, "holdout_samples": self.n_holdout},
            "initial": {nm(n): v for n, v in self.initial.items()},
            "nuisance": {nm(n.removesuffix("_offset")) + "_offset": v
                         for n, v in self.nuisance.items()},
            "hardware": {n: {"estimate": _finite(v), "stderr": _finite(self.bench_stderr[n]),
                             "interval95": [_finite(b) for b in self.bench_interval[n]],
                             "unit": self.bench_unit(n)} for n, v in self.bench.items()},
            "given": dict(self.given),
            "correlation": self.correlation.tolist(), "fitted": [nm(n) for n in self.fitted],
            "band_hz": list(self.band_hz),
            "Ts": self.Ts, "log": self.log, "columns": {nm(q): h for q, h in
                                                        self.columns.items()},
            "notes": list(self.notes), "warnings": list(self.warnings),
        }

    def to_toml(self) -> str:
        """A parameter file of the estimates (floats exact), commented with the standard
        errors: ``[sea]``, and where the bench departs from the ideal actuator its
        ``[hardware]`` with the log's ``[sampling]``; every command takes it (``--design
        FILE``; ``--params FILE`` reads its ``[sea]`` only). A rotary joint's holds
        ``kind = "rotary"`` and its names and units."""
        k = self.params.kind
        lines = [f"# Identified by sea-codegen identify from {self.log}",
                 f"# ({self.n_fit} samples fitted, {self.n_holdout} held out; "
                 "± is one standard error). SI units.", "[sea]"]
        if not k.linear:
            lines.append(f'kind = "{k.name}"')
        for n in NAMES:
            text = f"{k.name_of(n)} = {float(getattr(self.params, n))!r}"
            lines.append(f"{text:<28s} # {k.param_unit(n)}, ± {self.stderr[n]:.3g}")
        hw = self.hardware()
        if not hw.ideal:
            Ts = float(f"{self.Ts:.12g}")  # the log's median step, its rounding off
            lines += ["", "[sampling]", f"{f'Ts = {Ts!r}':<28s} # s, the log's", "",
                      "[hardware]"]
            for n in ("delay", "force_bandwidth", "coulomb_m"):
                if n in self.bench or n in self.given:
                    how = f"± {self.bench_stderr[n]:.3g}" if n in self.bench else "given"
                    text = f"{n} = {float(getattr(hw, n))!r}"
                    lines.append(f"{text:<28s} # {self.bench_unit(n)}, {how}")
        return "\n".join(lines) + "\n"

    def write(self, path: str | Path) -> Path:
        """Write :meth:`to_toml` to ``path``; return it."""
        out = Path(path)
        out.write_text(self.to_toml(), encoding="utf-8")
        return out


def _finite(value: float) -> float | None:
    """``value``, or None (JSON's null) for an infinite one (a force loop's bandwidth of
    a time constant that reaches zero)."""
    return value if math.isfinite(value) else None


__all__ = ["Z95", "Identification", "OutputFit"]
