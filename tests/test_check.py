# test_check.py - the checker: what it accepts, the fields of what it rejects, values it computes
from pathlib import Path

import pytest

from ctl_lang import check as check_module
from ctl_lang.check import LAWS, WORLDS, check
from ctl_lang.errors import CtlSemanticError, CtlUnitError
from ctl_lang.syntax import ast, parse

ROOT = Path(__file__).resolve().parents[1]
FRAME = "frame f { origin at tool  orientation tracked }\n"


def move(x="velocity 1 mm/s", y="force 2 N", az="velocity 0 rad/s", until=" until time > 1 s"):
    return f"move compliantly in f {{ x: {x} y: {y} az: {az} }}{until}\n"


def ok(text: str, **kw):
    return check(parse(text, "t.ctl"), text, "t.ctl", **kw)


def errors(text: str, **kw) -> list[dict]:
    with pytest.raises(CtlSemanticError) as info:
        ok(text, **kw)
    return info.value.records()


def one(text: str) -> dict:
    (record,) = errors(text)
    return record


@pytest.mark.parametrize("program", sorted((ROOT / "programs").glob("*.ctl")), ids=lambda p: p.stem)
def test_example_programs_check_without_warnings(program):
    text = program.read_text(encoding="utf-8")
    checked = ok(text)
    assert checked.warnings == []
    spatial = "3d" in program.stem  # the spatial examples run in the 3-D worlds
    assert checked.space == ("spatial" if spatial else "planar")
    assert checked.directions == (("x", "y", "z", "ax", "ay", "az") if spatial else ("x", "y", "az"))


def test_params_get_canonical_values():
    checked = ok("param a = 1 m\nparam b = 2 * a\nparam c = 90 deg\nparam d = 20 ms\nparam e = 1 kN")
    p = checked.params
    assert p["a"].magnitude == pytest.approx(1000) and p["b"].magnitude == pytest.approx(2000)
    assert p["c"].magnitude == pytest.approx(1.5707963) and p["d"].magnitude == pytest.approx(0.02)
    assert p["e"].magnitude == pytest.approx(1000)


def test_no_world_means_the_planar_wall():
    checked = ok(FRAME + move())
    assert checked.world == "wall" and checked.space == "planar"


def test_spatial_space_needs_six_directions():
    record = errors(FRAME + move(), space="spatial")[0]
    assert record["message"] == "directions `z`, `ax` and `ay` are missing"
    text = FRAME + ("move compliantly in f { x: velocity 1 mm/s y: force 2 N z: force 0 N "
                    "ax: velocity 0 rad/s ay: velocity 0 rad/s az: force 0 N*mm } until time > 1 s")
    assert ok(text, space="spatial").directions == ("x", "y", "z", "ax", "ay", "az")


def test_every_error_is_reported_sorted_by_position():
    records = errors(FRAME + move(x="velocity 1 N", az="force 1") + "run nowhere\n" + move(y="force 1 mm"))
    assert [(r["line"], r["code"]) for r in records] == [
        (2, "unit"), (2, "missing-unit"), (3, "unknown-name"), (4, "unit")]


def test_unit_errors_alone_raise_a_unit_error():
    with pytest.raises(CtlUnitError):
        ok(FRAME + move(y="force 10 mm/s"))
    with pytest.raises(CtlSemanticError) as info:
        ok(FRAME + move(y="force 10 mm/s") + "run nowhere")
    assert not isinstance(info.value, CtlUnitError)


def test_unit_error_points_at_the_number():
    record = one(FRAME + "move compliantly in f {\n    x: velocity 0 mm/s\n    y: force 10 mm/s\n"
                 "    az: velocity 0 rad/s\n} until time > 1 s")
    assert (record["line"], record["col"], record["end_col"]) == (4, 14, 21)
    assert record["message"] == "expected a force in N, got a velocity (mm/s)"


def test_missing_unit_names_what_to_write():
    record = one(FRAME + move(y="force 10"))
    assert record["message"] == "missing unit: expected a force in N, got a plain number"
    assert record["hint"] == "write `10 N`"
    assert one(FRAME + move(az="force -3"))["hint"] == "write `-3 N*mm`"


def test_missing_direction_is_named_at_the_move():
    record = one(FRAME + "move compliantly in f { x: velocity 1 mm/s y: force 2 N } until time > 1 s")
    assert record["message"] == "direction `az` is missing" and (record["line"], record["col"]) == (2, 1)


def test_did_you_mean_for_names():
    text = "frame contact { origin at tool }\nmove compliantly in contakt { x: velocity 1 mm/s y: force 2 N az: velocity 0 rad/s } until time > 1 s"
    record = one(text)
    assert record["hint"] == "did you mean `contact`?" and record["col"] == 21


def test_frames_and_tasks_may_be_used_before_their_definition():
    ok("run t\ntask t { " + move() + " }\n" + FRAME)


def test_task_arguments_shadow_params():
    ok("param f = 10 mm/s\n" + FRAME + "task t(f = 5 N) { " + move(y="force f") + " }\nrun t")


def test_an_argument_without_default_takes_its_dimension_from_run():
    text = FRAME + "task t(f) { " + move(y="force f") + " }\n"
    ok(text + "run t(f = 5 N)")
    ok(text + "run t(5 N)")
    record = one(text + "run t(f = 5 mm/s)")
    assert record["message"] == "expected a force in N, got a velocity (mm/s)" and record["line"] == 2


def test_ramp_is_allowed_in_setpoints_and_feedforward():
    ok(FRAME + "move compliantly in f { x: velocity ramp(0 mm/s, 10 mm/s, 2 s) y: force ramp(0 N, 5 N, 1 s) "
       "az: velocity 0 rad/s feedforward y ramp(0 mm/s, 1 mm/s, 1 s) } until time > 3 s")
    assert one("param p = ramp(0 N, 1 N, 1 s)")["code"] == "misplaced"


def test_laws_and_their_gains():
    ok(FRAME + move(y="force 2 N using state_feedback(speed = 71 %)"))
    ok(FRAME + move(y="force 2 N using I(ki = 5.5 /s)"))
    ok(FRAME + move(y="force 2 N using PI(kp = 1, ki = 11 rad/s)"))
    assert set(LAWS) == {"I", "PI", "state_feedback"}
    assert one(FRAME + move(y="force 2 N using PI(speed = 0 %)"))["code"] == "range"


def test_world_parameters_and_world_files():
    for name, table in WORLDS.items():
        assert "friction" in table, name
    ok('world "plate.toml" { friction = 0.2, velocity = 1 mm/s }\n' + FRAME + move())
    # a world file takes what `ctl run` gives it (issue 12: `radius` passed check, run refused it)
    record = one('world "plate.toml" { radius = 40 mm }\n' + FRAME + move())
    assert record["message"] == "the world has no parameter `radius`"
    ok("world insertion { tilt = 2 deg, offset = 1 mm, clearance = 0.1 mm, peg_width = 30 mm, "
       "depth = 40 mm, chamfer = 1.5 mm, friction = 0.1 }")
    ok("world wall { gap = 0 mm, velocity = -2 mm/s, disturbance = 3 N, disturbance_at = 2 s }")
    ok("world insertion { gap = 2 mm }")
    ok("world contour { gap = 3 mm, velocity = 1 mm/s, servo_stiffness = 50 N/mm }")
    record = one("world contour { tilt = 3 deg }")
    assert record["message"] == "world `contour` has no parameter `tilt`"
    # the checker's table is the worlds' own: every parameter a world takes is accepted
    from ctl_lang.backends.worlds import WORLD_PARAMS
    assert {w: set(t) for w, t in WORLDS.items()} == {w: set(t) for w, t in WORLD_PARAMS.items() if w != "file"}


def test_measurements_have_the_dimension_of_their_direction():
    ok(FRAME + move(until=" until az force > 10 N*mm or az position > 0.1 rad or x velocity > 1 mm/s"
                    " or az velocity > 1 deg/s or distance > 1 mm or x displacement < -3 mm"))
    assert one(FRAME + move(until=" until az force > 10 N"))["message"] == "cannot compare a torque (N*mm) with a force (N)"


def test_warnings_for_moves_that_never_end():
    checked = ok(FRAME + move(until="") + move(until=" until time < 0 s") + move(until=" until time > 0 s"))
    assert [(w.line, w.code, w.severity) for w in checked.warnings] == [
        (2, "never-ends", "warning"), (3, "never-ends", "warning")]
    assert checked.warnings[0].message == "this move has no `until`: it never ends by itself"


def test_conditions_that_can_end_a_move_are_not_warned_about():
    for until in (" until not (time < 0 s)", " until distance <= 0 mm", " until y force < 0 N",
                  " until time < 0 s or time > 1 s", " until 2 s > time"):
        assert ok(FRAME + move(until=until)).warnings == [], until


def test_tracking_needs_a_tracked_frame():
    text = "frame g { origin at tool }\n" + move(az="track on velocity").replace(" in f ", " in g ")
    assert one(text)["message"] == "frame `g` is not tracked, so `az` cannot track"
    ok(FRAME + move(az="track on velocity using PI(kp = 1, ki = 1 /s)"))
    ok(FRAME + move(x="force 0 N", y="velocity 1 mm/s", az="track on force"))


def test_the_checker_handles_every_node_class():
    """A new node class must get a rule in the checker (or be listed as handled by its parent)."""
    by_parent = {"Program", "Quantity", "Name", "Measure", "BinOp", "Neg", "Call", "Kwarg", "Tuple",
                 "DirValue", "CallArg", "TaskParam"}
    for cls in ast.node_classes():
        name = cls.__name__
        has_rule = hasattr(check_module._Checker, f"visit_{name}")
        assert has_rule != (name in by_parent), name
