"""The package face ``sea_codegen/__init__.py``: every public name resolves (the lazy
ones on first use), and the names issue 25 settled."""

from __future__ import annotations

import pytest

import sea_codegen
from sea_codegen import errors


@pytest.mark.parametrize("name", sea_codegen.__all__)
def test_every_public_name_resolves(name: str) -> None:
    assert getattr(sea_codegen, name) is not None


def test_every_error_is_exported() -> None:
    assert set(errors.__all__) <= set(sea_codegen.__all__)
    assert sea_codegen.IdentificationError is errors.IdentificationError


def test_the_impedance_fit_is_fit_impedance() -> None:
    """``fit_impedance`` fits an impedance to a run; ``identify`` (an actuator from a log)
    is the CLI's, not a name of the face."""
    from sea_codegen.sim.run import fit_impedance

    assert sea_codegen.fit_impedance is fit_impedance
    assert "identify" not in sea_codegen.__all__
    with pytest.raises(AttributeError):
        sea_codegen.identify  # noqa: B018
