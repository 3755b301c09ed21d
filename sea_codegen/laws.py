"""The controller laws, and the one protocol every implemented step follows.

A :class:`Law` says what a law *is*: its name in a design file and on the command line,
the paper's name for its controller, the prefix of its generated C step, whether it runs on
the Kalman filter, the order of its external-force model (hence its estimator state and
reference), its run-time tuning, and what it does with a desired damping ``b_des``. Code
that differs between laws asks the :class:`Law` (``law.estimator``, ``law.voigt``,
``law.b_des``, ...) rather than comparing names; :data:`LAWS` lists the four laws of the
paper and :func:`law_named` reads one from a name.

:class:`Step` is what the NumPy references (:mod:`sea_codegen.reference`), the cffi-loaded C
steps and their bound fast paths (:mod:`sea_codegen.codegen`) have in common: one tick of
``step(y, K, u_max, r)`` returning the status and the applied force first, and the state;
a :class:`TunableStep` also computes the gains of a run-time tuning. :class:`BakedStep` is
what the two step designs (SEFF's and BIC's) have in common.

Adding a law: a :class:`Law` here, then one place per layer (the derivation in
``derive/``, the gains in ``numeric/gains.py``, the step design in ``numeric/steps.py``, the
template in ``codegen/templates/``); ``docs/architecture.md`` has the checklist.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal, Protocol, runtime_checkable

import numpy.typing as npt

from sea_codegen.errors import ParameterError
from sea_codegen.gen import law_formulas, model_formulas, seff_formulas
from sea_codegen.params import SeaParams

Damping = Literal["required", "refused", "optional"]
"""What a law does with ``b_des``: needs it (a Voigt target), refuses it (a pure spring),
or takes it when given (BIC / BIC-AF: a Voigt target then)."""


@dataclass(frozen=True)
class Law:
    """One controller law.

    Attributes
    ----------
    name : str
        Its name in a design's ``[controller] law`` and in ``--law``: ``"seff-spring"``.
    kind : str
        The paper's name of its controller (Table 2): ``"SEFF"``, ``"BIC"`` or ``"BIC-AF"``.
    c_prefix : str
        Prefix of the generated C step (``<prefix>_step``, ``<prefix>_f32_gains``):
        ``"seff_spring"``, ``"seff_voigt"`` or ``"bic"`` (BIC and BIC-AF share one step;
        its tuning's ``af`` switch tells them apart).
    estimator : bool
        True for the SEFF laws: the steady-state Kalman filter of Sec. 4 and the state
        feedback ``u = -K x_e``; False for BIC / BIC-AF (derivative filters).
    force_order : int
        Order of the external-force model of the filter: 0 (:math:`f_{ext}` constant, the
        spring law (15)) or 1 (:math:`f_{ext}, \\dot f_{ext}`, the Voigt law (17)); 0 for
        BIC / BIC-AF, which estimate no force.
    b_des : {"required", "refused", "optional"}
        What the law does with a desired damping ``b_des`` [N s/m].
    free_gains : bool
        True where ``force_gain`` / ``velocity_gain`` may depart from the law (seff-spring).
    acceleration_feedforward : bool
        True for BIC-AF: the BIC law minus the feedforward :math:`u_{ff}` of (12)/(13).
    """

    name: str
    kind: str
    c_prefix: str
    estimator: bool
    force_order: int = 0
    b_des: Damping = "optional"
    free_gains: bool = False
    acceleration_feedforward: bool = False

    def __str__(self) -> str:
        return self.name

    def __eq__(self, other: object) -> bool:
        if isinstance(other, str):
            # a law compared with a name was a string comparison once: always False now,
            # so refuse it loudly (compare ``law.name``, or ask the law)
            raise TypeError(f"a Law is compared with the string {other!r}: compare "
                            f"law.name, or use law_named({other!r})")
        if not isinstance(other, Law):
            return NotImplemented
        return self.name == other.name

    def __hash__(self) -> int:
        return hash(self.name)

    @property
    def voigt(self) -> bool:
        """True when the filter estimates :math:`\\dot f_{ext}` too (the Voigt law (17))."""
        return self.force_order == 1

    @property
    def state(self) -> tuple[str, ...]:
        """The estimator state, in the order of ``K`` (SEFF; the model of (8) with the load
        accelerometer and no gravity state); empty for BIC / BIC-AF."""
        if not self.estimator:
            return ()
        return model_formulas.AUGMENTED_NAMES[(self.force_order, "load", "none")][0]

    @property
    def reference(self) -> tuple[str, ...]:
        """The names of the step's reference input ``r``: ``x_lr`` [m] and the derivatives
        the law's feedforward needs (SEFF: 2 for the spring, 3 for Voigt; BIC / BIC-AF: the
        2 of the motor feedforward, the step filters ``x_lr`` itself) [m/s, m/s², m/s³]."""
        if not self.estimator:
            return law_formulas.REFERENCE[:3]
        return law_formulas.VOIGT_REFERENCE if self.voigt else law_formulas.SPRING_REFERENCE

    @property
    def gain_formula(self) -> Callable[..., Any]:
        """Its gains, the generated formula (``gen/``, from the derivation; no checks:
        :mod:`sea_codegen.numeric.gains` validates the tuning and the loop around it):
        SEFF :math:`K(M_m, B_m, M_l, B_l, k, k_{des}, P, D[, b_{des}])` of (15) / (17); BIC
        / BIC-AF the gains on the signals of the run-time law, of
        :math:`(M_m, B_m, M_l, B_l, k, \\Lambda_P, \\Lambda_D, k_{des}, b_{des}, ff_{ref},
        ff_s, af)`."""
        if not self.estimator:
            return law_formulas.bic_gains
        return seff_formulas.voigt_gains if self.voigt else seff_formulas.spring_gains

    @property
    def tuning(self) -> tuple[str, ...]:
        """The run-time arguments of its gains (SEFF: ``<prefix>_gains``): k_des [N/m],
        P [N/m], D [N s/m], and b_des [N s/m] where the law needs it."""
        return ("k_des", "P", "D") + (("b_des",) if self.b_des == "required" else ())


SEFF_SPRING = Law("seff-spring", "SEFF", "seff_spring", estimator=True, force_order=0,
                  b_des="refused", free_gains=True)
"""SEFF rendering a pure spring :math:`M_l s + B_l + k_{des}/s` (gains (15))."""
SEFF_VOIGT = Law("seff-voigt", "SEFF", "seff_voigt", estimator=True, force_order=1,
                 b_des="required")
"""SEFF rendering a Voigt model :math:`M_l s + b_{des} + k_{des}/s` (gains (17))."""
BIC = Law("bic", "BIC", "bic", estimator=False)
"""Basic impedance control (Sec. 3.1)."""
BIC_AF = Law("bic-af", "BIC-AF", "bic", estimator=False, acceleration_feedforward=True)
"""BIC with acceleration feedforward (Sec. 3.2)."""

LAWS: dict[str, Law] = {law.name: law for law in (SEFF_SPRING, SEFF_VOIGT, BIC, BIC_AF)}
"""The laws by name, in the order the documentation lists them."""
LAW_NAMES: tuple[str, ...] = tuple(LAWS)
"""Their names (the choices of ``--law``)."""


def law_named(law: Law | str) -> Law:
    """The :class:`Law` of a name (a :class:`Law` is returned as it is).

    Raises
    ------
    ParameterError
        For a name that is no law; the message lists the laws.
    """
    if isinstance(law, Law):
        return law
    found = LAWS.get(law) if isinstance(law, str) else None
    if found is None:
        raise ParameterError(f"law must be one of {', '.join(LAW_NAMES)}, got {law!r}")
    return found


def seff_law(voigt: bool) -> Law:
    """:data:`SEFF_VOIGT` if ``voigt`` else :data:`SEFF_SPRING`."""
    return SEFF_VOIGT if voigt else SEFF_SPRING


@runtime_checkable
class BakedStep(Protocol):
    """What one generated step bakes in, as its C prefix, actuator and sample time, its
    state and its reference: :class:`~sea_codegen.numeric.steps.StepDesign` (the SEFF
    Kalman-filter step) and :class:`~sea_codegen.numeric.steps.BicDesign` (the BIC / BIC-AF
    filters) both are one."""

    @property
    def name(self) -> str:
        """The C prefix of the step (``seff_spring``, ``seff_voigt``, ``bic``)."""
        ...

    @property
    def params(self) -> SeaParams:
        """The actuator the step is built for (SI)."""
        ...

    @property
    def Ts(self) -> float:
        """The sample time [s]."""
        ...

    @property
    def n(self) -> int:
        """The length of the step's state."""
        ...

    @property
    def reference(self) -> tuple[str, ...]:
        """The names of the reference input ``r``."""
        ...

    @property
    def n_ref(self) -> int:
        """The length of ``r``."""
        ...


@runtime_checkable
class Step(Protocol):
    """One implemented controller step: a NumPy reference or a compiled C step.

    Every step keeps its own state between ticks and follows the status convention of the
    generated C: 0 ok, 1 bad input, 2 bad result (the state kept and ``u = 0`` unless 0).
    """

    def step(self, y: npt.ArrayLike, K: npt.ArrayLike, u_max: float,
             r: npt.ArrayLike | None = None) -> tuple[Any, ...]:
        """One tick: the readings ``y`` (SI), the gains ``K``, the force limit ``u_max``
        [N] and the reference ``r`` (None: 0); returns ``(status, u [N], ...)``."""
        ...

    def state(self) -> npt.NDArray[Any]:
        """A copy of the state the next tick starts from."""
        ...


@runtime_checkable
class TunableStep(Step, Protocol):
    """A :class:`Step` that also computes its gains from a run-time tuning, as the
    generated ``<name>_gains`` does: the NumPy references and the cffi-loaded C steps (a
    bound fast path, ``CStep.bind``, is a :class:`Step` with its gains fixed)."""

    def gains(self, tuning: Sequence[float]) -> npt.NDArray[Any]:
        """The feedback gains of a run-time tuning."""
        ...

    def all_gains(self, tuning: Sequence[float]) -> npt.NDArray[Any]:
        """The feedback gains, then the reference gains, as ``<name>_gains`` writes them."""
        ...
