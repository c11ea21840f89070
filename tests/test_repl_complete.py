# test_repl_complete.py - context-aware tab completion of the REPL
import pytest

from ctl_lang.repl.complete import UNITS, candidates
from ctl_lang.repl.session import COMMANDS

NAMES = {"param": ["speed", "press"], "frame": ["contact", "peg"], "task": ["follow", "insert"]}
WORLDS = ["contour", "insertion", "wall"]


def complete(text):
    return candidates(text, lambda kind: NAMES[kind], WORLDS, [c.name for c in COMMANDS])


@pytest.mark.parametrize("text, word, expected", [
    ("", "", ["world", "robot", "param", "frame", "task", "run", "move", "retry", "if", "let"]),
    ("mo", "mo", ["move"]),
    ("move ", "", ["compliantly"]),
    ("move compliantly ", "", ["in"]),
    ("move compliantly in ", "", ["contact", "peg"]),
    ("move compliantly in p", "p", ["peg"]),
    ("run ", "", ["follow", "insert"]),
    ("run f", "f", ["follow"]),
    ("world ", "", WORLDS),
    ("move compliantly in contact {\n    ", "", ["x", "y", "z", "ax", "ay", "az", "feedforward", "constrain"]),
    ("move compliantly in contact {\n    y: ", "", ["velocity", "force", "track"]),
    ("move compliantly in contact {\n    y: force 10 N using ", "", ["I", "PI", "state_feedback"]),
    ("move compliantly in contact {\n    az: track ", "", ["on"]),
    ("move compliantly in contact {\n    az: track on ", "", ["velocity", "force"]),
    ("move compliantly in contact {\n    x: velocity sp", "sp", ["speed"]),
    ("move compliantly in contact { x: velocity 1 mm/s } until y ", "", ["force", "velocity", "position", "displacement"]),
    ("move compliantly in contact { x: velocity 1 mm/s } until {\n    time > 1 s => ", "", ["next", "done", "fail"]),
    ("move compliantly in contact { x: velocity 1 mm/s } until {\n    di", "di", ["distance"]),
    ("robot {\n    li", "li", ["limit"]),
    ("robot {\n    limit ", "", ["force", "torque", "velocity"]),
    ("frame f {\n    orientation ", "", ["tracked", "fixed"]),
    ("frame f {\n    orientation fixed ", "", ["to"]),
    ("frame f {\n    orientation fixed to ", "", ["tool", "world"]),
    ("task t {\n    ", "", ["move", "run"]),
    (":", ":", [":" + c.name for c in COMMANDS]),
    (":s", ":s", [":state", ":save"]),
    (":world c", "c", ["contour"]),
    (":help pl", "pl", ["plan", "plot"]),
    ('move compliantly in contact { x: velocity 1 mm/s } until time > 1 s => fail "lo', "lo", []),
])
def test_candidates(text, word, expected):
    assert complete(text) == (word, expected)


def test_units_after_a_number_and_the_task_arguments_inside_a_task():
    word, units = complete("param f = 10 ")
    assert word == "" and units == list(UNITS)
    word, names = complete("task t(v = 1 mm/s, g = press) {\n    move compliantly in contact {\n        x: velocity ")
    assert {"v", "g", "speed", "press", "ramp"} <= set(names)


def test_a_keyword_is_completed_with_its_space_a_name_without():
    from ctl_lang.repl.complete import completions

    def insert(text):
        return completions(text, lambda kind: NAMES.get(kind, []), WORLDS, [])[1]
    assert insert("mo") == ["move "]
    assert insert("move ") == ["compliantly "]
    assert insert("move compliantly ") == ["in "]
    assert insert("move compliantly in p") == ["peg "]  # then `{`
    assert insert("move compliantly in contact {\n    y: ") == ["velocity ", "force ", "track "]
    assert insert("move compliantly in contact {\n    y: force 10 N using ") == ["I", "PI", "state_feedback"]
    assert insert("move compliantly in contact {\n    a") == ["ax", "ay", "az"]  # `:` follows
    assert insert("run f") == ["follow"]  # `(` may follow
    assert insert("param f = 10 ")[0] == "mm"  # units never get a space
    assert insert("move compliantly in contact { x: velocity 1 mm/s } until {\n    ")[:3] == ["x ", "y ", "z "]


def test_only_the_worlds_directions_are_offered():
    planar = {**NAMES, "direction": ["x", "y", "az"]}

    def offered(text):
        return candidates(text, lambda kind: planar.get(kind, []), WORLDS, [])[1]
    assert offered("move compliantly in contact {\n    ") == ["x", "y", "az", "feedforward", "constrain"]
    assert offered("move compliantly in contact {\n    a") == ["az"]
    assert offered("robot { compliance {\n    ") == ["x", "y", "az"]
    until = offered("move compliantly in contact { x: velocity 1 mm/s } until {\n    ")
    assert until[:3] == ["x", "y", "az"] and "z" not in until and "ax" not in until


@pytest.mark.parametrize("text, first", [
    ("move compliantly in contact {\n    y: force 10 ", ["N", "kN", "N*mm"]),
    ("move compliantly in contact {\n    x: velocity 10 ", ["mm/s", "rad/s", "deg/s"]),
    ("move compliantly in contact { x: velocity 1 mm/s } until y force > 9 ", ["N", "kN", "N*mm"]),
    ("move compliantly in contact { x: velocity 1 mm/s } until y force > 9 N for 0.2 ", ["s", "ms"]),
    ("move compliantly in contact { x: velocity 1 mm/s } until time > 3 ", ["s", "ms"]),
    ("move compliantly in contact { x: velocity 1 mm/s } until distance > 100 ", ["mm", "cm", "m"]),
    ("robot {\n    rate 50 ", ["Hz"]),
    ("robot {\n    compliance 0.3 ", ["mm/N", "rad/(N*mm)"]),
])
def test_units_of_the_expected_dimension_come_first(text, first):
    word, units = complete(text)
    assert units[:len(first)] == first and sorted(units) == sorted(UNITS)


def test_ramp_is_offered_in_a_setpoint_but_not_in_until():
    _, setpoint = complete("move compliantly in contact {\n    y: force r")
    assert setpoint == ["ramp"]
    _, until = complete("move compliantly in contact { x: velocity 1 mm/s } until time > r")
    assert until == []
    _, until_block = complete("move compliantly in contact { x: velocity 1 mm/s } until {\n    y force > m")
    assert "min" in until_block and "max" in until_block and "ramp" not in until_block
