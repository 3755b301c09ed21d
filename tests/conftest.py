"""Shared pytest configuration: the ``--update-golden`` option."""

from __future__ import annotations

import pytest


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
