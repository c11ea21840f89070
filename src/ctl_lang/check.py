# check.py - semantic checks of a parsed program: names, directions, units, laws, outcomes
"""Semantic checking (STUB: replaced by the full checker of issue #2).

``check(program, text, path)`` returns a :class:`Checked` program or raises
:class:`~ctl_lang.errors.CtlSemanticError` carrying every problem found, sorted by position.
Warnings (a move that can never end, ...) come back in ``Checked.warnings``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .errors import Diagnostic
from .syntax import ast

__all__ = ["Checked", "check"]


@dataclass
class Checked:
    """A program that passed the checks, with the text it came from and its warnings."""

    program: ast.Program
    text: str
    path: str
    warnings: list[Diagnostic] = field(default_factory=list)


def check(program: ast.Program, text: str = "", path: str = "<input>") -> Checked:
    return Checked(program, text, path)
