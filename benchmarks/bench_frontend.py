# bench_frontend.py - front-end speed: parse+check throughput and cold `ctl check` wall time
"""Prints two figures (targets from issue #2):

* parse + check throughput on a generated 10,000-line program (target >= 20,000 lines/s);
* cold wall time of ``ctl check programs/contour.ctl`` in a fresh process, median of several
  runs (target <= 0.3 s). "Cold" is a new interpreter each time; the on-disk caches (Lark's
  parser tables, the unit memo) are warm, as they are for a user after the first run.

Run: ``python benchmarks/bench_frontend.py [--lines N] [--runs K] [--profile]``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

TASK = """task follow_{i}(v = speed, f = press) {{
    move compliantly in contact {{
        x:  velocity 0 mm/s
        y:  force f using PI
        az: velocity 0 rad/s
    }} until y force > 0.9 * f for 0.2 s

    move compliantly in contact {{
        x:  velocity v + {i} mm/s * 0
        y:  force f using PI(kp = 0.75, ki = 8.3 /s)
        az: track on velocity using I(ki = 1 /s)
    }} until {{
        distance > 1100 mm          => done
        y force < 0.5 N for 0.1 s   => fail "lost contact"
        time > 200 s                => fail "timeout"
    }}
}}

run follow_{i}
"""

HEADER = """world contour
robot {
    position_loop omega = 11 rad/s, zeta = 0.75
    compliance 0.32 mm/N
    rate 50 Hz
    limit force 60 N
}
param speed = 10 mm/s
param press = 10 N
frame contact {
    origin at tool
    orientation tracked
}
"""


def generated_program(lines: int) -> str:
    """A valid program of about ``lines`` lines: the contour task repeated under new names."""
    parts, count, i = [HEADER], HEADER.count("\n"), 0
    while count < lines:
        block = TASK.format(i=i)
        parts.append(block)
        count += block.count("\n")
        i += 1
    return "".join(parts)


def throughput(lines: int, repeats: int = 5) -> tuple[float, float, float, int]:
    from ctl_lang.check import check
    from ctl_lang.syntax import parse

    text = generated_program(lines)
    n = text.count("\n")
    check(parse(text), text)  # warm: grammar loaded, units memoised
    best_parse = best_check = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        program = parse(text, "bench.ctl")
        t1 = time.perf_counter()
        check(program, text, "bench.ctl")
        t2 = time.perf_counter()
        best_parse, best_check = min(best_parse, t1 - t0), min(best_check, t2 - t1)
    return n / (best_parse + best_check), best_parse, best_check, n


def cold_check(runs: int) -> list[float]:
    script = shutil.which("ctl", path=str(Path(sys.executable).parent))
    cmd = [script] if script else [sys.executable, "-m", "ctl_lang"]
    cmd += ["check", str(ROOT / "programs" / "contour.ctl")]
    subprocess.run(cmd, capture_output=True, check=True)  # fills the on-disk caches once
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run(cmd, capture_output=True, check=True)
        times.append(time.perf_counter() - t0)
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lines", type=int, default=10_000)
    ap.add_argument("--runs", type=int, default=9)
    ap.add_argument("--profile", action="store_true", help="profile parse+check of the big program")
    args = ap.parse_args()
    if args.profile:
        import cProfile
        import pstats
        cProfile.runctx("throughput(lines, 1)", globals(), {"lines": args.lines}, "/tmp/ctl_frontend.prof")
        pstats.Stats("/tmp/ctl_frontend.prof").sort_stats("cumulative").print_stats(25)
        return
    rate, p, c, n = throughput(args.lines)
    print(f"parse+check: {n} lines in {p + c:.3f} s (parse {p:.3f} s, check {c:.3f} s) "
          f"= {rate:,.0f} lines/s  (target >= 20,000)")
    times = cold_check(args.runs)
    bytecode = "off: PYTHONDONTWRITEBYTECODE is set" if sys.flags.dont_write_bytecode else "on"
    print(f"cold `ctl check programs/contour.ctl`: median {statistics.median(times):.3f} s, "
          f"min {min(times):.3f} s over {len(times)} runs  (target <= 0.3 s; Python's bytecode "
          f"cache {bytecode})")
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
