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
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Iterable, Optional

__all__ = [
    "Diagnostic", "CtlError", "CtlSyntaxError", "CtlSemanticError", "CtlUnitError",
    "CtlRuntimeError", "SafeStop", "render", "internal_error_message",
]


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
    lines = source.splitlines() if source is not None else []
    out: list[str] = []
    for d in diagnostics:
        where = f"{d.file}:{d.line}:{d.col}" if d.line else d.file
        prefix = "warning: " if d.severity == "warning" else ""
        out.append(f"{where}: {prefix}{d.message}")
        if 0 < d.line <= len(lines):
            text = lines[d.line - 1].expandtabs(1)
            out.append(f"    {text}")
            width = 1
            if d.end_col and d.end_col > d.col:
                width = d.end_col - d.col
            out.append("    " + " " * (max(d.col, 1) - 1) + "^" * width)
        if d.hint:
            out.append(f"    hint: {d.hint}")
    return "\n".join(out)


def internal_error_message(exc: BaseException) -> str:
    """What the CLI prints for a bug of ours (never a bare traceback)."""
    return (
        f"internal error: {type(exc).__name__}: {exc}\n"
        "This is a bug in ctl_lang, not in your program. Please report it with the program and\n"
        "the command you ran; set CTL_DEBUG=1 to see the Python traceback."
    )
