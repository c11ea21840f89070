# test_compiler.py - lowering a checked program to its TaskPlan: values, runs, warnings, CLI
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from ctl_lang.check import check
from ctl_lang.compiler import compile_warnings, lower
from ctl_lang.compiler.lower import HANDLED_BY_EXPR, HANDLED_BY_PARENT, Lowerer
from ctl_lang.errors import CtlSemanticError, CtlUnitError
from ctl_lang.syntax import ast, parse
from ctl_lang.syntax.printer import expr_text

ROOT = Path(__file__).resolve().parents[1]


def checked_of(text: str):
    return check(parse(text, "t.ctl"), text, "t.ctl")


def plan_of(text: str, overrides=None, task=None):
    return lower(checked_of(text), overrides, task)


HEAD = """world wall
robot { compliance 0.32 mm/N  limit force 50 N  limit velocity 100 mm/s }
frame f { origin at tool  orientation tracked }
"""

TASKS = HEAD + """param speed = 10 mm/s
param press = 10 N
param half = press / 2
task push(f = press, v = speed) {
    move compliantly in f {
        x: velocity v
        y: force f
        az: velocity 0 rad/s
    } until y force > 0.9 * f for 0.2 s
}
task slide(v) {
    move compliantly in f {
        x: velocity v
        y: force half using I
        az: velocity 0 rad/s
    } until time > 2 s => done
}
move compliantly in f {
    x: velocity 1 mm/s
    y: force 1 N
    az: velocity 0 rad/s
} until time > 1 s
run push(20 N)
run slide(v = 3 mm/s)
run push(f = 5 N, v = 7 mm/s)
"""


# ---- exhaustiveness ----------------------------------------------------------------------

def test_every_ast_node_class_is_handled_by_the_lowering():
    classes = {cls.__name__ for cls in ast.node_classes()}
    assert len(classes) > 30  # the whole tree, not an empty list
    missing = [name for name in sorted(classes)
               if not hasattr(Lowerer, f"visit_{name}") and name not in HANDLED_BY_PARENT
               and name not in HANDLED_BY_EXPR]
    assert missing == []
    # the lists name real classes only (a renamed class must not hide behind a stale entry)
    assert set(HANDLED_BY_PARENT) <= classes and HANDLED_BY_EXPR <= classes
    # and the parents that claim them do exist
    for parents in HANDLED_BY_PARENT.values():
        for parent in parents.replace(",", " ").split():
            if parent.startswith("visit_"):
                assert hasattr(Lowerer, parent), parent


def test_an_unhandled_node_is_a_bug_not_silence():
    @__import__("dataclasses").dataclass(frozen=True)
    class Strange(ast.Node):
        pass

    lowerer = Lowerer(checked_of(HEAD), {}, None)
    with pytest.raises(TypeError, match="visit_Strange"):
        lowerer.visit(Strange())


# ---- sequence, tasks, arguments -----------------------------------------------------------

def test_sequence_follows_the_top_level_runs_and_moves_in_source_order():
    plan = plan_of(TASKS)
    assert [(m.task, m.line) for m in plan.sequence] == [("main", 21), ("push", 8), ("slide", 15), ("push", 8)]
    forces = [m.directions["y"].setpoint for m in plan.sequence]
    assert forces == [1.0, 20.0, 5.0, 5.0]  # positional, the param `half`, keywords
    assert plan.sequence[1].directions["x"].setpoint == 10.0  # default v = speed
    assert plan.sequence[3].directions["x"].setpoint == 7.0
    # the until line is resolved with the run's argument: 0.9 * 20 N
    assert plan.sequence[1].until[0].text == "y force > 18 N for 0.2 s"


def test_tasks_hold_each_task_with_its_first_run():
    plan = plan_of(TASKS)
    assert list(plan.tasks) == ["push", "slide", "main"]
    assert plan.tasks["push"][0].directions["y"].setpoint == 20.0
    assert plan.tasks["slide"][0].directions["x"].setpoint == 3.0
    assert plan.tasks["main"][0].line == 21
    assert set(plan.to_json()["tasks"]) == {"push", "slide", "main"}


def test_task_option_compiles_one_task_with_its_defaults():
    plan = plan_of(TASKS, task="push")
    assert [(m.task, m.directions["y"].setpoint) for m in plan.sequence] == [("push", 10.0)]
    with pytest.raises(CtlSemanticError, match="no task named `psh`") as info:
        plan_of(TASKS, task="psh")
    assert "did you mean `push`" in info.value.diagnostics[0].hint


def test_a_task_that_runs_another_inlines_its_moves():
    text = TASKS.replace("run push(20 N)", "task both { run push(12 N) run slide(1 mm/s) }\nrun both")
    plan = plan_of(text)
    assert [(m.task, m.directions["y"].setpoint) for m in plan.sequence][:3] == [("main", 1.0), ("push", 12.0), ("slide", 5.0)]


# ---- params and -p overrides --------------------------------------------------------------

def test_overrides_replace_params_and_flow_into_dependent_params():
    plan = plan_of(TASKS, {"press": "16 N", "speed": "0.02 m/s"})
    slide = [m for m in plan.sequence if m.task == "slide"][0]
    assert slide.directions["y"].setpoint == 8.0  # half = press / 2, with the override
    push_default = plan_of(TASKS, {"speed": "0.02 m/s"}, task="push").sequence[0]
    assert push_default.directions["x"].setpoint == pytest.approx(20.0)  # canonical mm/s


def test_override_of_a_task_argument():
    plan = plan_of(TASKS, {"v": "4 mm/s"}, task="slide")
    assert plan.sequence[0].directions["x"].setpoint == 4.0


def test_override_with_the_wrong_unit_names_it():
    with pytest.raises(CtlUnitError) as info:
        plan_of(TASKS, {"speed": "20 N"})
    d = info.value.diagnostics[0]
    assert "-p speed=20 N" in d.message and "a velocity" in d.message and "a force" in d.message
    assert "mm/s" in d.hint


def test_override_of_an_unknown_name_suggests_one():
    with pytest.raises(CtlSemanticError) as info:
        plan_of(TASKS, {"sped": "20 mm/s"})
    assert "`sped`" in info.value.diagnostics[0].message
    assert info.value.diagnostics[0].hint == "did you mean `speed`?"


def test_override_that_is_not_a_value():
    with pytest.raises(CtlSemanticError, match="not a value"):
        plan_of(TASKS, {"speed": "20 mm/s }"})


# ---- moves: setpoints, until, frames, robot ------------------------------------------------

def move_text(body: str, until: str = "until time > 1 s", head: str = HEAD) -> str:
    return head + "move compliantly in f {\n" + body + "\n} " + until + "\n"


def test_ramp_setpoint_keeps_its_resolved_expression():
    text = "param top = 12 N\n" + move_text("x: velocity 0 mm/s\ny: force ramp(2 N, top, 0.5 s)\naz: velocity 0 rad/s")
    y = plan_of(text).sequence[0].directions["y"]
    assert y.setpoint == 2.0
    assert expr_text(y.setpoint_expr) == "ramp(2 N, 12 N, 0.5 s)"
    assert y.approach_speed == pytest.approx(12 * 0.32 * 11)  # the setpoint it ramps to
    assert y.to_json()["setpoint_expr"] == "ramp(2 N, 12 N, 0.5 s)"


def test_until_lines_keep_measurements_and_outcomes():
    text = move_text("x: velocity 5 mm/s\ny: force 5 N\naz: velocity 0 rad/s",
                     'until {\n  x displacement > 2 cm or time > 3 s => done\n  not (y force > 1 N) for 500 ms => fail "lost"\n}')
    until = plan_of(text).sequence[0].until
    assert [u.text for u in until] == ["x displacement > 20 mm or time > 3 s", "(not y force > 1 N) for 0.5 s"]
    assert [(u.outcome, u.message, u.duration) for u in until] == [("done", None, None), ("fail", "lost", 0.5)]
    assert until[0].line == 9 and isinstance(until[1].cond, ast.Not)


def test_frame_plan_constraints_and_feedforward():
    head = """world wall
frame g {
    origin at world (10 mm, 2 cm)
    orientation fixed to world 90 deg
    constrain tool orientation fixed to world
    feedforward y 3 mm/s in world
}
"""
    text = head + "move compliantly in g {\nx: velocity 1 mm/s\ny: force 2 N\naz: velocity 0 rad/s\nfeedforward x 1 mm/s\n} until time > 1 s\n"
    move = plan_of(text).sequence[0]
    assert (move.frame.origin, move.frame.origin_point) == ("world", (10.0, 20.0))
    assert move.frame.orientation == "world" and move.frame.angle == pytest.approx(math.pi / 2)
    assert move.constraints == ("tool",)
    assert [(f.direction, expr_text(f.value), f.in_world) for f in move.feedforward] == [
        ("y", "3 mm/s", True), ("x", "1 mm/s", False)]


def test_robot_defaults_are_the_paper_set_up():
    plan = plan_of("world wall\nframe f { origin at tool orientation tracked }\n" + move_text(
        "x: velocity 0 mm/s\ny: force 1 N\naz: velocity 0 rad/s", head=""))
    r = plan.robot
    assert (r.omega, r.zeta, r.rate, r.delay) == (11.0, 0.75, 50.0, 0)
    assert r.compliance == {"x": 0.32, "y": 0.32, "az": 1e-4}
    assert plan.world.name == "wall"


def test_per_direction_compliance_reaches_each_direction():
    head = """world wall
robot { position_loop omega = 15 rad/s, zeta = 0.9  compliance { x: 0.2 mm/N  y: 0.5 mm/N  az: 0.0002 rad/(N*mm) }  rate 100 Hz }
frame f { origin at tool  orientation fixed to tool }
"""
    plan = plan_of(move_text("x: force 0 N\ny: force 4 N\naz: force 0 N*mm", head=head))
    d = plan.sequence[0].directions
    assert (d["x"].compliance, d["y"].compliance, d["az"].compliance) == (0.2, 0.5, 0.0002)
    assert d["y"].K_vx == pytest.approx(0.5 * 15) and d["az"].K_vx == pytest.approx(0.0002 * 15)
    assert (plan.robot.omega, plan.robot.zeta, plan.robot.rate) == (15.0, 0.9, 100.0)


def test_tracking_direction_defaults_and_K_vx():
    text = move_text("x: velocity 10 mm/s\ny: force 5 N\naz: track on velocity")
    az = plan_of(text).sequence[0].directions["az"]
    assert (az.mode, az.source, az.setpoint, az.law.type, az.law.ki, az.K_vx) == ("track", "velocity", None, "I", 1.0, 1.0)


# ---- warnings ------------------------------------------------------------------------------

def test_approach_faster_than_the_velocity_limit_warns_at_the_direction():
    # K_vx * F_d = 0.32 * 11 * 40 = 141 mm/s > 100 mm/s
    plan = plan_of(move_text("x: velocity 0 mm/s\n  y: force 40 N\naz: velocity 0 rad/s"))
    (w,) = [w for w in plan.warnings if "approach speed" in w.message]
    assert (w.line, w.col) == (6, 3) and "141 mm/s" in w.message and "100 mm/s" in w.message
    assert "speed = 71 %" in w.hint
    assert plan.sequence[0].warnings == [w]
    assert not [w for w in plan_of(move_text("x: velocity 0 mm/s\ny: force 20 N\naz: velocity 0 rad/s")).warnings
                if "approach" in w.message]


def test_force_setpoint_above_the_force_limit_warns():
    plan = plan_of(move_text("x: velocity 0 mm/s\ny: force 60 N using PI(speed = 10 %)\naz: velocity 0 rad/s"))
    (w,) = [w for w in plan.warnings if "above the robot's limit" in w.message]
    assert w.line == 6 and w.col == 10  # the setpoint value


def test_tracking_on_velocity_without_motion_warns():
    plan = plan_of(move_text("x: velocity 0 mm/s\ny: force 5 N\naz: track on velocity"))
    (w,) = [w for w in plan.warnings if "tracks on velocity" in w.message]
    assert (w.line, w.col) == (7, 1)
    moving = plan_of(move_text("x: velocity 5 mm/s\ny: force 5 N\naz: track on velocity"))
    assert not [w for w in moving.warnings if "tracks on velocity" in w.message]
    on_force = plan_of(move_text("x: velocity 0 mm/s\ny: force 5 N\naz: track on force"))
    assert not [w for w in on_force.warnings if "tracks on" in w.message]


def test_a_move_that_never_ends_is_warned_about_once():
    text = move_text("x: velocity 1 mm/s\ny: force 5 N\naz: velocity 0 rad/s", until="")
    checked = checked_of(text)
    ours = [w for w in lower(checked).warnings if "never end" in w.message]
    theirs = [d for d in checked.warnings if "never end" in d.message]
    assert len(ours) + len(theirs) == 1


def test_compile_warnings_gives_diagnostics_for_ctl_check():
    text = move_text("x: velocity 0 mm/s\ny: force 40 N\naz: track on velocity")
    diags = compile_warnings(checked_of(text))
    assert {d.severity for d in diags} == {"warning"} and all(d.file == "t.ctl" for d in diags)
    assert any("approach speed" in d.message for d in diags) and any("tracks on velocity" in d.message for d in diags)


def test_json_has_the_documented_keys():
    data = plan_of(TASKS).to_json()
    move = data["tasks"]["push"]["moves"][0]
    assert move["line"] == 8
    y = move["directions"]["y"]
    assert {"mode", "setpoint", "law", "K_vx", "approach_speed"} <= set(y)
    assert y["law"]["type"] == "PI" and y["approach_speed"] == pytest.approx(0.32 * 11 * 20)
    assert {"line", "col", "message"} <= set(w for warning in data["warnings"] for w in warning) or data["warnings"] == []
    assert {"robot", "world", "tasks", "sequence"} <= set(data)
    json.dumps(data)  # plain data all the way down


# ---- the command line ------------------------------------------------------------------------

def ctl(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "ctl_lang", *args], cwd=cwd, capture_output=True, text=True)


def test_ctl_compile_prints_a_table_per_move():
    out = ctl("compile", "programs/contour.ctl")
    assert out.returncode == 0, out.stderr
    assert "move 2: task follow, line 26" in out.stdout
    assert "PI kp 0.75, ki 8.3 /s" in out.stdout and "2.656 mm/(s*N)" in out.stdout
    assert "PI kp 1, ki 11 /s (designed)" in out.stdout
    # the best prediction (the world's loop modelled tick by tick), eq. 25 beside it
    assert "arc force error 0.543 N" in out.stdout and "v²/(r·K_f·K_tr) = 0.4706 N" in out.stdout


def test_ctl_compile_json_and_overrides(tmp_path):
    out = ctl("compile", "programs/contour.ctl", "--json", "-p", "speed=20 mm/s")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["tasks"]["follow"]["moves"][1]["directions"]["x"]["setpoint"] == 20.0
    assert data["tasks"]["follow"]["moves"][1]["predictions"]["contour"]["arc_force_error"] == pytest.approx(1.88, rel=0.01)


def test_ctl_compile_reports_errors_with_file_line_col(tmp_path):
    bad = tmp_path / "bad.ctl"
    bad.write_text(move_text("x: velocity 0 mm/s\ny: force 10 N using PI(kp = 1, ki = 60 /s)\naz: velocity 0 rad/s"))
    out = ctl("compile", str(bad))
    assert out.returncode == 2
    assert f"{bad}:6:15: " in out.stderr and "unstable" in out.stderr and "^" in out.stderr
    assert "Traceback" not in out.stderr
    wrong = ctl("compile", "programs/contour.ctl", "-p", "speed=3 N")
    assert wrong.returncode == 2 and "-p speed=3 N" in wrong.stderr


def test_a_missing_world_file_is_an_error_at_the_world_statement(tmp_path):
    program = tmp_path / "p.ctl"
    text = ('world "plate.toml"\nframe f { origin at tool  orientation tracked }\n'
            "move compliantly in f { x: velocity 1 mm/s  y: force 1 N  az: velocity 0 rad/s } until time > 1 s\n")
    program.write_text(text)
    with pytest.raises(CtlSemanticError) as info:
        lower(check(parse(text, str(program)), text, str(program)))
    (record,) = info.value.records()
    assert (record["line"], record["col"], record["message"]) == (1, 1, "no such world file: plate.toml")
    # the same file next to the program is found (relative to the program's folder, not the cwd)
    (tmp_path / "plate.toml").write_text('[[segment]]\na = [-100.0, 5.0]\nb = [100.0, 5.0]\n')
    assert lower(check(parse(text, str(program)), text, str(program))).world.path == "plate.toml"


def test_resolved_angles_read_in_degrees():
    # a param of 3 deg in an until line reads `3 deg` in the plan (it read 0.0523598775598 rad)
    plan = plan_of("world contour\nparam lim = 3 deg\nframe f { origin at tool orientation tracked }\n"
                   "move compliantly in f { x: velocity 10 mm/s y: force 10 N using PI az: track on velocity }"
                   " until az position > lim or distance > 30 mm\n")
    text = plan.to_json()["tasks"]["main"]["moves"][0]["until"][0]["condition"]
    assert text == "az position > 3 deg or distance > 30 mm"
