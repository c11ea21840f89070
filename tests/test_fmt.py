# test_fmt.py - the canonical style of `ctl fmt`: round trips, idempotence, comments, exact layout
from pathlib import Path

import pytest

from ctl_lang.syntax import ast, parse
from ctl_lang.syntax.fmt import comments_of, format_program, format_source

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted((ROOT / "programs").glob("*.ctl")) + sorted((ROOT / "tests" / "golden" / "ast").glob("*.ctl"))


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.stem)
def test_round_trip_and_idempotence(path):
    text = path.read_text(encoding="utf-8")
    once = format_source(text)
    assert parse(once) == parse(text)
    assert format_source(once) == once


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.stem)
def test_comments_are_kept(path):
    text = path.read_text(encoding="utf-8")
    once = format_source(text)
    assert [c.text for c in comments_of(once)] == [c.text for c in comments_of(text)]


def test_canonical_layout():
    messy = ('world insertion{tilt=2 deg,offset=1 mm} robot{compliance{x:0.2 mm/N y:0.2 mm/N}'
             ' limit force 80 N} param a=1 mm param b=2*(a+a) frame peg{origin at tool orientation fixed to tool}'
             ' task insert(f=10 N){move compliantly in peg{x:force 0 N y:force f using PI(kp=1,ki=8 /s)'
             ' az:force 0 N*mm}until y force>8 N for 0.1 s move compliantly in peg{x:force 0 N y:velocity 5 mm/s'
             ' az:track on force}until{y displacement>38 mm=>done time>20 s=>fail "timeout"}} run insert run insert(5 N)')
    assert format_source(messy) == '''\
world insertion { tilt = 2 deg, offset = 1 mm }

robot {
    compliance { x: 0.2 mm/N, y: 0.2 mm/N }
    limit force 80 N
}

param a = 1 mm
param b = 2 * (a + a)

frame peg {
    origin at tool
    orientation fixed to tool
}

task insert(f = 10 N) {
    move compliantly in peg {
        x:  force 0 N
        y:  force f using PI(kp = 1, ki = 8 /s)
        az: force 0 N*mm
    } until y force > 8 N for 0.1 s

    move compliantly in peg {
        x:  force 0 N
        y:  velocity 5 mm/s
        az: track on force
    } until {
        y displacement > 38 mm => done
        time > 20 s            => fail "timeout"
    }
}

run insert
run insert(5 N)
'''


def test_comment_placement():
    text = ('# header\n\nrobot {   # the robot\n    rate 50 Hz\n    # closing note\n}\n'
            'move compliantly in f { x: velocity 1 mm/s y: force 1 N az: velocity 0 rad/s } until {\n'
            '    time > 1 s => fail "a # b"  # why\n    # last line\n}\n# the end\n')
    assert format_source(text) == '''\
# header

robot {  # the robot
    rate 50 Hz
    # closing note
}

move compliantly in f {
    x:  velocity 1 mm/s
    y:  force 1 N
    az: velocity 0 rad/s
} until {
    time > 1 s => fail "a # b"  # why
    # last line
}

# the end
'''


def test_a_hash_in_a_string_is_not_a_comment():
    assert comments_of('run t\n# x\nmove compliantly in f {} until time > 1 s => fail "#no" # yes') == [
        (2, "# x", False), (3, "# yes", True)]


def test_without_source_comments_are_dropped():
    text = "param a = 1 mm  # note\n"
    assert format_program(parse(text)) == "param a = 1 mm\n"


def test_minimal_parentheses_keep_the_tree():
    text = "param a = (1 mm - (2 mm - 3 mm)) * -(4 + 5) / (6 / 7)"
    once = format_source(text)
    assert once == "param a = (1 mm - (2 mm - 3 mm)) * -(4 + 5) / (6 / 7)\n"
    assert parse(once) == parse(text)


def test_formatter_handles_every_statement_and_item_class():
    """A kitchen-sink program covers every node class; it must survive the round trip."""
    text = (ROOT / "tests" / "golden" / "ast").glob("*.ctl")
    program = ast.Program(tuple(s for p in sorted(text) for s in parse(p.read_text()).statements))
    seen = {type(n) for n in ast.walk(program)}
    assert seen == set(ast.node_classes()) - {ast.Program} | {ast.Program}
    assert parse(format_program(program)) == program


def test_trailing_comments_of_consecutive_lines_line_up():
    text = ("robot {\n    rate 50 Hz # a\n    compliance 0.32 mm/N   # b\n    noise 0.1 N\n"
            "    resolution 0.01 mm # c\n}\n")
    assert format_source(text) == (
        "robot {\n"
        "    rate 50 Hz            # a\n"
        "    compliance 0.32 mm/N  # b\n"
        "    noise 0.1 N\n"  # a line without a comment ends the run
        "    resolution 0.01 mm  # c\n"
        "}\n")


# The programs of DESIGN.md are kept exactly as written there (hand-aligned comments).
AS_IN_DESIGN = {"contour.ctl", "insertion.ctl", "contour3d.ctl", "contour3d_arm.ctl", "insert_retry.ctl"}


@pytest.mark.parametrize("path", sorted(p for p in (ROOT / "programs").glob("*.ctl") if p.name not in AS_IN_DESIGN),
                         ids=lambda p: p.stem)
def test_example_programs_are_in_canonical_style(path):
    text = path.read_text(encoding="utf-8")
    assert format_source(text, str(path)) == text, f"run `ctl fmt -w {path.relative_to(ROOT)}`"
