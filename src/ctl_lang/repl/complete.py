# complete.py - tab completion for the REPL, aware of where in a statement the cursor is
"""Completion candidates for the text before the cursor.

:func:`candidates` is a pure function (tested directly); :class:`CtlCompleter` wraps it for
prompt_toolkit and completes file names after ``:load``, ``:save``, ``:plot`` and ``:trace``.

The context comes from the words before the cursor and the braces that are open: after
``using`` come laws, after ``move compliantly in`` frames, after ``run`` tasks, after a number
units (those of the dimension the place expects first: N after ``force 10``, s after ``for
0.2``, Hz after ``rate 50``, …), at the start of a line inside a move's block the directions of
the session's world (``x y az`` in the plane), inside ``until`` measurements, after ``=>``
outcomes, at the top level statement keywords, and in expressions params (and the task's own
arguments inside a task); ``ramp`` only where it is allowed (setpoints and feedforward).

A keyword is completed with the space that must follow it (``move`` → ``move ``, ``force`` →
``force ``), so Tab-Tab-Tab writes ``move compliantly in``; a name, a unit, a law (which may
take ``(``) or a direction (which takes ``:``) is completed without one.
"""

from __future__ import annotations

import re
from typing import Callable, Iterable

from prompt_toolkit.completion import Completer, Completion, PathCompleter
from prompt_toolkit.document import Document

from ..lexer import DIRECTIONS, FUNCTIONS, LAWS, MEASURES, OUTCOMES, STATEMENT_KEYWORDS

__all__ = ["candidates", "completions", "CtlCompleter", "UNITS", "expected_units"]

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

# Units a place expects, first in the list after a number (then all the others).
_FORCE = ("N", "kN", "N*mm")
_SPEED = ("mm/s", "rad/s", "deg/s")
_LENGTH = ("mm", "cm", "m", "rad", "deg")
_TIME = ("s", "ms")
_UNITS_AFTER = {
    "force": _FORCE, "velocity": _SPEED, "position": _LENGTH, "displacement": _LENGTH,
    "distance": ("mm", "cm", "m"), "time": _TIME, "for": _TIME, "rate": ("Hz",),
    "resolution": ("mm",), "noise": ("N",), "compliance": ("mm/N", "rad/(N*mm)"),
    "omega": ("rad/s", "/s"), "ki": ("/s",), "speed": ("%",), "torque": ("N*mm",),
    "tilt": ("deg", "rad"), "offset": ("mm",), "gap": ("mm",), "friction": (),
}
# Words always followed by more of the statement: completed with a trailing space.
_SPACED = set(STATEMENT_KEYWORDS) | {
    "compliantly", "in", "on", "at", "fixed", "to", "tool", "world", "tracked", "velocity",
    "force", "track", "position", "displacement", "distance", "time", "not", "and", "or", "fail",
    "limit", "origin", "orientation", "constrain", "feedforward", "using", "rate", "resolution",
    "noise", "compliance", "position_loop", "torque", "frame"}
_NOT_SPACED_KINDS = ("unit", "name", "law", "direction")


def expected_units(tokens: list[str]) -> tuple[str, ...]:
    """The units the place before a number expects: after ``y force >`` forces, after ``for``
    times, after ``rate`` frequencies, ... (empty when nothing in particular)."""
    for tok in reversed(tokens[-6:]):
        if tok in ("{", "}", "=>", "\n"):
            break
        if tok in _UNITS_AFTER:
            return _UNITS_AFTER[tok]
    return ()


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

    ``names(kind)`` gives the session's params, frames and tasks (kind: param | frame | task)
    and the directions of its world (kind: direction; none given: all six).
    """
    word, options = completions(text, names, worlds, commands)
    return word, [o.rstrip(" ") for o in options]


def completions(text: str, names: Names = lambda kind: (), worlds: Iterable[str] = (),
                commands: Iterable[str] = ()) -> tuple[str, list[str]]:
    """Like :func:`candidates`, but each option is the text Tab inserts: a keyword with the
    space that follows it."""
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

    try:  # the session world's directions (x y az in the plane); all six when not told
        directions = tuple(names("direction")) or DIRECTIONS
    except LookupError:
        directions = DIRECTIONS

    def pick(options: Iterable[str], kind: str = "keyword") -> tuple[str, list[str]]:
        seen, out = set(), []
        for o in options:
            if o.startswith(word) and o not in seen:
                seen.add(o)
                spaced = kind not in _NOT_SPACED_KINDS and o in _SPACED
                out.append(o + " " if spaced else o)
        return word, out

    if prev == "in" and prev2 == "compliantly":
        return word, [f + " " for f in pick(sorted(names("frame")), "name")[1]]  # `{` follows
    if prev == "run":
        return pick(sorted(names("task")), "name")
    if prev == "world" and (prev2 is None or prev2 == "}" or line_start):
        return pick(sorted(worlds), "name")
    if prev in _AFTER and _AFTER[prev]:
        if prev == "to" and prev2 != "fixed":
            pass
        elif prev == "on" and prev2 != "track":
            pass
        else:
            return pick(_AFTER[prev], "law" if prev == "using" else "keyword")
    if prev is not None and _NUMBER.match(prev):
        first = expected_units(tokens[:-1])
        return pick(list(first) + [u for u in UNITS if u not in first], "unit")
    if prev == ":" and prev2 in directions and inner == "move":
        return pick(_DIRECTION_KINDS)
    if prev in directions and inner in ("until",) or (prev in directions and "until" in tokens[-3:]):
        return pick(MEASURES[:4])
    in_until = inner == "until" or "until" in tokens
    functions = [f for f in FUNCTIONS if f != "ramp" or (inner == "move" and not in_until)]
    expression = (sorted(names("param")) + _task_args(tokens) + functions)
    if inner == "move" and (line_start or prev in ("{", ",")):
        return word, (pick([d for d in _MOVE_ITEMS if d in directions or d not in DIRECTIONS],
                           "direction")[1])
    if inner == "robot" and (line_start or prev == "{"):
        return pick(_ROBOT_ITEMS)
    if inner == "frame" and (line_start or prev == "{"):
        return pick(_FRAME_ITEMS)
    if inner == "task" and (line_start or prev in ("{", "}")):
        return pick(("move", "run"))
    if inner == "compliance" and (line_start or prev == "{"):
        return pick(directions, "direction")
    if inner == "until" and (line_start or prev in ("{", "and", "or", "not", "(")) or \
            prev in ("until", "and", "or", "not"):
        # a direction here is followed by its measurement: `y force`, so it takes a space
        return word, ([d + " " for d in pick(directions, "direction")[1]]
                      + pick(["distance", "time", "not"])[1] + pick(expression, "name")[1])
    if inner is None and (prev is None or line_start and prev in ("}",) or prev == "}"):
        return pick(STATEMENT_KEYWORDS)
    if inner is None and line_start:
        return word, pick(STATEMENT_KEYWORDS)[1] + pick(expression, "name")[1]
    return word, pick(expression, "name")[1] + (pick(["distance", "time"])[1] if "until" in tokens else [])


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
        word, options = completions(text, self.names, self.worlds(), self.commands)
        for option in options:
            yield Completion(option, start_position=-len(word), display=option.rstrip(" "))
