# null.py - a backend that does (almost) nothing: for measuring the executor's own cost
"""``--backend null``: no physics at all.

The pose integrates the commanded twist (so ``distance`` and ``displacement`` conditions can end
a move), the twist reads back as commanded, and the wrench is constant: zero, or
``BackendOptions.extra["wrench"]`` (fx, fy, mz; six values in a spatial world). Every call
costs a few hundred nanoseconds, so a benchmark of the executor on this backend measures the
executor alone. Its space is the program's (``WorldPlan.space``): a spatial program gets
:class:`~ctl_lang.backends.base.State6` readings, the tool's rotation integrated exactly.
"""

from __future__ import annotations

import math

from .base import (IDENTITY, BackendError, BackendOptions, Pose, Pose6, State, State6, Twist, Twist6, Wrench,
                   Wrench6)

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
        self.space = getattr(options.world, "space", "planar") or "planar"
        if self.space == "spatial":
            self._reset6(extra)
            return
        self._wrench = Wrench(*extra.get("wrench", (0.0, 0.0, 0.0)))
        self._tick = 0
        self._twist = Twist()
        self._pose = Pose()
        self._state = State(0.0, self._pose, self._twist, self._wrench, self._pose, self._pose)
        self._running = True

    def _reset6(self, extra: dict) -> None:
        self._wrench = Wrench6(*extra.get("wrench", (0.0,) * 6))
        self._tick = 0
        self._twist = Twist6()
        self._p = (0.0, 0.0, 0.0)
        self._R = IDENTITY
        self._state = State6(0.0, Pose6(), Twist6(), self._wrench, Pose6(), Pose6(), IDENTITY)
        self._running = True

    def read(self):
        return self._state

    def command(self, twist) -> None:
        if self.space == "spatial":
            if not all(math.isfinite(v) for v in twist) or len(twist) != 6:
                raise BackendError(f"not a finite spatial twist: {tuple(twist)}")
            self._twist = Twist6(*twist)
            return
        vx, vy, wz = twist
        if not (math.isfinite(vx) and math.isfinite(vy) and math.isfinite(wz)):
            raise BackendError(f"non-finite commanded twist ({vx}, {vy}, {wz})")
        self._twist = Twist(vx, vy, wz)

    def step(self) -> None:
        if not self._running:
            raise BackendError("the null backend is not running: call reset() first")
        if self.space == "spatial":
            self._step6()
            return
        T, p, v = self.period, self._pose, self._twist
        self._pose = p = Pose(p.x + v.vx * T, p.y + v.vy * T, p.az + v.wz * T)
        self._tick += 1
        self._state = State(self._tick * T, p, v, self._wrench, p, p)

    def close(self) -> None:
        self._running = False

    def _step6(self) -> None:
        from ..rotations import exp, mul, to_xyz
        T, (x, y, z), v = self.period, self._p, self._twist
        self._p = p = (x + v.vx * T, y + v.vy * T, z + v.vz * T)
        self._R = R = mul(exp(v.wx * T, v.wy * T, v.wz * T), self._R)  # ω in world axes
        self._tick += 1
        prev = self._state.pose
        # unwrapped next to the last tick's, as the MuJoCo world's: a turn past 180° reads 181°
        angles = tuple(a + 2.0 * math.pi * round((b - a) / (2.0 * math.pi))
                       for a, b in zip(to_xyz(R), (prev.ax, prev.ay, prev.az)))
        pose = Pose6(*p, *angles)
        self._state = State6(self._tick * T, pose, v, self._wrench, pose, pose, R)
