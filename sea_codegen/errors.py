"""Exception hierarchy of sea-codegen.

Every error raised on bad user input derives from :class:`SeaCodegenError`, so that the CLI
can turn it into a one-line message and exit code 2.
"""


class SeaCodegenError(Exception):
    """Base class of every error sea-codegen raises on bad input."""


class ParameterError(SeaCodegenError, ValueError):
    """An actuator parameter (or a parameter file) is invalid; the message names the field."""


class GainError(SeaCodegenError, ValueError):
    """Controller gains or tuning values are invalid or give an unstable loop."""


class EstimatorError(SeaCodegenError, ValueError):
    """Noise specification, sample time or Kalman-filter design is invalid or unstable."""
