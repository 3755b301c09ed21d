"""The checks of a fit's estimates (:mod:`sea_codegen.analysis.identify.actuator`): a band
that ends far below the spring, a quantity the log does not pin down, implausible values.
Those of the data before the fit are in :mod:`sea_codegen.analysis.identify.spectra`;
those of the model against the data (does it fit at all?) in
:mod:`sea_codegen.analysis.identify.misfit`.

Not :mod:`sea_codegen.codegen.checks` (the checks of the generated C's arithmetic): a
namesake at another level, another thing.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from sea_codegen.analysis.identify.response import NAMES
from sea_codegen.analysis.identify.space import Space
from sea_codegen.errors import IdentificationError
from sea_codegen.kinds import LINEAR, ActuatorKind

Array = npt.NDArray[np.float64]

MAX_REL_STDERR = 0.5
"""A parameter whose standard error exceeds this fraction of its value (95 % interval
reaching zero) is not identifiable from the log: refused."""
MAX_DELAY_STDERR = 0.5
"""[samples] the largest standard error of a fitted delay or force loop time constant."""
SPRING_MIN = 0.1
"""Somewhere in the informative band the load's response to the spring must differ from a
rigid actuator's by this fraction (:func:`check_spring`)."""
PLAUSIBLE = {"M_m": (1e-4, 1e4), "B_m": (0.0, 1e6), "M_l": (1e-4, 1e4), "B_l": (0.0, 1e6),
             "k": (1.0, 1e9)}
"""The range of each parameter outside which a warning asks for the units."""


def check_spring(theta: Array, band: tuple[float, float]) -> None:
    """Refuse a band that ends far below the spring: the load's response to the spring's
    deflection, :math:`k/(k - M_l\\omega^2 + j\\omega B_l)`, must differ from 1 (a rigid
    actuator) by :data:`SPRING_MIN` somewhere in it (``theta`` the five parameters, SI;
    ``band`` [Hz])."""
    _, _, M_l, B_l, k = theta[:len(NAMES)]
    w = 2 * np.pi * np.linspace(band[0], band[1], 64)
    dev = float(np.max(np.abs(k / (k - M_l * w**2 + 1j * w * B_l) - 1.0)))
    if dev < SPRING_MIN:
        f_load = math.sqrt(k / M_l) / (2 * math.pi)
        raise IdentificationError(
            f"excitation too narrow: its band {band[0]:.3g}-{band[1]:.3g} Hz ends far below "
            f"the spring (the load mode is near {f_load:.3g} Hz; the load follows the motor "
            f"within {100 * dev:.2g} %), so k and the split of the mass between motor and "
            "load are not in the data; excite up to and above the spring mode, e.g. 0.5-50 "
            "Hz (docs/identification.md)")


def refuse_unidentifiable(theta: Array, rel: Array, band: tuple[float, float],
                          limit: float, kind: ActuatorKind = LINEAR) -> None:
    """Refuse the five parameters ``theta`` (SI) when one's relative standard error
    ``rel`` exceeds ``limit`` (``band`` [Hz] for the message; ``kind`` names them)."""
    worst = int(np.argmax(rel[:len(NAMES)]))
    if rel[worst] > limit:
        name = NAMES[worst]
        raise IdentificationError(
            f"{kind.name_of(name)} is not identifiable from this log: its standard error is "
            f"{100 * rel[worst]:.0f} % of the estimate {theta[worst]:.4g} "
            f"{kind.param_unit(name)}"
            f" (band {band[0]:.3g}-{band[1]:.3g} Hz); excite a wider band, longer or harder "
            "(docs/identification.md)")


def refuse_bench_unidentifiable(space: Space, x: Array, sd: Array,
                                band: tuple[float, float]) -> None:
    """Refuse a fitted delay or force loop time constant whose standard error (``sd``, of
    the coordinates ``x``) exceeds :data:`MAX_DELAY_STDERR` samples: below the band's top
    a force loop's lag and a delay look alike (the phase :math:`\\omega(\\tau + T_c)`,
    the magnitude differing only by :math:`(\\omega T_c)^2/2`). A time constant near
    zero with a small error is an answer (an ideal force source, or a loop faster than
    the interval's lower end), as is a Coulomb friction whose interval reaches zero."""
    v = space.values(x)
    if "delay" in space.bench_names:
        s = float(sd[space.index("delay")])
        if s > MAX_DELAY_STDERR:
            raise IdentificationError(
                f"the delay is not identifiable from this log: its standard error is "
                f"{s:.3g} samples (estimate {v['delay']:.3g} s, band {band[0]:.3g}-"
                f"{band[1]:.3g} Hz); excite a wider band, or give the delay measured on the "
                "bench (--delay, docs/hardware.md)")
    if "force_bandwidth" in space.bench_names:
        s = space.lag_stderr(sd) / space.Ts
        if s > MAX_DELAY_STDERR:
            raise IdentificationError(
                f"force_bandwidth is not identifiable from this log: the standard error of "
                f"its time constant is {s:.3g} samples (estimate "
                f"{v['force_bandwidth']:.4g} Hz; band {band[0]:.3g}-{band[1]:.3g} Hz): "
                "below the band's top a force loop looks like a delay of its time constant. "
                "Give the delay measured on the bench (--delay) and excite up to a quarter "
                "of the sampling rate, or leave the force loop to the fitted delay (without "
                "--estimate force_bandwidth; docs/hardware.md)")


def implausible(theta: Array, kind: ActuatorKind = LINEAR) -> list[str]:
    """Warnings for the five parameters (SI) outside :data:`PLAUSIBLE` (``kind`` names
    them)."""
    out = []
    for name, v in zip(NAMES, theta, strict=False):
        lo, hi = PLAUSIBLE[name]
        if not lo <= v <= hi:
            out.append(f"{kind.name_of(name)} = {v:.4g} {kind.param_unit(name)} is "
                       "implausible: "
                       + ("are u in N and x_m in m (not mN, A, mm)?" if kind.linear else
                          "are u in N m at the joint and theta_m in rad at the joint "
                          "(not at the motor shaft, not in degrees)?"))
    return out


__all__ = ["MAX_DELAY_STDERR", "MAX_REL_STDERR", "PLAUSIBLE", "SPRING_MIN", "check_spring",
           "implausible", "refuse_bench_unidentifiable", "refuse_unidentifiable"]
