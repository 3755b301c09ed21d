"""The environment ``make test`` runs in is the one ``constraints.txt`` pins.

``make venv`` installs with ``-c constraints.txt``; a venv made before a pin moved, or a
tool upgraded in it by hand, would otherwise give another verdict (a newer mypy, ruff or
hypothesis) than a fresh machine's, and hide the difference. These tests fail on any
distribution of the running interpreter's environment at another version than the pinned
one, and on any distribution the file does not pin (so nothing installed is unrecorded).
They are skipped outside a virtual environment (a user's ``pip install .``), where other
versions are the user's choice.
"""

from __future__ import annotations

import re
import sys
import sysconfig
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONSTRAINTS = ROOT / "constraints.txt"
FIX = "rebuild the venv: rm -rf .venv && make venv"

_PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s#;]+)\s*(?:#.*)?$")

pytestmark = pytest.mark.skipif(sys.prefix == sys.base_prefix,
                                reason="not in a virtual environment (make venv makes one)")


def _norm(name: str) -> str:
    """The normalised project name (PEP 503): ``Typing_Extensions`` -> ``typing-extensions``."""
    return re.sub(r"[-_.]+", "-", name).lower()


def parse_pins(text: str) -> dict[str, str]:
    """``{normalised name: version}`` of a constraints file of exact pins only.

    Raises
    ------
    ValueError
        On a line that is neither blank, a comment nor ``name==version``, or a name pinned
        twice (a range would leave the version to the day's index).
    """
    pins: dict[str, str] = {}
    for n, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        m = _PIN.match(line)
        if m is None:
            raise ValueError(f"constraints.txt:{n}: {raw!r} is not an exact pin name==version")
        name = _norm(m.group(1))
        if name in pins:
            raise ValueError(f"constraints.txt:{n}: {m.group(1)} is pinned twice")
        pins[name] = m.group(2)
    return pins


def installed() -> dict[str, str]:
    """``{normalised name: version}`` of every distribution installed in this environment's
    site-packages, but the project itself (installed editable from the checkout); not the
    ones vendored inside a package that ``sys.path`` may also reach (setuptools puts its
    ``_vendor`` folder there once imported)."""
    site = sorted({sysconfig.get_path("purelib"), sysconfig.get_path("platlib")})
    found = {_norm(d.metadata["Name"]): d.version for d in metadata.distributions(path=site)}
    found.pop("sea-codegen", None)
    return found


def mismatches(pins: dict[str, str], have: dict[str, str]) -> list[str]:
    """One line per pinned distribution missing or at another version, and per installed
    distribution the pins do not name."""
    out = [f"{name}: pinned {v}, installed {have.get(name, 'nothing')}"
           for name, v in sorted(pins.items()) if have.get(name) != v]
    out += [f"{name} {v}: installed, not pinned" for name, v in sorted(have.items())
            if name not in pins]
    return out


def test_venv_matches_the_pins() -> None:
    bad = mismatches(parse_pins(CONSTRAINTS.read_text(encoding="utf-8")), installed())
    assert not bad, f"{FIX}:\n" + "\n".join(bad)


def test_the_tools_make_test_runs_are_pinned() -> None:
    pins = parse_pins(CONSTRAINTS.read_text(encoding="utf-8"))
    assert {"mypy", "ruff", "pytest", "pytest-xdist", "hypothesis", "setuptools",
            "pip"} <= set(pins)


def test_a_moved_or_missing_pin_is_reported() -> None:
    pins = parse_pins("# tools\nmypy==2.5.0\nRuff==0.17.8  # linter\n\nTyping_Extensions==4\n")
    assert pins == {"mypy": "2.5.0", "ruff": "0.17.8", "typing-extensions": "4"}
    have = {"mypy": "2.5.0", "ruff": "0.18.0", "typing-extensions": "4", "six": "1.17.0"}
    assert mismatches(pins, have) == ["ruff: pinned 0.17.8, installed 0.18.0",
                                      "six 1.17.0: installed, not pinned"]
    assert mismatches(pins, {"mypy": "2.5.0", "ruff": "0.17.8"}) == [
        "typing-extensions: pinned 4, installed nothing"]
    assert mismatches(pins, {"mypy": "2.5.0", "ruff": "0.17.8", "typing-extensions": "4"}) == []


@pytest.mark.parametrize("text", ["mypy>=2.5\n", "mypy\n", "mypy==2.5.0\nMyPy==2.5.1\n",
                                  "-e .\n"])
def test_a_range_or_a_double_pin_is_refused(text: str) -> None:
    with pytest.raises(ValueError, match=r"constraints\.txt:\d"):
        parse_pins(text)
