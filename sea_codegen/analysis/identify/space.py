"""What the identification fits: the vector :math:`x` of the optimiser and the quantities
it stands for.

The five parameters of (1) are fitted as logarithms (:data:`~sea_codegen.analysis.
identify.response.NAMES`); the bench's quantities (:data:`BENCH_NAMES`, the ``[hardware]``
keys of a design) follow when they are estimated:

* ``delay`` [s] -- always, unless given: :math:`x = \\tau/T_s` (any real value; a whole
  tick shifts the command, the rest splits the sample);
* ``force_bandwidth`` [Hz] -- on request: :math:`x = T_c/T_s`, :math:`T_c =
  1/(2\\pi f_c)` the force loop's time constant, taken as :math:`T_s |x|` (zero, an ideal
  force source, is within reach, with a gradient on both sides); its interval in Hz is the
  image of the symmetric one of :math:`T_c`, unbounded above where that reaches zero;
* ``coulomb_m`` [N] -- on request: :math:`x = F_c/\\bar u`, :math:`\\bar u` the RMS of the
  logged force.

Each can instead be given (fixed, not fitted): a delay measured on a scope, a force loop
from the drive's data sheet.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from sea_codegen.analysis.identify.response import NAMES, Bench
from sea_codegen.errors import IdentificationError

Array = npt.NDArray[np.float64]

BENCH_NAMES: tuple[str, ...] = ("delay", "force_bandwidth", "coulomb_m")
"""The bench's quantities identify can estimate, named as in ``[hardware]``."""
BENCH_UNITS: dict[str, str] = {"delay": "s", "force_bandwidth": "Hz", "coulomb_m": "N"}
"""Their units."""
OPTIONAL: tuple[str, ...] = ("force_bandwidth", "coulomb_m")
"""Estimated only on request (``--estimate``); the delay always is, unless given."""


@dataclass(frozen=True)
class Space:
    """The fitted vector of one identification.

    Attributes
    ----------
    Ts : float
        [s] the log's sample time.
    delay : float or None
        [s] a given (fixed) delay; None: fitted.
    force_bandwidth : float or None
        [Hz] a given force loop; None: an ideal force source unless ``fit_lag``.
    fit_lag : bool
        The force loop is fitted.
    fit_coulomb : bool
        The motor's Coulomb friction is fitted.
    u_scale : float
        [N] the scale of the Coulomb friction's coordinate (the logged force's RMS).
    """

    Ts: float
    delay: float | None = None
    force_bandwidth: float | None = None
    fit_lag: bool = False
    fit_coulomb: bool = False
    u_scale: float = 1.0

    def __post_init__(self) -> None:
        if self.fit_lag and self.force_bandwidth is not None:
            raise IdentificationError("force_bandwidth is both given and to be estimated: "
                                      "give one of the two")

    @property
    def names(self) -> tuple[str, ...]:
        """The fitted quantities, in the order of :math:`x`."""
        return NAMES + tuple(n for n, on in zip(
            BENCH_NAMES, (self.delay is None, self.fit_lag, self.fit_coulomb), strict=True)
            if on)

    @property
    def bench_names(self) -> tuple[str, ...]:
        """The bench's fitted quantities."""
        return self.names[len(NAMES):]

    def index(self, name: str) -> int:
        """Where ``name`` sits in :math:`x`."""
        return self.names.index(name)

    def theta(self, x: Array) -> Array:
        """[M_m, B_m, M_l, B_l, k] of ``x``."""
        return np.asarray(np.exp(x[:len(NAMES)]))

    def lag(self, x: Array) -> float | None:
        """[s] the force loop's time constant of ``x`` (None: an ideal force source)."""
        if self.fit_lag:
            lag = self.Ts * abs(float(x[self.index("force_bandwidth")]))
            return lag if lag > 0 else None
        if self.force_bandwidth is not None:
            return 1.0 / (2 * math.pi * self.force_bandwidth)
        return None

    def bench(self, x: Array, friction: Array | None = None) -> Bench:
        """The model's :class:`Bench` at ``x`` (``friction``: the motor friction per sample
        over its Coulomb level, from :mod:`sea_codegen.analysis.identify.friction`)."""
        delay = self.delay if self.delay is not None else self.Ts * float(x[self.index("delay")])
        coulomb = (self.u_scale * float(x[self.index("coulomb_m")]) if self.fit_coulomb
                   else 0.0)
        return Bench(delay=delay, lag=self.lag(x), coulomb=coulomb,
                     friction=friction if self.fit_coulomb else None)

    def start(self, theta: Array, delay: float = 0.0, lag: float | None = None,
              coulomb: float = 0.0) -> Array:
        """The vector of ``theta`` and the bench's values (``lag`` [s] by default a tenth
        of a sample)."""
        extra = {"delay": delay / self.Ts,
                 "force_bandwidth": (0.1 * self.Ts if lag is None else lag) / self.Ts,
                 "coulomb_m": coulomb / self.u_scale}
        return np.concatenate([np.log(theta), [extra[n] for n in self.bench_names]])

    def holding_lag(self, x: Array) -> tuple[Space, Array]:
        """This space with the force loop held at its value at ``x`` (given, not fitted)
        and ``x`` without its coordinate (itself when the loop is not fitted)."""
        if not self.fit_lag:
            return self, x
        lag = self.lag(x)
        held = dataclasses.replace(self, fit_lag=False, force_bandwidth=None if lag is None
                                   else 1.0 / (2 * math.pi * lag))
        return held, np.delete(x, self.index("force_bandwidth"))

    def releasing_lag(self, held: Space, x: Array) -> Array:
        """``x`` of ``held`` (:meth:`holding_lag`) as this space's vector, the force loop's
        coordinate back at the value held."""
        if not self.fit_lag:
            return x
        return np.insert(x, self.index("force_bandwidth"), (held.lag(x) or 0.0) / self.Ts)

    def values(self, x: Array) -> dict[str, float]:
        """Every fitted quantity of ``x`` in SI units (a force loop in Hz)."""
        out = dict(zip(NAMES, (float(v) for v in self.theta(x)), strict=True))
        b = self.bench(x)
        for n in self.bench_names:
            out[n] = {"delay": b.delay, "coulomb_m": b.coulomb,
                      "force_bandwidth": math.inf if not b.lag else 1.0 / (2 * math.pi * b.lag)
                      }[n]
        return out

    def stderr(self, x: Array, sd: Array) -> dict[str, float]:
        """The standard errors in SI units of the coordinates' ``sd`` (the delta method;
        a force loop's in Hz from its time constant's, infinite at zero)."""
        v = self.values(x)
        scale = {"delay": self.Ts, "coulomb_m": self.u_scale}
        out = {n: float(sd[i]) * (scale[n] if n in scale else abs(v[n]))
               for i, n in enumerate(self.names) if n != "force_bandwidth"}
        if self.fit_lag:
            lag = self.lag(x) or 0.0
            se = self.Ts * float(sd[self.index("force_bandwidth")])
            out["force_bandwidth"] = se / (2 * math.pi * lag**2) if lag else math.inf
        return out

    def lag_stderr(self, sd: Array) -> float:
        """[s] the standard error of a fitted force loop's time constant."""
        return self.Ts * float(sd[self.index("force_bandwidth")])

    def intervals(self, x: Array, sd: Array, z: float) -> dict[str, tuple[float, float]]:
        """``z``-sigma intervals in SI units: symmetric for all but the force loop, whose
        interval [Hz] is the image of its time constant's (unbounded above where that
        reaches zero)."""
        v, se = self.values(x), self.stderr(x, sd)
        out = {n: (v[n] - z * se[n], v[n] + z * se[n]) for n in self.names
               if n != "force_bandwidth"}
        if self.fit_lag:
            lag, s = self.lag(x) or 0.0, self.lag_stderr(sd)
            hi = lag - z * s
            out["force_bandwidth"] = (1.0 / (2 * math.pi * (lag + z * s)),
                                      1.0 / (2 * math.pi * hi) if hi > 0 else math.inf)
        return {n: out[n] for n in self.names}


__all__ = ["BENCH_NAMES", "BENCH_UNITS", "OPTIONAL", "Space"]
