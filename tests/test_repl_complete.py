# test_repl_complete.py - context-aware tab completion of the REPL
import pytest

from ctl_lang.repl.complete import UNITS, candidates
from ctl_lang.repl.session import COMMANDS

NAMES = {"param": ["speed", "press"], "frame": ["contact", "peg"], "task": ["follow", "insert"]}
WORLDS = ["contour", "insertion", "wall"]


def complete(text):
    return candidates(text, lambda kind: NAMES[kind], WORLDS, [c.name for c in COMMANDS])


@pytest.mark.parametrize("text, word, expected", [
    ("", "", ["world", "robot", "param", "frame", "task", "run", "move"]),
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
