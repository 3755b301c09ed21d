"""The actuator's kind -- linear or rotary -- and its vocabulary: the one value every layer
asks for a name or a unit it shows (reports, CSV headers, plot axes, design-file comments,
the generated C's documentation).

The two-mass model (1) is the same for both kinds: a rotary joint is the linear model with
masses read as inertias, forces as torques and positions as angles. The package computes in
the linear names (``M_m, B_m, M_l, B_l, k``; ``x_m, x_l, f_ext, u``); what differs is what
the user reads and writes:

==================  ==================  ===================
quantity            linear              rotary
==================  ==================  ===================
parameters          M_m B_m M_l B_l k   J_m b_m J_l b_l k
mass / inertia      kg                  kg m^2
damping             N s/m               N m s/rad
stiffness           N/m                 N m/rad
position / angle    m                   rad
velocity            m/s                 rad/s
acceleration        m/s^2               rad/s^2
force / torque      N                   N m
signals             x_m x_l xdot_l a_l  theta_m theta_l omega_l alpha_l
external            f_ext               tau_ext
==================  ==================  ===================

Every text of the :data:`LINEAR` kind is what the package printed before the rotary kind
existed, byte for byte: :meth:`ActuatorKind.words` is the identity for it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Literal

KindName = Literal["linear", "rotary"]

PARAMETERS: tuple[str, ...] = ("M_m", "B_m", "M_l", "B_l", "k")
"""The parameters in the package's (linear) names, the order used everywhere."""


@dataclass(frozen=True, eq=False)
class ActuatorKind:
    """One actuator kind: its parameter and signal names and its units (SI).

    Two kinds are equal when their names are (a kind is hashable: it is part of
    :class:`~sea_codegen.params.SeaParams`, a cache key).

    Attributes
    ----------
    name : {"linear", "rotary"}
        The value of ``[sea] kind`` in a design file.
    mass, damping, stiffness : str
        Units of the masses (inertias) [kg or kg m^2], the dampings and the stiffnesses.
    position, velocity, acceleration, jerk : str
        Units of the load and motor positions (angles) and their derivatives.
    force, force_rate : str
        Units of the motor and external force (torque) and of its rate.
    force_word, position_word, mass_word : str
        ``"force"`` / ``"torque"``, ``"position"`` / ``"angle"``, ``"mass"`` /
        ``"inertia"``: the words of reports and axis labels.
    milli : str
        The unit a thousandth of ``position`` is shown in (``"mm"``, ``"mrad"``).
    travel : float
        The largest position [``position``] a reference may ask for and a simulated run
        may reach and still count as in range: 1 m for a linear actuator, 10 turns
        (20 pi rad) for a rotary joint.
    travel_text : str
        ``travel`` as a report writes it.
    names : tuple of (str, str)
        Pairs (the package's, i.e. linear, name of a parameter or signal, this kind's); a
        name not among them is the same for both kinds (:meth:`name_of`).
    meanings : tuple of str
        What each parameter of :data:`PARAMETERS` is, for docs and messages.
    macros : tuple of str
        The suffix of the generated C's actuator macro of each parameter
        (``<PREFIX>_<suffix>``, units in the name).
    tex_names : tuple of (str, str)
        The package's TeX symbol -> this kind's (``f_{ext}`` -> ``\\tau_{ext}``), for
        :meth:`tex`.
    """

    name: KindName
    mass: str
    damping: str
    stiffness: str
    position: str
    velocity: str
    acceleration: str
    jerk: str
    force: str
    force_rate: str
    force_word: str
    position_word: str
    mass_word: str
    milli: str
    travel: float
    travel_text: str
    names: tuple[tuple[str, str], ...] = field(repr=False)
    meanings: tuple[str, ...] = field(repr=False)
    macros: tuple[str, ...] = field(repr=False)
    tex_names: tuple[tuple[str, str], ...] = field(default=(), repr=False)
    _regex: re.Pattern[str] | None = field(init=False, repr=False, default=None)
    _lookup: Mapping[str, str] = field(init=False, repr=False, compare=False,
                                       default_factory=dict)

    def __post_init__(self) -> None:
        # a tuple of pairs, not a mapping proxy: dataclasses.astuple deep-copies the
        # fields of a kind inside a design (Table 2's rows), and a mappingproxy does not copy
        object.__setattr__(self, "_lookup", dict(self.names))
        if self.names:
            pattern = "|".join(sorted(map(re.escape, self._lookup), key=len, reverse=True))
            regex: re.Pattern[str] | None = re.compile(
                rf"(?<![A-Za-z0-9_])({pattern})(?![A-Za-z0-9_])")
        else:
            regex = None
        object.__setattr__(self, "_regex", regex)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, ActuatorKind) and other.name == self.name

    def __hash__(self) -> int:
        return hash(("ActuatorKind", self.name))

    def __repr__(self) -> str:
        return f"ActuatorKind({self.name!r})"

    def __reduce__(self) -> tuple[object, tuple[str]]:
        """Pickled by name: a kind sent to another process (a worker of the tuner or of
        Table 2) is the same kind there (:func:`kind_named`)."""
        return (kind_named, (self.name,))

    @property
    def linear(self) -> bool:
        """True for the linear kind (the paper's)."""
        return self.name == "linear"

    def name_of(self, name: str) -> str:
        """This kind's name of a parameter or signal given in the package's name
        (``"M_m"`` -> ``"J_m"``, ``"x_l"`` -> ``"theta_l"`` for the rotary kind)."""
        return self._lookup.get(name, name)

    def words(self, text: str) -> str:
        """``text`` with every parameter and signal name (a whole identifier) replaced by
        this kind's: the identity for :data:`LINEAR`."""
        if self._regex is None:
            return text
        return self._regex.sub(lambda m: self._lookup[m.group(1)], text)

    def tex(self, text: str) -> str:
        """``text`` (a figure label) with the package's TeX symbols (``f_{ext}``,
        ``x_l``, ``x_{lr}``, ``f_m``) replaced by this kind's: the identity for
        :data:`LINEAR`."""
        for old, new in self.tex_names:
            text = text.replace(old, new)
        return text

    @property
    def params(self) -> tuple[str, ...]:
        """This kind's names of :data:`PARAMETERS`, in order (the keys of ``[sea]``)."""
        return tuple(self.name_of(n) for n in PARAMETERS)

    def param_unit(self, name: str) -> str:
        """The unit of a parameter given in the package's name (``"M_m"`` -> ``"kg"``)."""
        return {"M_m": self.mass, "B_m": self.damping, "M_l": self.mass,
                "B_l": self.damping, "k": self.stiffness}[name]

    @property
    def units(self) -> dict[str, str]:
        """The unit of each parameter, in the package's names (``params.UNITS`` for the
        linear kind)."""
        return {n: self.param_unit(n) for n in PARAMETERS}

    def squared(self, unit: str) -> str:
        """``unit`` squared as a design file writes it: ``N^2``, ``(N m)^2``."""
        return f"({unit})^2" if " " in unit else f"{unit}^2"

    def state_unit(self, name: str) -> str:
        """The unit of an entry of the estimator's state ``x_e`` or of the reference ``r``
        (``xdot_m``, ``x_m``, ``xdot_l``, ``x_l``, ``f_ext``, ``fdot_ext``, ``x_lr``,
        ``xdot_lr``, ``xddot_lr``, ``xdddot_lr``)."""
        return {"xdot_m": self.velocity, "x_m": self.position, "xdot_l": self.velocity,
                "x_l": self.position, "f_ext": self.force, "fdot_ext": self.force_rate,
                "x_lr": self.position, "xdot_lr": self.velocity,
                "xddot_lr": self.acceleration, "xdddot_lr": self.jerk}[name]

    def gain_unit(self, name: str) -> str:
        """The unit of the gain on an entry of ``x_e`` or ``r`` (force per its unit)."""
        return {"xdot_m": self.damping, "x_m": self.stiffness, "xdot_l": self.damping,
                "x_l": self.stiffness, "f_ext": "1", "fdot_ext": "s",
                "x_lr": self.stiffness, "xdot_lr": self.damping, "xddot_lr": self.mass,
                "xdddot_lr": f"{self.mass} s"}[name]


_ROTARY_NAMES: tuple[tuple[str, str], ...] = tuple({
    "M_m": "J_m", "B_m": "b_m", "M_l": "J_l", "B_l": "b_l",
    "x_m": "theta_m", "x_l": "theta_l", "xdot_m": "omega_m", "xdot_l": "omega_l",
    "xddot_l": "alpha_l", "a_l": "alpha_l", "a_r": "alpha_r",
    "x_m_enc": "theta_m_enc", "x_l_enc": "theta_l_enc", "xdot_l_gyro": "omega_l_gyro",
    "f_ext": "tau_ext", "fdot_ext": "taudot_ext", "f_ext_hat": "tau_ext_hat",
    "f_m": "tau_m", "f_s": "tau_s",
    "x_lr": "theta_lr", "xdot_lr": "omega_lr", "xddot_lr": "alpha_lr",
    "xdddot_lr": "alphadot_lr",
}.items())

LINEAR = ActuatorKind(
    name="linear", mass="kg", damping="N s/m", stiffness="N/m", position="m",
    velocity="m/s", acceleration="m/s^2", jerk="m/s^3", force="N", force_rate="N/s",
    force_word="force", position_word="position", mass_word="mass", milli="mm",
    travel=1.0, travel_text="1 m", names=(),
    meanings=("motor-side mass", "motor-side viscous damping", "load-side mass",
              "load-side viscous damping", "spring stiffness"),
    macros=("M_M_KG", "B_M_NS_PER_M", "M_L_KG", "B_L_NS_PER_M", "K_N_PER_M"),
)
"""The linear SEA of the paper (SI: kg, N s/m, N/m, m, N)."""

ROTARY_TURNS = 10
"""The travel of a rotary joint [turns] (:attr:`ActuatorKind.travel`)."""

ROTARY = ActuatorKind(
    name="rotary", mass="kg m^2", damping="N m s/rad", stiffness="N m/rad", position="rad",
    velocity="rad/s", acceleration="rad/s^2", jerk="rad/s^3", force="N m",
    force_rate="N m/s", force_word="torque", position_word="angle", mass_word="inertia",
    milli="mrad", travel=2 * math.pi * ROTARY_TURNS,
    travel_text=f"{ROTARY_TURNS} turns ({2 * math.pi * ROTARY_TURNS:.4g} rad)",
    names=_ROTARY_NAMES,
    meanings=("motor-side inertia (reflected to the joint)",
              "motor-side viscous damping (reflected to the joint)", "load-side inertia",
              "load-side viscous damping", "torsional spring stiffness"),
    macros=("J_M_KGM2", "B_M_NMS_PER_RAD", "J_L_KGM2", "B_L_NMS_PER_RAD", "K_NM_PER_RAD"),
    tex_names=(("f_{ext}", r"\tau_{ext}"), ("f_m", r"\tau_m"), ("x_{lr}", r"\theta_{lr}"),
               ("x_l", r"\theta_l"), ("x_m", r"\theta_m")),
)
"""A rotary joint: angles at the joint (output) side, SI (kg m^2, N m s/rad, N m/rad,
rad, N m)."""

KINDS: Mapping[str, ActuatorKind] = MappingProxyType({"linear": LINEAR, "rotary": ROTARY})
"""The kinds by name (``[sea] kind``)."""


def kind_named(name: str) -> ActuatorKind:
    """The kind called ``name`` (``"linear"`` or ``"rotary"``).

    Raises
    ------
    ValueError
        For another name (the caller turns it into its typed error).
    """
    try:
        return KINDS[name]
    except (KeyError, TypeError):
        raise ValueError(f"kind must be one of {', '.join(map(repr, KINDS))}, "
                         f"got {name!r}") from None


def unit_help(quantity: str) -> str:
    """The unit of a quantity (an attribute of :class:`ActuatorKind`: ``"stiffness"``,
    ``"force"``, ...) in both kinds, for a help text written before the actuator's kind is
    known: ``unit_help("stiffness")`` is ``"N/m (N m/rad for a rotary joint)"``."""
    return f"{getattr(LINEAR, quantity)} ({getattr(ROTARY, quantity)} for a rotary joint)"


__all__ = ["KINDS", "LINEAR", "PARAMETERS", "ROTARY", "ActuatorKind", "kind_named",
           "unit_help"]
