# bench_world.py - real-time factor of the pymunk contour world under a hand-written controller
"""How fast the planar world runs with no ctl_lang interpreter in the loop.

A plain-Python PI force law (normal direction) with velocity tracking (paper §4, the experiment
of Fig. 12: k_fp 0.75, k_fi 8.3 /s, k_ti 1 /s, compliance 0.32 mm/N, 50 Hz) follows the contour
edge at 10 mm/s, pressing 10 N, until 1100 mm of edge are done: the same job as
``programs/contour.ctl``. Printed: robot time, wall time and real-time factor at each physics
substep rate, the force error on the arcs against the prediction v²/(r·K_f·K_tr) (paper eq. 25)
and on the straight parts, and the cost of one control period split into physics and the rest.
The runtime's benchmark compares ``ctl run programs/contour.ctl`` with these figures.

    .venv/bin/python benchmarks/bench_world.py [--speed 10] [--rates 2000,1000]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

from ctl_lang.backends import BackendOptions, Twist
from ctl_lang.backends.pymunk_world import PymunkBackend
from ctl_lang.compiler.plan import RobotPlan, WorldPlan


def follow_contour(backend: PymunkBackend, speed: float = 10.0, force: float = 10.0,
                   kp: float = 0.75, ki: float = 8.3, k_tr: float = 1.0, until: float = 1100.0,
                   max_time: float = 300.0) -> dict:
    """Approach the edge under force control, then follow it; returns the samples.

    The PI law in velocity form, normalised by the compliance c (paper eq. 11):
    ``v_n = c·(ki·e + kp·de/dt)``; the task frame turns by ``k_tr·atan2(v_y, v_x)`` of the
    measured velocity in the task frame (guarded below 1 mm/s).
    """
    T = backend.period
    c = 1.0 / backend.stiffness[1]
    world = backend.world
    phi, e_prev, t = 0.0, 0.0, 0.0
    contact_since: float | None = None
    following = False
    start_s = 0.0
    samples = []
    read, command, step = backend.read, backend.command, backend.step
    cos, sin, atan2 = math.cos, math.sin, math.atan2
    while t < max_time:
        st = read()
        t = st.t
        fx, fy, _ = st.wrench
        vx, vy, _ = st.twist
        cp, sp = cos(phi), sin(phi)
        f_n = -sp * fx + cp * fy
        e = force - f_n
        v_n = c * (ki * e + kp * (e - e_prev) / T)
        e_prev = e
        if not following:
            # approach: force control only, then 0.2 s above 90 % of the force
            v_t, w = 0.0, 0.0
            if f_n > 0.9 * force:
                contact_since = t if contact_since is None else contact_since
                if t - contact_since >= 0.2:
                    following = True
                    start_s = world.arc_length((st.pose.x, st.pose.y))
            else:
                contact_since = None
        else:
            v_t = speed
            tx, ty = cp * vx + sp * vy, -sp * vx + cp * vy
            w = k_tr * atan2(ty, tx) if tx * tx + ty * ty > 1.0 else 0.0
            s = world.arc_length((st.pose.x, st.pose.y))
            samples.append((t, s, f_n))
            if s - start_s >= until:
                break
        command(Twist(cp * v_t - sp * v_n, sp * v_t + cp * v_n, w))
        step()
        phi += w * T
    return {"t": t, "samples": samples}


def force_errors(world, samples, force: float) -> dict:
    """Mean force error on the straight parts and on the arcs (away from the joints)."""
    straight, arcs = [], []
    for t, s, f in samples:
        # skip 30 mm after each joint: the error needs the loop's time to settle
        edges = [0.0, 200.0] + [200.0 + k * math.pi * 80.0 for k in (1, 2, 3)]
        if any(0.0 <= s - j < 30.0 for j in edges):
            continue
        kind = world.piece_at(s)
        (straight if kind == "straight" else arcs).append(abs(force - f))
    return {"straight": statistics.fmean(straight) if straight else float("nan"),
            "arcs": statistics.fmean(arcs) if arcs else float("nan")}


def run(rate: float, speed: float, timed: bool = False) -> dict:
    """One contour run; ``timed`` also splits the wall time into physics and controller."""
    backend = PymunkBackend(substep_rate=rate)
    backend.reset(BackendOptions(RobotPlan(), WorldPlan(name="contour")))
    in_step = [0.0]
    if timed:
        step, clock = backend.step, time.perf_counter

        def timed_step():
            t = clock()
            step()
            in_step[0] += clock() - t

        backend.step = timed_step
    t0 = time.perf_counter()
    out = follow_contour(backend, speed=speed)
    wall = time.perf_counter() - t0
    n = round(out["t"] / backend.period)
    errors = force_errors(backend.world, out["samples"], 10.0)
    backend.close()
    return {"rate": rate, "robot_time": out["t"], "wall": wall, "rtf": out["t"] / wall,
            "tick_us": wall / n * 1e6, "physics_us": in_step[0] / n * 1e6, "errors": errors,
            "lost": min(f for _, _, f in out["samples"])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed", type=float, default=10.0)
    ap.add_argument("--rates", default="2000,1000")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    K_f, K_tr = 0.32 * 8.3, 1.0
    predicted = args.speed ** 2 / (80.0 * K_f * K_tr)
    print(f"contour world, hand-written PI + tracking, {args.speed:g} mm/s, 10 N, 1100 mm of edge")
    print(f"predicted force error on the arcs v²/(r·K_f·K_tr) = {predicted:.3f} N")
    print(f"{'substeps':>9} {'robot s':>8} {'wall s':>7} {'RTF':>7} {'tick µs':>8} {'physics µs':>10}"
          f" {'|ΔF| arcs':>9} {'|ΔF| straight':>13} {'min F':>6}")
    for rate in (float(r) for r in args.rates.split(",")):
        best = min((run(rate, args.speed) for _ in range(args.repeat)), key=lambda r: r["wall"])
        timed = run(rate, args.speed, timed=True)
        print(f"{rate:7.0f}Hz {best['robot_time']:8.1f} {best['wall']:7.3f} {best['rtf']:6.0f}x {best['tick_us']:8.1f}"
              f" {timed['physics_us']:10.1f} {best['errors']['arcs']:9.3f} {best['errors']['straight']:13.3f}"
              f" {best['lost']:6.2f}")
    print("RTF = robot time / wall time (best of --repeat runs); physics µs = time in backend.step()"
          " per control period;")
    print("|ΔF| = mean |F_d - F| on arcs and straight parts, 30 mm after each joint left out; min F = lowest"
          " force while following.")
    refined = predicted * (1.0 + 2 * 0.75 / 11.0)
    print(f"with the position loop's ramp lag 2ζ/ωp the arc error is v²/(r·K_f)·(1/K_tr + 2ζ/ωp) = {refined:.3f} N")


if __name__ == "__main__":
    main()
