# bench_spatial.py - how fast six directions run: contour3d real-time factor, 6-D tick cost on `null`
"""Speed of the spatial runtime (figures for the README; not a test).

1. ``programs/contour3d.ctl`` on the MuJoCo world, on ``arm point`` and on ``arm ur5e``: robot
   time / wall time of ``execute`` (best of ``--repeat``), beside a bare loop that replays the
   run's own commanded twists on a fresh backend (the same physics and contacts, no
   interpreter): the ratio says what the executor adds. Targets: >= 50x (point), >= 30x (arm).
2. The executor's own cost per tick in six directions on the ``null`` backend (a 6-D move: three
   force directions decoupled by a full compliance block, a velocity direction, a tracked frame
   turning about z, two `until` lines with a `for` timer, the 53-column trace row), beside a
   hand-written float loop doing the same arithmetic on the same backend. Targets: p99 tick
   <= 100 µs, and the ratio to the hand loop.

    .venv/bin/python benchmarks/bench_spatial.py [--repeat 3]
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

from ctl_lang import compile_program  # noqa: E402
from ctl_lang.backends.base import BackendOptions, Twist6  # noqa: E402
from ctl_lang.backends.null import NullBackend  # noqa: E402
from ctl_lang.runtime import execute  # noqa: E402

CONTOUR3D = ROOT / "programs" / "contour3d.ctl"

NULL_PROGRAM = """world wall3d
robot {
    compliance { x: 0.32 mm/N  y: 0.32 mm/N  z: 0.32 mm/N
                 ax: 0.00002 rad/(N*mm)  ay: 0.00002 rad/(N*mm)  az: 0.0001 rad/(N*mm)
                 centre at (0 mm, 0 mm, -60 mm) }
    rate 100 Hz
}
frame f { origin at tool  orientation tracked }
move compliantly in f {
    x:  velocity 10 mm/s
    y:  force 10 N using PI
    z:  force 5 N using PI
    ax: force 0 N*mm
    ay: velocity 0 rad/s
    az: velocity 0.01 rad/s
} until {
    distance > 1000 mm          => done
    y force < 0.5 N for 0.1 s   => fail "lost contact"
}
"""


# ---- 1. contour3d on MuJoCo -------------------------------------------------------------------

def rtf_contour3d(repeat: int, arm: str = "point"):
    """(robot time, wall time of execute, ticks, wall time of the bare replay): the replay sends
    the executor's own commanded twists, recorded during the run, to a fresh backend — the same
    physics, contacts included, with no interpreter."""
    from ctl_lang.backends.mujoco_world import MujocoBackend
    text = CONTOUR3D.read_text(encoding="utf-8")
    if arm != "point":
        text = text.replace("arm point ", f"arm {arm} ", 1)
    plan = compile_program(text, str(CONTOUR3D))
    best = None
    for _ in range(repeat):
        backend = MujocoBackend()
        sent = []
        command = backend.command

        def record(twist, command=command, sent=sent):
            sent.append(twist)
            command(twist)
        backend.command = record
        t0 = time.perf_counter()
        result = execute(plan, backend, watchdog=0)
        wall = time.perf_counter() - t0
        assert result.outcome == "done", result.message
        if best is None or wall < best[1]:
            best = (result.sim_time, wall, len(result.trace), list(sent))
    sim, wall, ticks, sent = best
    bare = None
    for _ in range(repeat):
        backend = MujocoBackend()
        backend.reset(BackendOptions(robot=plan.robot, world=plan.world))
        read, command, step = backend.read, backend.command, backend.step
        t0 = time.perf_counter()
        for twist in sent:
            read()
            command(twist)
            step()
        wall_bare = time.perf_counter() - t0
        bare = wall_bare if bare is None else min(bare, wall_bare)
    return sim, wall, ticks, bare


# ---- 2. the 6-D tick on null ------------------------------------------------------------------

def per_tick_executor(repeat: int):
    plan = compile_program(NULL_PROGRAM, "bench.ctl")
    samples = []
    for _ in range(repeat):
        backend = NullBackend()
        options = BackendOptions(robot=plan.robot, world=plan.world, extra={"wrench": (0, 10, 5, 0, 0, 0)})
        stamps = []
        real_step = backend.step

        def timed_step():
            stamps.append(time.perf_counter_ns())
            real_step()
        backend.step = timed_step
        gc.disable()
        try:
            result = execute(plan, backend, options=options, watchdog=0)
        finally:
            gc.enable()
        assert result.outcome == "done", result.message
        samples.extend((b - a) / 1000.0 for a, b in zip(stamps, stamps[1:]))
    return samples


def per_tick_hand(repeat: int):
    """The same arithmetic written out: frame rotation and transforms, three PI laws, a 3x3
    decoupling block, frame integration, two until checks, a 53-value row."""
    from ctl_lang.compiler.spatial import task_compliance
    from ctl_lang.rotations import exp, mul, tmul, to_xyz
    plan = compile_program(NULL_PROGRAM, "bench.ctl")
    C = task_compliance(plan.robot.compliance, plan.robot.compliance_centre)
    F = [1, 2, 3]
    Cff = [[C[i][j] for j in F] for i in F]
    samples = []
    T = 0.01
    for _ in range(repeat):
        backend = NullBackend()
        backend.reset(BackendOptions(robot=plan.robot, world=plan.world, extra={"wrench": (0, 10, 5, 0, 0, 0)}))
        Rtf = None
        laws = [[0.0, None] for _ in F]
        rows = []
        dist, since, lo = 0.0, None, None
        kp, ki = 1.0, 11.0
        setpoints = (10.0, 5.0, 0.0)
        last = time.perf_counter_ns()
        gc.disable()
        while True:
            st = backend.read()
            t, pose, tw, wr, cmd, _, R = st[:7]
            px, py, pz = pose[:3]
            if Rtf is None:
                Rtf = R
                lo = (px, py, pz)
            r = Rtf
            f = (r[0] * wr[0] + r[3] * wr[1] + r[6] * wr[2], r[1] * wr[0] + r[4] * wr[1] + r[7] * wr[2],
                 r[2] * wr[0] + r[5] * wr[1] + r[8] * wr[2])
            m = (r[0] * wr[3] + r[3] * wr[4] + r[6] * wr[5], r[1] * wr[3] + r[4] * wr[4] + r[7] * wr[5],
                 r[2] * wr[3] + r[5] * wr[4] + r[8] * wr[5])
            v = (r[0] * tw[0] + r[3] * tw[1] + r[6] * tw[2], r[1] * tw[0] + r[4] * tw[1] + r[7] * tw[2],
                 r[2] * tw[0] + r[5] * tw[1] + r[8] * tw[2])
            measured = (f[1], f[2], m[0])
            g = []
            for k, law in enumerate(laws):
                F_now = measured[k]
                Fp = law[1]
                e = setpoints[k] - F_now
                g.append(ki * e if Fp is None else ki * e - kp * (F_now - Fp) / T)
                law[1] = F_now
            u = [10.0, 0.0, 0.0, 0.0, 0.0, 0.01]
            for k, i in enumerate(F):
                row = Cff[k]
                u[i] = row[0] * g[0] + row[1] * g[1] + row[2] * g[2]
            _ = tmul(R, Rtf)
            W = (r[0] * u[0] + r[1] * u[1] + r[2] * u[2], r[3] * u[0] + r[4] * u[1] + r[5] * u[2],
                 r[6] * u[0] + r[7] * u[1] + r[8] * u[2])
            O = (r[2] * u[5], r[5] * u[5], r[8] * u[5])
            backend.command(Twist6(*W, *O))
            angles = to_xyz(r)
            Rtf = mul(Rtf, exp(0.0, 0.0, T * u[5]))
            dist += math.sqrt((px - lo[0]) ** 2 + (py - lo[1]) ** 2 + (pz - lo[2]) ** 2)
            lo = (px, py, pz)
            low = measured[0] < 0.5
            since = (since if since is not None else t) if low else None
            done = dist > 1000.0
            rows.append((t, 0, 1, *pose, px, py, pz, *angles, *f, *m, *u, *v, *tw[3:], 10.0, 10.0, 5.0, 0.0, 0.0,
                         0.01, 0.0, dist, *cmd, *(math.nan,) * 6))
            if done or (since is not None and t - since >= 0.1):
                break
            backend.step()
            now = time.perf_counter_ns()
            samples.append((now - last) / 1000.0)
            last = now
        gc.enable()
    return samples


def p(q, xs):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(f"bench_spatial.py, python {sys.version.split()[0]}")
    for arm, target in (("point", 50), ("ur5e", 30)):
        sim, wall, ticks, bare = rtf_contour3d(args.repeat, arm)
        print(f"contour3d (arm {arm}, MuJoCo): {sim:.1f} s of robot time in {wall:.2f} s: {sim / wall:.0f}x real "
              f"time (target >= {target}x); {ticks} ticks, {wall / ticks * 1e6:.0f} us a tick")
        print(f"  bare replay of the same twists on the same model: {bare:.2f} s, {sim / bare:.0f}x real time; "
              f"executor run / bare loop = {wall / bare:.2f} ({(wall - bare) / ticks * 1e6:.0f} us a tick of "
              f"interpreter)")
    ex = per_tick_executor(args.repeat)
    hand = per_tick_hand(args.repeat)
    print(f"6-D tick on null: executor mean {statistics.mean(ex):.1f} us, median {statistics.median(ex):.1f}, "
          f"p99 {p(0.99, ex):.1f} us (target <= 100)")
    print(f"  hand-written 6-D loop: mean {statistics.mean(hand):.1f} us, median {statistics.median(hand):.1f}, "
          f"p99 {p(0.99, hand):.1f} us; ratio executor / hand = {statistics.mean(ex) / statistics.mean(hand):.2f} "
          f"mean, {statistics.median(ex) / statistics.median(hand):.2f} median")
    return 0


if __name__ == "__main__":
    sys.exit(main())
