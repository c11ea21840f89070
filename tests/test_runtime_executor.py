# test_runtime_executor.py - the tick loop against a fake spring wall: laws, frames, measurements, outcomes
import math

import numpy as np
import pytest

from ctl_lang.compiler.plan import FramePlan
from ctl_lang.runtime import execute

from runtime_fakes import SpringWall, feedforward, force, move, plan, track, until, vel

C0 = 0.32  # mm/N, the fake's 1/k0


def approach(fd=10.0, **kw):
    return move([vel("x", 0.0), force("y", fd, **kw), vel("az", 0.0)],
                until(("y force > 0.9 * %g N for 0.2 s" % fd, "next")), line=10)


def test_approach_speed_is_k_vx_times_the_force_setpoint():
    """Paper eq. (15): with no contact the force law drives the tool at K_vx*F_d."""
    r = execute(plan(approach()), SpringWall(wall=200.0), max_time=2.0)
    assert r.outcome == "stopped" and r.cause == "time limit"
    tr = r.trace
    late = (tr["t"] > 1.0) & (tr["t"] <= 2.0)  # the last row is the stop's reading (commanded 0)
    assert np.allclose(tr["vy"][late], C0 * 11.0 * 10.0)
    assert tr["t"][-1] > 2.0 and tr["vy"][-1] == 0.0
    assert np.mean(tr["mvy"][late]) == pytest.approx(C0 * 11.0 * 10.0, rel=0.01)


def test_force_settles_at_the_setpoint_and_the_move_ends_on_its_condition():
    p = plan(approach(), move([vel("x", 0.0), force("y", 10.0), vel("az", 0.0)],
                              until(("time > 2 s", "done")), line=20))
    r = execute(p, SpringWall(wall=20.0))
    assert r.outcome == "done" and r.exit_code == 0
    first, second = r.moves
    assert (first.outcome, first.fired_line, first.fired_text) == ("next", 100, "y force > 0.9 * 10 N for 0.2 s")
    assert second.t_start == pytest.approx(first.t_end + 0.02)
    assert second.t_end - second.t_start == pytest.approx(2.02, abs=1e-9)
    assert second.final["fy"] == pytest.approx(10.0, abs=0.05)
    assert r.trace.marks[len(r.trace) - 1] == "done@100"


def test_steady_force_error_against_a_moving_wall_and_feedforward():
    """Paper eq. (16): dF = v0/K_vx; a feedforward of the wall's speed removes it (§3.5)."""
    v0 = 10.0
    hold = [vel("x", 0.0), force("y", 10.0), vel("az", 0.0)]
    end = until(("time > 6 s", "done"))
    moving = execute(plan(move(hold, end)), SpringWall(wall=0.0, wall_velocity=v0))
    tr = moving.trace
    late = tr["t"] > 4.0
    assert np.mean(10.0 - tr["fy"][late]) == pytest.approx(v0 / (C0 * 11.0), rel=0.02)
    ff = execute(plan(move(hold, end, feedforward=[feedforward("y", "10 mm/s")])),
                 SpringWall(wall=0.0, wall_velocity=v0))
    assert abs(np.mean(10.0 - ff.trace["fy"][ff.trace["t"] > 4.0])) < 0.01
    world = execute(plan(move(hold, end, feedforward=[feedforward("y", "10 mm/s", in_world=True)])),
                    SpringWall(wall=0.0, wall_velocity=v0))
    assert np.allclose(world.trace["fy"], ff.trace["fy"])


def test_contact_is_lost_when_the_wall_is_faster_than_k_vx_times_f_d():
    """Paper eq. (17)."""
    fd, kvx = 10.0, C0 * 11.0
    # the wall recedes from t = 0 while the robot starts from rest (no proportional kick at the
    # setpoint step, docs/laws.md): at 0.8 K_vx F_d it catches up after 0.7 s, so allow 1 s
    p = plan(move([vel("x", 0.0), force("y", fd), vel("az", 0.0)],
                  until(("y force < 0.01 N for 1 s", "fail", "lost contact"), ("time > 8 s", "done"))))
    slow = execute(p, SpringWall(wall=0.0, wall_velocity=0.8 * kvx * fd))
    fast = execute(p, SpringWall(wall=0.0, wall_velocity=1.2 * kvx * fd))
    assert slow.outcome == "done"
    assert fast.outcome == "fail" and fast.message == "lost contact" and fast.exit_code == 1


def test_ramped_setpoint_is_followed():
    from runtime_fakes import expr
    ramp = force("y", 0.0, setpoint_expr=expr("ramp(2 N, 20 N, 3 s)"))
    r = execute(plan(move([vel("x", 0.0), ramp, vel("az", 0.0)], until(("time > 5 s", "done")))),
                SpringWall(wall=0.0))
    tr = r.trace
    assert tr["sp_y"][0] == pytest.approx(2.0)
    mid = np.argmin(abs(tr["t"] - 1.5))
    assert tr["sp_y"][mid] == pytest.approx(11.0, abs=0.1)
    # the wall does not move; the PI (kp 1, ki 11 /s) has its P term on the measured force, so
    # a setpoint ramp of 6 N/s lags by 6 N/s * (1 + kp) / ki (docs/laws.md; the error form: 6/ki)
    assert tr["fy"][mid] == pytest.approx(11.0 - 6.0 * (1.0 + 1.0) / 11.0, abs=0.15)
    assert tr["fy"][-1] == pytest.approx(20.0, abs=0.05)


def test_measurements_displacement_distance_position_and_time():
    p = plan(move([vel("x", 4.0), vel("y", -3.0), vel("az", 0.0)],
                  until(("x displacement > 20 mm", "next"))),
             move([vel("x", 0.0), vel("y", 5.0), vel("az", 0.0)],
                  until(("distance > 10 mm", "next")), line=20),
             move([vel("x", 0.0), vel("y", 0.0), vel("az", 0.0)],
                  until(("time >= 1 s", "done")), line=30))
    r = execute(p, SpringWall(wall=1e9))
    a, b, c = r.moves
    tr = r.trace
    # the fake's position loop lags the setpoint; the conditions watch the measured tool
    assert a.final["x"] == pytest.approx(20.0, abs=0.1)
    first = tr["move"] == 0
    assert tr["distance"][first][-1] == pytest.approx(math.hypot(a.final["x"], a.final["y"]), rel=1e-3)
    # distance is the path length, not the net displacement: the tool first overshoots along -y
    second = np.flatnonzero(tr["move"] == 1)
    x, y = tr["x"][second], tr["y"][second]  # measured from the move's first reading
    path = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    assert np.allclose(tr["distance"][second], path)
    assert tr["distance"][second][-1] > 10.0 >= tr["distance"][second][-2]
    assert b.final["y"] - a.final["y"] < 10.0
    assert c.t_end - c.t_start == pytest.approx(1.0, abs=1e-9)
    assert tr["x"][second][-1] == b.final["x"] and tr["y"][second][-1] == b.final["y"]


def test_frame_fixed_to_world_expresses_force_and_twist_in_its_axes():
    """A frame turned by 90 degrees: its +x is world +y, so pressing the wall is `x force`."""
    frame = FramePlan("w", "tool", None, "world", math.pi / 2)
    p = plan(move([force("x", 10.0), vel("y", 0.0), vel("az", 0.0)],
                  until(("time > 3 s", "done")), frame=frame))
    r = execute(p, SpringWall(wall=20.0))
    assert r.moves[0].final["fx"] == pytest.approx(10.0, abs=0.05)
    assert r.moves[0].final["fy"] == pytest.approx(0.0, abs=1e-9)
    assert np.allclose(r.trace["tf_az"], math.pi / 2)


def test_origin_at_world_point_takes_moments_about_it():
    """Wrench about the frame origin: the wall force at distance x from it gives mz = -x*fy."""
    frame = FramePlan("w", "world", (-50.0, 0.0), "world", 0.0)
    p = plan(move([vel("x", 0.0), force("y", 10.0), vel("az", 0.0)],
                  until(("time > 3 s", "done")), frame=frame))
    r = execute(p, SpringWall(wall=20.0))
    f = r.moves[0].final
    assert f["fy"] == pytest.approx(10.0, abs=0.05)
    assert f["mz"] == pytest.approx((f["x"] + 50.0) * f["fy"], rel=1e-6)
    assert np.allclose(r.trace["tf_x"], -50.0)


def test_rotation_about_a_world_origin_moves_the_tool_on_a_circle():
    frame = FramePlan("hinge", "world", (0.0, -100.0), "world", 0.0)
    w = 0.2  # rad/s
    p = plan(move([vel("x", 0.0), vel("y", 0.0), vel("az", w)], until(("time > 2 s", "done")), frame=frame))
    backend = SpringWall(wall=1e9)
    execute(p, backend)
    vx, vy, wz = backend.commands[0]
    assert (vx, vy, wz) == pytest.approx((-w * 100.0, 0.0, w))  # v = w x r, r from origin to tool


def test_tracked_frame_turns_towards_the_motion_and_carries_to_the_next_move():
    """A tool moving at 10 mm/s along a direction 5 degrees off the frame's x: the tracker turns
    the frame until its x lies along the motion, and the next move in that frame starts there."""
    frame = FramePlan("contact", "tool", None, "tracked")
    angle = math.radians(5.0)
    wind = [feedforward("x", "10 mm/s * %r" % math.cos(angle), in_world=True),
            feedforward("y", "10 mm/s * %r" % math.sin(angle), in_world=True)]
    still = [vel("x", 0.0), vel("y", 0.0)]
    p = plan(move(still + [track(ki=2.0)], until(("time > 6 s", "next")), frame=frame, feedforward=wind),
             move(still + [vel("az", 0.0)], until(("time > 0.1 s", "done")), frame=frame, line=20))
    r = execute(p, SpringWall(wall=1e9))
    tr = r.trace
    first = tr["move"] == 0
    assert tr["tf_az"][first][-1] == pytest.approx(angle, abs=1e-3)
    assert tr["tf_az"][~first][0] == pytest.approx(tr["tf_az"][first][-1], abs=1e-3)
    assert tr["theta"][first][-1] == pytest.approx(0.0, abs=1e-3)


def test_constraint_keeps_the_tool_orientation():
    frame = FramePlan("contact", "tool", None, "tracked")
    p = plan(move([vel("x", 0.0), vel("y", 0.0), vel("az", 0.3)], until(("time > 1 s", "done")),
                  frame=frame, constraints=("tool",)))
    backend = SpringWall(wall=1e9)
    r = execute(p, backend)
    assert all(c.wz == 0.0 for c in backend.commands)
    assert r.trace["tf_az"][-1] == pytest.approx(0.3 * 1.0, abs=0.01)  # the frame still turns


def test_done_ends_the_task_and_fail_ends_the_program():
    end_task = until(("time > 0.1 s", "done"))
    p = plan(move([vel("x", 1.0), vel("y", 0.0), vel("az", 0.0)], end_task, task="a", line=10),
             move([vel("x", 1.0), vel("y", 0.0), vel("az", 0.0)], end_task, task="a", line=11),
             move([vel("x", 2.0), vel("y", 0.0), vel("az", 0.0)],
                  until(("time > 0.1 s", "fail", "on purpose")), task="b", line=20),
             move([vel("x", 3.0), vel("y", 0.0), vel("az", 0.0)], end_task, task="b", line=21))
    r = execute(p, SpringWall(wall=1e9))
    assert [m.line for m in r.moves] == [10, 20]
    assert r.outcome == "fail" and r.message == "on purpose" and r.exit_code == 1
    assert r.to_json()["moves"][1]["outcome"] == "fail"


def test_same_plan_and_seed_give_an_identical_trace(tmp_path):
    p = plan(approach(), move([vel("x", 5.0), force("y", 10.0), vel("az", 0.0)],
                              until(("time > 1 s", "done")), line=20))
    a = execute(p, SpringWall(wall=20.0), trace_path=str(tmp_path / "a.csv"))
    b = execute(p, SpringWall(wall=20.0), trace_path=str(tmp_path / "b.csv"))
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    assert a.trace.path == str(tmp_path / "a.csv") and b.trace.path == str(tmp_path / "b.csv")


def test_execute_without_reset_continues_like_one_run():
    """The REPL's contract: plan A then plan B without reset = one run of A's and B's moves."""
    a = approach()
    b = move([vel("x", 5.0), force("y", 10.0), vel("az", 0.0)], until(("time > 1 s", "done")), line=20)
    whole = execute(plan(a, b), SpringWall(wall=20.0))
    backend = SpringWall(wall=20.0)
    first = execute(plan(a), backend)
    second = execute(plan(b), backend, reset=False, carry=first.carry)
    assert backend.resets == 1
    assert second.moves[0].final == whole.moves[1].final
    assert second.moves[0].t_start == whole.moves[1].t_start


def test_done_skips_the_rest_of_its_task_including_the_tasks_it_runs():
    from ctl_lang import compile_program
    still = "{ x: velocity 1 mm/s  y: velocity 0 mm/s  az: velocity 0 rad/s }"
    text = f"""world wall
frame f {{ origin at tool  orientation fixed to tool }}
task b {{
    move compliantly in f {still} until time > 0.1 s => done
    move compliantly in f {still} until time > 0.1 s
}}
task a {{
    move compliantly in f {still} until time > 0.1 s => done
    run b
    move compliantly in f {still} until time > 0.1 s
}}
run a
run b
move compliantly in f {still} until time > 0.1 s
"""
    r = execute(compile_program(text, "<test>"), SpringWall(wall=1e9))
    assert r.outcome == "done"
    # a's first move ends task a (b inside it and a's last move are skipped); then `run b`:
    # its first move ends b; then the top-level move
    assert [(m.task, m.line) for m in r.moves] == [("a", 8), ("b", 4), ("main", 14)]
