"""Speed of `arm ur5e` (issue 10): per-tick costs of the driver and real-time factors.

Prints, for the UR5e flange driver of the MuJoCo world:

- the cost of one resolution step (``command``: MuJoCo's flange Jacobian, the damped solve) and
  of one servo call (``control``) for each servo, beside one bare ``mj_step`` of the same model;
- the real-time factor of a bare arm loop (bench arm and wrist, no executor): command once a
  period, servo and ``mj_step`` at every physics step;
- ``programs/contour3d.ctl`` end to end (the executor and the MuJoCo world) on ``arm ur5e`` and on
  ``arm point``, with their real-time factors and the ratio of the two.

Not a test: figures vary with the machine and its load. Run:
``.venv/bin/python benchmarks/bench_arm.py [--quick]`` (``--quick`` skips the contour run).
"""

from __future__ import annotations

import argparse
import pathlib
import time

import mujoco
import numpy as np

from ctl_lang.backends.ur5e import ArmBench

ROOT = pathlib.Path(__file__).resolve().parent.parent


def per_call(fn, n: int) -> float:
    """Best of three: seconds per call of ``fn`` over ``n`` calls."""
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - start) / n)
    return best


def driver_costs() -> None:
    for servo in ("computed_torque", "independent"):
        bench = ArmBench(servo=servo)
        m, d, driver = bench.model, bench.data, bench.driver
        twist = np.array([0.01, 0.0, 0.0, 0.0, 0.0, 0.05])
        resolution = per_call(lambda: driver.command(twist, bench.period), 2000)
        servo_call = per_call(lambda: driver.control(m, d), 20000)

        def physics_step():
            driver.control(m, d)  # hold the pose: the arm stays where it is
            mujoco.mj_step(m, d)
        physics = per_call(physics_step, 20000) - servo_call
        supervision = per_call(lambda: driver.check(m, d), 2000)
        print(f"{servo:16s} resolution {resolution * 1e6:6.1f} us/period   servo {servo_call * 1e6:5.1f} us/step"
              f"   supervision {supervision * 1e6:5.1f} us/period   (bare mj_step {physics * 1e6:5.1f} us)")


def bare_loop(seconds: float = 20.0) -> float:
    """Real-time factor of the arm alone: 100 Hz commands, 1 kHz servo and physics."""
    bench = ArmBench()
    twist = np.array([0.01, 0.0, 0.0, 0.0, 0.0, 0.05])
    periods = int(seconds / bench.period)
    start = time.perf_counter()
    for _ in range(periods):
        bench.step_period(twist)
        bench.driver.check(bench.model, bench.data)
    wall = time.perf_counter() - start
    return seconds / wall


def contour(arm: str) -> tuple[float, float, str]:
    """``programs/contour3d.ctl`` with ``arm``: (simulated s, wall s, outcome)."""
    from ctl_lang import compile_program
    from ctl_lang.backends.mujoco_world import MujocoBackend
    from ctl_lang.runtime import execute
    text = (ROOT / "programs" / "contour3d.ctl").read_text()
    lines = [(f"    arm {arm}" if line.strip().startswith("arm ") else line) for line in text.splitlines()]
    plan = compile_program("\n".join(lines) + "\n", "contour3d.ctl")
    backend = MujocoBackend()
    start = time.perf_counter()
    result = execute(plan, backend, watchdog=0)
    wall = time.perf_counter() - start
    simulated = float(result.trace["t"][-1])
    backend.close()
    return simulated, wall, result.outcome


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the contour3d runs")
    args = parser.parse_args()
    print("per-tick costs of the UR5e driver (1 kHz physics, 100 Hz control):")
    driver_costs()
    rtf = bare_loop()
    print(f"bare arm loop: {rtf:.0f}x real time")
    if args.quick:
        return
    results = {}
    for arm in ("ur5e", "point"):
        simulated, wall, outcome = contour(arm)
        results[arm] = simulated / wall
        print(f"contour3d on arm {arm:5s}: {outcome}, {simulated:.1f} s simulated in {wall:.2f} s, "
              f"{simulated / wall:.0f}x real time")
    print(f"ratio ur5e / bare arm loop: {results['ur5e'] / rtf:.2f}; ur5e / point: "
          f"{results['ur5e'] / results['point']:.2f}")


if __name__ == "__main__":
    main()
