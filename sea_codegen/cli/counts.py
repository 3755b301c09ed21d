"""Integer options of the CLI: ``--seed``, ``--draws`` (of a Monte Carlo estimate or of a
search over a box) and ``--jobs`` (worker processes)."""

from __future__ import annotations

import argparse

MIN_DRAWS = 10
MAX_DRAWS = 1_000_000


def parse_seed(text: str) -> int:
    """Parse ``--seed``: an integer >= 0.

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not a non-negative integer.
    """
    try:
        value = int(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not an integer; write a seed >= 0 like 0 or 3") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}; write a seed like 0 or 3")
    return value


def parse_jobs(text: str) -> int:
    """Parse ``--jobs``: an integer >= 1 (worker processes).

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not a positive integer.
    """
    try:
        value = int(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not an integer; write a number of processes like 1 or 2") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text!r}; 1 runs everything in "
                                         "this process")
    return value


def _draws(text: str, low: int) -> int:
    try:
        value = int(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not an integer; write a count like 10000 (not 1e4)") from None
    if not low <= value <= MAX_DRAWS:
        raise argparse.ArgumentTypeError(
            f"must be between {low} and {MAX_DRAWS}, got {text!r}; e.g. 10000")
    return value


def parse_draws(text: str) -> int:
    """Parse ``--draws`` of a Monte Carlo estimate: an integer in [10, 1000000].

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not an integer in that range.
    """
    return _draws(text, MIN_DRAWS)


def parse_search_draws(text: str) -> int:
    """Parse ``--draws`` of a search over a box, besides its corners: an integer in
    [0, 1000000] (0: the corners and the nominal point only).

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not an integer in that range.
    """
    return _draws(text, 0)
