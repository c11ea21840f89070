# test_lexer.py - the Pygments lexer: whole programs, every grammar keyword, units, the entry point
import re
from pathlib import Path

import pytest
from pygments.token import Comment, Error, Keyword, Name, Number, String, Token

from ctl_lang.lexer import CtlLexer
from ctl_lang.syntax.parser import grammar_text

ROOT = Path(__file__).resolve().parents[1]
PROGRAMS = sorted((ROOT / "programs").glob("*.ctl"))


def tokens(text: str) -> list[tuple]:
    return [(t, v) for t, v in CtlLexer().get_tokens(text) if v.strip()]


def kind_of(text: str, word: str):
    return next(t for t, v in tokens(text) if v == word)


@pytest.mark.parametrize("path", PROGRAMS, ids=lambda p: p.name)
def test_every_program_lexes_without_errors_and_round_trips(path):
    text = path.read_text()
    toks = list(CtlLexer().get_tokens(text))
    expected = text if text.endswith("\n") else text + "\n"  # Pygments ends the text with a newline
    assert "".join(v for _, v in toks) == expected
    assert not [v for t, v in toks if t in Error]
    # nothing of a real program falls through to the catch-all
    assert not [v for t, v in toks if t is Token.Text and v.strip()]


def test_every_keyword_of_the_grammar_is_highlighted_as_a_word_of_the_language():
    words = set(re.findall(r'"([a-z_]+)"', grammar_text()))
    assert {"move", "compliantly", "until", "track", "feedforward"} <= words
    plain = []
    for word in sorted(words):
        kind = kind_of(f"{word} ", word)
        if not (kind in Keyword or kind in Name.Builtin):
            plain.append((word, kind))
    assert plain == []


@pytest.mark.parametrize("text, word, kind", [
    ("y: force 10 N using PI(kp = 0.75, ki = 8.3 /s)", "PI", Name.Class),
    ("y: force 10 N using PI(kp = 0.75, ki = 8.3 /s)", "kp", Name.Variable),
    ("y: force 10 N using PI(kp = 0.75, ki = 8.3 /s)", "/s", Keyword.Type),
    ("y: force 10 N using state_feedback", "state_feedback", Name.Class),
    ("az: track on velocity using I", "az", Name.Attribute),
    ("az: track on velocity using I", "I", Name.Class),
    ("compliance { az: 0.0001 rad/(N*mm) }", "rad/(N*mm)", Keyword.Type),
    ("x: velocity 10 mm/s", "10", Number.Float),
    ("x: velocity 10 mm/s", "mm/s", Keyword.Type),
    ("PI(speed = 71 %)", "%", Keyword.Type),
    ('} until time > 20 s => fail "timeout"', '"timeout"', String.Double),
    ('} until time > 20 s => fail "timeout"', "fail", Keyword.Constant),
    ("} until y force > 0.9 * f for 0.2 s", "force", Name.Builtin),
    ("} until y force > 0.9 * f for 0.2 s", "f", Name),
    ("task follow(v = speed) {", "follow", Name.Function),
    ("run follow", "follow", Name.Function),
    ("move compliantly in contact {", "contact", Name.Function),
    ("param speed = 10 mm/s", "speed", Name.Variable),
    ("x: velocity ramp(0 mm/s, v, 2 s)", "ramp", Name.Builtin),
    ("param speed = 10 mm/s   # the feed rate", "# the feed rate", Comment.Single),
])
def test_token_kinds(text, word, kind):
    assert kind_of(text, word) is kind


def test_a_unit_is_only_a_unit_after_a_number():
    # `s` and `m` are units after a number, but names elsewhere
    assert kind_of("param s = 1 s", "s") is Name.Variable
    assert [v for t, v in tokens("param m = 2 m") if t is Keyword.Type] == ["m"]


def test_unfinished_input_in_the_repl_does_not_break_the_lexer():
    toks = list(CtlLexer().get_tokens('move compliantly in f { x: velocity 1 mm/s } until { time > 1 s => fail "no'))
    assert not [v for t, v in toks if t in Error]


def test_registered_as_a_pygments_plugin():
    from pygments import highlight
    from pygments.formatters import HtmlFormatter
    from pygments.lexers import get_lexer_by_name, get_lexer_for_filename

    assert isinstance(get_lexer_by_name("ctl"), CtlLexer)
    assert isinstance(get_lexer_by_name("ctl_lang"), CtlLexer)
    assert isinstance(get_lexer_for_filename("contour.ctl"), CtlLexer)
    html = highlight("move compliantly in f { x: velocity 1 mm/s }", get_lexer_by_name("ctl"), HtmlFormatter())
    assert '<span class="kd">move</span>' in html
