# ticktimer.py - time the executor's work per tick against a real-time backend's period
"""On a real robot ``step()`` returns when the robot's next period begins, and the executor has
until the end of that period to compute and send the next command (docs/backends.md, "Timing").
A backend that says so (``realtime = True``) is wrapped in a :class:`TickTimer` by ``ctl run``:
it measures the wall time from each return of ``step()`` to the next call — the executor's
reading, laws, conditions and trace, plus the backend's own ``read``/``command`` — and counts
the ticks that took longer than the period (late ticks: the robot held the last setpoint for a
period more than the design assumed).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

__all__ = ["TickTimer", "Timing"]


@dataclass(frozen=True)
class Timing:
    """Per-tick work of a run, in s: ``ticks`` timed, ``late`` (longer than ``period``), the
    mean, the 99th percentile and the largest."""

    ticks: int
    late: int
    period: float
    mean: float
    p99: float
    worst: float

    def text(self) -> str:
        ms = 1000.0
        return (f"timing: {self.late} of {self.ticks} ticks late (work per tick: mean "
                f"{self.mean * ms:.3g} ms, p99 {self.p99 * ms:.3g} ms, max {self.worst * ms:.3g} ms "
                f"of the {self.period * ms:.3g} ms period)")

    def to_json(self) -> dict:
        return {"ticks": self.ticks, "late": self.late, "period": self.period, "mean": self.mean,
                "p99": self.p99, "max": self.worst}


class TickTimer:
    """A backend wrapper that times the work between ``step()`` calls (everything else is the
    wrapped backend's own)."""

    def __init__(self, backend):
        self._backend = backend
        self._work: list[float] = []
        self._returned = None

    def __getattr__(self, name):  # space, period, world, robot_model, ... of the real backend
        return getattr(self._backend, name)

    def reset(self, options) -> None:
        self._returned = None
        self._backend.reset(options)

    def step(self) -> None:
        called = time.perf_counter()
        if self._returned is not None:
            self._work.append(called - self._returned)
        try:
            self._backend.step()
        finally:
            self._returned = time.perf_counter()

    def timing(self) -> Timing:
        work = sorted(self._work)
        period = float(getattr(self._backend, "period", 0.0) or 0.0)
        if not work:
            return Timing(0, 0, period, 0.0, 0.0, 0.0)
        late = sum(1 for w in work if period and w > period)
        return Timing(len(work), late, period, sum(work) / len(work),
                      work[min(len(work) - 1, int(0.99 * len(work)))], work[-1])
