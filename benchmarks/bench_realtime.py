# bench_realtime.py - does the executor keep up with a real robot's period? (overruns)
"""A real robot's ``step()`` returns when the robot's next period begins; the executor must
compute the next command before that deadline (docs/backends.md, "Timing"). This benchmark wraps
a simulated backend in a real-time pacer that behaves so (it sleeps until the next period
boundary, as a robot driver blocks on the controller's clock), runs ``programs/contour.ctl`` for
a few seconds of robot time at several rates, and reports per tick:

- ``compute``: wall time from the return of ``step()`` to the next call of ``step()`` — the
  executor's read, laws, conditions and trace, plus the backend's own work in read/command;
- ``overruns``: ticks whose compute plus the simulated world's step took longer than the period,
  so the next command would have been late on a robot.

    .venv/bin/python benchmarks/bench_realtime.py [--seconds 4] [--rates 50,250,1000]

With ``--world null`` the pacer wraps the null backend (the executor's cost alone); the default
pymunk world adds its physics (most of the work at 2 kHz substeps) to each tick.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

from ctl_lang import compile_program  # noqa: E402
from ctl_lang.runtime import execute  # noqa: E402

CONTOUR = ROOT / "programs" / "contour.ctl"


class RealTimePacer:
    """Wraps a backend: ``step()`` advances it, then sleeps until the next period boundary."""

    def __init__(self, inner):
        self.inner = inner
        self.space = inner.space
        self.compute: list[float] = []  # s, per tick
        self.busy: list[float] = []  # s, compute + the world's step, per tick
        self._deadline = None
        self._returned = None

    @property
    def period(self):
        return self.inner.period

    def reset(self, options):
        self.inner.reset(options)
        self._deadline = None

    def read(self):
        return self.inner.read()

    def command(self, twist):
        self.inner.command(twist)

    def step(self):
        start = time.perf_counter()
        if self._returned is not None:
            self.compute.append(start - self._returned)
        self.inner.step()
        done = time.perf_counter()
        if self._returned is not None:
            self.busy.append(done - self._returned)
        if self._deadline is None:
            self._deadline = done
        self._deadline += self.inner.period
        pause = self._deadline - time.perf_counter()
        if pause > 0:
            time.sleep(pause)
        else:  # late: a robot would have held the last setpoint; start the next period now
            self._deadline = time.perf_counter()
        self._returned = time.perf_counter()

    def close(self):
        self.inner.close()


def run(rate: float, seconds: float, world: str) -> dict:
    text = CONTOUR.read_text(encoding="utf-8").replace("rate 50 Hz", f"rate {rate:g} Hz")
    plan = compile_program(text, str(CONTOUR))
    if world == "null":
        from ctl_lang.backends.null import NullBackend
        inner = NullBackend()
    else:
        from ctl_lang.backends.pymunk_world import PymunkBackend
        inner = PymunkBackend()
    pacer = RealTimePacer(inner)
    wall = time.perf_counter()
    execute(plan, pacer, max_time=seconds, watchdog=0)
    wall = time.perf_counter() - wall
    period = 1.0 / rate
    compute = sorted(pacer.compute)
    busy = pacer.busy
    over = sum(1 for b in busy if b > period)
    return {"rate": rate, "ticks": len(busy), "wall": wall,
            "mean_us": statistics.fmean(compute) * 1e6, "p99_us": compute[int(0.99 * (len(compute) - 1))] * 1e6,
            "max_us": compute[-1] * 1e6, "busy_p99_us": sorted(busy)[int(0.99 * (len(busy) - 1))] * 1e6,
            "overruns": over, "period_us": period * 1e6}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=4.0, help="robot time per rate (s)")
    ap.add_argument("--rates", default="50,250,1000", help="control rates in Hz")
    ap.add_argument("--world", choices=("pymunk", "null"), default="pymunk")
    args = ap.parse_args(argv)
    print(f"programs/contour.ctl paced in real time on the {args.world} world, "
          f"{args.seconds:g} s of robot time per rate")
    print(f"{'rate':>7}  {'period':>8}  {'ticks':>6}  {'compute mean':>12}  {'p99':>8}  {'max':>8}  "
          f"{'+world p99':>10}  {'overruns':>8}")
    for rate in (float(r) for r in args.rates.split(",")):
        r = run(rate, args.seconds, args.world)
        print(f"{rate:>5g} Hz  {r['period_us']:>6.0f} µs  {r['ticks']:>6}  {r['mean_us']:>9.1f} µs  "
              f"{r['p99_us']:>5.1f} µs  {r['max_us']:>5.0f} µs  {r['busy_p99_us']:>7.0f} µs  "
              f"{r['overruns']:>4} ({r['overruns'] / max(r['ticks'], 1):.1%})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
