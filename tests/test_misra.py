"""MISRA C:2012 on the generated C: cppcheck's MISRA addon over every file of ``generated/``
finds exactly the deviations that ``docs/misra.md`` records, rule by rule, with their
counts; a new finding (or one removed without the record following) fails. Needs Debian's
cppcheck (``firmware/install-toolchain.sh`` installs it; CI has it): without it the checks
are skipped and say so."""

from __future__ import annotations

import re
import shutil
import subprocess
from collections import Counter
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"
RECORD = ROOT / "docs" / "misra.md"
CPPCHECK = ["cppcheck", "--addon=misra", "--enable=warning,style,portability", "--std=c99",
            "--quiet", "--template={file}:{line}:{column}: {id}"]
"""The check (cppcheck 2.10 of Debian 12, its MISRA addon without the rule texts)."""

needs_cppcheck = pytest.mark.skipif(
    shutil.which("cppcheck") is None,
    reason="cppcheck is not installed: the MISRA check is not run "
           "(firmware/install-toolchain.sh installs Debian's cppcheck; CI has it)")


def findings(folder: Path) -> Counter[str]:
    """cppcheck's findings over every ``.c`` of ``folder`` (and the headers they include),
    by rule (``15.5``) or by cppcheck's own id (``uninitvar``)."""
    r = subprocess.run([*CPPCHECK, "-I", str(folder), *map(str, sorted(folder.glob("*.c")))],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    out: Counter[str] = Counter()
    for line in r.stderr.splitlines():
        m = re.match(r"^\S+:\d+:\d+: (\S+)$", line)
        if m:
            out[m.group(1).removeprefix("misra-c2012-")] += 1
        elif line.strip() and "misra" in line.lower():
            raise AssertionError(f"unread cppcheck output: {line}")
    return out


def recorded(text: str) -> Counter[str]:
    """The deviations table of ``docs/misra.md``: its rows ``| rule | count | ...``."""
    out: Counter[str] = Counter()
    for m in re.finditer(r"^\| (\d+\.\d+|[a-zA-Z]+) \| (\d+) \|", text, re.M):
        out[m.group(1)] += int(m.group(2))
    return out


@pytest.mark.slow
@needs_cppcheck
def test_the_findings_are_the_recorded_deviations(tmp_path: Path) -> None:
    # on a copy: the addon writes its .dump and .ctu-info files beside the sources, which
    # the tests reading generated/ at the same time (or an interrupted run) would find
    work = tmp_path / "generated"
    shutil.copytree(GENERATED, work)
    found = findings(work)
    record = recorded(RECORD.read_text(encoding="utf-8"))
    new = {k: v - record[k] for k, v in found.items() if v > record[k]}
    gone = {k: v - found[k] for k, v in record.items() if v > found[k]}
    assert not new, f"new MISRA findings in generated/ (rule: how many more): {new}; remove " \
        "them in the generator or record them in docs/misra.md with the reason"
    assert not gone, f"fewer findings than docs/misra.md records: {gone}; update its table"


@needs_cppcheck
def test_a_new_finding_fails(tmp_path: Path) -> None:
    """The check sees a violation of the kind the generated files avoid (a parameter
    modified, rule 17.8; a NULL test without parentheses, 12.1), and only those."""
    (tmp_path / "extra.c").write_text(
        "#include <stddef.h>\nint extra(const int *p, int a);\n"
        "int extra(const int *p, int a) {\n    if (p == NULL || a > 0) {\n        a = 0;\n"
        "    }\n    return a;\n}\n")
    assert findings(tmp_path) == Counter({"17.8": 1, "12.1": 1})


def test_the_record_is_read() -> None:
    text = "| rule | count | where |\n|---|---|---|\n| 15.5 | 90 | early returns |\n" \
           "| uninitvar | 0 | none |\n| 2.5 | 84 | macros |\n"
    assert recorded(text) == Counter({"15.5": 90, "2.5": 84})
