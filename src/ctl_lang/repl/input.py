# input.py - when is a REPL entry finished: statement completeness and command lines
"""Decide whether the text typed so far is a whole entry, or the REPL should ask for more.

Completeness comes from Lark's interactive parser (:func:`ctl_lang.syntax.is_complete`): the
text is complete when the parser could stop at its end. One rule is added on top, for moves:
``move … { … }`` is already a whole statement, but its ``until`` part is usually written after
the closing brace — often on the next line. So a move that has no ``until`` yet waits for one
more line; an empty line sends it as it is (the same rule Python's REPL uses for blocks).

Command lines start with ``:`` and are always one line.
"""

from __future__ import annotations

from ..errors import CtlError
from ..syntax import ast, is_complete, parse

__all__ = ["needs_more", "is_command"]


def is_command(text: str) -> bool:
    """True for a REPL command line such as ``:save out.ctl``."""
    return text.lstrip().startswith(":")


def needs_more(text: str) -> bool:
    """True when ``text`` is an unfinished entry: show the continuation prompt and read on."""
    if not text.strip() or is_command(text):
        return False
    if not is_complete(text):
        return True  # an open brace, a move without its block, `until` without a condition...
    if not text.split("\n")[-1].strip():
        return False  # an empty line sends what is there
    return _ends_in_open_move(text)


def _ends_in_open_move(text: str) -> bool:
    """The last statement is a move that has no ``until`` (yet)."""
    try:
        program = parse(text)
    except CtlError:
        return False  # a syntax error: send it, so the user sees the message
    if not program.statements:
        return False
    last = program.statements[-1]
    return isinstance(last, ast.MoveStmt) and last.until is None
