"""The fast lexer (syntax/scan.py) against Lark's contextual lexer: the same tokens, always.

Both lexers feed the same LALR parser. Where the fast lexer gives a program's tokens, they must
be exactly Lark's (type, text, offsets, lines, columns); where it stops (``Fallback``), what it
gave so far must be the start of Lark's tokens, because the parser then starts again with
Lark's lexer and the user sees Lark's result. Checked on every program, every golden case, the
benchmark's program, and mutated and generated programs.
"""

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from lark.lexer import LexerThread
from test_properties import FAST, SEEDS, SEPARATORS, _TOKEN, _mutate, program

from ctl_lang.errors import CtlError
from ctl_lang.syntax import ast, parse
from ctl_lang.syntax import parser as syntax_parser
from ctl_lang.syntax.fmt import format_program
from ctl_lang.syntax.scan import Fallback

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = sorted((ROOT / "tests" / "golden").glob("*/*.ctl"))


class _Recorder:
    def __init__(self, inner):
        self.inner, self.tokens = inner, []

    def lex(self, parser_state):
        for token in self.inner.lex(parser_state):
            self.tokens.append(token)
            yield token


def _fields(tokens):
    return [(t.type, str(t), t.start_pos, t.line, t.column, t.end_line, t.end_column, t.end_pos)
            for t in tokens]


def _run(parse, text):
    """(outcome, tokens): outcome is 'ok', 'fallback' or the error's class name."""
    inline = syntax_parser.load_grammar().options.transformer
    inline.depth.clear()
    inline.builder.grouped.clear()
    reset = syntax_parser._SOURCE.set(text)  # Lark's path checks keywords against the text
    tokens = []
    try:
        parse(tokens)
        outcome = "ok"
    except Fallback:
        outcome = "fallback"
    except Exception as exc:  # the parser's and the callbacks' own errors
        outcome = type(exc).__name__
    finally:
        syntax_parser._SOURCE.reset(reset)
        inline.depth.clear()
        inline.builder.grouped.clear()
    return outcome, _fields(tokens)


def _lark(text, tokens):
    grammar = syntax_parser.load_grammar()
    recorder = _Recorder(LexerThread.from_text(grammar.parser.lexer, text))
    try:
        syntax_parser._lalr(grammar).parse(recorder, "start")
    finally:
        tokens.extend(recorder.tokens)


def _compare(text):
    ref_outcome, ref = _run(lambda tokens: _lark(text, tokens), text)
    outcome, fast = _run(lambda tokens: syntax_parser._fast_parser().parse(text, tokens), text)
    if outcome == "fallback":
        assert fast == ref[:len(fast)], "the fast path took other tokens before it stopped"
        assert ref_outcome != "ok", "the fast path gave up on a program Lark parses"
    else:
        assert (outcome, fast) == (ref_outcome, ref)
    return outcome


def _spans(node):
    """Every node's class and span, in order: equality of trees ignores spans, this does not."""
    return [(type(n).__name__, n.span) for n in ast.walk(node) if hasattr(n, "span")]


@pytest.mark.parametrize("path", sorted((ROOT / "programs").glob("*.ctl")) + GOLDEN,
                         ids=lambda p: f"{p.parent.name}/{p.name}")
def test_programs_and_golden_cases_lex_alike(path):
    text = path.read_text(encoding="utf-8")
    outcome = _compare(text)
    if outcome == "ok":
        fast = syntax_parser.parse_fast(text)
        assert fast is not None
        assert _spans(fast) == _spans(_reference_parse(text)) and fast == _reference_parse(text)


def _reference_parse(text):
    """The tree from Lark's own lexer (the path a fallback takes)."""
    original = syntax_parser.parse_fast
    syntax_parser.parse_fast = lambda _text: None
    try:
        return parse(text)
    finally:
        syntax_parser.parse_fast = original


def test_every_valid_program_in_the_repository_takes_the_fast_path():
    # the speed of the front end rests on this: a valid program that fell back would parse
    # correctly but at Lark's pace
    texts = [p.read_text(encoding="utf-8") for p in sorted((ROOT / "programs").glob("*.ctl"))]
    texts += [p.read_text(encoding="utf-8") for p in sorted((ROOT / "tests" / "golden" / "ast").glob("*.ctl"))]
    assert texts
    for text in texts:
        assert syntax_parser.parse_fast(text) is not None


def test_the_benchmark_program_takes_the_fast_path():
    import sys
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        from bench_frontend import generated_program
    finally:
        sys.path.pop(0)
    text = generated_program(400)
    assert _compare(text) == "ok"


@pytest.mark.parametrize("text, outcome", [
    ("param force = 10 N", "ok"),                       # a keyword where only a name can be
    ("param a = 10 mm/s param b = 71 %", "ok"),         # units after numbers, `%` included
    ("param a = 10\nmm", "ok"),                         # a unit atom on the next line is a unit
    ("param a = (1 + 2) * 3 /s", "ok"),
    ("task go { } rungo", "fallback"),                  # glued keyword: Lark's words for it
    ("param a = 1 N @", "fallback"),                    # no token starts with `@`
    ('world "unterminated', "fallback"),
    ("param a = 1 N; param b = 2 N", "fallback"),
    ("", "ok"), ("   # only a comment\n", "ok"),
])
def test_cases_where_context_decides(text, outcome):
    assert _compare(text) == outcome


def test_a_syntax_error_reads_the_same_on_either_path():
    text = "param a = 1 N\nmove compliantly in f { x: velocity 1 mm/s } until y force > 2 N =>\n"
    with pytest.raises(CtlError) as fast:
        parse(text, "e.ctl")
    original = syntax_parser.parse_fast
    syntax_parser.parse_fast = lambda _text: None
    try:
        with pytest.raises(CtlError) as slow:
            parse(text, "e.ctl")
    finally:
        syntax_parser.parse_fast = original
    assert fast.value.render(text) == slow.value.render(text)


@settings(max_examples=600, **FAST)
@given(st.sampled_from(SEEDS), st.data())
def test_mutated_programs_lex_alike(seed, data):
    _compare(_mutate(seed, data))


@settings(max_examples=300, **FAST)
@given(program, st.data())
def test_generated_programs_in_any_layout_lex_alike(tree, data):
    tokens = _TOKEN.findall(format_program(tree))
    seps = data.draw(st.lists(SEPARATORS, min_size=len(tokens), max_size=len(tokens)))
    text = "".join(t + s for t, s in zip(tokens, seps))
    _compare(text)
    _compare(_mutate(text, data))
