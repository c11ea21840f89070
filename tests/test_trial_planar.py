# test_trial_planar.py - what a new user of the planar product met (a trial from the README alone)
"""Each test is a mistake or a documented behaviour that a user's own program ran into: the
checker, compiler, `ctl check` and `ctl sweep` now agree with the README and with `ctl run`."""

from __future__ import annotations

import subprocess
import sys

import pytest

from ctl_lang import compile_program
from ctl_lang.check import check
from ctl_lang.errors import CtlError, CtlSemanticError
from ctl_lang.sweep.build import build_from_text
from ctl_lang.syntax import parse

FRAME = "frame f { origin at tool  orientation fixed to tool }\n"
MOVE = "move compliantly in f { x: velocity 0 mm/s  y: force 10 N  az: velocity 0 rad/s } until time > 1 s\n"


def ok(text: str):
    return check(parse(text, "t.ctl"), text, "t.ctl")


def errors(text: str) -> list[dict]:
    with pytest.raises(CtlSemanticError) as info:
        ok(text)
    return info.value.records()


def ctl(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "ctl_lang", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd, timeout=120)


# ---- a compliance written as a stiffness (README: `compliance 0.32 mm/N` ... also `3 N/mm`) ----

def test_a_compliance_may_be_written_as_a_stiffness():
    text = "robot { compliance 3 N/mm }\n" + FRAME + MOVE
    ok(text)  # was: "expected a compliance in mm/N, got a stiffness (N/mm)"
    plan = compile_program(text, "t.ctl")
    assert plan.robot.compliance["y"] == pytest.approx(1 / 3)
    per_direction = "robot { compliance { x: 2 N/mm  y: 0.25 mm/N  az: 5000 N*mm/rad } }\n" + FRAME + MOVE
    ok(per_direction)
    assert compile_program(per_direction, "t.ctl").robot.compliance["az"] == pytest.approx(2e-4)


@pytest.mark.parametrize("value, message", [
    ("0 N/mm", "the compliance must be positive, got 0 N/mm"),
    ("1e9 N/mm", "the compliance must be between 1e-06 and 100 mm/N, got 1e9 N/mm"),
    ("3 N", "expected a compliance in mm/N, got a force (N)"),
])
def test_a_stiffness_is_held_to_the_range_of_the_compliance_it_stands_for(value, message):
    (record,) = errors(f"robot {{ compliance {value} }}\n")
    assert record["message"] == message and (record["line"], record["col"]) == (1, 20)
    assert record.get("hint")


# ---- ranges shown in the unit the hint asks for ----------------------------------------------

def test_an_angle_range_is_shown_in_degrees_not_the_radian_bound():
    (record,) = errors("frame f { origin at tool  orientation fixed to world 1e6 deg }\n")
    # the bound is 1e4 rad; it used to read "within ±10000 deg"
    assert "within ±572958 deg" in record["message"]


# ---- the world's own limits are the checker's (they were found only by `ctl run`) -------------

@pytest.mark.parametrize("world, message", [
    ("contour { radius = 2 mm }", "`radius` must be between 2.5 and 1000 mm, got 2 mm"),
    ("contour { radius = 2.5 mm }", "`radius` must be between 2.5 and 1000 mm, got 2.5 mm"),
    ("contour { radius = 1.5 m }", "`radius` must be between 2.5 and 1000 mm, got 1.5 m"),
    ("insertion { tilt = 40 deg }", "`tilt` must be within ±30 deg, got 40 deg"),
    ("insertion { tilt = -30 deg }", "`tilt` must be within ±30 deg, got -30 deg"),
])
def test_world_parameters_out_of_the_worlds_range_are_check_errors(world, message):
    (record,) = errors(f"world {world}\n")
    assert record["message"] == message and record["line"] == 1 and record["col"] > 1
    assert record["code"] == "range" and "deg" in record["hint"] or "mm" in record["hint"]


@pytest.mark.parametrize("world", ["contour { radius = 2.6 mm }", "contour { radius = 1000 mm }",
                                   "insertion { tilt = 29.9 deg }"])
def test_world_parameters_at_the_worlds_limits_are_accepted(world):
    ok(f"world {world}\n")


def test_ctl_check_reads_a_toml_world_file(tmp_path):
    (tmp_path / "w.toml").write_text("[[arc]]\ncenter = [0.0, 10.0]\nradius = -5.0\nstart = 0\nend = 1\n")
    (tmp_path / "p.ctl").write_text('world "w.toml"\n' + FRAME + MOVE)
    done = ctl("check", "p.ctl", cwd=tmp_path)
    assert done.returncode == 2  # was: "p.ctl: ok", and only `ctl run` said what was wrong
    assert "w.toml:3:1: `radius` in [[arc]] #1 must be > 0, got -5 mm" in done.stderr
    done = ctl("check", "--json", "p.ctl", cwd=tmp_path)
    assert done.returncode == 2 and '"file": "w.toml"' in done.stdout and '"line": 3' in done.stdout
    (tmp_path / "w.toml").write_text("[[segment]]\na = [-100.0, 5.0]\nb = [100.0, 5.0]\n")
    assert ctl("check", "p.ctl", cwd=tmp_path).returncode == 0


def test_a_built_in_world_that_cannot_be_built_is_reported_without_a_placeholder_file():
    from ctl_lang.backends.worlds import WorldError, contour
    from ctl_lang.commands.run import _world_problem
    with pytest.raises(WorldError) as info:
        contour(radius=2.0)
    assert _world_problem(info.value).startswith("contour: `radius` must be more than")  # not "<input>: …"


# ---- a ramp fed forward: the steady force error against a moving wall --------------------------

def test_a_ramp_feedforward_counts_with_its_final_value():
    head = "world wall { gap = 4 mm, velocity = 8 mm/s }\nframe f { origin at tool  orientation fixed to tool  "
    body = "}\nmove compliantly in f { x: velocity 0 mm/s  y: force 12 N  az: velocity 0 rad/s } until time > 6 s\n"
    errs = {}
    for ff in ("", "feedforward y 8 mm/s", "feedforward y ramp(0 mm/s, 8 mm/s, 1 s)"):
        plan = compile_program(head + ff + body, "t.ctl")
        errs[ff] = plan.sequence[0].directions["y"].predictions["moving_world_force_error"]
    assert errs[""] == pytest.approx(8 / 3.52, rel=1e-3)
    # the run measures 0 N once the ramp is over; the compiler predicted 2.27 N
    assert errs["feedforward y 8 mm/s"] == errs["feedforward y ramp(0 mm/s, 8 mm/s, 1 s)"] == 0


# ---- ctl sweep: a grid value out of the checker's range is a usage error (README) ---------------

CONTOUR = "world contour\n" + FRAME + MOVE


@pytest.mark.parametrize("vary, message", [
    ("radius=2mm,40mm", "`radius` must be between 2.5 and 1000 mm"),
    ("robot.rate=20kHz", "`robot.rate` must be between 0.1 and 10000 Hz"),
    ("robot.compliance.az=2rad/(N*mm)", "`robot.compliance.az` must be between 1e-10 and 1 rad/(N*mm)"),
])
def test_a_sweep_value_out_of_range_is_a_usage_error(vary, message):
    with pytest.raises(CtlError) as info:  # was: a row `error, rejected` for each such value
        build_from_text(CONTOUR, "c.ctl", [vary])
    assert message in info.value.diagnostics[0].message


def test_a_sweep_tilt_beyond_the_insertion_worlds_limit_is_a_usage_error():
    with pytest.raises(CtlError) as info:
        build_from_text("world insertion\n", "i.ctl", ["tilt=-40deg..40deg:3"])
    assert "`tilt` must be within ±30 deg" in info.value.diagnostics[0].message
    assert len(build_from_text("world insertion\n", "i.ctl", ["tilt=-6deg..6deg:3"]).axes[0].values) == 3


# ---- -p overrides are checked where the param goes (they skipped every range) ------------------

PARAMS = ("param r = 50 Hz\nparam g = 6 mm\nparam t0 = 2 deg\n"
          "robot { rate r }\nworld wall { gap = g }\n" + FRAME + MOVE)


@pytest.mark.parametrize("override, message", [
    ({"r": "1e6 Hz"}, "the control rate must be between 0.1 and 10000 Hz, got r (r = 1e6 Hz from the command line)"),
    ({"g": "-5mm"}, "`gap` cannot be negative, got g (g = -5mm from the command line)"),
])
def test_a_param_override_is_held_to_the_range_of_its_places(override, message):
    with pytest.raises(CtlSemanticError) as info:  # compiled (and ran) before
        compile_program(PARAMS, "t.ctl", override)
    (record,) = info.value.records()
    assert record["message"] == message and record["line"] in (4, 5) and record["col"] > 1


def test_a_param_override_reaches_a_worlds_limit_before_the_world_is_built():
    text = "param t0 = 2 deg\nworld insertion { tilt = t0 }\n"
    with pytest.raises(CtlSemanticError) as info:  # was "1:1: insertion: … +-30 deg" from ctl run
        compile_program(text, "t.ctl", {"t0": "45 deg"})
    assert info.value.records()[0]["message"] == "`tilt` must be within ±30 deg, got t0 (t0 = 45 deg from the command line)"
    assert compile_program(text, "t.ctl", {"t0": "3 deg"}).world.params["tilt"] == pytest.approx(0.05236, rel=1e-3)


def test_a_misspelt_override_lists_the_task_arguments():
    text = FRAME + "task go(v = 10 mm/s) { " + MOVE.replace("x: velocity 0 mm/s", "x: velocity v") + "}\nrun go\n"
    with pytest.raises(CtlSemanticError) as info:
        compile_program(text, "t.ctl", {"spead": "20 mm/s"})
    assert info.value.records()[0]["hint"] == "the task arguments are v"  # was "this program has no params"


# ---- a `let` in an `until` line is shown as a person reads it -------------------------------------

def test_a_let_value_in_the_fired_condition_is_short():
    from ctl_lang import execute
    from ctl_lang.backends.pymunk_world import PymunkBackend
    text = ("world wall { gap = 20 mm }\n" + FRAME + "move to tool (0 mm, 3.3333333 mm) at 10 mm/s\n"
            "let p = y position\n"
            "move compliantly in f { x: velocity 0 mm/s  y: velocity 5 mm/s  az: velocity 0 rad/s }"
            " until y position > p + 1 mm\n")
    result = execute(compile_program(text, "t.ctl"), PymunkBackend())
    fired = result.moves[-1].fired_text
    # was "y position > 3.3333333017461424 mm + 1 mm" (the float's repr)
    assert fired.startswith("y position > 3.3") and fired.endswith(" mm + 1 mm") and len(fired) <= 30


# ---- ctl compile of a setpoint that uses a `let` (README: a let may be used in setpoints) ---------

def test_ctl_compile_prints_a_setpoint_that_uses_a_let(tmp_path):
    (tmp_path / "p.ctl").write_text(
        "world wall { gap = 3 mm }\n" + FRAME + MOVE + "let f0 = y force\n"
        "move compliantly in f { x: velocity 0 mm/s  y: force ramp(f0, 3 * f0, 1 s)  az: velocity 0 rad/s }"
        " until time > 1 s\n"
        "move compliantly in f { x: velocity 0 mm/s  y: force max(5 N, f0)  az: velocity 0 rad/s } until time > 1 s\n")
    done = ctl("compile", "p.ctl", cwd=tmp_path)
    assert done.returncode == 0, done.stderr  # was exit 4: "internal error: TypeError: unsupported format string"
    assert "ramp(f0, 3 * f0, 1 s)" in done.stdout and "max(5 N, f0)" in done.stdout


def test_a_sweep_value_of_a_param_out_of_range_where_it_is_used_is_a_usage_error():
    text = "param g = 6 mm\nworld wall { gap = g }\n" + FRAME + MOVE
    with pytest.raises(CtlError) as info:  # was: a row `error, rejected`
        build_from_text(text, "p.ctl", ["g=-5mm,6mm"])
    message = info.value.diagnostics[0].message
    assert message.startswith("--vary g=-5mm,6mm: p.ctl:2:20: `gap` cannot be negative")
    assert len(build_from_text(text, "p.ctl", ["g=4mm..16mm:3"]).axes[0].values) == 3


# ---- every message has a hint; every `check --json` record has the documented keys --------------

@pytest.mark.parametrize("text", [
    "world wall { gap = -3 mm }\n", "robot { rate 0 Hz }\n", "robot { compliance 0 mm/N }\n",
    "robot { limit force 0 N }\n", FRAME + "move to tool (0 mm, 1 mm) at 0 mm/s\n",
    FRAME + MOVE.replace("until time > 1 s", "until time > 1 s for 0 s"),
    FRAME + MOVE.replace("force 10 N", "force 10 N using PI(kp = 0, ki = 1 /s)"),
    FRAME + MOVE.replace("force 10 N", "force 10 N using PI limit 0 mm/s"),
])
def test_a_value_at_or_below_zero_gets_a_hint(text):
    (record,) = errors(text)  # these had no hint at all
    assert record["code"] == "range" and record.get("hint")


@pytest.mark.parametrize("text, code", [
    (FRAME + "move to world (1 mm, 2 mm)\n", "syntax"),
    ("world wall { gap = -3 mm }\n", "range"),
])
def test_check_json_records_have_every_documented_key(tmp_path, text, code):
    import json
    (tmp_path / "p.ctl").write_text(text)
    done = ctl("check", "--json", "p.ctl", cwd=tmp_path)
    (record,) = json.loads(done.stdout)["errors"]
    # README: "Each JSON record has file, line, col, end_col, message, hint, severity and code"
    assert set(record) >= {"file", "line", "col", "end_col", "message", "hint", "severity", "code"}
    assert record["code"] == code  # a syntax error had no code, no end_col


# ---- a task with a required argument, run by another task, is not warned about -----------------

# a helper task with a required argument, run twice by another task with other arguments
HELPER_TASK = ("param base = 6 N\n" + FRAME +
               "task press(f, t = 0.5 s) {\n"
               "    move compliantly in f { x: velocity 0 mm/s  y: force f  az: velocity 0 rad/s } until time > t\n}\n"
               "task both(lo = base, hi) { run press(lo)  run press(hi, t = 1 s) }\nrun both(hi = 12 N)\n")


def test_a_task_run_by_another_task_is_not_warned_about():
    plan = compile_program(HELPER_TASK, "t.ctl")
    # was: "task `press` is not compiled on its own: it is never run at top level ..."
    assert plan.warnings == [] and len(plan.sequence) == 2
    lone = compile_program(FRAME + "task lone(f) { run lone2 }\ntask lone2 { }\n", "t.ctl")
    (warning,) = lone.warnings
    assert warning.message == "task `lone` is never run and has no default for `f`: it is not compiled"
    assert warning.hint == "run it (`run lone(f = …)`) or give its arguments defaults"


def test_task_option_mistakes_say_what_to_write():
    text = FRAME + "task press(f, t = 0.5 s) {\n" + MOVE.replace("force 10 N", "force f") + "}\nrun press(5 N)\n"
    with pytest.raises(CtlError) as info:
        compile_program_task(text, "nosuch")
    assert info.value.diagnostics[0].hint == "the tasks are press"  # was "define it with `task NAME { … }`"
    with pytest.raises(CtlError) as info:
        compile_program_task(text, "press")
    assert info.value.diagnostics[0].hint.endswith("with --task, give it as `-p f=…`")


def compile_program_task(text: str, task: str):
    from ctl_lang.compiler import lower
    return lower(ok(text), {}, task=task)


def test_ctl_run_shows_the_hint_of_a_compiler_warning(tmp_path):
    (tmp_path / "p.ctl").write_text(
        "world contour { radius = 40 mm }\nframe c { origin at tool  orientation tracked }\n"
        "move compliantly in c { x: velocity 30 mm/s  y: force 10 N using PI(kp = 0.75, ki = 8.3 /s)"
        "  az: track on velocity using I(ki = 1 /s) } until { distance > 150 mm => done }\n")
    done = ctl("run", "p.ctl", "--trace", tmp_path / "t.csv", cwd=tmp_path)
    assert "warning: contact will be lost on the arcs" in done.stderr
    assert "hint: go slower than" in done.stderr  # ctl check and compile showed it, ctl run did not


def test_a_top_level_let_used_in_a_task_says_a_task_does_not_see_it():
    (record,) = errors(FRAME + "let p = y position\ntask t { move to world (0 mm, p) at 5 mm/s }\nrun t\n")
    assert record["code"] == "let-order" and (record["line"], record["col"]) == (3, 31)
    assert record["hint"].startswith("a task does not see the `let`s of the code that runs it")


# ---- contact loss against a receding wall: what the compiler can know -----------------------------

MOVING = "world wall { gap = 3 mm, velocity = 8 mm/s }\n" + FRAME


def _loss_warnings(text: str) -> list[str]:
    return [w.message for w in compile_program(text, "t.ctl").warnings if "contact will be lost" in w.message]


def test_a_speed_cap_below_the_wall_speed_warns_of_contact_loss():
    capped = MOVING + MOVE.replace("force 10 N", "force 10 N using PI limit 5 mm/s")
    # was no warning (K_vx·F_d = 35 mm/s > 8 mm/s); the run loses contact
    assert _loss_warnings(capped) == ["contact will be lost: the workpiece moves away at 8 mm/s, faster than "
                                      "the speed limit 5 mm/s of the force law"]
    assert _loss_warnings(MOVING + MOVE.replace("force 10 N", "force 10 N using PI limit 20 mm/s")) == []


def test_a_setpoint_known_only_at_run_time_is_not_warned_as_zero():
    text = MOVING + "let p = y position\n" + MOVE.replace("force 10 N", "force 5 N + p / 1 mm * 1 N")
    assert _loss_warnings(text) == []  # was "... faster than K_vx·F_d = 0 mm/s (eq. 17)"


@pytest.mark.parametrize("statement, what", [
    ("param a = p", "a param"), ("world wall { gap = p }", "the world"),
    ("robot { limit force p * 1 N/mm }", "the robot"),
    ("frame g { origin at tool  orientation fixed to tool  feedforward y p / 1 s }", "a frame"),
])
def test_a_let_in_a_statement_fixed_before_the_run_is_misplaced(statement, what):
    (record,) = errors("let p = y position\n" + statement + "\n")
    # was "`p` (the `let` at line 1) is not visible here": it is above, in the same block
    assert record["message"] == f"`p` is a `let`, known only when the program runs; {what} is fixed before the run"
    assert record["code"] == "misplaced" and record["line"] == 2


def test_an_until_line_that_can_never_fire_has_a_hint():
    (warning,) = ok(FRAME + MOVE.replace("until time > 1 s", "until { time < 0 s => next  time > 1 s => done }")).warnings
    assert warning.code == "never-fires" and "count up from 0" in warning.hint  # had no hint


@pytest.mark.parametrize("measure", ["time < 1 s", "distance > 5 mm", "y displacement > 1 mm"])
def test_time_distance_displacement_in_an_if_are_warned_about(measure):
    warnings = ok(FRAME + f"if y force > 1 N and {measure} {{ {MOVE} }}\n").warnings
    # README: they are 0 where an `if` is decided; `if ... and time < 1 s` was silently always true
    assert [w.code for w in warnings] == ["constant-if"] and "is always 0 in an `if`" in warnings[0].message


def test_time_in_a_let_is_warned_about():
    (warning,) = ok("let t0 = time\n").warnings
    assert warning.code == "constant-let" and warning.message.startswith("`time` is always 0 in a `let`")


def _dangling(plan) -> list:
    data = plan.to_json()
    return [s for s in data["sequence"]
            if not any(m["line"] == s["line"] for m in data["tasks"].get(s["task"], {}).get("moves", []))]


def test_every_move_of_the_sequence_is_in_tasks_of_the_plan_json():
    plan = compile_program(HELPER_TASK, "t.ctl")
    # the sequence named task `press`, which `tasks` did not hold (DESIGN §7: tasks.NAME.moves)
    assert _dangling(plan) == []
    assert [m["directions"]["y"]["setpoint"] for m in plan.to_json()["tasks"]["press"]["moves"]] == [6.0]


@pytest.mark.parametrize("name", ["touch_retry.ctl", "insert_retry.ctl", "peg_retry.ctl", "probe_branch.ctl",
                                  "contour.ctl", "step_follow.ctl"])
def test_shipped_programs_have_no_dangling_sequence_entries(name):
    from pathlib import Path
    path = Path(__file__).resolve().parents[1] / "programs" / name
    assert _dangling(compile_program(path.read_text(encoding="utf-8"), str(path))) == []


def test_a_wrong_kind_of_override_is_hinted_as_the_program_writes_the_param():
    with pytest.raises(CtlError) as info:
        compile_program("param t0 = 2 deg\nworld insertion { tilt = t0 }\n", "t.ctl", {"t0": "3 N"})
    # was "write the value in rad, e.g. -p 't0=0.0349066 rad'"
    assert info.value.diagnostics[0].hint == "write it as the program does, e.g. -p 't0=2 deg'"
