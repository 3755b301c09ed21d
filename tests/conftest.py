"""Shared pytest configuration: the ``--update-golden`` option, and the slow tests first.

``make test`` runs the suite on every core (pytest-xdist, ``-n auto``), which hands the tests
out in the order collected: a test of a minute handed out last keeps one core busy after the
others have finished. :func:`pytest_collection_modifyitems` therefore moves the tests marked
``slow`` to the front (in their collected order; the rest keep theirs), so they start at
once, side by side, and the short ones fill the gaps.

OpenBLAS runs one thread a process here (``OPENBLAS_NUM_THREADS=1`` unless set): the
workers already fill the cores, and its threads on the suite's small matrices only add
synchronisation (the identification tests took 1.6x as long with two threads as with one,
even alone). Set before any test module imports NumPy; the workers inherit it.

Under xdist each worker builds its own module fixtures: an expensive one shared by several
tests is built on every worker that runs one of them (tests/test_report.py's regenerated
derivations/, 16 s, was built twice, so it is one test). The modules of
:data:`SHARED_FIXTURES` build such a fixture for many tests: their tests get one
``xdist_group`` each, and ``make test`` runs ``--dist loadgroup --no-loadscope-reorder``, so
that a module goes to one worker, built once, while the other tests are handed out one by
one in the order above (the measured duplicates: test_figures' two reproductions, 40 s on
two workers; test_example_reference's firmware runs, 20 s; test_crosscheck's checks, 7 s).
"""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def pytest_addoption(parser: pytest.Parser) -> None:
    """Add ``--update-golden``: rewrite golden files instead of comparing with them."""
    parser.addoption(
        "--update-golden",
        action="store_true",
        default=False,
        help="rewrite the golden (expected-output) files from the current code, then pass",
    )


@pytest.fixture
def update_golden(request: pytest.FixtureRequest) -> bool:
    """Return True when pytest runs with ``--update-golden``."""
    return bool(request.config.getoption("--update-golden"))


SHARED_FIXTURES: frozenset[str] = frozenset({
    "test_figures.py", "test_example_reference.py", "test_crosscheck.py",
    "test_experiments.py",
})
"""Test modules whose module fixture (seconds to build) serves many of their tests."""


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Reorder ``items`` in place: the ``slow``-marked tests first, each group in its
    collected order (deterministic, so every xdist worker collects the same order); the
    tests of :data:`SHARED_FIXTURES` marked ``xdist_group`` by module."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
    for item in items:
        if item.path.name in SHARED_FIXTURES:
            item.add_marker(pytest.mark.xdist_group(item.path.stem))

