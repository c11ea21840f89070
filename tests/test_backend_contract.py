# test_backend_contract.py - a user's backend (docs/backends.md): loading, robot model, faults
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

PROGRAM = """\
world wall
frame f { origin at tool  orientation fixed to tool }
move compliantly in f {
    x:  velocity 0 mm/s
    y:  force 10 N using PI
    az: velocity 0 rad/s
} until time >= 0.2 s => done
"""

# A backend as a lab would write one around its robot driver: here the null backend (no
# physics) standing in for the robot, with the robot's own model and a name for its world.
BACKEND = '''\
from ctl_lang.backends.base import BackendFault
from ctl_lang.backends.null import NullBackend


class LabRobot(NullBackend):
    world_name = "lab bench 2"

    def robot_model(self):
        return {"omega": 20.0, "zeta": 0.7, "rate": 100.0,
                "compliance": {"x": 0.5, "y": 0.5}, "limits": {"force": 50.0}}


class Heartbeat(NullBackend):
    """Misses the robot's heartbeat after 5 ticks."""

    def step(self):
        super().step()
        if self._tick >= 5:
            raise BackendFault("heartbeat", "the robot missed 3 periods (no reply since 30 ms)")
'''


def ctl(args, cwd, **env):
    environ = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    environ.update(CTL_DEBUG="", **env)
    return subprocess.run([sys.executable, "-m", "ctl_lang", *args], cwd=cwd, env=environ,
                          capture_output=True, text=True, timeout=120)


@pytest.fixture
def lab(tmp_path):
    folder = tmp_path / "lab"
    folder.mkdir()
    (folder / "prog.ctl").write_text(PROGRAM, encoding="utf-8")
    (folder / "lab_robot.py").write_text(BACKEND, encoding="utf-8")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    return folder, elsewhere


def test_a_backend_module_is_found_in_the_programs_folder(lab):
    folder, elsewhere = lab  # run from another folder, no PYTHONPATH
    proc = ctl(["run", str(folder / "prog.ctl"), "--backend", "lab_robot:LabRobot",
                "--trace", "t.csv"], cwd=elsewhere)
    assert proc.returncode == 0, proc.stderr
    header = proc.stdout.splitlines()[0]
    assert header == (f"{folder / 'prog.ctl'}: world wall, backend lab_robot:LabRobot "
                      f"(lab bench 2), robot model from the backend, 1 move in the sequence")


def test_the_design_uses_the_backends_robot_model(lab):
    """PI designed for the backend's robot: ki = wp = 20 /s, c = 0.5 mm/N, so the approach in
    free space is K_vx·F_d = 0.5 · 20 · 10 = 100 mm/s (eq. 15), at the backend's 100 Hz."""
    from ctl_lang.runtime import read_csv
    folder, elsewhere = lab
    proc = ctl(["run", str(folder / "prog.ctl"), "--backend", "lab_robot:LabRobot",
                "--trace", "t.csv"], cwd=elsewhere)
    assert proc.returncode == 0, proc.stderr
    trace = read_csv(str(elsewhere / "t.csv"))
    assert trace["vy"][3] == pytest.approx(100.0, rel=1e-6)
    assert trace["t"][1] - trace["t"][0] == pytest.approx(0.01)


def test_the_programs_robot_block_wins_over_the_model(lab):
    folder, elsewhere = lab
    prog = folder / "own.ctl"
    prog.write_text(PROGRAM.replace("world wall\n", "world wall\nrobot { compliance 0.2 mm/N }\n"),
                    encoding="utf-8")
    from ctl_lang.runtime import read_csv
    proc = ctl(["run", str(prog), "--backend", "lab_robot:LabRobot", "--trace", "t.csv"],
               cwd=elsewhere)
    assert proc.returncode == 0, proc.stderr
    assert read_csv(str(elsewhere / "t.csv"))["vy"][3] == pytest.approx(0.2 * 20 * 10, rel=1e-6)


def test_a_backend_that_cannot_be_loaded_is_a_clear_error(lab):
    folder, elsewhere = lab
    proc = ctl(["run", str(folder / "prog.ctl"), "--backend", "no_such_driver:Robot"], cwd=elsewhere)
    assert proc.returncode == 2
    assert "cannot load backend `no_such_driver:Robot`: no module `no_such_driver`" in proc.stderr
    assert f"looked in {folder}" in proc.stderr and "Traceback" not in proc.stderr
    proc = ctl(["run", str(folder / "prog.ctl"), "--backend", "lab_robot:Nope"], cwd=elsewhere)
    assert proc.returncode == 2
    assert "module `lab_robot`" in proc.stderr and "has no factory `Nope`" in proc.stderr


def test_a_missed_heartbeat_is_a_safe_stop_that_says_so(lab):
    folder, elsewhere = lab
    proc = ctl(["run", str(folder / "prog.ctl"), "--backend", "lab_robot:Heartbeat", "--json",
                "--trace", "t.csv"], cwd=elsewhere)
    assert proc.returncode == 3, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["outcome"] == "stopped"
    assert "missed 3 periods" in summary["message"]
    assert (elsewhere / "t.csv").read_text().count("\n") >= 5  # the trace is kept


REALTIME = '''\
import time

from ctl_lang.backends.null import NullBackend


class PacedRobot(NullBackend):
    """Keeps real time as a robot driver does; its command() stalls once, on the 10th tick."""

    realtime = True

    def reset(self, options):
        super().reset(options)
        self._deadline = None
        self._commands = 0

    def command(self, twist):
        self._commands += 1
        if self._commands == 10:
            time.sleep(2.5 * self.period)  # a hiccup: this tick's work overruns the period
        super().command(twist)

    def step(self):
        super().step()
        now = time.perf_counter()
        self._deadline = (self._deadline or now) + self.period
        if self._deadline > now:
            time.sleep(self._deadline - now)
        else:
            self._deadline = now
'''


def test_a_real_time_backends_late_ticks_are_counted_and_reported(lab):
    folder, elsewhere = lab
    (folder / "paced.py").write_text(REALTIME, encoding="utf-8")
    proc = ctl(["run", str(folder / "prog.ctl"), "--backend", "paced:PacedRobot", "--json",
                "--trace", "t.csv"], cwd=elsewhere)
    assert proc.returncode == 0, proc.stderr
    timing = json.loads(proc.stdout)["timing"]
    assert timing["period"] == pytest.approx(0.02) and timing["ticks"] >= 9
    assert timing["late"] >= 1 and timing["max"] >= 0.05  # the stalled tick
    assert "ticks took longer than the robot's period" in proc.stderr
    text = ctl(["run", str(folder / "prog.ctl"), "--backend", "paced:PacedRobot", "--trace", "t.csv"],
               cwd=elsewhere)
    assert any(line.startswith("timing: ") and "ticks late" in line for line in text.stdout.splitlines())
    plain = ctl(["run", str(folder / "prog.ctl"), "--backend", "lab_robot:LabRobot", "--json",
                 "--trace", "t.csv"], cwd=elsewhere)
    assert "timing" not in json.loads(plain.stdout)  # a simulator is not timed


def test_a_robot_models_delay_is_its_dead_time_modelled_not_added():
    """A backend's `delay` (its robot's own latency) goes into the compiler's loop model as
    `dead_time`; `ctl run` adds only the program's `delay` (the robot already has its own)."""
    from ctl_lang.backends.null import NullBackend
    from ctl_lang.check import check
    from ctl_lang.compiler import lower
    from ctl_lang.runtime import execute
    from ctl_lang.syntax import parse

    def plan_of(text, model=None):
        return lower(check(parse(text), text), {}, None, model)

    text = "world wall\n" + PROGRAM.split("\n", 1)[1]
    model = {"rate": 100.0, "delay": 2}
    modelled = plan_of(text, model)
    assert (modelled.robot.delay, modelled.robot.dead_time) == (0, 2)
    declared = plan_of(text.replace("world wall\n", "world wall\nrobot { rate 100 Hz  delay 20 ms }\n"))
    assert declared.robot.loop_delay == modelled.robot.loop_delay == 2
    y = lambda p: p.sequence[0].directions["y"].predictions["stability"]["gain_margin"]  # noqa: E731
    assert y(modelled) == y(declared) < y(plan_of(text, {"rate": 100.0}))  # the same loop, less margin
    sent = []

    class Recording(NullBackend):
        def command(self, twist):
            sent.append(twist)
            super().command(twist)
    execute(modelled, Recording(), watchdog=0)
    assert sent[0][1] != 0.0  # the first command goes out at once, not 2 ticks late
    sent.clear()
    execute(declared, Recording(), watchdog=0)
    assert sent[0][1] == sent[1][1] == 0.0 != sent[2][1]  # the program's own delay: added by ctl


def test_a_robot_models_dead_time_beyond_twenty_periods_is_capped_and_said():
    from ctl_lang.check import check
    from ctl_lang.compiler import lower
    from ctl_lang.syntax import parse
    text = PROGRAM.replace("using PI", "using PI(speed = 5 %)")  # slow enough to stay stable
    plan = lower(check(parse(text), text), {}, None, {"dead_time": 100})
    assert plan.robot.dead_time == 20 and plan.robot.delay == 0
    assert [w.message for w in plan.warnings] == ["the backend's robot model gives a dead time of 100 ticks; "
                                                  "modelled as 20"]
