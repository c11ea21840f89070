# null.py - a backend that does (almost) nothing: for measuring the executor's own cost
"""``--backend null``: no physics at all.

The pose integrates the commanded twist (so ``distance`` and ``displacement`` conditions can end
a move), the twist reads back as commanded, and the wrench is constant: zero, or
``BackendOptions.extra["wrench"]`` (fx, fy, mz). Every call costs a few hundred nanoseconds,
so a benchmark of the executor on this backend measures the executor alone.
"""

from __future__ import annotations

import math

from .base import BackendError, BackendOptions, Pose, State, Twist, Wrench

__all__ = ["NullBackend"]


class NullBackend:
    """A backend with no world: pose = integrated command, constant wrench."""

    space = "planar"

    def __init__(self, **_ignored):
        self.period = 1.0 / 50.0
        self._state = State(0.0, Pose(), Twist(), Wrench())
        self._twist = Twist()
        self._tick = 0
        self._running = False

    def reset(self, options: BackendOptions) -> None:
        rate = getattr(options.robot, "rate", 50.0) if options.robot is not None else 50.0
        self.period = 1.0 / rate
        extra = options.extra or {}
        self._wrench = Wrench(*extra.get("wrench", (0.0, 0.0, 0.0)))
        self._tick = 0
        self._twist = Twist()
        self._pose = Pose()
        self._state = State(0.0, self._pose, self._twist, self._wrench, self._pose, self._pose)
        self._running = True

    def read(self) -> State:
        return self._state

    def command(self, twist: Twist) -> None:
        vx, vy, wz = twist
        if not (math.isfinite(vx) and math.isfinite(vy) and math.isfinite(wz)):
            raise BackendError(f"non-finite commanded twist ({vx}, {vy}, {wz})")
        self._twist = Twist(vx, vy, wz)

    def step(self) -> None:
        if not self._running:
            raise BackendError("the null backend is not running: call reset() first")
        T, p, v = self.period, self._pose, self._twist
        self._pose = p = Pose(p.x + v.vx * T, p.y + v.vy * T, p.az + v.wz * T)
        self._tick += 1
        self._state = State(self._tick * T, p, v, self._wrench, p, p)

    def close(self) -> None:
        self._running = False
