"""Physical parameters of a linear series elastic actuator (SI units).

The two-mass model of Sec. 2.1 of the paper has five parameters:

=========  ==========================  =======
field      meaning                     unit
=========  ==========================  =======
``M_m``    motor-side mass             kg
``B_m``    motor-side viscous damping  N s/m
``M_l``    load-side mass              kg
``B_l``    load-side viscous damping   N s/m
``k``      spring stiffness            N/m
=========  ==========================  =======

Presets ``simulation`` and ``experiment`` are the two columns of Table 1.
"""

from __future__ import annotations

import itertools
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from sea_codegen.errors import GainError, ParameterError

FIELDS: tuple[str, ...] = ("M_m", "B_m", "M_l", "B_l", "k")
"""Parameter names, in the order used everywhere (symbols, JSON, C headers)."""

UNITS: dict[str, str] = {"M_m": "kg", "B_m": "N s/m", "M_l": "kg", "B_l": "N s/m", "k": "N/m"}
SPRING_MODE_MAX_NYQUIST = 0.5
"""The highest spring mode :meth:`SeaParams.plausibility` accepts without a warning, as a
fraction of the Nyquist frequency (250 Hz at 1 kHz; the presets' are 16.6 and 19.0 Hz)."""
SPRING_MODE_MIN_HZ = 0.3
"""[Hz] the lowest spring mode :meth:`SeaParams.plausibility` accepts without a warning."""

_MAY_BE_ZERO: frozenset[str] = frozenset({"B_m", "B_l"})

MAX_DECAY_PER_SAMPLE = 20.0
"""Largest ``Ts B/M`` of either side (:meth:`SeaParams.check_sampling`): the ZOH model
and the Van Loan noise covariance of the Kalman filter lose about ``2 Ts B/M / ln 10``
digits (1e-9 relative at 20, nothing left at 50, checked against quadrature)."""


@dataclass(frozen=True)
class SeaParams:
    """Parameters of the two-mass SEA model (1), SI units.

    Parameters
    ----------
    M_m : float
        Motor-side mass [kg], finite and > 0.
    B_m : float
        Motor-side viscous damping [N s/m], finite and >= 0.
    M_l : float
        Load-side mass [kg], finite and > 0.
    B_l : float
        Load-side viscous damping [N s/m], finite and >= 0.
    k : float
        Spring stiffness [N/m], finite and > 0.

    Raises
    ------
    ParameterError
        If a value is not a finite real number, or is out of range; the message names
        the field.
    """

    M_m: float
    B_m: float
    M_l: float
    B_l: float
    k: float

    def __post_init__(self) -> None:
        for name in FIELDS:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(
                    f"{name} must be a real number in {UNITS[name]}, got {value!r}"
                )
            value = float(value)
            object.__setattr__(self, name, value)
            if not math.isfinite(value):
                raise ParameterError(f"{name} must be finite, got {value!r} {UNITS[name]}")
            if name in _MAY_BE_ZERO:
                if value < 0:
                    raise ParameterError(
                        f"{name} must be >= 0 {UNITS[name]}, got {value!r}"
                    )
            elif value <= 0:
                raise ParameterError(f"{name} must be > 0 {UNITS[name]}, got {value!r}")

    def check_sampling(self, Ts: float) -> None:
        """Check that both sides' time constants ``M/B`` are at least ``Ts /``
        :data:`MAX_DECAY_PER_SAMPLE` (50 us at 1 kHz; a real actuator's are milliseconds
        or more), so that the model sampled at ``Ts`` [s] is accurate.

        Raises
        ------
        ParameterError
            Naming the mass and the damping and the range of each that would do.
        """
        for mass, damping, side in (("M_m", "B_m", "motor"), ("M_l", "B_l", "load")):
            m, b = getattr(self, mass), getattr(self, damping)
            if b * Ts > MAX_DECAY_PER_SAMPLE * m:
                lim = MAX_DECAY_PER_SAMPLE
                raise ParameterError(
                    f"[sea] {mass} = {m:g} {UNITS[mass]} is too small for {damping} = {b:g} "
                    f"{UNITS[damping]} at Ts = {Ts:g} s: the {side} side's time constant "
                    f"{mass}/{damping} = {m / b:.3g} s must be >= Ts/{lim:g} = {Ts / lim:.3g} s "
                    f"for an accurate sampled model, i.e. {mass} >= {b * Ts / lim:.3g} "
                    f"{UNITS[mass]} or {damping} <= {lim * m / Ts:.3g} {UNITS[damping]} (a real "
                    "actuator's is milliseconds or more): check the values and their units")

    def spring_mode_hz(self) -> float:
        r"""The free actuator's spring mode [Hz], :math:`\frac{1}{2\pi}\sqrt{k (1/M_m +
        1/M_l)}` (the two masses against each other, dampings left out)."""
        return math.sqrt(self.k * (1 / self.M_m + 1 / self.M_l)) / (2 * math.pi)

    def plausibility(self, Ts: float) -> list[str]:
        """Warnings (empty when none) for an actuator whose spring mode lies where no SEA
        of the sampled loop at ``Ts`` [s] has it: above :data:`SPRING_MODE_MAX_NYQUIST` of
        the Nyquist frequency (masses in g rather than kg, or k in N/mm as N/m x 1000?) or
        below :data:`SPRING_MODE_MIN_HZ` (masses in g as kg, or k in N/mm?). The values
        are accepted: a warning, not an error."""
        f, nyquist = self.spring_mode_hz(), 0.5 / Ts
        units = "; check the units: masses in kg, k in N/m, dampings in N s/m"
        if f > SPRING_MODE_MAX_NYQUIST * nyquist:
            return [f"the actuator's spring mode sqrt(k (1/M_m + 1/M_l))/2pi = {f:.4g} Hz is "
                    f"above {SPRING_MODE_MAX_NYQUIST:g} x the Nyquist frequency "
                    f"{nyquist:g} Hz of Ts = {Ts:g} s, where no sampled loop can control it "
                    f"(masses typed in g?){units}"]
        if f < SPRING_MODE_MIN_HZ:
            return [f"the actuator's spring mode sqrt(k (1/M_m + 1/M_l))/2pi = {f:.4g} Hz is "
                    f"below {SPRING_MODE_MIN_HZ:g} Hz, softer than any series elastic "
                    f"actuator's (k typed in N/mm, or masses in kg x 1000?){units}"]
        return []

    def as_dict(self) -> dict[str, float]:
        """Return the parameters as ``{name: value}`` in :data:`FIELDS` order."""
        return {name: float(getattr(self, name)) for name in FIELDS}

    def scaled(self, **factors: float) -> SeaParams:
        """Return a copy with some parameters multiplied by the given factors.

        Used for the multiplicative model errors Δ of Sec. 5, e.g.
        ``p.scaled(k=1.2)`` is the parameter set a controller that overestimates the
        spring by 20 % uses.
        """
        unknown = set(factors) - set(FIELDS)
        if unknown:
            raise ParameterError(f"unknown parameter(s) {sorted(unknown)}; known: {FIELDS}")
        values = self.as_dict()
        for name, factor in factors.items():
            values[name] *= factor
        return SeaParams(**values)

    @classmethod
    def preset(cls, name: str) -> SeaParams:
        """Return a preset from Table 1: ``"simulation"`` or ``"experiment"``."""
        try:
            return cls(**PRESETS[name])
        except KeyError:
            raise ParameterError(
                f"unknown preset {name!r}; choose one of {sorted(PRESETS)} or give a TOML file"
            ) from None

    @classmethod
    def from_toml(cls, path: str | Path) -> SeaParams:
        """Load parameters from the ``[sea]`` table of a TOML file.

        The table must hold exactly the keys ``M_m, B_m, M_l, B_l, k`` (SI units); a
        missing or unknown key is an error.

        Examples
        --------
        .. code-block:: toml

            [sea]
            M_m = 1.793   # kg
            B_m = 2.008   # N s/m
            M_l = 0.445   # kg
            B_l = 4.933   # N s/m
            k   = 3858.0  # N/m
        """
        return cls.from_mapping(read_toml(path, "parameter file"), source=str(path))

    @classmethod
    def from_mapping(cls, data: dict[str, Any], source: str = "input") -> SeaParams:
        """Build parameters from a mapping holding a ``sea`` table (as read from TOML)."""
        if "sea" not in data or not isinstance(data["sea"], dict):
            raise ParameterError(f"{source}: needs a [sea] table with keys {', '.join(FIELDS)}")
        table = data["sea"]
        unknown = sorted(set(table) - set(FIELDS))
        if unknown:
            raise ParameterError(
                f"{source}: unknown key(s) {', '.join(unknown)} in [sea]; "
                f"allowed: {', '.join(FIELDS)}"
            )
        missing = [name for name in FIELDS if name not in table]
        if missing:
            raise ParameterError(f"{source}: missing key(s) {', '.join(missing)} in [sea]")
        try:
            return cls(**{name: table[name] for name in FIELDS})
        except ParameterError as exc:
            raise ParameterError(f"{source}: {exc}") from None

    @classmethod
    def load(cls, spec: str) -> SeaParams:
        """Return a preset by name, or load a TOML file when ``spec`` is a path."""
        if spec in PRESETS:
            return cls.preset(spec)
        if spec.endswith(".toml") or Path(spec).exists():
            return cls.from_toml(spec)
        raise ParameterError(
            f"--params {spec!r} is neither a preset ({', '.join(sorted(PRESETS))}) "
            "nor a .toml file"
        )


def box_corners(params: SeaParams, uncertainty: Mapping[str, float]) -> list[SeaParams]:
    """The parameter sets a controller may believe: nominal plus every corner of the box
    of multiplicative model errors :math:`\\Delta \\in [1 - u, 1 + u]` (the Δ of Sec. 5).

    Parameters
    ----------
    params : SeaParams
        The nominal parameters (SI units).
    uncertainty : mapping of str to float
        The relative uncertainty ``u`` of each uncertain parameter (a fraction, 0 <= u < 1;
        0.2 is ± 20 %); parameters not named are exact.

    Returns
    -------
    list of SeaParams
        ``params`` first, then the :math:`2^n` corners of the ``n`` uncertain parameters
        (each scaled by 1 - u or 1 + u; a damping of 0 stays 0). With no uncertainty the
        nominal set is listed twice.

    Raises
    ------
    GainError
        If a name is not a parameter or an uncertainty is outside [0, 1).
    """
    for name, u in uncertainty.items():
        if name not in FIELDS:
            raise GainError(f"unknown parameter {name!r} in the uncertainty; use {FIELDS}")
        if not (0.0 <= u < 1.0):
            raise GainError(f"uncertainty of {name} must be in [0, 100) %, got {100 * u:g} %")
    names = [n for n in FIELDS if uncertainty.get(n, 0.0) > 0]
    out = [params]
    for signs in itertools.product((-1.0, 1.0), repeat=len(names)):
        factors = {n: 1.0 + s * uncertainty[n] for n, s in zip(names, signs, strict=True)}
        if any(getattr(params, n) == 0.0 for n in factors):  # B = 0 stays 0
            factors = {n: f for n, f in factors.items() if getattr(params, n) != 0.0}
        out.append(params.scaled(**factors))
    return out


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """Read a TOML file; a missing, unreadable or invalid ``what`` (e.g. "design file")
    is a :class:`~sea_codegen.errors.ParameterError` with a one-line message."""
    path = Path(path)
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ParameterError(f"{what} {str(path)!r} does not exist") from None
    except OSError as exc:
        raise ParameterError(f"cannot read {what} {str(path)!r}: {exc}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{path}: not valid TOML: {exc}") from None


PRESETS: Mapping[str, Mapping[str, float]] = MappingProxyType(
    {
        # Table 1 of the paper, SI units.
        "simulation": MappingProxyType(
            {"M_m": 1.793, "B_m": 2.008, "M_l": 0.445, "B_l": 4.933, "k": 3858.0}
        ),
        "experiment": MappingProxyType(
            {"M_m": 1.879, "B_m": 30.099, "M_l": 0.4617, "B_l": 13.864, "k": 5299.0}
        ),
    }
)
"""Table 1 of the paper (read-only)."""
