# test_properties.py - hypothesis: fmt round trips of generated programs; mutated programs fail cleanly
"""Property tests of the front end.

Programs are generated as syntax trees (every construct of the grammar), printed by the
formatter, and must parse back to the same tree; re-laid-out with random whitespace and
comments they must still parse to it, and formatting must be idempotent. Mutated programs
(tokens deleted, doubled, swapped or replaced, stray bytes, truncation) may be rejected, but only
with a CtlError that renders — never with another exception.
"""

import re
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ctl_lang.check import check
from ctl_lang.errors import CtlError
from ctl_lang.syntax import ast, is_complete, parse
from ctl_lang.syntax.fmt import format_program, format_source

FAST = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

NAMES = ["a", "b", "speed", "press", "v", "f", "gain_1", "depth_mm", "k"]
DIRS = ["x", "y", "az", "z", "ax", "ay"]
UNITS = [None, "mm", "mm/s", "N", "N*mm", "s", "ms", "rad", "rad/s", "deg", "/s", "Hz", "mm/N",
         "rad/(N*mm)", "%", "kN", "mm/(s*N)"]
NUMBERS = st.one_of(st.integers(0, 2000).map(str),
                    st.builds(lambda a, b: f"{a}.{b}", st.integers(0, 99), st.integers(0, 99)),
                    st.sampled_from([".5", "1e-3", "2.5E2", "0.0001", "10."]))
WORDS = st.text(alphabet="abcdefghij klm#:{}()=>,.-", max_size=12)

quantity = st.builds(lambda n, u: ast.Quantity(float(n), u, n), NUMBERS, st.sampled_from(UNITS))
name = st.builds(ast.Name, st.sampled_from(NAMES))


def _extend(children):
    return st.one_of(
        st.builds(ast.BinOp, st.sampled_from(["+", "-", "*", "/"]), children, children),
        st.builds(ast.Neg, children),
        st.builds(lambda f, xs: ast.Call(f, tuple(xs)), st.sampled_from(["min", "max"]),
                  st.lists(children, min_size=2, max_size=3)),
        st.builds(lambda f, x: ast.Call(f, (x,)), st.sampled_from(["abs", "sin", "cos"]), children),
        st.builds(lambda a, b, c: ast.Call("ramp", (a, b, c)), children, children, children),
    )


expr = st.recursive(st.one_of(quantity, name), _extend, max_leaves=6)
measure = st.one_of(
    st.builds(ast.Measure, st.sampled_from(DIRS), st.sampled_from(["force", "velocity", "position", "displacement"])),
    st.builds(ast.Measure, st.none(), st.sampled_from(["distance", "time"])),
)
cond_expr = st.recursive(st.one_of(quantity, name, measure), _extend, max_leaves=4)
compare = st.builds(ast.Compare, st.sampled_from(["<", ">", "<=", ">="]), cond_expr, cond_expr)
cond = st.recursive(compare, lambda c: st.one_of(
    st.builds(ast.BoolOp, st.sampled_from(["and", "or"]), c, c), st.builds(ast.Not, c),
    st.builds(ast.Held, c, expr)), max_leaves=4)  # Held: `cond for D` anywhere in a condition

kwarg = st.builds(ast.Kwarg, st.sampled_from(NAMES + ["omega", "zeta", "kp", "ki", "tilt"]), expr)
kwargs = st.lists(kwarg, max_size=3).map(tuple)
message = WORDS.filter(lambda s: '"' not in s)
outcome = st.one_of(st.builds(ast.Outcome, st.just("next"), st.none()),
                    st.builds(ast.Outcome, st.just("done"), st.none()),
                    st.builds(ast.Outcome, st.just("fail"), st.one_of(st.none(), message)))
until_line = st.builds(ast.UntilLine, cond, st.one_of(st.none(), expr), outcome)
until = st.one_of(
    st.builds(lambda line: ast.Until((line,), False), until_line),
    st.builds(lambda lines: ast.Until(tuple(lines), True), st.lists(until_line, max_size=3)),
)
law = st.builds(ast.Law, st.sampled_from(["I", "PI", "state_feedback", "P"]), kwargs)
feedforward = st.builds(ast.Feedforward, st.sampled_from(DIRS), expr, st.booleans())
constraint = st.builds(ast.Constraint, st.sampled_from(["tool", "frame"]))
move_item = st.one_of(
    st.builds(ast.VelocityDir, st.sampled_from(DIRS), expr),
    st.builds(ast.ForceDir, st.sampled_from(DIRS), expr, st.one_of(st.none(), law), st.one_of(st.none(), expr)),
    st.builds(ast.TrackDir, st.sampled_from(DIRS), st.sampled_from(["velocity", "force"]),
              st.one_of(st.none(), law)),
    feedforward, constraint,
)
move = st.builds(ast.MoveStmt, st.sampled_from(["f", "contact", "peg"]),
                 st.lists(move_item, max_size=4).map(tuple), st.one_of(st.none(), until))
call_arg = st.builds(ast.CallArg, st.one_of(st.none(), st.sampled_from(NAMES)), expr)
run = st.builds(ast.RunStmt, st.sampled_from(["t", "follow"]), st.lists(call_arg, max_size=3).map(tuple))
move_to = st.builds(ast.MoveToStmt, st.sampled_from(["world", "tool"]), st.lists(expr, min_size=1, max_size=3).map(tuple),
                    expr, st.one_of(st.none(), until))
let = st.builds(ast.LetStmt, st.sampled_from(NAMES), cond_expr)


def _blocks(inner):
    """`retry`/`if` statements holding the statements of ``inner`` (issue 13's control flow)."""
    body = st.lists(inner, max_size=2).map(tuple)
    return st.one_of(
        st.builds(ast.RetryStmt, expr, body, st.one_of(st.none(), body)),
        st.builds(ast.IfStmt, cond, body, st.one_of(st.none(), body)),
    )


flow = st.recursive(st.one_of(move, run, move_to, let), _blocks, max_leaves=4)
robot_item = st.one_of(
    st.builds(ast.PositionLoop, st.lists(kwarg, min_size=1, max_size=2).map(tuple)),
    st.builds(lambda v: ast.Compliance(v, ()), expr),
    st.builds(lambda dv: ast.Compliance(None, tuple(dv)),
              st.lists(st.builds(ast.DirValue, st.sampled_from(DIRS), expr), min_size=1, max_size=3)),
    st.builds(ast.Setting, st.sampled_from(["rate", "resolution", "noise"]), expr),
    st.builds(ast.Limit, st.sampled_from(["force", "torque", "velocity"]), expr),
)
frame_item = st.one_of(
    st.builds(ast.OriginTool), st.builds(ast.OriginWorld, expr, expr),
    st.builds(ast.Orientation, st.sampled_from(["tracked", "tool"]), st.none()),
    st.builds(ast.Orientation, st.just("world"), st.one_of(st.none(), expr)),
    constraint, feedforward,
)
statement = st.one_of(
    st.builds(ast.WorldStmt, st.sampled_from(["wall", "contour", "insertion"]), st.none(), kwargs),
    st.builds(ast.WorldStmt, st.none(), st.sampled_from(["w.toml", "worlds/a b.toml"]), kwargs),
    st.builds(ast.RobotStmt, st.lists(robot_item, max_size=3).map(tuple)),
    st.builds(ast.ParamStmt, st.sampled_from(NAMES), expr),
    st.builds(ast.FrameStmt, st.sampled_from(["f", "contact"]), st.lists(frame_item, max_size=3).map(tuple)),
    st.builds(ast.TaskStmt, st.sampled_from(["t", "follow"]),
              st.lists(st.builds(ast.TaskParam, st.sampled_from(NAMES), st.one_of(st.none(), expr)),
                       max_size=2).map(tuple),
              st.lists(st.one_of(move, run, flow), max_size=2).map(tuple)),
    run, move, flow,
)
program = st.builds(ast.Program, st.lists(statement, max_size=4).map(tuple))

_TOKEN = re.compile(r'"[^"\n]*"|\S+')
SEPARATORS = st.sampled_from([" ", "  ", "\n", "\n    ", "\t", " # note\n", "\n\n", " #{ x: \"y\n"])


@settings(max_examples=500, **FAST)
@given(program)
def test_formatted_tree_parses_back(tree):
    text = format_program(tree)
    assert parse(text) == tree
    assert format_source(text) == text


@settings(max_examples=300, **FAST)
@given(program, st.data())
def test_any_layout_formats_to_one_text(tree, data):
    tokens = _TOKEN.findall(format_program(tree))
    seps = data.draw(st.lists(SEPARATORS, min_size=len(tokens), max_size=len(tokens)))
    layout = "".join(t + s for t, s in zip(tokens, seps))
    assert parse(layout) == tree
    once = format_source(layout)
    assert parse(once) == tree
    assert format_source(once) == once  # idempotent, comments included
    outside_strings = re.sub(r'"[^"\n]*"', '""', layout)  # a `#` inside a string is no comment
    assert all(c in once for c in re.findall(r"#[^\n]*", outside_strings) if not c.startswith('#{ x: "y'))


# ---- mutations ---------------------------------------------------------------------------------

ROOT = Path(__file__).resolve().parents[1]
SEEDS = [p.read_text(encoding="utf-8") for p in sorted((ROOT / "programs").glob("*.ctl"))]
_LEX = re.compile(r'"[^"\n]*"|#[^\n]*|[A-Za-z_]\w*|(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|=>|<=|>=|\s+|\S')
VOCAB = ["{", "}", "(", ")", ":", ",", "=", "=>", "move", "until", "for", "using", "track", "on",
         "force", "velocity", "in", "compliantly", "task", "run", "param", "frame", "10", "mm/s",
         "N", "%", '"', "#", "and", "or", "not", "x", "az", "ramp", "\n", "1e999", "0"]


def _mutate(text: str, data) -> str:
    tokens = _LEX.findall(text)
    for _ in range(data.draw(st.integers(1, 3))):
        kind = data.draw(st.sampled_from(["delete", "double", "swap", "replace", "stray", "truncate"]))
        if not tokens:
            break
        i = data.draw(st.integers(0, len(tokens) - 1))
        if kind == "delete":
            del tokens[i]
        elif kind == "double":
            tokens.insert(i, tokens[i])
        elif kind == "swap" and i + 1 < len(tokens):
            tokens[i], tokens[i + 1] = tokens[i + 1], tokens[i]
        elif kind == "replace":
            tokens[i] = data.draw(st.sampled_from(VOCAB))
        elif kind == "stray":
            tokens.insert(i, data.draw(st.one_of(st.characters(), st.sampled_from(["\x00", "\ufeff", "é", "\r", "@", ";"]))))
        else:
            tokens = tokens[:i]
    return "".join(tokens)


def _front_end(text: str) -> None:
    try:
        check(parse(text, "m.ctl"), text, "m.ctl")
    except CtlError as exc:
        rendered = exc.render(text)
        assert rendered.startswith("m.ctl") and exc.records()
    is_complete(text)


@settings(max_examples=800, **FAST)
@given(st.sampled_from(SEEDS), st.data())
def test_mutated_programs_raise_only_ctl_errors(seed, data):
    _front_end(_mutate(seed, data))


@settings(max_examples=500, **FAST)
@given(program, st.data())
def test_mutated_generated_programs_raise_only_ctl_errors(tree, data):
    text = format_program(tree)
    _front_end(text)  # a generated tree need not make sense: it may be rejected, never crash
    _front_end(_mutate(text, data))


# ---- hostile inputs (issue 11): edge values, extreme magnitudes, deep nesting, glued keywords,
# odd files. Each may be rejected, never with anything but a CtlError — through the compiler too,
# where the crashes were (a rate of 1e5 Hz divided by zero in lowering).

from ctl_lang.commands.common import decode_program  # noqa: E402
from ctl_lang.compiler import lower  # noqa: E402
from ctl_lang.errors import CtlSyntaxError  # noqa: E402

HOSTILE_NUMBERS = ["0", "0.0", "1e308", "1.7976931348623157e308", "1e309", "1e999", "1e-320", "4.9e-324",
                   "1e-30", "1e30", "1e200", "123456789012345678901234567890", "00000.0000001", "1e-6",
                   "90000", "1e5"]


def _compile_end(text: str) -> None:
    """Parse, check and lower ``text``: a CtlError (rendered, with records) or a plan, nothing else."""
    try:
        checked = check(parse(text, "h.ctl"), text, "h.ctl")
        lower(checked)
    except CtlError as exc:
        assert exc.render(text) and exc.records()


HOSTILE_LINES = [
    "robot {{ rate {n} Hz }}", "robot {{ compliance {n} mm/N }}", "robot {{ position_loop omega = {n} rad/s }}",
    "robot {{ position_loop omega = 11 rad/s, zeta = {n} }}", "robot {{ limit force {n} N }}",
    "robot {{ noise {n} N  resolution {n} mm }}", "param p = {n} N / ({n} N - {n} N)",
    "param p = sin({n} * {n}) * 1 N", "param p = {n} mm/s * {n} * {n}",
]
_NUMBER_TOKEN = re.compile(r"(?<![\w.])(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


@settings(max_examples=800, **FAST)
@given(st.sampled_from(SEEDS), st.data())
def test_programs_with_hostile_numbers_fail_cleanly(seed, data):
    numbers = list(_NUMBER_TOKEN.finditer(seed))
    text = seed
    for m in sorted(data.draw(st.lists(st.sampled_from(numbers), min_size=1, max_size=4, unique_by=lambda m: m.start())),
                    key=lambda m: -m.start()):
        text = text[:m.start()] + data.draw(st.sampled_from(HOSTILE_NUMBERS)) + text[m.end():]
    _compile_end(text)


@settings(max_examples=800, **FAST)
@given(st.sampled_from(SEEDS), st.sampled_from(HOSTILE_LINES), st.sampled_from(HOSTILE_NUMBERS))
def test_hostile_robot_settings_and_params_fail_cleanly(seed, line, number):
    text = re.sub(r"(?m)^robot \{.*?^\}\n", "", seed, flags=re.S) if line.startswith("robot") else seed
    world_end = text.index("\n", text.index("world")) + 1 if "world" in text else 0
    _compile_end(text[:world_end] + line.format(n=number) + "\n" + text[world_end:])


@settings(max_examples=300, **FAST)
@given(st.integers(1, 400), st.sampled_from(["({})", "-{}", "abs({})", "min({}, 1 N)"]),
       st.sampled_from(["param p = {}\n", "world wall\nframe f {{ origin at tool }}\n"
                        "move compliantly in f {{ x: velocity 0 mm/s y: force {} az: velocity 0 rad/s }} until time > 1 s\n"]))
def test_deep_nesting_fails_cleanly(depth, wrap, place):
    inner = "1 N"
    for _ in range(depth):
        inner = wrap.format(inner)
    _compile_end(place.format(inner))


GLUE = re.compile(r"\b(world|robot|param|frame|task|run|move|limit|until|using|origin|orientation)([ \t]+)(?=[A-Za-z_])"
                  # a number and the word after it that is no unit: `zeta = 0.75compliance`
                  r"|(?<![\w.])([0-9]+(?:\.[0-9]+)?)(\s+)(?=(?!(?:mm|cm|um|m|kN|mN|N|ms|us|s|min|kHz|Hz|mrad|rad|deg)\b)[A-Za-z_])")


STATEMENT_KEYWORDS = ["world", "robot", "param", "frame", "task", "run", "move"]


@settings(max_examples=1000, **FAST)
@given(st.sampled_from(SEEDS), st.data())
def test_glued_keywords_are_syntax_errors(seed, data):
    spots = [m for m in GLUE.finditer(seed)  # outside comments
             if "#" not in seed[seed.rfind("\n", 0, m.start()) + 1:m.start()]]
    if data.draw(st.booleans()):
        m = data.draw(st.sampled_from(spots))
        gap = 2 if m.group(2) is not None else 4
        text = seed[:m.start(gap)] + seed[m.end(gap):]  # `task go` -> `taskgo`, `0.75 omega` -> `0.75omega`
    else:  # a new statement whose keyword runs into a name: `paramspeed = 1 N`, `rungo`
        keyword = data.draw(st.sampled_from(STATEMENT_KEYWORDS))
        name = data.draw(st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,8}", fullmatch=True))
        tail = data.draw(st.sampled_from(["", " = 1 N", " { }", "(1 N)", " compliantly in f { }"]))
        text = seed + f"\n{keyword}{name}{tail}\n"
    try:
        parse(text, "g.ctl")
    except CtlSyntaxError as exc:
        assert exc.diagnostics[0].line >= 1
    else:
        raise AssertionError(f"accepted a glued keyword in {text[-60:]!r}")


@settings(max_examples=2000, **FAST)
@given(st.one_of(st.binary(max_size=400),
                 st.builds(lambda s, b, i: s.encode()[:i] + b + s.encode()[i:], st.sampled_from(SEEDS),
                           st.binary(min_size=1, max_size=8), st.integers(0, 2000)),
                 st.builds(lambda s: b"\xef\xbb\xbf" + s.encode(), st.sampled_from(SEEDS))))
def test_any_bytes_as_a_program_fail_cleanly(data):
    try:
        text = decode_program(data, "b.ctl")
        check(parse(text, "b.ctl"), text, "b.ctl")
    except CtlError as exc:
        assert exc.render() and exc.records()
