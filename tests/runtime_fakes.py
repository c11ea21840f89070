# runtime_fakes.py - a small planar fake backend (spring contact, position loop) and plan builders
"""Test helpers for the runtime, independent of pymunk and of the compiler.

:class:`SpringWall` is the paper's Fig. 3 model in a planar frame: every axis of the flange
follows its commanded position through ``h(s) = w²/(s² + 2 z w s + w²)`` (integrated at 2 kHz),
and a wall at ``y = wall`` (moving at ``wall_velocity`` along +y) pushes back with stiffness
``k0`` when the tool is beyond it. The wrench reported is the force the tool exerts on the wall.
Faults can be injected at a given tick: ``raise_at``, ``nan_at``, ``hang_at`` (seconds of sleep).
"""

from __future__ import annotations

import math
import time

from ctl_lang.backends.base import Pose, State, Twist, Wrench
from ctl_lang.compiler.plan import (DirectionPlan, FeedforwardPlan, FramePlan, LawPlan, MovePlan,
                                    RobotPlan, TaskPlan, UntilPlan, WorldPlan)
from ctl_lang.expr import compile_expr, resolve
from ctl_lang.syntax import parse


class SpringWall:
    """Planar fake: second-order position loop per axis, a spring wall along y."""

    space = "planar"

    def __init__(self, wall: float = 5.0, k0: float = 1 / 0.32, omega: float = 11.0,
                 zeta: float = 0.75, wall_velocity: float = 0.0, substeps: int = 40,
                 raise_at: int | None = None, nan_at: int | None = None,
                 hang_at: int | None = None, hang_for: float = 30.0, start_az: float = 0.0):
        self.wall0, self.k0, self.omega, self.zeta = wall, k0, omega, zeta
        self.wall_velocity, self.substeps = wall_velocity, substeps
        self.raise_at, self.nan_at, self.hang_at, self.hang_for = raise_at, nan_at, hang_at, hang_for
        self.start_az = start_az
        self.period = 0.02
        self.commands: list[Twist] = []
        self.closed = False
        self.resets = 0

    def reset(self, options) -> None:
        self.resets += 1
        self.period = 1.0 / options.robot.rate
        self.omega, self.zeta = options.robot.omega, options.robot.zeta
        self.t, self.k = 0.0, 0
        self.q = [0.0, 0.0, self.start_az]  # flange pose = tool pose (rigid tool, spring wall)
        self.qd = [0.0, 0.0, 0.0]
        self.setpoint = list(self.q)
        self.twist = Twist()
        self.wall = self.wall0

    def _force(self) -> float:
        return max(0.0, self.k0 * (self.q[1] - self.wall))

    def read(self) -> State:
        if self.raise_at is not None and self.k >= self.raise_at:
            raise RuntimeError("sensor bus error")
        if self.hang_at is not None and self.k >= self.hang_at:
            time.sleep(self.hang_for)
        fy = self._force()
        if self.nan_at is not None and self.k >= self.nan_at:
            fy = math.nan
        return State(self.t, Pose(*self.q), Twist(*self.qd), Wrench(0.0, fy, 0.0),
                     Pose(*self.setpoint))

    def command(self, twist: Twist) -> None:
        self.commands.append(twist)
        self.twist = twist

    def step(self) -> None:
        h = self.period / self.substeps
        w2, zw2 = self.omega ** 2, 2 * self.zeta * self.omega
        for _ in range(self.substeps):
            for i, v in enumerate(self.twist):
                self.setpoint[i] += v * h
                a = w2 * (self.setpoint[i] - self.q[i]) - zw2 * self.qd[i]
                self.qd[i] += a * h
                self.q[i] += self.qd[i] * h
            self.wall += self.wall_velocity * h
        self.t = (self.k + 1) * self.period
        self.k += 1

    def close(self) -> None:
        self.closed = True


def cond(text: str):
    """The condition node of ``until TEXT`` (names must not appear: units only)."""
    move = parse(f"move compliantly in f {{ x: velocity 0 mm/s }} until {text}").statements[0]
    line = move.until.lines[0]
    return line.cond, (float(compile_expr(resolve(line.duration, {}))(0, None)) if line.duration else None)


def expr(text: str):
    """A resolved expression node from source text (constants and ramp only)."""
    move = parse(f"move compliantly in f {{ x: velocity {text} }}").statements[0]
    return resolve(move.items[0].value, {})


def until(*lines, line0: int = 100):
    """UntilPlans from ``(condition text, outcome[, message])`` tuples."""
    out = []
    for k, item in enumerate(lines):
        text, outcome = item[0], item[1]
        message = item[2] if len(item) > 2 else None
        node, duration = cond(text)
        out.append(UntilPlan(line0 + k, 5, node, duration, outcome, message))
    return out


def vel(name, value, setpoint_expr=None):
    return DirectionPlan(name, "velocity", value, setpoint_expr=setpoint_expr)


def force(name, value, law="PI", kp=1.0, ki=11.0, c=0.32, setpoint_expr=None, gains=()):
    return DirectionPlan(name, "force", value, setpoint_expr=setpoint_expr,
                         law=LawPlan(law, kp=kp if law != "I" else 0.0, ki=ki, gains=gains),
                         compliance=c, K_vx=c * ki)


def track(name="az", source="velocity", ki=1.0, kp=0.0, law="I"):
    return DirectionPlan(name, "track", None, source=source, law=LawPlan(law, kp=kp, ki=ki))


def move(directions, lines, task="t", line=10, frame=None, constraints=(), feedforward=()):
    frame = frame or FramePlan("f", "tool", None, "tool")
    return MovePlan(task, line, 1, frame, {d.name: d for d in directions}, until=lines,
                    constraints=tuple(constraints), feedforward=list(feedforward))


def plan(*moves, limits=None, rate=50.0, delay=None):
    robot = RobotPlan(rate=rate)
    if limits:
        robot.limits.update(limits)
    if delay is not None:
        robot.delay = delay
    return TaskPlan(robot, WorldPlan("fake"), {"t": list(moves)}, list(moves), source="<test>")


def feedforward(direction, text, in_world=False):
    return FeedforwardPlan(direction, expr(text), in_world)


# ---- factories for `ctl run --backend runtime_fakes:NAME` (subprocess tests) -------------------

def RaisingWall():
    return SpringWall(wall=20.0, raise_at=30)


def NanWall():
    return SpringWall(wall=20.0, nan_at=30)


def HangingWall():
    return SpringWall(wall=20.0, hang_at=30, hang_for=60.0)


class SlowWall(SpringWall):
    """A wall that takes real time per step (for Ctrl-C tests): 5 ms per control period."""

    def step(self) -> None:
        time.sleep(0.005)
        super().step()


def QuietWall():
    return SpringWall(wall=20.0)
