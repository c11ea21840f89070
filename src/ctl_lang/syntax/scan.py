# scan.py - the fast path of the parser: one regular expression a token, Lark's LALR table
"""Parse with Lark's own LALR table and callbacks, lexing as Lark's contextual lexer does, faster.

Lark's contextual lexer matches each token with the terminals of the parser's current state
only, matches the whitespace between tokens as a token of its own, and hands each token to the
LALR loop through a generator. Here one regular expression takes the gap and the next token in
one match, the LALR loop runs in the same function over the same table (Lark's, with each
reduction's callback looked up once), and the parser's state is consulted only where the grammar
is ambiguous without it:

* a word is the keyword when the state takes that keyword, else a ``NAME`` when the state takes
  a name (``param force = …`` names a param ``force``);
* right after a number the state takes a ``UNIT``, and a unit is tried first, as the grammar's
  priority on ``UNIT`` says (``10 mm/s``).

Anything else, and anything that is not a well-formed program — a token the state does not
take, a word run into the number before it, a character no terminal matches, an operator where
the state takes only a shorter one — stops this parser with :class:`Fallback`; the caller then
parses the text again with Lark's lexer and loop, which give the result or the syntax error a
user would have seen without this module. So the fast path is only ever a faster way to the
same tree: tests compare its tokens with Lark's on every program, golden case and fuzzed input.
"""

from __future__ import annotations

import re

from lark import Token
from lark.lexer import PatternStr
from lark.parsers.lalr_analysis import Shift

__all__ = ["Fallback", "FastParser"]

_new_token = getattr(Token, "_future_new", Token)  # Token() without the keyword-argument shim
_WORD_CHARS = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_")


class Fallback(Exception):
    """The fast path stops here: only Lark's lexer and loop can say what the text is."""


class FastParser:
    """A parser on Lark's ``parse_table`` and ``callbacks``, its lexer built from Lark's terminals.

    The grammar must have the shape of ``ctl.lark``: the regular terminals ``NAME``,
    ``NUMBER``, ``STRING`` and ``UNIT``, one ignored gap terminal, and literal keywords and
    operators for the rest. The lexer is built from those terminal definitions, so it follows
    the grammar file rather than repeating its patterns.
    """

    def __init__(self, terminals, ignore, parse_table, callbacks, start: str = "start"):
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
        self.start_state = parse_table.start_states[start]
        self.end_state = parse_table.end_states[start]
        # the table with its actions unpacked: a shift is the next state (an int), a reduction
        # (length of the rule, the rule's name, its callback); the callback is None for a rule
        # that passes its one child up (`?expr: term`): the value stays where it is on the stack
        self.table = {
            state: {symbol: arg if action is Shift else
                    (len(arg.expansion), arg.origin.name, None if _passes_child_up(arg) else callbacks[arg])
                    for symbol, (action, arg) in actions.items()}
            for state, actions in parse_table.states.items()}

    def parse(self, text: str, tokens: list | None = None):
        """The value of the start rule's callback for ``text``; raises :class:`Fallback`.

        ``tokens``, when given, receives every token as the parser takes it (the tests compare
        them with the tokens of Lark's contextual lexer).
        """
        table, keywords, operators, end_state = self.table, self.keywords, self.operators, self.end_state
        match, unit = self.token.match, self.unit.match
        new, word_chars = _new_token, _WORD_CHARS
        stack, values = [self.start_state], []
        pos, line, line_start, size = 0, 1, 0, len(text)
        while True:
            m = match(text, pos)
            takes = table[stack[-1]]
            if m is None:  # the end, after any gap; or a character no token starts with
                gap = self.gap.match(text, pos)
                if (gap.end() if gap else pos) < size:
                    raise Fallback(pos)
                kind, token, start = "$END", None, size
            else:
                kind = m.lastgroup
                start, end = m.span(kind)
                if start != pos:  # the gap before the token: count its lines
                    newlines = text.count("\n", pos, start)
                    if newlines:
                        line += newlines
                        line_start = text.rindex("\n", pos, start) + 1
                if "UNIT" in takes:
                    u = unit(text, start)
                    if u is not None:
                        kind, end = "UNIT", u.end()
                value = text[start:end]
                if kind == "NAME":
                    if start and text[start - 1] in word_chars:
                        raise Fallback(start)  # run into the number before it: the parser's error
                    keyword = keywords.get(value)
                    if keyword is not None and keyword in takes:
                        kind = keyword
                elif kind == "OP":
                    kind = operators.get(value)  # None for a `%` that is not a unit here
                column = start - line_start + 1
                token = new(kind, value, start, line, column, line, column + end - start, end)
            while True:  # reduce until the token shifts (or, at the end, the start rule is done)
                action = takes.get(kind)
                if action is None:
                    raise Fallback(start)  # a syntax error, or a token only Lark's lexer sees
                if type(action) is int:
                    if token is None:
                        raise Fallback(start)
                    stack.append(action)
                    values.append(token)
                    if tokens is not None:
                        tokens.append(token)
                    break
                length, name, callback = action
                if callback is None:  # one child, passed up as it is
                    stack.pop()
                else:
                    if length:
                        children = values[-length:]
                        del stack[-length:]
                        del values[-length:]
                    else:
                        children = []
                    values.append(callback(children))
                state = table[stack[-1]][name]
                stack.append(state)
                if token is None and state == end_state:
                    return values[-1]
                takes = table[state]
            pos = end


def _passes_child_up(rule) -> bool:
    """True when Lark's callback for ``rule`` returns its one child unchanged: an inlined rule
    (``?name``) of one symbol that is neither spliced (``_name``) nor optional."""
    options = rule.options
    return (options.expand1 and not rule.alias and len(rule.expansion) == 1
            and not rule.expansion[0].name.startswith("_") and not any(options.empty_indices))
