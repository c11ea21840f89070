# lexer.py - a Pygments lexer for ctl_lang, for the REPL's highlighting, docs and editors
"""Syntax highlighting of ctl_lang with Pygments.

Registered as the Pygments plugin lexer ``ctl`` (entry point group ``pygments.lexers``), so
``pygmentize -l ctl programs/contour.ctl``, Sphinx/MkDocs code blocks marked ``ctl`` and any
Pygments-based editor plugin pick it up once ctl_lang is installed.

The token classes follow the words of the language: statement and structure keywords, the
directions of the task frame (``x y z ax ay az``), the control laws (``I PI state_feedback``),
measurements in ``until`` conditions, numbers with their units, strings and ``#`` comments.
The word lists are kept beside the grammar's (``grammar/ctl.lark``); a test checks that every
keyword of the grammar is highlighted as one.
"""

from __future__ import annotations

from pygments.lexer import RegexLexer, bygroups, words
from pygments.token import (Comment, Keyword, Name, Number, Operator, Punctuation, String, Text,
                            Whitespace)

from .space import SPATIAL

__all__ = ["CtlLexer", "STATEMENT_KEYWORDS", "KEYWORDS", "DIRECTIONS", "LAWS", "MEASURES",
           "FUNCTIONS", "OUTCOMES", "UNIT_PATTERN"]

STATEMENT_KEYWORDS = ("world", "robot", "param", "frame", "task", "run", "move", "retry", "if", "let")
KEYWORDS = (
    "compliantly", "in", "until", "using", "track", "on", "for", "and", "or", "not",
    "origin", "at", "orientation", "tracked", "fixed", "to", "tool", "constrain", "feedforward",
    "position_loop", "compliance", "rate", "resolution", "noise", "limit", "torque", "damping", "delay",
    "arm", "servo", "centre", "times", "else",
)
OUTCOMES = ("next", "done", "fail")
DIRECTIONS = SPATIAL.directions
LAWS = ("I", "PI", "state_feedback")
# `force` and `velocity` are both direction kinds and measurements; one token class for both
MEASURES = ("force", "velocity", "position", "displacement", "distance", "time")
FUNCTIONS = ("min", "max", "abs", "sin", "cos", "ramp")

# the unit that follows a number, as in the grammar's UNIT terminal (same line only)
_UNIT_ATOM = r"(?:mm|cm|um|m|kN|mN|N|ms|us|s|min|kHz|Hz|mrad|rad|deg)(?![A-Za-z0-9_])(?:\^-?[0-9]+)?"
_UNIT_GROUP = rf"\({_UNIT_ATOM}(?:[*/]{_UNIT_ATOM})*\)"
UNIT_PATTERN = rf"(?:%|/?(?:{_UNIT_ATOM}|{_UNIT_GROUP})(?:[*/](?:{_UNIT_ATOM}|{_UNIT_GROUP}))*)"
_NUMBER = r"(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?"
_NAME = r"[A-Za-z_][A-Za-z0-9_]*"


class CtlLexer(RegexLexer):
    """Pygments lexer for ctl_lang task programs (``*.ctl``)."""

    name = "ctl_lang"
    aliases = ["ctl", "ctl_lang"]
    filenames = ["*.ctl"]
    mimetypes = ["text/x-ctl"]
    url = "https://github.com/ctl-lang/ctl_lang"

    tokens = {
        "root": [
            (r"[ \t\r\f]+", Whitespace),
            (r"\n", Whitespace),
            (r"#[^\n]*", Comment.Single),
            (r'"[^"\n]*"', String.Double),
            (r'"[^"\n]*', String.Double),  # unterminated, while typing in the REPL
            # a definition names something: highlight the new name as a definition
            (rf"(task|frame)(\s+)({_NAME})", bygroups(Keyword.Declaration, Whitespace, Name.Function)),
            (rf"(param|let)(\s+)({_NAME})", bygroups(Keyword.Declaration, Whitespace, Name.Variable)),
            (rf"(run)(\s+)({_NAME})", bygroups(Keyword, Whitespace, Name.Function)),
            (rf"(in)(\s+)(?!world\b)({_NAME})", bygroups(Keyword, Whitespace, Name.Function)),
            (rf"({_NUMBER})([ \t]*)({UNIT_PATTERN})",
             bygroups(Number.Float, Whitespace, Keyword.Type)),
            (_NUMBER, Number.Float),
            (r"%", Keyword.Type),
            (words(STATEMENT_KEYWORDS, suffix=r"\b"), Keyword.Declaration),
            (words(OUTCOMES, suffix=r"\b"), Keyword.Constant),
            (words(KEYWORDS, suffix=r"\b"), Keyword),
            (words(LAWS, suffix=r"\b"), Name.Class),
            (words(MEASURES, suffix=r"\b"), Name.Builtin),
            (words(DIRECTIONS, suffix=r"\b"), Name.Attribute),
            (rf"({'|'.join(FUNCTIONS)})(\s*)(\()", bygroups(Name.Builtin, Whitespace, Punctuation)),
            (rf"({_NAME})(\s*)(=)(?!>)", bygroups(Name.Variable, Whitespace, Operator)),
            (_NAME, Name),
            (r"=>|<=|>=|[<>=+\-*/]", Operator),
            (r"[{}(),:]", Punctuation),
            (r".", Text),
        ],
    }
