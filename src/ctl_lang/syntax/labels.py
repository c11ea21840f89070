# labels.py - turn Lark's syntax errors into messages that say what was expected
"""Syntax-error diagnosis.

Lark reports the token it did not expect and the terminals it would have taken. We turn that
into a sentence, name the terminals as the user writes them, and for the common mistakes
(recognised with ``UnexpectedInput.match_examples`` on small bad programs) add a specific hint.
"""

from __future__ import annotations

import difflib
import functools
import re

from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from ..errors import Diagnostic, source_lines
from ..space import SPATIAL

__all__ = ["diagnose", "EXAMPLES"]

DIRECTIONS = SPATIAL.directions
MEASUREMENTS = ("force", "velocity", "position", "displacement")

# Labelled examples of common mistakes: each label maps to programs that make that mistake at
# their last token. Lark matches a new error against the parser state these examples end in.
EXAMPLES: dict[str, list[str]] = {
    "unclosed_brace": [
        "frame f { origin at tool",
        "robot { rate 50 Hz",
        "task t { move compliantly in f { x: velocity 0 mm/s }",
        "move compliantly in f { x: velocity 0 mm/s y: force 1 N",
        "world w { a = 1",
    ],
    "missing_unit": [
        "robot { rate 50 Hz/ }",
        "param p = 10 mm/",
    ],
    "direction_colon": [
        "move compliantly in f { x velocity 0 mm/s }",
        "move compliantly in f { x: velocity 0 mm/s y force 10 N }",
    ],
    "missing_until_arrow": [
        "move compliantly in f { x: velocity 1 mm/s } until { time > 1 s done }",
        'move compliantly in f { x: velocity 1 mm/s } until { time > 1 s fail "x" }',
    ],
    "directive_kind": [
        "move compliantly in f { x: speed 0 mm/s }",
        "move compliantly in f { x: velocity 0 mm/s y: forse 10 N }",
        "move compliantly in f { x: tracking on velocity }",
    ],
}


def _terminal_text(parser, name: str) -> str:
    """How a terminal looks in a program: keywords and punctuation as written."""
    special = {"NAME": "a name", "NUMBER": "a number", "UNIT": "a unit", "STRING": "a string",
               "$END": "the end of the program"}
    if name in special:
        return special[name]
    try:
        pattern = parser.get_terminal(name).pattern
    except (KeyError, AttributeError):
        return name.lower()
    if pattern.type == "str":
        return f"`{pattern.value}`"
    return name.lower()


def _keyword_values(parser, names) -> list[str]:
    out = []
    for name in names:
        try:
            pattern = parser.get_terminal(name).pattern
        except (KeyError, AttributeError):
            continue
        if pattern.type == "str" and re.fullmatch(r"[a-z_]+", pattern.value):
            out.append(pattern.value)
    return out


@functools.lru_cache(maxsize=None)
def _example_parser():
    from .parser import load_grammar
    return load_grammar()


@functools.lru_cache(maxsize=1)
def _example_states() -> list[tuple[str, object, frozenset, str]]:
    """(label, LALR state, accepted terminals, token) of each example's error, computed once."""
    parser = _example_parser()
    out = []
    for label, programs in EXAMPLES.items():
        for program in programs:
            try:
                parser.parse(program)
            except UnexpectedInput as ut:
                state = getattr(ut, "state", None)
                if state is not None:
                    out.append((label, state.position, frozenset(getattr(ut, "accepts", None) or ()),
                                str(getattr(ut, "token", ""))))
    return out


def _label(exc: UnexpectedInput) -> str | None:
    """The label of the example that fails in the same parser state as ``exc``.

    Lark's ``match_examples`` also compares the depth of the parser stack, which depends on how
    many statements come before the error; the LALR state and the accepted terminals alone say
    which mistake it is, wherever it is in a program.
    """
    state = getattr(exc, "state", None)
    if state is None:
        return None
    accepts = frozenset(getattr(exc, "accepts", None) or ())
    token = str(getattr(exc, "token", ""))
    candidate = None
    for label, position, example_accepts, example_token in _example_states():
        if position == state.position and example_accepts == accepts:
            if example_token == token:
                return label
            candidate = candidate or label
    return candidate


def _expected_list(parser, expected) -> str:
    words = sorted({_terminal_text(parser, e) for e in expected if not e.startswith("__")})
    if len(words) > 8:
        words = words[:8] + ["…"]
    return ", ".join(words)


def diagnose(exc: UnexpectedInput, text: str, path: str) -> Diagnostic:
    """One diagnostic for a syntax error: place, what was found, what was expected, a hint."""
    parser = _example_parser()
    line, col = getattr(exc, "line", 0) or 0, getattr(exc, "column", 0) or 0

    if isinstance(exc, UnexpectedCharacters):
        char = text[exc.pos_in_stream] if exc.pos_in_stream < len(text) else ""
        if char == '"':
            return Diagnostic("unterminated string", line, col, path,
                              hint='close the string with `"` on the same line')
        return Diagnostic(f"unexpected character `{char}`", line, col, path,
                          hint=_chars_hint(parser, exc, char))

    if isinstance(exc, UnexpectedEOF) or (isinstance(exc, UnexpectedToken) and exc.token.type == "$END"):
        expected = getattr(exc, "expected", None) or getattr(exc, "accepts", None) or set()
        # the parser's lines (split at \n only), the end of the text on the last one
        lines = source_lines(text[:-1] if text.endswith("\n") else text) or [""]
        line = len(lines)
        col = len(lines[-1]) + 1
        if "RBRACE" in expected:
            return Diagnostic("unexpected end of the program: a `{` is not closed", line, col, path,
                              hint="add the missing `}`; every `{` needs its `}`")
        if _label(exc) == "missing_unit" or text.rstrip().endswith("/"):
            return Diagnostic("unexpected end of the program", line, col, path,
                              hint="`/` needs a unit or a value after it, e.g. `10 mm/s` or `8.3 /s`")
        return Diagnostic("unexpected end of the program", line, col, path,
                          hint=f"expected {_expected_list(parser, expected)}")

    assert isinstance(exc, UnexpectedToken)
    token = exc.token
    expected = exc.accepts or exc.expected
    found = f"`{token}`" if token.type != "$END" else "the end of the program"
    message = f"unexpected {found}"
    hint = f"expected {_expected_list(parser, expected)}"
    end_col = col + len(str(token))

    label = _label(exc)
    keywords = _keyword_values(parser, expected)
    if token.type == "NAME" and _prev_name(text, exc) in DIRECTIONS:
        # `y forse > 3 N`: after a direction, a word is a measurement (Lark's state there has
        # already reduced the direction to a name, so the measurements are not in `expected`)
        keywords = keywords + list(MEASUREMENTS)
    close = difflib.get_close_matches(str(token), keywords, n=1, cutoff=0.6) if token.type == "NAME" else []

    unit = _unit_before(text, token)
    if close:
        message = f"unknown word `{token}`"
        hint = f"did you mean `{close[0]}`?"
    elif unit is not None:
        # a word right after a number on its line was meant as a unit: `0 mms` (then the parser
        # took it for a direction and failed on the token after it)
        word, uline, ucol = unit
        return Diagnostic(f"unknown unit `{word}`", uline, ucol, path,
                          hint=_unit_hint(word), end_col=ucol + len(word))
    elif str(token) == "at" and _prev_name(text, exc) == "center":
        # `compliance { … center at (…) }`: the word is `centre`
        match = re.search(r"(center)\s*$", text[: exc.token.start_pos])
        pos = match.start(1)
        cline = text.count("\n", 0, pos) + 1
        ccol = pos - (text.rfind("\n", 0, pos) + 1) + 1
        return Diagnostic("unknown word `center`", cline, ccol, path,
                          hint="did you mean `centre`? The compliance centre is `centre at (x, y, z)`",
                          end_col=ccol + len("center"))
    elif str(token) == "centre" and "COMPLIANCE" in expected:
        hint = ("the compliance centre goes inside the compliance's braces: "
                "`compliance { x: 0.3 mm/N … centre at (0 mm, 0 mm, -60 mm) }`")
    elif label == "unclosed_brace" or ("RBRACE" in expected and token.type in {"MOVE", "TASK", "FRAME", "ROBOT", "PARAM", "RUN", "WORLD"}):
        message = f"unexpected {found}: the block before it is not closed"
        hint = "add the missing `}`; every `{` needs its `}`"
    elif label == "direction_colon" or ("COLON" in expected and token.type in {"VELOCITY", "FORCE", "TRACK"}):
        kind = str(token) if str(token) in ("velocity", "force", "track") else "velocity"
        name = _prev_name(text, exc)
        word = _word_before_name(text, exc)
        if name not in DIRECTIONS and word is not None and word[0].lower() in ("inf", "infinity", "nan"):
            # `y: force inf N`: `inf` was read as a name, `N` as the next direction; the caret
            # goes to `inf`, not to the line after it
            pos = word[1]
            line = text.count("\n", 0, pos) + 1
            col = pos - (text.rfind("\n", 0, pos) + 1) + 1
            return Diagnostic(f"`{word[0]}` is not a number", line, col, path,
                              hint="write a finite number (at most about 1.8e308)", end_col=col + len(word[0]))
        message = f"missing `:` after the direction `{name}`"
        hint = f"write the direction with a colon: `{name}: {kind} …`"
    elif label == "missing_unit":
        hint = "`/` needs a unit or a value after it, e.g. `10 mm/s` or `8.3 /s`"
    elif label == "missing_until_arrow":
        message = f"missing `=>` before `{token}`"
        hint = "each line of an `until { … }` block reads `condition => outcome`"
    elif label == "directive_kind" or token.type == "NAME" and {"VELOCITY", "FORCE", "TRACK"} <= set(expected):
        hint = "a direction is `velocity <value>`, `force <value> [using LAW]` or `track on velocity|force`"
    elif token.type == "NAME" and _after_number(text, token):
        message = f"unknown unit `{token}`"
        hint = _unit_hint(str(token))
    elif token.type == "NAME" and str(token) not in DIRECTIONS and "COLON" in expected:
        hint = f"directions are {', '.join(DIRECTIONS)}"
    return Diagnostic(message, line, col, path, hint=hint, end_col=end_col)


_COMMON_UNITS = ("mm", "mm/s", "N", "N*mm", "N/mm", "mm/N", "s", "ms", "Hz", "rad", "rad/s", "deg",
                 "deg/s", "/s", "rad/(N*mm)", "%")
_UNITS_TEXT = ("units are mm, cm, m, um, N, kN, mN, s, ms, min, Hz, kHz, rad, mrad, deg, % and "
               "products or quotients of them, e.g. `mm/s`, `N*mm`, `rad/(N*mm)`")
_UNIT_ATOM = re.compile(r"(?:mm|cm|um|m|kN|mN|N|ms|us|s|min|kHz|Hz|mrad|rad|deg)")
_BEFORE = re.compile(r"(?:^|[^\w.])(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?[ \t]+([A-Za-z_]\w*)[ \t]*(?:#[^\n]*)?\s*$")


def _unit_hint(word: str) -> str:
    close = difflib.get_close_matches(word, _COMMON_UNITS, n=1, cutoff=0.6)
    return f"did you mean `{close[0]}`?" if close else _UNITS_TEXT


def _unit_before(text: str, token):
    """``(word, line, col)`` when the word before ``token`` directly follows a number on its line."""
    if token.type == "$END" or getattr(token, "start_pos", None) is None:
        return None
    start = max(0, token.start_pos - 200)
    m = _BEFORE.search(text, start, token.start_pos)
    if not m or m.group(1) in DIRECTIONS or _UNIT_ATOM.fullmatch(m.group(1)):
        return None
    pos = m.start(1)
    line = text.count("\n", 0, pos) + 1
    return m.group(1), line, pos - text.rfind("\n", 0, pos)


def _after_number(text: str, token) -> bool:
    before = text[: token.start_pos].rstrip(" \t")
    return bool(re.search(r"[0-9.]$", before)) or bool(re.search(r"[0-9.]\s*[A-Za-z%/()*^0-9]*[*/]$", before))


def _word_before_name(text: str, exc):
    """``(word, position)`` of the word before the name that precedes the unexpected token."""
    match = re.search(r"([A-Za-z_]\w*)\s+[A-Za-z_]\w*\s*$", text[: exc.token.start_pos])
    return (match.group(1), match.start(1)) if match else None


def _prev_name(text: str, exc) -> str:
    match = re.search(r"([A-Za-z_]\w*)\s*$", text[: exc.token.start_pos])
    return match.group(1) if match else "x"


def _chars_hint(parser, exc: UnexpectedCharacters, char: str) -> str:
    allowed = getattr(exc, "allowed", None) or set()
    if allowed:
        return f"expected {_expected_list(parser, allowed)}"
    return "this character has no meaning in ctl_lang"
