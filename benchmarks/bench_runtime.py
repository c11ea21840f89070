# bench_runtime.py - how fast the executor runs: contour real-time factor, per-tick cost on `null`
"""Speed of the ctl_lang runtime (figures for the README; not a test).

1. ``programs/contour.ctl`` on the pymunk world: robot time / wall time of ``execute`` (the
   program compiled once; best of ``--repeat``), beside the same world stepped by a hand-written
   controller with no interpreter (``benchmarks/bench_world.py``'s loop). Targets: >= 100x, and
   at least half the bare world's factor.
2. The executor's own cost per control tick on the ``null`` backend (the contour program, the
   sensor reading a constant 10 N so the approach ends and the follow move runs 5500 ticks),
   beside a hand-written float loop doing the same work on the same backend: frame rotation,
   PI force law, velocity tracking, the three `until` checks with a `for` timer, a 26-column
   trace row. Targets: ratio <= 2, p99 tick <= 100 µs.

    .venv/bin/python benchmarks/bench_runtime.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import gc
import math
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from ctl_lang import compile_program  # noqa: E402
from ctl_lang.backends.base import BackendOptions, Twist  # noqa: E402
from ctl_lang.backends.null import NullBackend  # noqa: E402
from ctl_lang.runtime import execute  # noqa: E402

CONTOUR = ROOT / "programs" / "contour.ctl"


def contour_plan():
    return compile_program(CONTOUR.read_text(encoding="utf-8"), str(CONTOUR))


# ---- 1. real-time factor on the pymunk world ------------------------------------------------

def rtf_ctl(repeat: int) -> tuple[float, float, float]:
    from ctl_lang.backends.pymunk_world import PymunkBackend
    plan = contour_plan()
    best = None
    for _ in range(repeat):
        backend = PymunkBackend()
        t0 = time.perf_counter()
        result = execute(plan, backend)
        wall = time.perf_counter() - t0
        assert result.outcome == "done", result.message
        if best is None or wall < best[1]:
            best = (result.sim_time, wall)
    return best[0], best[1], best[0] / best[1]


def rtf_bare(repeat: int) -> tuple[float, float, float]:
    try:
        from bench_world import run as world_run
    except ImportError:  # pragma: no cover - the world's benchmark is not there
        return math.nan, math.nan, math.nan
    best = min((world_run(2000.0, 10.0) for _ in range(repeat)), key=lambda r: r["wall"])
    return best["robot_time"], best["wall"], best["rtf"]


# ---- 2. per-tick cost on the null backend ---------------------------------------------------

class Stamped(NullBackend):
    """The null backend, stamping the wall clock at every read (one tick = read to read)."""

    def reset(self, options) -> None:
        super().reset(options)
        self.stamps = []
        self._stamp = self.stamps.append

    def read(self):
        self._stamp(time.perf_counter())
        return self._state


def null_options(plan):
    return BackendOptions(robot=plan.robot, world=plan.world, extra={"wrench": (0.0, 10.0, 0.0)})


def ticks_executor(plan) -> list[float]:
    backend = Stamped()
    result = execute(plan, backend, options=null_options(plan))
    assert result.outcome == "done", result.message
    return _durations(backend.stamps)


def hand_loop(backend, T: float, log: bool = True) -> None:
    """The contour follow move written out by hand: the same arithmetic the executor does."""
    read, command, step = backend.read, backend.command, backend.step
    cos, sin, atan2, hypot = math.cos, math.sin, math.atan2, math.hypot
    c_f, kp, ki, k_tr, v, fd = 0.32, 0.75, 8.3, 1.0, 10.0, 10.0
    a, b = c_f * kp / T, c_f * ki
    phi, e_prev, dist = 0.0, 0.0, 0.0
    first = read()
    t0, lx, ly = first.t, first.pose.x, first.pose.y
    low_since = None
    rows = []
    append = rows.append
    nan = math.nan
    while True:
        st = read()
        t = st.t
        px, py, paz = st.pose
        wvx, wvy, wwz = st.twist
        wfx, wfy, wmz = st.wrench
        c, s = cos(phi), sin(phi)
        fx, fy = c * wfx + s * wfy, c * wfy - s * wfx
        mvx, mvy = c * wvx + s * wvy, c * wvy - s * wvx
        dist += hypot(px - lx, py - ly)
        lx, ly = px, py
        tm = t - t0
        e = fd - fy
        un = a * (e - e_prev) + b * e
        e_prev = e
        theta = atan2(mvy, mvx) if mvx > 2.0 else 0.0
        w = k_tr * theta
        command(Twist(c * v - s * un, s * v + c * un, w))
        phi += w * T
        done = dist > 1100.0
        if fy < 0.5:
            low_since = tm if low_since is None else low_since
            lost = tm - low_since >= 0.1
        else:
            low_since, lost = None, False
        timeout = tm > 200.0
        if log:
            append((t, 1, 26, px, py, paz, px, py, phi, fx, fy, wmz, v, un, w, mvx, mvy, wwz,
                    v, fd, nan, theta, dist, px, py, paz))
        if done or lost or timeout:
            break
        step()


def ticks_hand(plan, log: bool = True) -> list[float]:
    backend = Stamped()
    backend.reset(null_options(plan))
    hand_loop(backend, backend.period, log)
    return _durations(backend.stamps)


def _durations(stamps: list[float]) -> list[float]:
    return [b - a for a, b in zip(stamps, stamps[1:])]


def summary(durations: list[float]) -> tuple[float, float, float]:
    d = sorted(durations)
    return statistics.fmean(d) * 1e6, d[len(d) // 2] * 1e6, d[int(0.99 * (len(d) - 1))] * 1e6


def best_of(fn, repeat: int):
    runs = []
    for _ in range(repeat):
        gc.collect()
        runs.append(fn())
    return min(runs, key=lambda ds: statistics.fmean(ds))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()

    print("1. programs/contour.ctl on the pymunk world (2 kHz physics, 50 Hz control)")
    sim, wall, rtf = rtf_ctl(args.repeat)
    bsim, bwall, brtf = rtf_bare(args.repeat)
    print(f"   ctl run (executor)       {sim:7.1f} s robot time in {wall:6.3f} s wall: {rtf:6.0f}x real time")
    print(f"   bare world, hand loop    {bsim:7.1f} s robot time in {bwall:6.3f} s wall: {brtf:6.0f}x real time")
    print(f"   ratio ctl / bare: {rtf / brtf:.2f}   (targets: ctl >= 100x, ratio >= 0.5)")

    plan = contour_plan()
    ex = best_of(lambda: ticks_executor(plan), args.repeat)
    hand = best_of(lambda: ticks_hand(plan), args.repeat)
    bare = best_of(lambda: ticks_hand(plan, log=False), args.repeat)
    (em, e50, e99), (hm, h50, h99), (bm, b50, b99) = summary(ex), summary(hand), summary(bare)
    print(f"2. per-tick cost on the null backend, contour program ({len(ex)} ticks)")
    print(f"   {'':28s} {'mean µs':>8} {'median':>8} {'p99':>8}")
    print(f"   {'executor':28s} {em:8.2f} {e50:8.2f} {e99:8.2f}")
    print(f"   {'hand loop, same trace row':28s} {hm:8.2f} {h50:8.2f} {h99:8.2f}")
    print(f"   {'hand loop, no trace':28s} {bm:8.2f} {b50:8.2f} {b99:8.2f}")
    print(f"   ratio executor / hand loop: {em / hm:.2f} (mean), {e50 / h50:.2f} (median); "
          f"vs no trace {em / bm:.2f}   (targets: ratio <= 2, p99 <= 100 µs)")


if __name__ == "__main__":
    main()
