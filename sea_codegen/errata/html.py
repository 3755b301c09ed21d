"""Render ``derivations/derivations.md`` and ``derivations/errata.md`` into one HTML file.

The output is self-contained and works offline: the Markdown is converted with the
``markdown`` package (tables extension), every ``$$...$$`` and ``$...$`` formula with
``latex2mathml`` into MathML, which browsers render natively (no script, no CDN, no
network). A formula that ``latex2mathml`` cannot convert is kept as LaTeX source in a
``<code>`` element and counted. The output depends only on the two Markdown files and the
versions of the two packages (no time stamp).

Used by ``sea-codegen report``::

    sea-codegen report --out build/derivations.html
"""

from __future__ import annotations

import html
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from sea_codegen.errors import ReportError

SOURCES: tuple[str, ...] = ("derivations.md", "errata.md")
"""The files of the derivations folder rendered, in this order."""

_DISPLAY = re.compile(r"\$\$(.+?)\$\$", re.DOTALL)
_INLINE = re.compile(r"(?<![\\$])\$(?!\$)([^$\n]+?)(?<!\\)\$")
_TOKEN = "SEAMATHTOKEN{:05d}X"
_TOKEN_RE = re.compile(r"SEAMATHTOKEN(\d{5})X")
_COMMENT = re.compile(r"<!--.*?-->", re.DOTALL)

_STYLE = """\
body { font-family: system-ui, sans-serif; max-width: 72em; margin: 2em auto;
       padding: 0 1em; line-height: 1.45; color: #222; }
h1 { border-bottom: 2px solid #ccc; padding-bottom: .2em; margin-top: 2em; }
h2 { margin-top: 1.6em; }
table { border-collapse: collapse; margin: 1em 0; font-size: 90%; }
th, td { border: 1px solid #ccc; padding: .3em .5em; vertical-align: top; text-align: left; }
th { background: #f2f2f2; }
code { background: #f4f4f4; padding: 0 .2em; }
.display { overflow-x: auto; margin: .8em 0; padding: .4em 0; }
math { font-family: "Latin Modern Math", "STIX Two Math", "Cambria Math", math; }
math[display="block"] { font-size: 110%; }
code.math-failed { color: #a00; }
nav a { margin-right: 1em; }
"""


@dataclass(frozen=True)
class HtmlReport:
    """Result of :func:`render_report`.

    Attributes
    ----------
    html : str
        The whole HTML document.
    converted : int
        Formulas converted to MathML.
    failed : int
        Formulas kept as LaTeX code because ``latex2mathml`` could not convert them.
    """

    html: str
    converted: int
    failed: int


def _to_mathml(latex: str, display: bool) -> str | None:
    from latex2mathml.converter import convert

    try:
        out: str = convert(latex.strip(), display="block" if display else "inline")
    except Exception:  # latex2mathml raises many types on unsupported input
        return None
    return out


def _render_markdown(text: str) -> tuple[str, int, int]:
    """Return (HTML body fragment, converted, failed) for one Markdown document."""
    import markdown

    text = _COMMENT.sub("", text)
    formulas: list[tuple[str, bool]] = []

    def stash(display: bool) -> Callable[[re.Match[str]], str]:
        def repl(match: re.Match[str]) -> str:
            formulas.append((match.group(1), display))
            token = _TOKEN.format(len(formulas) - 1)
            return f"\n\n{token}\n\n" if display else token

        return repl

    text = _DISPLAY.sub(stash(True), text)
    text = _INLINE.sub(stash(False), text)
    body = markdown.markdown(text, extensions=["tables"], output_format="html")

    converted = 0
    failed = 0
    rendered: list[str] = []
    for latex, display in formulas:
        mathml = _to_mathml(latex, display)
        if mathml is None:
            failed += 1
            code = f'<code class="math-failed">{html.escape(latex.strip())}</code>'
            rendered.append(f'<div class="display">{code}</div>' if display else code)
        else:
            converted += 1
            rendered.append(f'<div class="display">{mathml}</div>' if display else mathml)

    def unstash(match: re.Match[str]) -> str:
        return rendered[int(match.group(1))]

    body = re.sub(r"<p>\s*SEAMATHTOKEN(\d{5})X\s*</p>", unstash, body)
    body = _TOKEN_RE.sub(unstash, body)
    return body, converted, failed


def render_report(folder: Path) -> HtmlReport:
    """Render the Markdown files of ``folder`` (see :data:`SOURCES`) into one HTML page.

    Parameters
    ----------
    folder : Path
        The folder written by ``sea-codegen derive`` (normally ``derivations/``).

    Returns
    -------
    HtmlReport
        The document and the formula counts.

    Raises
    ------
    ReportError
        If a source file is missing or unreadable.
    """
    parts: list[str] = []
    converted = 0
    failed = 0
    for name in SOURCES:
        path = folder / name
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise ReportError(
                f"{str(path)!r} does not exist; run 'sea-codegen derive' first or give "
                "--derivations DIR"
            ) from None
        except (OSError, UnicodeDecodeError) as exc:
            raise ReportError(f"cannot read {str(path)!r}: {exc}") from None
        body, ok, bad = _render_markdown(text)
        converted += ok
        failed += bad
        anchor = name.removesuffix(".md")
        parts.append(f'<section id="{anchor}">\n{body}\n</section>')
    nav = " ".join(f'<a href="#{n.removesuffix(".md")}">{n}</a>' for n in SOURCES)
    document = (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        "<title>sea-codegen: derivations and errata</title>\n"
        f"<style>\n{_STYLE}</style>\n</head>\n<body>\n"
        f"<nav>{nav}</nav>\n"
        "<p><em>Rendered by <code>sea-codegen report</code> from "
        f"{html.escape(str(folder))}/{{{', '.join(SOURCES)}}}; "
        "generated files, do not edit.</em></p>\n"
        + "\n<hr>\n".join(parts)
        + "\n</body>\n</html>\n"
    )
    return HtmlReport(document, converted, failed)


def write_report(folder: Path, out: Path) -> HtmlReport:
    """Render ``folder`` with :func:`render_report` and write the HTML to ``out``.

    Creates the parent folder of ``out`` if needed.

    Raises
    ------
    ReportError
        If a source is missing or ``out`` cannot be written.
    """
    report = render_report(folder)
    if out.exists() and out.is_dir():
        raise ReportError(f"--out {str(out)!r} is a folder; give a file name like report.html")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(report.html, encoding="utf-8")
    except OSError as exc:
        raise ReportError(f"cannot write --out {str(out)!r}: {exc}") from None
    return report
