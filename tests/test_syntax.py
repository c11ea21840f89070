# test_syntax.py - the parser: the language of DESIGN.md, positions, layout freedom, labelled errors
import pytest

from ctl_lang.errors import CtlSyntaxError
from ctl_lang.syntax import ast, is_complete, load_grammar, parse
from ctl_lang.syntax.labels import EXAMPLES, _label

MOVE = "move compliantly in f { x: velocity 1 mm/s y: force 2 N az: velocity 0 rad/s }"


def syntax_error(text: str):
    with pytest.raises(CtlSyntaxError) as info:
        parse(text, "t.ctl")
    (d,) = info.value.diagnostics
    return d


def test_grammar_is_loaded_once():
    assert load_grammar() is load_grammar()


def test_units_are_kept_as_written():
    program = parse("param a = 8.3 /s\nparam b = 71 %\nparam c = 0.0001 rad/(N*mm)\nparam d = .5 mm")
    values = [(s.value.value, s.value.unit) for s in program.statements]
    assert values == [(8.3, "/s"), (71.0, "%"), (0.0001, "rad/(N*mm)"), (0.5, "mm")]


def test_newlines_and_spaces_are_interchangeable():
    one_line = parse(f"frame f {{ origin at tool orientation tracked }} {MOVE} until time > 1 s => done")
    many = parse("frame f {\n origin at tool\n orientation\n tracked\n}\n"
                 "move compliantly in f {\n x: velocity 1 mm/s\n y: force 2 N\n az: velocity 0 rad/s\n}\n"
                 "until time > 1 s\n=> done\n")
    assert one_line == many


def test_positions_are_line_and_column():
    program = parse("param a = 1 mm\n\ntask t(v = 2 mm/s) {\n    run t\n}")
    param, task = program.statements
    assert (param.span.line, param.span.col) == (1, 1)
    assert (param.value.span.line, param.value.span.col) == (1, 11)
    assert (task.params[0].default.span.line, task.params[0].default.span.col) == (3, 12)
    assert (task.body[0].span.line, task.body[0].span.col) == (4, 5)


def test_precedence_of_arithmetic_and_logic():
    (move,) = parse(MOVE + " until time > 1 s or not distance > 2 mm and time > 2 s").statements
    cond = move.until.lines[0].cond
    assert isinstance(cond, ast.BoolOp) and cond.op == "or"
    assert cond.right.op == "and" and isinstance(cond.right.left, ast.Not)
    (param,) = parse("param a = 1 mm - 2 mm * 3 / 4").statements
    assert param.value.op == "-" and param.value.right.op == "/" and param.value.right.left.op == "*"


def test_single_until_defaults_to_next_and_block_keeps_lines():
    (move,) = parse(MOVE + " until time > 1 s for 0.5 s").statements
    line = move.until.lines[0]
    assert (line.outcome.kind, line.duration.value, move.until.block) == ("next", 0.5, False)
    (move,) = parse(MOVE + ' until { time > 1 s => fail "slow"  distance > 3 mm => done }').statements
    assert [l.outcome.kind for l in move.until.lines] == ["fail", "done"]
    assert move.until.lines[0].outcome.message == "slow"


def test_comments_are_ignored():
    assert parse("# hello\nparam a = 1 mm # there\n") == parse("param a = 1 mm")


def test_a_word_on_the_next_line_is_not_a_unit():
    program = parse("task t(a = 1\n) {}\nrun t")
    assert program.statements[0].params[0].default.unit is None


@pytest.mark.parametrize("label", sorted(EXAMPLES))
def test_every_label_is_recognised(label):
    """Each example of each label fails in a state that is labelled with that label."""
    from lark.exceptions import UnexpectedInput
    for example in EXAMPLES[label]:
        try:
            load_grammar().parse(example)
        except UnexpectedInput as exc:
            assert _label(exc) == label, example
        else:
            pytest.fail(f"example of {label} parses: {example!r}")


LABEL_HINTS = {
    "unclosed_brace": "add the missing `}`",
    "missing_unit": "`/` needs a unit or a value after it",
    "direction_colon": "write the direction with a colon",
    "missing_until_arrow": "each line of an `until { … }` block reads `condition => outcome`",
    "directive_kind": None,
}


@pytest.mark.parametrize("label", sorted(EXAMPLES))
def test_every_label_gives_its_hint(label):
    assert set(LABEL_HINTS) == set(EXAMPLES), "a new label needs its hint here"
    for example in EXAMPLES[label]:
        d = syntax_error(example)
        expected = LABEL_HINTS[label]
        if expected is None:  # a kind word: a misspelling is named, anything else explained
            assert "did you mean" in d.hint or "a direction is `velocity <value>`" in d.hint
        else:
            assert expected in d.hint, (example, d)


def test_labels_work_after_other_statements():
    d = syntax_error("param a = 1 mm\nframe f { origin at tool }\n"
                     "move compliantly in f {\n    x: velocity 0 mm/s\n    y force 10 N\n}")
    assert (d.line, d.col, d.message) == (5, 7, "missing `:` after the direction `y`")
    assert d.hint == "write the direction with a colon: `y: force …`"


def test_unknown_unit_after_a_number_points_at_the_word():
    d = syntax_error("move compliantly in f {\n    x: velocity 0 mms\n    y: force 1 N\n}")
    assert (d.message, d.line, d.col, d.end_col) == ("unknown unit `mms`", 2, 19, 22)
    assert d.hint == "did you mean `mm/s`?"
    d = syntax_error("param p = 10 mms")
    assert (d.message, d.col) == ("unknown unit `mms`", 14)


def test_misspelled_keywords_are_named():
    assert syntax_error("move compliant in f {}").hint == "did you mean `compliantly`?"
    assert syntax_error(MOVE + " until time > 1 s => don").hint == "did you mean `done`?"
    assert syntax_error("frame f { orientaton tracked }").hint == "did you mean `orientation`?"


def test_unterminated_string_and_stray_characters():
    d = syntax_error(MOVE + ' until time > 1 s => fail "oops\n')
    assert (d.message, d.col) == ("unterminated string", len(MOVE) + 27)
    d = syntax_error("param a = 1 mm;")
    assert d.message == "unexpected character `;`" and d.col == 15


def test_unclosed_block_at_the_end():
    d = syntax_error("task t {\n    " + MOVE)
    assert d.message == "unexpected end of the program: a `{` is not closed"
    assert d.line == 2


def test_is_complete_for_the_repl():
    assert is_complete(MOVE)
    assert is_complete("param a = 1 mm")
    assert not is_complete("frame f {")
    assert not is_complete("task t { " + MOVE)
    # a string cannot go on past its line: unterminated, it is an error to report now (waiting
    # for more made the REPL swallow every later line into the string)
    assert is_complete('world "abc')
    assert is_complete("param = 3")  # a real error is complete, so it gets reported


def test_too_deep_nesting_is_an_error_not_a_crash():
    d = syntax_error("param a = " + "-" * 5000 + "1 mm")
    assert d.message == "the program is nested too deeply to be read (more than 200 levels)"
    assert (d.line, d.col) == (1, 11 + 5000 - 201)  # the innermost minus past the limit
    # nesting within the limit is fine, and so are long flat expressions
    from ctl_lang.syntax import parse
    parse("param a = " + "-" * 150 + "1 mm")
    parse("param a = " + " + ".join(["1 mm"] * 150))


def test_every_node_class_has_a_docstring_and_a_span():
    for cls in ast.node_classes():
        assert cls.__doc__, cls
        assert "span" in cls.__dataclass_fields__, cls
