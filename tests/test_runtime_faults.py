# test_runtime_faults.py - every fault ends in a safe stop: zero velocity, trace on disk, cause named, exit 3
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ctl_lang.runtime import execute, read_csv

from runtime_fakes import SpringWall, force, move, plan, until, vel

TESTS = Path(__file__).parent
PRESS = [vel("x", 0.0), force("y", 10.0), vel("az", 0.0)]


def press_plan(**kw):
    return plan(move(PRESS, until(("time > 5 s", "done"))), **kw)


def assert_safe_stop(result, backend, cause, words, trace_path):
    assert result.outcome == "stopped" and result.exit_code == 3
    assert result.cause == cause
    for word in words:
        assert word in result.message
    assert backend.commands and tuple(backend.commands[-1]) == (0.0, 0.0, 0.0)  # zero velocity
    on_disk = read_csv(trace_path)
    assert len(on_disk) == len(result.trace) > 0
    assert on_disk.marks[len(on_disk) - 1] == "stopped"
    assert result.moves[-1].outcome == "stopped" and result.moves[-1].message == result.message


def test_force_limit(tmp_path):
    backend = SpringWall(wall=20.0)
    p = plan(move([vel("x", 0.0), force("y", 50.0), vel("az", 0.0)], until(("time > 5 s", "done"))),
             limits={"force": 30.0})
    path = str(tmp_path / "t.csv")
    r = execute(p, backend, trace_path=path)
    assert_safe_stop(r, backend, "force limit", ["force limit", "30 N"], path)
    assert r.moves[-1].final["fy"] > 30.0
    # the reading that stopped the run is the trace's last row, marked, with zero commanded
    on_disk = read_csv(path)
    assert on_disk["fy"][-1] == pytest.approx(r.moves[-1].final["fy"]) and on_disk["fy"][-2] <= 30.0
    assert (on_disk["vx"][-1], on_disk["vy"][-1], on_disk["wz"][-1]) == (0.0, 0.0, 0.0)


def test_time_limit_keeps_the_last_reading(tmp_path):
    path = str(tmp_path / "t.csv")
    r = execute(press_plan(), SpringWall(wall=20.0), trace_path=path, max_time=1.0)
    assert r.outcome == "stopped" and r.cause == "time limit"
    on_disk = read_csv(path)
    assert on_disk["t"][-1] > 1.0 >= on_disk["t"][-2] and on_disk.marks[len(on_disk) - 1] == "stopped"


def test_velocity_and_torque_limits():
    fast = execute(plan(move([vel("x", 50.0), vel("y", 0.0), vel("az", 0.0)], until(("time > 5 s", "done"))),
                        limits={"velocity": 40.0}), SpringWall(wall=1e9))
    assert fast.cause == "velocity limit" and "40 mm/s" in fast.message
    backend = SpringWall(wall=1e9)
    original = backend.read

    def twisted():
        s = original()
        return s._replace(wrench=s.wrench._replace(mz=500.0 if s.t > 0.5 else 0.0))
    backend.read = twisted
    r = execute(plan(move(PRESS, until(("time > 5 s", "done"))), limits={"torque": 100.0}), backend)
    assert r.cause == "torque limit" and "N*mm" in r.message


def test_non_finite_reading(tmp_path):
    backend = SpringWall(wall=20.0, nan_at=40)
    path = str(tmp_path / "t.csv")
    r = execute(press_plan(), backend, trace_path=path)
    assert_safe_stop(r, backend, "non-finite reading", ["non-finite", "wrench.fy"], path)
    assert len(r.trace) == 40


def test_backend_raising(tmp_path):
    backend = SpringWall(wall=20.0, raise_at=25)
    path = str(tmp_path / "t.csv")
    r = execute(press_plan(), backend, trace_path=path)
    assert_safe_stop(r, backend, "backend error", ["read()", "sensor bus error"], path)


def test_backend_hanging_is_interrupted_by_the_watchdog(tmp_path):
    backend = SpringWall(wall=20.0, hang_at=25, hang_for=60.0)
    path = str(tmp_path / "t.csv")
    start = time.monotonic()
    r = execute(press_plan(), backend, trace_path=path, watchdog=0.2)
    assert time.monotonic() - start < 10.0  # far less than the 60 s the backend would sleep
    assert_safe_stop(r, backend, "backend hang", ["did not answer", "0.2 s"], path)


def test_ctrl_c_inside_the_loop(tmp_path):
    backend = SpringWall(wall=20.0)
    original = backend.step

    def step():
        if backend.k == 30:
            raise KeyboardInterrupt
        original()
    backend.step = step
    path = str(tmp_path / "t.csv")
    r = execute(press_plan(), backend, trace_path=path)
    assert_safe_stop(r, backend, "interrupted", ["Ctrl-C"], path)


def test_safe_stop_survives_a_backend_that_cannot_even_stop():
    backend = SpringWall(wall=20.0, raise_at=10)

    def broken(twist):
        raise RuntimeError("link down")
    backend.command = broken
    r = execute(press_plan(), backend)
    assert r.outcome == "stopped" and "command()" in r.message


# ---- the real CLI in a subprocess ------------------------------------------------------------

PROGRAM = """\
# a press against the wall, long enough to be interrupted
world wall
robot { limit force 30 N }
frame f { origin at tool  orientation fixed to tool }
move compliantly in f {
    x: velocity 0 mm/s
    y: force 10 N
    az: velocity 0 rad/s
} until time > 60 s => done
"""


def ctl(args, cwd, **kw):
    env = dict(os.environ, PYTHONPATH=str(TESTS) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.Popen([sys.executable, "-m", "ctl_lang", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


@pytest.mark.parametrize("backend, words", [
    ("runtime_fakes:RaisingWall", ["backend failed in read()", "sensor bus error"]),
    ("runtime_fakes:NanWall", ["non-finite reading", "wrench.fy"]),
    ("runtime_fakes:HangingWall", ["did not answer"]),
])
def test_cli_safe_stop(tmp_path, backend, words):
    (tmp_path / "press.ctl").write_text(PROGRAM)
    proc = ctl(["run", "press.ctl", "--backend", backend], tmp_path)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 3, err
    for word in words:
        assert word in err
    assert "safe stop" in err
    trace = tmp_path / "press.trace.csv"
    assert trace.exists() and f"trace: {trace}" in out
    assert read_csv(str(trace)).marks[len(read_csv(str(trace))) - 1] == "stopped"


def test_cli_ctrl_c_is_a_safe_stop(tmp_path):
    (tmp_path / "press.ctl").write_text(PROGRAM)
    proc = ctl(["run", "press.ctl", "--backend", "runtime_fakes:SlowWall", "--json"], tmp_path)
    trace = tmp_path / "press.trace.csv"
    deadline = time.monotonic() + 30
    while not trace.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)  # well inside the 60 s move
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 3, err
    import json
    summary = json.loads(out)
    assert summary["outcome"] == "stopped" and "Ctrl-C" in summary["message"]
    assert summary["trace"] == str(trace)
    rows = read_csv(str(trace))
    assert 0 < len(rows) < 3000 and rows.marks[len(rows) - 1] == "stopped"
