# complete.py - tab completion for the REPL, aware of where in a statement the cursor is
"""Completion candidates for the text before the cursor.

:func:`candidates` is a pure function (tested directly); :class:`CtlCompleter` wraps it for
prompt_toolkit and completes file names after ``:load``, ``:save``, ``:plot`` and ``:trace``.

The context comes from the words before the cursor and the braces that are open: after
``using`` come laws, after ``move compliantly in`` frames, after ``run`` tasks, after a number
units, at the start of a line inside a move's block directions, inside ``until`` measurements,
after ``=>`` outcomes, at the top level statement keywords, and in expressions params (and the
task's own arguments inside a task).
"""

from __future__ import annotations

import re
from typing import Callable, Iterable

from prompt_toolkit.completion import Completer, Completion, PathCompleter
from prompt_toolkit.document import Document

from ..lexer import DIRECTIONS, FUNCTIONS, LAWS, MEASURES, OUTCOMES, STATEMENT_KEYWORDS

__all__ = ["candidates", "CtlCompleter", "UNITS"]

UNITS = ("mm", "mm/s", "N", "N*mm", "N/mm", "mm/N", "rad", "rad/s", "deg", "deg/s", "s", "ms",
         "Hz", "/s", "%", "rad/(N*mm)", "m", "cm", "kN")
_ROBOT_ITEMS = ("position_loop", "compliance", "rate", "resolution", "noise", "limit")
_FRAME_ITEMS = ("origin", "orientation", "constrain", "feedforward")
_MOVE_ITEMS = DIRECTIONS + ("feedforward", "constrain")
_DIRECTION_KINDS = ("velocity", "force", "track")
_AFTER = {  # the word that must come next
    "move": ("compliantly",), "compliantly": ("in",), "track": ("on",),
    "on": ("velocity", "force"), "origin": ("at",), "at": ("tool", "world"),
    "orientation": ("tracked", "fixed"), "fixed": ("to",), "to": ("tool", "world"),
    "constrain": ("tool", "frame"), "limit": ("force", "torque", "velocity"),
    "using": LAWS, "=>": OUTCOMES, "not": (),
}
_TOKEN = re.compile(r'"[^"\n]*"?|#[^\n]*|=>|<=|>=|[0-9.]+(?:[eE][-+]?[0-9]+)?|[A-Za-z_][A-Za-z0-9_]*|\S')
_NUMBER = re.compile(r"[0-9.]+(?:[eE][-+]?[0-9]+)?$")

Names = Callable[[str], Iterable[str]]


def _tokens(text: str) -> list[str]:
    return [t for t in _TOKEN.findall(text) if not t.startswith("#")]


def _blocks(tokens: list[str]) -> list[str]:
    """What each open ``{`` belongs to: move, until, robot, frame, task, world, compliance."""
    stack: list[str] = []
    for i, tok in enumerate(tokens):
        if tok == "{":
            kind = "block"
            for back in reversed(tokens[:i]):
                if back in ("until", "move", "robot", "frame", "task", "world", "compliance"):
                    kind = back
                    break
                if back in ("{", "}"):
                    break
            stack.append(kind)
        elif tok == "}" and stack:
            stack.pop()
    return stack


def _task_args(tokens: list[str]) -> list[str]:
    """The parameters of the task whose body the cursor is in."""
    for i in range(len(tokens) - 1, -1, -1):
        if tokens[i] == "task" and i + 2 < len(tokens) and tokens[i + 2] == "(":
            out, j = [], i + 3
            while j < len(tokens) and tokens[j] != ")":
                if re.match(r"[A-Za-z_]\w*$", tokens[j]) and tokens[j - 1] in ("(", ","):
                    out.append(tokens[j])
                j += 1
            return out
    return []


def candidates(text: str, names: Names = lambda kind: (), worlds: Iterable[str] = (),
               commands: Iterable[str] = ()) -> tuple[str, list[str]]:
    """``(word, candidates)``: the word being typed before the cursor and what may complete it.

    ``names(kind)`` gives the session's params, frames and tasks (kind: param | frame | task).
    """
    stripped = text.lstrip()
    if stripped.startswith(":"):
        head, sep, rest = stripped[1:].partition(" ")
        if not sep:
            return ":" + head, [":" + c for c in commands if c.startswith(head)]
        word = rest.split(" ")[-1]
        if head == "world":
            return word, sorted(w for w in worlds if w.startswith(word))
        if head == "help":
            return word, [c for c in commands if c.startswith(word)]
        return word, []
    m = re.search(r"[A-Za-z_][A-Za-z0-9_]*$", text)
    word = m.group(0) if m else ""
    before = text[: len(text) - len(word)]
    tokens = _tokens(before)
    if tokens and tokens[-1].startswith('"') and not (len(tokens[-1]) > 1 and tokens[-1].endswith('"')):
        return word, []  # inside a string
    prev = tokens[-1] if tokens else None
    prev2 = tokens[-2] if len(tokens) > 1 else None
    line_start = not before.split("\n")[-1].strip()
    blocks = _blocks(tokens)
    inner = blocks[-1] if blocks else None

    def pick(options: Iterable[str]) -> tuple[str, list[str]]:
        seen, out = set(), []
        for o in options:
            if o.startswith(word) and o not in seen:
                seen.add(o)
                out.append(o)
        return word, out

    if prev == "in" and prev2 == "compliantly":
        return pick(sorted(names("frame")))
    if prev == "run":
        return pick(sorted(names("task")))
    if prev == "world" and (prev2 is None or prev2 == "}" or line_start):
        return pick(sorted(worlds))
    if prev in _AFTER and _AFTER[prev]:
        if prev == "to" and prev2 != "fixed":
            pass
        elif prev == "on" and prev2 != "track":
            pass
        else:
            return pick(_AFTER[prev])
    if prev is not None and _NUMBER.match(prev):
        return pick(UNITS)
    if prev == ":" and prev2 in DIRECTIONS and inner == "move":
        return pick(_DIRECTION_KINDS)
    if prev in DIRECTIONS and inner in ("until",) or (prev in DIRECTIONS and "until" in tokens[-3:]):
        return pick(MEASURES[:4])
    expression = (sorted(names("param")) + _task_args(tokens) + list(FUNCTIONS))
    if inner == "move" and (line_start or prev in ("{", ",")):
        return pick(_MOVE_ITEMS)
    if inner == "robot" and (line_start or prev == "{"):
        return pick(_ROBOT_ITEMS)
    if inner == "frame" and (line_start or prev == "{"):
        return pick(_FRAME_ITEMS)
    if inner == "task" and (line_start or prev in ("{", "}")):
        return pick(("move", "run"))
    if inner == "compliance" and (line_start or prev == "{"):
        return pick(DIRECTIONS)
    if inner == "until" and (line_start or prev in ("{", "and", "or", "not", "(")) or \
            prev in ("until", "and", "or", "not"):
        return pick([d for d in DIRECTIONS] + ["distance", "time", "not"] + expression)
    if inner is None and (prev is None or line_start and prev in ("}",) or prev == "}"):
        return pick(STATEMENT_KEYWORDS)
    if inner is None and line_start:
        return pick(list(STATEMENT_KEYWORDS) + expression)
    return pick(expression + (["distance", "time"] if "until" in tokens else []))


class CtlCompleter(Completer):
    """prompt_toolkit completer over :func:`candidates`, with file names for file commands."""

    FILE_COMMANDS = ("load", "save", "plot", "trace")

    def __init__(self, names: Names, worlds: Callable[[], Iterable[str]], commands: Iterable[str]):
        self.names = names
        self.worlds = worlds
        self.commands = list(commands)
        self.paths = PathCompleter(expanduser=True)

    def get_completions(self, document, complete_event):
        text = document.text_before_cursor
        stripped = text.lstrip()
        if stripped.startswith(":"):
            head, sep, rest = stripped[1:].partition(" ")
            if sep and head in self.FILE_COMMANDS:
                sub = Document(rest, len(rest))
                yield from self.paths.get_completions(sub, complete_event)
                return
        word, options = candidates(text, self.names, self.worlds(), self.commands)
        for option in options:
            yield Completion(option, start_position=-len(word))
