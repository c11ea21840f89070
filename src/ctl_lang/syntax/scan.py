# scan.py - the fast lexer: one regular expression for all tokens, the parser's state for context
"""A lexer that gives Lark's LALR parser the same tokens as Lark's contextual lexer, faster.

Lark's contextual lexer matches each token with the terminals of the parser's current state
only, and matches the whitespace between tokens as a token of its own. Here one regular
expression takes the gap and the next token in one match, and the parser's state is consulted
only where the grammar is ambiguous without it:

* a word is the keyword when the state takes that keyword, else a ``NAME`` when the state takes
  a name (``param force = …`` names a param ``force``);
* right after a number the state takes a ``UNIT`` and a unit is tried first, as the grammar's
  priority on ``UNIT`` says (``10 mm/s``).

Everything else the contextual lexer would decide by itself — a token the state does not take,
a keyword run into the word before it, a character no terminal matches, an operator where the
state takes only a shorter one — makes this lexer stop with :class:`Fallback`; the caller then
parses the text again with Lark's own lexer, which gives the exact result or error that a user
would have seen without this module. So the fast path is only ever a faster way to the same
tokens: tests compare both lexers on every program, golden case and fuzzed input.
"""

from __future__ import annotations

import re

from lark import Token
from lark.lexer import PatternStr

__all__ = ["Fallback", "FastLexer"]

_new_token = getattr(Token, "_future_new", Token)  # Token() without the keyword-argument shim
_WORD_CHARS = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_")


class Fallback(Exception):
    """The fast lexer cannot decide this token the way Lark's contextual lexer would."""


class FastLexer:
    """Tokens for ``parse_table``'s states, from the terminals of a loaded Lark grammar.

    The grammar must have the shape of ``ctl.lark``: the regular terminals ``NAME``,
    ``NUMBER``, ``STRING`` and ``UNIT``, one ignored gap terminal, and literal keywords and
    operators for the rest. The lexer is built from those terminal definitions, so it follows
    the grammar file rather than repeating its patterns.
    """

    def __init__(self, terminals, ignore, parse_table):
        by_name = {t.name: t for t in terminals}
        expected = {"NAME", "NUMBER", "STRING", "UNIT"}
        regexps = {t.name for t in terminals if not isinstance(t.pattern, PatternStr)}
        if len(ignore) != 1 or regexps != expected | set(ignore):
            raise ValueError(f"grammar terminals not of the expected shape: {sorted(regexps)}")
        name_re = re.compile(by_name["NAME"].pattern.to_regexp())
        self.keywords: dict[str, str] = {}  # word -> terminal name
        operators: dict[str, str] = {}
        for t in terminals:
            if isinstance(t.pattern, PatternStr):
                text = t.pattern.value
                if name_re.fullmatch(text):
                    self.keywords[text] = t.name
                else:
                    operators[text] = t.name
        self.operators = operators
        # `%` is a unit only (the UNIT check takes it); in the operator group it is matched,
        # so that a program writing `50 %` stays on the fast path
        ops = "|".join(re.escape(op) for op in sorted([*operators, "%"], key=len, reverse=True))
        gap = by_name[ignore[0]].pattern.to_regexp()
        # the gap is atomic, `(?>…)`: matched alone, as Lark matches it, and never given back
        # (a comment `# c` must not end early so that `c` becomes a name)
        self.gap = re.compile(gap)
        self.token = re.compile(
            f"(?>{gap})?(?:(?P<NAME>{by_name['NAME'].pattern.to_regexp()})"
            f"|(?P<NUMBER>{by_name['NUMBER'].pattern.to_regexp()})"
            f"|(?P<OP>{ops})"
            f"|(?P<STRING>{by_name['STRING'].pattern.to_regexp()}))")
        self.unit = re.compile(by_name["UNIT"].pattern.to_regexp())
        self.states = parse_table.states  # state -> {symbol: action}: the symbols it takes

    def lex(self, text: str, parser_state):
        """Yield the tokens of ``text``; ``parser_state`` is the LALR state being fed."""
        stack = parser_state.state_stack
        states, keywords, operators = self.states, self.keywords, self.operators
        match, unit = self.token.match, self.unit.match
        new, word_chars = _new_token, _WORD_CHARS
        pos, line, line_start, size = 0, 1, 0, len(text)
        while True:
            m = match(text, pos)
            if m is None:  # the end, after any gap; or a character no token starts with
                gap = self.gap.match(text, pos)
                if (gap.end() if gap else pos) < size:
                    raise Fallback(pos)
                return
            kind = m.lastgroup
            start, end = m.span(kind)
            if start != pos:  # the gap before the token: count its lines
                newlines = text.count("\n", pos, start)
                if newlines:
                    line += newlines
                    line_start = text.rindex("\n", pos, start) + 1
            takes = states[stack[-1]]
            if "UNIT" in takes:
                u = unit(text, start)
                if u is not None:
                    kind, end = "UNIT", u.end()
            value = text[start:end]
            if kind == "NAME":
                keyword = keywords.get(value)
                if keyword is not None and keyword in takes:
                    if start and text[start - 1] in word_chars:
                        raise Fallback(start)  # run into the word before it: Lark's error
                    kind = keyword
                elif "NAME" not in takes:
                    raise Fallback(start)
            elif kind == "OP":
                kind = operators.get(value)  # None for a `%` that is not a unit here
                if kind not in takes:
                    raise Fallback(start)
            elif kind not in takes:
                raise Fallback(start)
            column = start - line_start + 1
            yield new(kind, value, start, line, column, line, column + end - start, end)
            pos = end
