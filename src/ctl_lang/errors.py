# errors.py - the CtlError family and how a problem is shown to a person
"""Errors a user of ctl_lang can meet, and their rendering.

Every problem in a program becomes a :class:`Diagnostic` (file, line, column, message, hint);
one or more of them travel in a :class:`CtlError`. Rendered, a diagnostic reads::

    programs/x.ctl:7:18: expected a force in N, got a velocity (mm/s)
        y:  force 10 mm/s
                     ^
    hint: write the setpoint in N, e.g. `10 N`

Anything that is not a ``CtlError`` reaching the command line is a bug of ours: the CLI reports
it as an internal error (see :func:`internal_error_message`).

What reaches the terminal is safe to show whatever the input held: lines are those of the
parser (split at ``\n`` only, so a form feed or U+2028 inside a comment does not shift the
caret), control characters are shown as escapes (a raw ESC sequence in a program cannot drive
the terminal), a very long line is shown as a window around the caret, and a long quoted token
in a message is cut (a 1 MB bad token is not echoed whole).
"""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass
from typing import Iterable, Optional

__all__ = [
    "Diagnostic", "CtlError", "CtlSyntaxError", "CtlSemanticError", "CtlUnitError",
    "CtlRuntimeError", "SafeStop", "render", "internal_error_message", "source_lines",
    "printable", "shorten",
]

#: Widest source line shown whole; a longer one is shown as a window around the caret.
MAX_SHOWN_LINE = 160
#: Longest `quoted` token kept whole in a message.
MAX_SHOWN_TOKEN = 60

_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f\u2028\u2029\ufeff]")


def source_lines(text: str) -> list[str]:
    """The lines of a program as the parser counts them: split at ``\n`` only (a ``\r`` before
    it dropped). ``str.splitlines`` also splits at form feeds, U+2028 and more, which the
    parser does not, so a line number from it would point at the wrong line."""
    return [line[:-1] if line.endswith("\r") else line for line in text.split("\n")]


def _escape(ch: str) -> str:
    code = ord(ch)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def printable(text: str) -> str:
    """``text`` with control characters (ESC, NUL, ...) written as escapes, tabs as spaces."""
    text = text.replace("\t", " ")
    return _CONTROL.sub(lambda m: _escape(m.group()), text)


def shorten(text: str, limit: int = MAX_SHOWN_TOKEN) -> str:
    """``text`` cut to ``limit`` characters with an ellipsis."""
    return text if len(text) <= limit else text[:limit - 1] + "…"


def _message(text: str) -> str:
    """A message or hint made safe to print: long quoted tokens cut, control characters escaped."""
    parts = text.split("`")  # `quoted` parts are the odd ones (an unpaired last one is not)
    quoted = range(1, len(parts) - (len(parts) % 2 == 0), 2)
    text = "`".join(shorten(p) if i in quoted else p for i, p in enumerate(parts))
    if len(text) > 4 * MAX_SHOWN_LINE:
        text = shorten(text, 4 * MAX_SHOWN_LINE)
    return printable(text)


def _shown_line(line: str, col: int, width: int) -> tuple[str, int, int]:
    """(the line as shown, the caret's column in it (0-based), the caret's width)."""
    cells = [printable(ch) for ch in line]  # one cell per source character
    before = sum(len(c) for c in cells[:max(col - 1, 0)])
    span = sum(len(c) for c in cells[max(col - 1, 0):max(col - 1, 0) + width]) or 1
    shown = "".join(cells)
    if len(shown) <= MAX_SHOWN_LINE:
        return shown, before, span
    span = min(span, MAX_SHOWN_LINE // 2)
    start = max(0, before - MAX_SHOWN_LINE // 3)
    window = shown[start:start + MAX_SHOWN_LINE]
    prefix = "…" if start > 0 else ""
    suffix = "…" if start + MAX_SHOWN_LINE < len(shown) else ""
    return prefix + window + suffix, before - start + len(prefix), span


@dataclass(frozen=True)
class Diagnostic:
    """One problem: where it is (1-based line and column), what it is, and what was expected."""

    message: str
    line: int = 0
    col: int = 0
    file: str = "<input>"
    hint: Optional[str] = None
    severity: str = "error"  # error | warning
    end_col: Optional[int] = None
    code: Optional[str] = None  # the kind of problem, e.g. "unknown-name", "unit", "missing-direction"

    def as_record(self) -> dict:
        """The structured form used by tests and by ``--json``."""
        return {k: v for k, v in asdict(self).items() if v is not None}


class CtlError(Exception):
    """Base of every error ctl_lang shows to a user; carries one or more diagnostics."""

    exit_code = 2

    def __init__(self, diagnostics: Diagnostic | Iterable[Diagnostic] | str, source: str | None = None):
        if isinstance(diagnostics, str):
            diagnostics = [Diagnostic(diagnostics)]
        elif isinstance(diagnostics, Diagnostic):
            diagnostics = [diagnostics]
        self.diagnostics: list[Diagnostic] = sorted(diagnostics, key=lambda d: (d.line, d.col))
        self.source = source
        super().__init__(self.diagnostics[0].message if self.diagnostics else "")

    def records(self) -> list[dict]:
        """The structured form: one dict per diagnostic (file, line, col, message, hint)."""
        return [d.as_record() for d in self.diagnostics]

    def render(self, source: str | None = None) -> str:
        """All diagnostics as a person reads them, with source line and caret."""
        return render(self.diagnostics, source if source is not None else self.source)

    def __str__(self) -> str:
        return self.render()


class CtlSyntaxError(CtlError):
    """The program text does not follow the grammar."""


class CtlSemanticError(CtlError):
    """The program parses but is wrong: unknown names, missing directions, bad gains, ..."""


class CtlUnitError(CtlSemanticError):
    """A value has the wrong physical dimension for its place."""


class CtlRuntimeError(CtlError):
    """Execution could not start or go on (bad backend, bad world file, ...)."""


class SafeStop(CtlError):
    """Supervision stopped the robot: zero velocity was commanded and the trace kept."""

    exit_code = 3


def render(diagnostics: Iterable[Diagnostic], source: str | None = None) -> str:
    """Render diagnostics as ``FILE:LINE:COL: message``, source line, caret and hint."""
    lines = source_lines(source) if source is not None else []
    out: list[str] = []
    for d in diagnostics:
        where = f"{printable(d.file)}:{d.line}:{d.col}" if d.line else printable(d.file)
        prefix = "warning: " if d.severity == "warning" else ""
        out.append(f"{where}: {prefix}{_message(d.message)}")
        if 0 < d.line <= len(lines):
            width = 1
            if d.end_col and d.end_col > d.col:
                width = d.end_col - d.col
            text, caret, width = _shown_line(lines[d.line - 1], max(d.col, 1), width)
            out.append(f"    {text}")
            out.append("    " + " " * caret + "^" * width)
        if d.hint:
            out.append(f"    hint: {_message(d.hint)}")
    return "\n".join(out)


def internal_error_message(exc: BaseException) -> str:
    """What the CLI prints for a bug of ours (never a bare traceback)."""
    return (
        f"internal error: {type(exc).__name__}: {exc}\n"
        "This is a bug in ctl_lang, not in your program. Please report it with the program and\n"
        "the command you ran; set CTL_DEBUG=1 to see the Python traceback."
    )
