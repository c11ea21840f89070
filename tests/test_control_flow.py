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
