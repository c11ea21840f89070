"""Speed and smoothness of the bare MuJoCo spatial world (``arm point``), no compiler, no executor.

Prints, for hand-written loops of ``reset`` / ``read`` / ``command`` / ``step``:

- ``contour3d``: the whole 1154 mm edge at 10 mm/s (and 20 mm/s with ``--fast``), the stylus
  pressed 10 N on the edge and 5 N on the table by I force laws along the measured normal; the
  real-time factor, the force along the path per piece (mean, standard deviation, peak to
  peak), and whether the stylus stayed in contact;
- ``wall3d``: a 5 N press held for 60 s, its real-time factor;
- the cost of one period split into the backend's own Python and MuJoCo's steps.

Real-time factors are given per wall-clock second and per CPU second of this process (the
second is less sensitive to other jobs sharing the machine). Not a test: the figures vary with
the machine and its load. Run:
``.venv/bin/python benchmarks/bench_spatial_world.py [--fast]``.
"""

from __future__ import annotations

import argparse
import math
import time

import mujoco
import numpy as np

from ctl_lang.backends.base import BackendOptions, Twist6
from ctl_lang.backends.mujoco_world import MujocoBackend
from ctl_lang.backends.worlds import contour
from ctl_lang.compiler.plan import RobotPlan, WorldPlan

COMPLIANCE = {"x": 0.32, "y": 0.32, "z": 0.32, "ax": 2e-5, "ay": 2e-5, "az": 1e-4}
GAIN = 0.32 * 0.5 * 11.0  # an I force law, kb = wp/2, normalised by the compliance (mm/s per N)


def backend(world: str, params=None, rate: float = 100.0) -> MujocoBackend:
    b = MujocoBackend()
    b.reset(BackendOptions(RobotPlan(compliance=dict(COMPLIANCE), rate=rate),
                           WorldPlan(name=world, params=params or {}, space="spatial")))
    return b


def follow_contour(speed: float) -> dict:
    """Run the whole edge; returns the wall and CPU time, the simulated time and the samples.

    The loop itself is plain float arithmetic, so the timing is the backend's; where each
    sample lies along the edge is worked out after the run.
    """
    b = backend("contour3d")
    edge = contour(gap=5.0)
    end = edge.pieces[-1].p1  # the last straight ends at x = 0
    nx, ny = 0.0, 1.0
    raw = []  # (x, y, |F_xy|, fz)
    t0, c0 = time.perf_counter(), time.process_time()
    limit = 2.0 * edge.length / speed
    while True:
        st = b.read()
        fx, fy, fz = st.wrench.fx, st.wrench.fy, st.wrench.fz
        norm = math.hypot(fx, fy)
        if norm > 1.0:
            nx, ny = fx / norm, fy / norm
        push = GAIN * (10.0 - (fx * nx + fy * ny))
        along = speed if norm > 1.0 else 0.0
        b.command(Twist6(along * ny + push * nx, -along * nx + push * ny, GAIN * (5.0 - fz)))
        b.step()
        st = b.read()
        raw.append((st.pose.x, st.pose.y, math.hypot(st.wrench.fx, st.wrench.fy), st.wrench.fz))
        # done 5 mm before the end of the last straight (heading -x at y = end y)
        if (st.pose.y > end[1] - 10.0 and st.pose.x < end[0] + 5.0) or st.t > limit:
            break
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    samples = np.array([(edge.nearest((x, y))[0], f, z) for x, y, f, z in raw])
    return {"wall": wall, "cpu": cpu, "sim": b.read().t, "samples": samples, "edge": edge}


def piece_table(run: dict) -> list[str]:
    samples, edge = run["samples"], run["edge"]
    lines = []
    names = {("line", 0): "straight", ("arc", 1): "convex", ("arc", -1): "concave"}
    for piece in edge.pieces:
        kind = names[(piece.kind, int(math.copysign(1, piece.sweep)) if piece.kind == "arc" else 0)]
        # skip 20 mm after each join: the force settles there (the law has no feedforward)
        inside = (samples[:, 0] > piece.s0 + 20.0) & (samples[:, 0] < piece.s0 + piece.length - 5.0)
        f = samples[inside, 1]
        z = samples[inside, 2]
        if len(f) < 10:
            continue
        lines.append(f"  {kind:8s} s {piece.s0:6.1f}..{piece.s0 + piece.length:6.1f} mm: |F_xy| mean {f.mean():6.3f} N "
                     f"std {f.std():.4f} N p-p {np.ptp(f):.4f} N; fz mean {z.mean():.3f} N std {z.std():.4f} N")
    return lines


def press_wall(seconds: float = 60.0) -> tuple[float, float, float]:
    b = backend("wall3d")
    ticks = int(seconds / b.period)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(ticks):
        st = b.read()
        b.command(Twist6(0.0, 0.0, GAIN * (5.0 - st.wrench.fz)))
        b.step()
    return time.perf_counter() - t0, time.process_time() - c0, b.read().t


def period_split(world: str = "contour3d", periods: int = 400, repeats: int = 5) -> tuple[float, float]:
    """Microseconds per period: the whole step, and MuJoCo's steps alone (same model, same n);
    the best of ``repeats`` runs each, since other jobs share the machine."""
    b = backend(world)
    for _ in range(200):
        st = b.read()
        b.command(Twist6(0.0, GAIN * (10.0 - st.wrench.fy), GAIN * (5.0 - st.wrench.fz)))
        b.step()
    twist = Twist6(0.0, 0.0, 0.0)
    whole, bare = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(periods):
            b.command(twist)
            b.step()
        whole.append((time.perf_counter() - t0) / periods)
        t0 = time.perf_counter()
        for _ in range(periods):
            mujoco.mj_step(b.model, b.data, b.substeps)
        bare.append((time.perf_counter() - t0) / periods)
    return min(whole) * 1e6, min(bare) * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="also run the contour at 20 mm/s")
    args = parser.parse_args()
    for speed in (10.0, 20.0) if args.fast else (10.0,):
        run = follow_contour(speed)
        s_end = run["samples"][-1, 0]
        lost = int(np.sum(run["samples"][:, 1] < 0.5))
        print(f"contour3d at {speed:g} mm/s: {run['sim']:.1f} s simulated in {run['wall']:.2f} s: "
              f"{run['sim'] / run['wall']:.0f}x real time ({run['sim'] / run['cpu']:.0f}x per CPU second of "
              f"this process); reached s = {s_end:.0f} mm; readings below 0.5 N (the approach): {lost}")
        print("\n".join(piece_table(run)))
    wall, cpu, sim = press_wall()
    print(f"wall3d 5 N press: {sim:.0f} s simulated in {wall:.2f} s: {sim / wall:.0f}x real time "
          f"({sim / cpu:.0f}x per CPU second)")
    for world in ("contour3d", "wall3d"):
        whole, bare = period_split(world)
        print(f"one 100 Hz period of {world} (best of 5): {whole:.0f} us, of which MuJoCo's 10 steps "
              f"{bare:.0f} us ({bare / whole * 100:.0f} %): {1e4 / whole:.0f}x real time for the backend alone, "
              f"{1e4 / bare:.0f}x for MuJoCo's steps")


if __name__ == "__main__":
    main()
