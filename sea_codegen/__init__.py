"""sea-codegen: derive, check and generate embeddable C for SEFF impedance control of SEAs.

Layout, in the order the data flows:

``params`` / ``model``
    Physical parameters (SI) and the symbolic two-mass model (1)/(2) and the Kalman-filter
    model (8) of the paper.
``derive``
    SymPy derivations of every result of the paper (pure functions returning SymPy objects).
``paper``
    The printed equations, transcribed once, and ``crosscheck`` which compares them with the
    derivations.
``report``
    Writes ``derivations/`` (Markdown + LaTeX, JSON of the expressions, the errata).
``gains``
    Numeric controller gains, evaluated from the derived SymPy expressions.
"""

from sea_codegen.errors import GainError, ParameterError, SeaCodegenError
from sea_codegen.params import SeaParams

__all__ = ["GainError", "ParameterError", "SeaCodegenError", "SeaParams"]
__version__ = "0.1.0"
