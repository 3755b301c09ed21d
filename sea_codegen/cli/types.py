"""Integer options of the CLI: ``--seed``, ``--draws`` (of a Monte Carlo estimate or of a
search over a box) and ``--jobs`` (worker processes); and the force limit ``--u-max``."""

from __future__ import annotations

import argparse
import math

MIN_DRAWS = 10
MAX_DRAWS = 1_000_000


def _integer(text: str, low: int, high: int | None, example: str) -> int:
    """``text`` as an integer in [low, high] (no upper bound: None); ``example`` ends the
    messages ("write a seed like 0 or 3")."""
    try:
        value = int(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer; {example}") from None
    if high is None and value < low:
        raise argparse.ArgumentTypeError(f"must be >= {low}, got {text!r}; {example}")
    if high is not None and not low <= value <= high:
        raise argparse.ArgumentTypeError(
            f"must be between {low} and {high}, got {text!r}; {example}")
    return value


def parse_seed(text: str) -> int:
    """Parse ``--seed``: an integer >= 0.

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not a non-negative integer.
    """
    return _integer(text, 0, None, "write a seed like 0 or 3")


def parse_jobs(text: str) -> int:
    """Parse ``--jobs``: an integer >= 1 (worker processes; 1: all in this process).

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not a positive integer.
    """
    return _integer(text, 1, None, "write a number of processes like 2 (1: this process only)")


def parse_draws(text: str) -> int:
    """Parse ``--draws`` of a Monte Carlo estimate: an integer in [10, 1000000].

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not an integer in that range.
    """
    return _integer(text, MIN_DRAWS, MAX_DRAWS, "write a count like 10000 (not 1e4)")


def parse_search_draws(text: str) -> int:
    """Parse ``--draws`` of a search over a box, besides its corners: an integer in
    [0, 1000000] (0: the corners and the nominal point only).

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not an integer in that range.
    """
    return _integer(text, 0, MAX_DRAWS, "write a count like 16 (0: the corners only)")


def parse_force_limit(text: str) -> float:
    """``--u-max N``: a finite force limit > 0 [N], or ``none`` (no limit: inf)."""
    if text.strip().lower() == "none":
        return math.inf
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a force > 0 in N or 'none', got {text!r}")
    return value
