"""Exception hierarchy of sea-codegen.

Every error raised on bad user input derives from :class:`SeaCodegenError`, so that the CLI
can turn it into a one-line message and exit code 2. Each class also derives from the
built-in exception that describes its kind (``ValueError`` for bad values,
``RuntimeError`` for a failed build or run, ``TypeError`` for an unsupported expression),
so callers that catch those keep working.

=====================  ====================================================================
class                  raised when
=====================  ====================================================================
``ParameterError``     an actuator parameter, a parameter file or a design file is invalid
``GainError``          controller gains or a tuning are invalid or give an unstable loop
``UnstableLoopError``  (a ``GainError``) a tuning whose sampled loop is unstable
``EstimatorError``     the noise specification, Ts or the Kalman design is invalid
``SimulationError``    a simulation request cannot be run
``ConversionError``    a SymPy expression has no CasADi counterpart
``BuildError``         the generated C cannot be compiled or loaded
``EmulatorError``      the firmware cannot be built or does not run to completion
``ReportError``        the derivations cannot be read or the HTML report not written
``OverwriteError``     an output would replace a file the writer did not write (a user's)
``CliError``           a command line that cannot be run
``NumericalError``     a computation on accepted inputs fails numerically (non-finite
                       matrices, a singular system): the inputs are extreme together
=====================  ====================================================================

``IdentificationError`` is raised when a log cannot be read or the actuator cannot be
identified from it (bad columns or time, too little excitation; ``sea-codegen identify``).
"""


class SeaCodegenError(Exception):
    """Base class of every error sea-codegen raises on bad input."""


class ParameterError(SeaCodegenError, ValueError):
    """An actuator parameter, a parameter file or a design file is invalid; the message
    names the field (or the table and key)."""


class GainError(SeaCodegenError, ValueError):
    """Controller gains or tuning values are invalid or give an unstable loop."""


class UnstableLoopError(GainError):
    """A tuning whose implemented sampled loop (the plant sampled at Ts with the step's
    linear map) is unstable, or within the margin of it: its spectral radius is at least
    :data:`sea_codegen.numeric.stability.RHO_LIMIT`; the message gives the radius and the
    mode's frequency."""


class EstimatorError(SeaCodegenError, ValueError):
    """Noise specification, sample time or Kalman-filter design is invalid or unstable."""


class SimulationError(SeaCodegenError, ValueError):
    """A simulation request that cannot be run (bad option or unstable loop)."""


class ConversionError(SeaCodegenError, TypeError):
    """A SymPy node has no CasADi counterpart here."""


class BuildError(SeaCodegenError, RuntimeError):
    """The generated C could not be compiled or loaded (the message holds the output)."""


class EmulatorError(SeaCodegenError, RuntimeError):
    """The firmware could not be built or did not run to completion."""


class ReportError(SeaCodegenError):
    """The derivations folder cannot be read or the report cannot be written."""


class OverwriteError(SeaCodegenError, FileExistsError):
    """An output would replace a file its writer did not write (a file of the user's of
    that name); nothing is written. The message names the file."""


class CliError(SeaCodegenError):
    """A command line that cannot be run; the message says what to change."""


class NumericalError(SeaCodegenError, ValueError):
    """A computation on inputs that passed the checks failed numerically (a non-finite
    matrix, a singular system); the message names the step. Typically the actuator
    parameters or the sample time are far from a real actuator's (check their units)."""


class IdentificationError(SeaCodegenError, ValueError):
    """A log that cannot be read, or from which the five parameters cannot be identified;
    the message says why (a missing column, t not uniform, too narrow an excitation, a
    load that does not move, ...) and what to change."""


__all__ = [
    "BuildError",
    "CliError",
    "ConversionError",
    "EmulatorError",
    "EstimatorError",
    "GainError",
    "IdentificationError",
    "NumericalError",
    "ParameterError",
    "ReportError",
    "SeaCodegenError",
    "SimulationError",
]
