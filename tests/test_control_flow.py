# test_control_flow.py - issue 13: `for` per condition, speed caps, retry/if/let, `move to`
"""The language's control flow and its newer motion forms, from the source to the tick loop.

Runs use the fake spring wall of ``runtime_fakes`` (no physics engine) unless a test needs a
world; each is a few simulated seconds at most.
"""

import pytest

from ctl_lang import compile_program
from ctl_lang.runtime import conditions as C
from ctl_lang.runtime import execute
from ctl_lang.syntax import ast, parse

from runtime_fakes import SpringWall

FRAME = "frame f { origin at tool  orientation fixed to tool }\n"
STILL = "{ x: velocity 0 mm/s  y: velocity 0 mm/s  az: velocity 0 rad/s }"


def _line(text: str) -> ast.UntilLine:
    program = parse(FRAME + f"move compliantly in f {STILL} until {{ {text} => done }}")
    return program.statements[1].until.lines[0]


# ---- `for` per condition ---------------------------------------------------------------------

def test_for_binds_to_the_comparison_before_it():
    line = _line("y force > 4.5 N for 0.2 s or time > 10 s")
    assert line.duration is None
    assert isinstance(line.cond, ast.BoolOp) and isinstance(line.cond.left, ast.Held)
    assert isinstance(line.cond.right, ast.Compare)


def test_for_after_a_group_holds_the_group():
    line = _line("(x force > 1 N and y force < 2 N) for 0.1 s or time > 1 s")
    held = line.cond.left
    assert isinstance(held, ast.Held) and isinstance(held.cond, ast.BoolOp) and held.cond.op == "and"


@pytest.mark.parametrize("text", ["y force > 1 N or time > 2 s for 0.3 s",
                                  "not y force > 1 N for 0.3 s",
                                  "(y force > 1 N and time > 2 s) for 0.3 s"])
def test_a_for_that_ends_the_line_holds_the_whole_line_as_before(text):
    line = _line(text)
    assert line.duration is not None and line.duration.value == 0.3
    assert not any(isinstance(n, ast.Held) for n in ast.walk(line.cond))


def test_a_for_in_parentheses_at_the_end_stays_with_its_comparison():
    line = _line("time > 2 s or (y force > 1 N for 1 s)")
    assert line.duration is None and isinstance(line.cond.right, ast.Held)


def _timer(text: str, S: list):
    """The compiled `until` line ``text`` as the tick loop checks it, reading ``S``."""
    plan = compile_program(FRAME + f"move compliantly in f {STILL} until {{ {text} => done }}")
    return C.UntilSet(plan.sequence[0].until, S).check


def test_each_timer_runs_on_its_own_condition():
    # `a for 0.2 s or b`: b fires at once without waiting; a must hold 0.2 s
    S = [0.0] * C.N_SLOTS
    check = _timer("y force > 5 N for 0.2 s or x force > 5 N", S)
    fy = C.SLOT_FORCE["y"]
    fx = C.SLOT_FORCE["x"]
    fired_at = None
    for k in range(30):
        S[C.SLOT_TIME] = k * 0.02
        S[fy] = 6.0 if k >= 5 else 0.0  # true from t = 0.1 s
        if check() >= 0:
            fired_at = S[C.SLOT_TIME]
            break
    assert fired_at == pytest.approx(0.3)  # 0.1 s + 0.2 s
    S2 = [0.0] * C.N_SLOTS
    check2 = _timer("y force > 5 N for 0.2 s or x force > 5 N", S2)
    S2[C.SLOT_TIME], S2[fx] = 0.0, 6.0
    assert check2() == 0  # the other side needs no time


def test_a_timer_on_the_right_of_or_is_updated_while_the_left_is_true():
    # the left side is true for the first 0.1 s; the timer of the right side must still have
    # started at t = 0 (no short circuit), so it fires at 0.25 s
    S = [0.0] * C.N_SLOTS
    check = _timer("time < 0.1 s and time > 5 s or y force > 5 N for 0.25 s", S)
    S[C.SLOT_FORCE["y"]] = 6.0
    fired = None
    for k in range(30):
        S[C.SLOT_TIME] = k * 0.02
        if check() >= 0:
            fired = S[C.SLOT_TIME]
            break
    assert fired == pytest.approx(0.26)  # the first tick at or after 0.25 s


def test_a_run_ends_when_the_held_force_comparison_has_held():
    text = FRAME + """move compliantly in f {
    x: velocity 0 mm/s
    y: force 10 N
    az: velocity 0 rad/s
} until {
    y force > 9 N for 0.2 s or time > 10 s => done
}
"""
    plan = compile_program(text, "<test>")
    r = execute(plan, SpringWall(wall=5.0))
    assert r.outcome == "done"
    t, fy = r.trace["t"], r.trace["fy"]
    first = next(k for k in range(len(t)) if fy[k] > 9.0)
    assert all(v > 9.0 for v in fy[first:])
    assert r.moves[0].t_end == pytest.approx(t[first] + 0.2, abs=0.021)


# ---- speed caps ----------------------------------------------------------------------------------

def _wall_approach(cap: str = "") -> str:
    return f"""world wall {{ gap = 40 mm }}
robot {{ position_loop omega = 11 rad/s, zeta = 0.75  compliance 0.32 mm/N  rate 50 Hz  limit force 60 N }}
{FRAME}task go {{
    move compliantly in f {{
        x: velocity 0 mm/s
        y: force 15 N using PI{cap}
        az: velocity 0 rad/s
    }} until {{
        y force > 0.1 N => next
        time > 5 s      => fail "no wall"
    }}
    move compliantly in f {{
        x: velocity 0 mm/s
        y: force 15 N using PI{cap}
        az: velocity 0 rad/s
    }} until time > 1.5 s => done
}}
run go
"""


def test_the_compiler_predicts_the_capped_approach_speed():
    free = compile_program(_wall_approach()).sequence[0].directions["y"]
    capped = compile_program(_wall_approach(" limit 30 mm/s")).sequence[0].directions["y"]
    assert free.approach_speed == pytest.approx(52.8, rel=1e-3)  # K_vx·F_d = 0.32 · 11 · 15
    assert capped.approach_speed == pytest.approx(30.0) and capped.speed_limit == 30.0
    assert capped.to_json()["speed_limit"] == 30.0 and "speed_limit" not in free.to_json()
    high = compile_program(_wall_approach(" limit 80 mm/s")).sequence[0].directions["y"]
    assert high.approach_speed == pytest.approx(52.8, rel=1e-3)  # a cap above K_vx·F_d: no change


def _run_wall(cap: str):
    pytest.importorskip("pymunk")
    from ctl_lang.backends import PymunkBackend
    plan = compile_program(_wall_approach(cap), "<test>")
    return plan, execute(plan, PymunkBackend())


def test_the_capped_approach_runs_at_the_limit_and_overshoots_no_more_than_uncapped():
    _, free = _run_wall("")
    plan, capped = _run_wall(" limit 30 mm/s")
    assert free.outcome == capped.outcome == "done"

    def approach_speed(result):
        # the plateau of free flight: after the 0.5 s rise, until 0.2 s before contact
        t, vy = result.trace["t"], result.trace["vy"]
        contact = result.moves[0].t_end
        speeds = [vy[k] for k in range(len(t)) if 0.5 <= t[k] <= contact - 0.2]
        assert len(speeds) >= 5
        return sum(speeds) / len(speeds)

    def overshoot(result):
        return max(result.trace["fy"]) - 15.0

    measured = approach_speed(capped)
    predicted = plan.sequence[0].directions["y"].approach_speed
    assert measured == pytest.approx(predicted, rel=0.05)
    assert approach_speed(free) == pytest.approx(52.8, rel=0.05)
    assert overshoot(capped) <= overshoot(free) + 1e-9


def test_the_spatial_loop_saturates_a_capped_force_direction():
    """Free space on the null backend: the z law would command K_vx·F_d; capped, it is the cap."""
    from ctl_lang.backends.base import BackendOptions
    from ctl_lang.backends.null import NullBackend
    free = {"x": "velocity 0 mm/s", "y": "velocity 0 mm/s", "ax": "velocity 0 rad/s",
            "ay": "velocity 0 rad/s", "az": "velocity 0 rad/s"}
    for cap, want in (("", None), (" limit 5 mm/s", 5.0)):
        body = "\n".join(f"    {d}: {v}" for d, v in free.items())
        text = (f"world wall3d\n{FRAME}move compliantly in f {{\n{body}\n    z: force -20 N using PI{cap}\n}} "
                "until time > 0.3 s\n")
        plan = compile_program(text, "t.ctl")
        r = execute(plan, NullBackend(), options=BackendOptions(robot=plan.robot, world=plan.world,
                                                                 extra={"wrench": (0.0,) * 6}), watchdog=0)
        z = plan.sequence[0].directions["z"]
        speed = max(abs(v) for v in r.trace["vz"])
        if want is None:
            assert speed == pytest.approx(abs(z.K_vx * 20.0), rel=1e-6) and speed > 5.0
        else:
            assert speed == pytest.approx(want) and z.approach_speed == pytest.approx(-want)


# ---- retry, if, let --------------------------------------------------------------------------------

def _y(speed: str, until: str) -> str:
    return (f"move compliantly in f {{ x: velocity 0 mm/s  y: velocity {speed}  az: velocity 0 rad/s }} "
            f"until {{ {until} }}\n")


def _run(text: str):
    plan = compile_program(FRAME + text, "<test>")
    return plan, execute(plan, SpringWall(wall=1e9))


def test_retry_runs_on_fail_between_tries_and_succeeds_when_a_try_does():
    # each try moves 2 mm in 0.2 s; the second reaches 3 mm from where the first stopped
    plan, r = _run("task t { " + _y("10 mm/s", 'y position > 3 mm => done  time > 0.2 s => fail "short"') + "}\n"
                   "retry 3 times { run t } on fail { " + _y("0 mm/s", "time > 0.1 s => next") + "}\n")
    assert r.outcome == "done"
    assert [(m.task, m.outcome) for m in r.moves] == [("t", "fail"), ("main", "next"), ("t", "done")]
    assert r.moves[0].message == "short"


def test_a_retry_whose_every_try_fails_fails_with_the_last_message():
    plan, r = _run("retry 3 times { " + _y("0 mm/s", 'time > 0.1 s => fail "stuck"') + "} on fail { "
                   + _y("0 mm/s", "time > 0.04 s => next") + "}\n" + _y("0 mm/s", "time > 0.1 s => done"))
    assert r.outcome == "fail" and r.message == "stuck"
    # three tries with on fail between them (not after the last); the move after never runs
    assert [m.outcome for m in r.moves] == ["fail", "next", "fail", "next", "fail"]
    assert r.exit_code == 1


def test_done_in_a_retry_ends_its_task_and_the_try_succeeds():
    plan, r = _run("task t { " + _y("0 mm/s", "time > 0.04 s => done") + _y("0 mm/s", 'time > 0.04 s => fail "x"')
                   + "}\nretry 2 times { run t  " + _y("0 mm/s", "time > 0.04 s => next") + "}\n")
    assert r.outcome == "done"
    assert [(m.task, m.outcome) for m in r.moves] == [("t", "done"), ("main", "next")]


def test_let_captures_a_measurement_once_and_if_branches_on_it():
    text = (_y("10 mm/s", "y position > 2 mm => next")
            + "let reached = y position\n"
            + "if reached > 1.5 mm { " + _y("-10 mm/s", "y position < reached - 1 mm => next")
            + "} else { " + _y("0 mm/s", 'time > 0.1 s => fail "wrong branch"') + "}\n")
    plan, r = _run(text)
    assert r.outcome == "done", r.message
    assert len(r.moves) == 2
    first, back = r.moves
    # the second move went back 1 mm from where the first ended: the let is the value when reached
    assert back.final["y"] == pytest.approx(first.final["y"] - 1.0, abs=0.25)
    flow = plan.to_json()["flow"]
    assert [s["step"] for s in flow] == ["move", "let", "if"]
    assert flow[1] == {"step": "let", "line": 3, "name": "reached", "value": "y position", "unit": "mm"}
    assert flow[2]["condition"] == "reached > 1.5 mm" and flow[2]["then"][0]["move"] == 1


def test_a_let_in_a_setpoint_is_bound_when_the_move_starts():
    text = (_y("10 mm/s", "y position > 2 mm => next") + "let speed = y position / 1 s\n"
            + _y("speed", "time > 0.5 s => next"))
    plan, r = _run(text)
    assert r.outcome == "done"
    assert plan.sequence[1].directions["y"].setpoint is None  # not known when compiled
    t, sp, mv = r.trace["t"], r.trace["sp_y"], r.trace["move"]
    rows = [k for k in range(len(t)) if mv[k] == 1]
    held = [sp[k] for k in rows]
    # the let read the robot when it was reached: where the next move's first tick finds it
    assert held[0] == pytest.approx(r.trace["y"][rows[0]], rel=1e-9) and max(held) == min(held)


def test_done_at_the_top_level_ends_the_program():
    plan, r = _run("let a = time\n" + _y("0 mm/s", "time > 0.04 s => done") + _y("0 mm/s", "time > 0.04 s => next"))
    assert r.outcome == "done" and len(r.moves) == 1


def test_programs_without_control_flow_have_no_flow():
    plan = compile_program(FRAME + _y("0 mm/s", "time > 0.1 s => done"))
    assert plan.flow is None and "flow" not in plan.to_json()


# ---- move to ---------------------------------------------------------------------------------------

def _pymunk(text: str):
    pytest.importorskip("pymunk")
    from ctl_lang.backends import PymunkBackend
    plan = compile_program(text, "<test>")
    return plan, execute(plan, PymunkBackend())


def test_move_to_ends_on_the_pose_with_a_velocity_that_never_steps():
    from ctl_lang.runtime.moveto import RAMP, TOLERANCE
    plan, r = _pymunk("world wall { gap = 40 mm }\nmove to world (30 mm, 10 mm, 10 deg) at 20 mm/s\n"
                      "move to tool (0 mm, -5 mm) at 20 mm/s\n")
    assert r.outcome == "done"
    first, second = r.moves
    assert first.fired_text == "on the pose" and first.outcome == "next"
    assert abs(first.final["x"] - 30.0) <= TOLERANCE and abs(first.final["y"] - 10.0) <= TOLERANCE
    assert first.final["az"] == pytest.approx(0.17453, abs=TOLERANCE / 50)
    # the tool target: 5 mm back along the tool's own y, turned 10 deg
    import math
    c, s = math.cos(first.final["az"]), math.sin(first.final["az"])
    assert second.final["x"] == pytest.approx(first.final["x"] + 5 * s, abs=0.05)
    assert second.final["y"] == pytest.approx(first.final["y"] - 5 * c, abs=0.05)
    # commanded velocity: starts from rest, changes by no more than the ramp's acceleration
    vx, vy, mv = r.trace["vx"], r.trace["vy"], r.trace["move"]
    step = 20.0 / RAMP * 0.02  # mm/s per tick at the profile's acceleration
    assert math.hypot(vx[0], vy[0]) <= step + 1e-9
    jumps = [math.hypot(vx[k] - vx[k - 1], vy[k] - vy[k - 1]) for k in range(1, len(vx)) if mv[k] == mv[k - 1]]
    assert max(jumps) <= 1.5 * step
    speed = max(math.hypot(a, b) for a, b in zip(vx, vy))
    assert speed == pytest.approx(20.0, rel=0.1)


def test_a_guarded_move_to_stops_on_its_until():
    plan, r = _pymunk("world wall { gap = 20 mm }\n"
                      "move to tool (0 mm, 40 mm) at 10 mm/s until y force > 2 N => next\n")
    assert r.outcome == "done"
    m = r.moves[0]
    assert m.fired_text == "y force > 2 N" and 15.0 < m.final["y"] < 25.0


def test_move_to_fails_when_it_cannot_reach_the_pose():
    # into the wall at 60 mm: the force limit stops it, or it fails as not on the pose
    plan, r = _pymunk("world wall { gap = 10 mm }\nrobot { limit force 500 N }\n"
                      "move to tool (0 mm, 12 mm) at 10 mm/s\n")
    assert r.outcome in ("fail", "stopped")


def test_move_to_in_the_spatial_loop():
    from ctl_lang.backends.base import BackendOptions
    from ctl_lang.backends.null import NullBackend
    from ctl_lang.runtime.moveto import TOLERANCE
    plan = compile_program("world wall3d\nmove to world (10 mm, -5 mm, 8 mm, 0 deg, 0 deg, 20 deg) at 20 mm/s\n", "t.ctl")
    r = execute(plan, NullBackend(), options=BackendOptions(robot=plan.robot, world=plan.world,
                                                             extra={"wrench": (0.0,) * 6}), watchdog=0)
    assert r.outcome == "done", r.message
    f = r.moves[0].final
    assert r.moves[0].fired_text == "on the pose"
    assert abs(f["x"] - 10) <= TOLERANCE and abs(f["y"] + 5) <= TOLERANCE and abs(f["z"] - 8) <= TOLERANCE
    assert f["az"] == pytest.approx(0.349066, abs=1e-3)


def test_compile_json_shows_the_target_and_its_ends():
    plan = compile_program("move to tool (0 mm, -2 mm, 0 deg) at 20 mm/s\n")
    move = plan.to_json()["tasks"]["main"]["moves"][0]
    assert move["target"] == {"frame": "tool", "values": ["0 mm", "-2 mm", "0 deg"], "speed": 20.0}
    assert [u["condition"] for u in move["until"]] == ["on the pose", "not on the pose in time"]
    assert all(d["mode"] == "velocity" for d in move["directions"].values())


# ---- the example programs -------------------------------------------------------------------------

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]


def _program(name: str, **overrides):
    pytest.importorskip("pymunk")
    from ctl_lang.backends import PymunkBackend
    text = (ROOT / "programs" / name).read_text(encoding="utf-8")
    plan = compile_program(text, str(ROOT / "programs" / name), overrides or None)
    return plan, execute(plan, PymunkBackend())


def test_peg_retry_jams_once_and_goes_in_on_the_second_try():
    plan, r = _program("peg_retry.ctl")
    assert r.outcome == "done"
    first, back, second = r.moves
    assert (first.outcome, first.message) == ("fail", "jammed") and first.final["y"] < 20.0
    assert back.fired_text == "on the pose" and abs(back.final["az"]) < 1e-3
    assert second.outcome == "done" and second.final["y"] > 43.0
    # numbered as they ran: the second try has a trace block of its own, mapped to its plan
    assert sorted(set(r.trace["move"].astype(int))) == [0, 1, 2] and [m.index for m in r.moves] == [0, 1, 2]
    assert r.executed[0] is r.executed[2] is plan.sequence[0] and r.executed[1].target is not None


def test_the_design_example_runs_as_written():
    text = (ROOT / "programs" / "insert_retry.ctl").read_text(encoding="utf-8")
    design = (ROOT.parent / "shared" / "DESIGN.md")
    if design.exists():
        assert text in design.read_text(encoding="utf-8")
    plan, r = _program("insert_retry.ctl")
    assert r.outcome == "done" and r.moves[-1].final["y"] > 40.0  # seated: the `if` is skipped


def test_approach_hold_retract_comes_back_to_its_start():
    plan, r = _program("approach_hold_retract.ctl")
    assert r.outcome == "done"
    approach, hold, retract = r.moves
    assert approach.fired_text == "y force > 1 N" and 19.0 < approach.final["y"] < 21.0
    assert hold.final["fy"] == pytest.approx(10.0, abs=0.3)
    assert retract.fired_text == "on the pose"
    assert abs(retract.final["x"]) < 0.05 and abs(retract.final["y"]) < 0.05


def test_probe_branch_takes_the_branch_of_where_contact_was():
    _, near = _program("probe_branch.ctl")
    _, far = _program("probe_branch.ctl", gap="15 mm")
    assert near.outcome == far.outcome == "done"
    assert near.moves[1].fired_text == "distance > 20 mm"  # slid along the near wall
    assert far.moves[1].fired_text == "on the pose"  # backed off from the far one
    assert far.moves[1].final["y"] == pytest.approx(far.moves[0].final["y"] - 5.0, abs=0.1)


# ---- the lexer ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("text, word, kind", [
    ("retry 3 times { run push } on fail { }", "retry", "Keyword.Declaration"),
    ("retry 3 times { run push } on fail { }", "times", "Keyword"),
    ("retry 3 times { run push } on fail { }", "fail", "Keyword.Constant"),
    ("if seated < 40 mm { } else { }", "if", "Keyword.Declaration"),
    ("if seated < 40 mm { } else { }", "else", "Keyword"),
    ("let seated = y position", "let", "Keyword.Declaration"),
    ("let seated = y position", "seated", "Name.Variable"),
    ("move to tool (0 mm, -2 mm, 0 deg) at 20 mm/s", "to", "Keyword"),
    ("y: force 20 N using PI limit 30 mm/s", "limit", "Keyword"),
])
def test_the_lexer_knows_the_new_statements(text, word, kind):
    from pygments.token import string_to_tokentype
    from ctl_lang.lexer import CtlLexer
    got = next(t for t, v in CtlLexer().get_tokens(text) if v == word)
    assert got == string_to_tokentype(kind)


# ---- the REPL -----------------------------------------------------------------------------------------

def test_the_repl_runs_the_new_statements_keeps_lets_and_save_replays_them(tmp_path):
    pytest.importorskip("pymunk")
    from ctl_lang.backends import PymunkBackend
    from ctl_lang.repl.session import Session
    out: list[str] = []
    s = Session("wall", out=out.append)
    entries = [
        FRAME.strip(),
        "task t { " + _y("10 mm/s", 'y position > 3 mm => done  time > 0.2 s => fail "short"') + "}",
        "retry 3 times { run t } on fail { move to tool (0 mm, 0 mm) at 10 mm/s }",
        "let p = y position",
        "if p > 1 mm { move to tool (0 mm, -1 mm) at 10 mm/s } else { move to tool (0 mm, 1 mm) at 10 mm/s }",
        "move to world (0 mm, p, 0 deg) at 20 mm/s",
    ]
    for text in entries:
        assert s.submit(text), "\n".join(out)
    assert any(line.startswith("[4] let p = 3.") for line in out)
    moves = [m for rec in s.episode() for m in rec.moves]
    assert moves[-1].final["y"] == pytest.approx(s.lets["p"][0], abs=0.05)  # a later entry read the let
    saved = tmp_path / "session.ctl"
    assert s.command(f"save {saved}")
    plan = compile_program(saved.read_text(), str(saved))
    replay = execute(plan, PymunkBackend())
    assert replay.outcome == "done"
    assert [round(m.final["y"], 2) for m in replay.moves] == [round(m.final["y"], 2) for m in moves]


# ---- the README's reference -----------------------------------------------------------------------

def _reference_rows() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("### Language reference", 1)[1].split("\n### ", 1)[0]
    return [line for line in section.splitlines() if line.startswith("| ") and not line.startswith("| construct")]


def test_the_readme_reference_has_an_example_of_every_keyword_of_the_grammar():
    import re
    from ctl_lang.syntax.parser import grammar_text
    rows = "\n".join(_reference_rows())
    examples = " ".join(re.findall(r"`([^`]+)`", rows))
    words = set(re.findall(r'"([a-z_]+)"', grammar_text()))
    missing = sorted(w for w in words if not re.search(rf"\b{w}\b", examples))
    assert missing == []
    for op in ("<=", ">=", "=>", "*", "/", "+", "%"):
        assert op in examples


def test_the_readme_control_flow_example_parses():
    import re
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("### Control flow: `retry`, `if`, `let`", 1)[1].split("\n### ", 1)[0]
    block = re.search(r"```ctl\n(.*?)```", section, re.S).group(1)
    assert [type(s).__name__ for s in parse(block).statements] == ["RetryStmt", "LetStmt", "IfStmt"]


def test_control_flow_in_the_spatial_loop():
    """retry, let and if over the 6-D tick loop (null backend: the tool follows the twist)."""
    from ctl_lang.backends.base import BackendOptions
    from ctl_lang.backends.null import NullBackend
    still = "x: velocity 0 mm/s  y: velocity 0 mm/s  ax: velocity 0 rad/s  ay: velocity 0 rad/s  az: velocity 0 rad/s"
    text = (f"world wall3d\n{FRAME}"
            f"task down {{ move compliantly in f {{ {still}  z: velocity -10 mm/s }} until {{ "
            f"z position < -3 mm => done  time > 0.2 s => fail \"short\" }} }}\n"
            "retry 3 times { run down } on fail { move to tool (0 mm, 0 mm, 0 mm) at 10 mm/s }\n"
            "let depth = z position\n"
            "if depth < -2 mm { move to world (5 mm, 0 mm, depth + 1 mm) at 10 mm/s }\n")
    plan = compile_program(text, "t.ctl")
    r = execute(plan, NullBackend(), options=BackendOptions(robot=plan.robot, world=plan.world,
                                                             extra={"wrench": (0.0,) * 6}), watchdog=0)
    assert r.outcome == "done", r.message
    outcomes = [m.outcome for m in r.moves]
    assert outcomes[0] == "fail" and outcomes[-2] == "done" and r.moves[-1].fired_text == "on the pose"
    depth = r.lets["depth"][0]
    assert depth < -3.0 and r.moves[-1].final["z"] == pytest.approx(depth + 1.0, abs=0.05)
    assert r.moves[-1].final["x"] == pytest.approx(5.0, abs=0.05)


def test_ctl_compile_text_shows_the_flow_and_the_move_to():
    from ctl_lang.commands.compile import format_plan
    text = (ROOT / "programs" / "insert_retry.ctl").read_text(encoding="utf-8")
    shown = format_plan(compile_program(text, "insert_retry.ctl"))
    assert ("flow: retry 3 times [run push [move 1]] on fail [move 2]; let seated = y position; "
            "if seated < 40 mm [move 3]") in shown
    assert "move to tool (0 mm, -2 mm, 0 deg) at 20 mm/s: every direction in velocity mode" in shown


@pytest.mark.parametrize("name", ["contour.ctl", "insertion.ctl", "wall_approach.ctl", "press_ramp.ctl",
                                  "moving_wall_ff.ctl", "identify_step.ctl"])
def test_programs_without_the_new_statements_run_the_sequence_as_before(name):
    """No flow: the executor's sequence loop, untouched by issue 13, runs them (their syntax
    trees and plans are the golden files of tests/test_golden.py and test_golden_plan.py)."""
    text = (ROOT / "programs" / name).read_text(encoding="utf-8")
    plan = compile_program(text, str(ROOT / "programs" / name))
    assert plan.flow is None and "flow" not in plan.to_json()
    assert all(m.target is None and all(u.builtin is None for u in m.until) for m in plan.sequence)
