# bench_sweep.py - how a sweep scales: runs/s on 1 and 2 local workers, Dask beside local, 500 runs
"""Throughput of ``ctl sweep`` (figures for the README; not a test).

1. Runs per second of the insertion map (the 55 runs of ``ctl reproduce``'s grid) on 1 and 2
   local worker processes, each pool warmed up first (its start-up is reported apart).
   Target: 2 workers >= 1.8x the runs/s of 1 on 2 cores. "Workers busy" is their CPU time over
   workers x wall time: well under 100 % means other users had the cores, not that the sweep
   waited.
2. Runs of about 1 s (``programs/contour.ctl`` at 5.5-6.5 mm/s, ~200 s of robot time each) on
   2 local processes and on a 2-worker Dask ``LocalCluster`` (worker processes, one thread each).
   Target: Dask within 10 % of local processes.
3. A 500-run sweep (the insertion experiment over tilt x offset x friction): wall time on 1 and 2
   local workers, and the model for more: ``T(n) = T0 + N * max(t / n, c) + t``, with ``t`` a
   run's CPU time in a worker, ``c`` the parent's CPU time per run (dispatch, row, CSV line;
   the parent works while the workers do) and ``T0`` the pool's start-up, all measured.

The machine is shared: figures vary with the load of others. Every comparison times its
engines in turn (1 worker, 2 workers, 1, 2, ...) so both meet the same load, takes the best of
``--repeat``, and prints the load average it ran under.

    .venv/bin/python benchmarks/bench_sweep.py [--repeat 2] [--skip-dask] [--quick] [--part N]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

from ctl_lang.reproduce import claims as cl  # noqa: E402
from ctl_lang.reproduce.runner import experiment_path  # noqa: E402
from ctl_lang.sweep import build_sweep, open_executor, run_sweep  # noqa: E402
from ctl_lang.sweep.engine import map_unordered  # noqa: E402

INSERTION = experiment_path("insertion.ctl")
CONTOUR = str(ROOT / "programs" / "contour.ctl")


def warm_up(engine) -> float:
    """Start every worker (imports, grammar) with one short run each; returns the seconds."""
    sweep = build_sweep(INSERTION, ["tilt=0deg", "robot.noise=0N"], seeds=engine.capacity)
    started = time.perf_counter()
    from functools import partial

    from ctl_lang.sweep.engine import run_job
    list(map_unordered(engine, partial(run_job, sweep.program), sweep.jobs()))
    return time.perf_counter() - started


def timed_sweep(sweep, engine):
    """(wall s, parent CPU s, worker CPU s summed over the runs) of one whole sweep."""
    with tempfile.TemporaryDirectory() as out:
        started, cpu = time.perf_counter(), time.process_time()
        run = run_sweep(sweep, engine, out, figure=False)
        wall, parent = time.perf_counter() - started, time.process_time() - cpu
    assert run.complete, "the sweep did not finish"
    return wall, parent, sum(r["cpu_time"] for r in run.rows.values())


def load() -> str:
    return "load average %.1f" % os.getloadavg()[0]


def interleaved(sweep, engines: dict, repeat: int) -> dict:
    """Best timing of ``sweep`` on each engine, timed in turn ``repeat`` times, so that every
    engine meets the same load of the machine's other users."""
    timings = {name: [] for name in engines}
    for _ in range(repeat):
        for name, engine in engines.items():
            timings[name].append(timed_sweep(sweep, engine))
    return {name: min(t, key=lambda timing: timing[0]) for name, t in timings.items()}


def local_scaling(repeat: int) -> dict:
    sweep = build_sweep(INSERTION, list(cl.INSERTION_VARY[False]))
    with open_executor(1) as one, open_executor(2) as two:
        engines = {1: one, 2: two}
        startups = {w: warm_up(e) for w, e in engines.items()}
        best_of = interleaved(sweep, engines, repeat)
    out = {}
    for workers, (wall, _, work) in best_of.items():
        out[workers] = len(sweep) / wall
        print(f"  {workers} local worker{'s' if workers > 1 else ' '}: {out[workers]:6.1f} runs/s "
              f"({len(sweep)} runs in {wall:.2f} s, workers busy {100 * work / (workers * wall):.0f} % "
              f"of the time; pool start-up {startups[workers]:.2f} s)")
    ratio = out[2] / out[1]
    print(f"  2 workers / 1 worker: {ratio:.2f}x  (target >= 1.8x; {load()})")
    return {"runs_per_s": out, "ratio": ratio}


def dask_against_local(repeat: int, runs: int) -> dict:
    import logging

    import distributed

    sweep = build_sweep(CONTOUR, [f"speed=5.5mm/s..6.5mm/s:{runs}"])
    started = time.perf_counter()
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        with open_executor(2) as local, open_executor(scheduler=cluster.scheduler_address) as dask:
            startup = time.perf_counter() - started + warm_up(dask)
            warm_up(local)
            best_of = interleaved(sweep, {"local": local, "dask": dask}, repeat)
        logging.getLogger("distributed").setLevel(logging.CRITICAL)  # the shutdown's chatter
    (local_wall, _, work), (dask_wall, _, _) = best_of["local"], best_of["dask"]
    per_run = work / len(sweep)
    print(f"  {len(sweep)} runs of {per_run:.2f} s CPU each: local processes {len(sweep) / local_wall:.2f} runs/s, "
          f"Dask LocalCluster {len(sweep) / dask_wall:.2f} runs/s (cluster start-up {startup:.1f} s)")
    print(f"  Dask / local wall time: {dask_wall / local_wall:.3f}  (target within 10 %; {load()})")
    return {"local": local_wall, "dask": dask_wall, "ratio": dask_wall / local_wall, "run_s": per_run}


def five_hundred(repeat: int) -> dict:
    sweep = build_sweep(INSERTION, ["tilt=-5deg..5deg:10", "offset=0mm..2mm:5", "friction=0.05..0.3:10"])
    n = len(sweep)
    assert n == 500
    started = time.perf_counter()
    with open_executor(1) as one, open_executor(2) as two:
        startup = time.perf_counter() - started + max(warm_up(one), warm_up(two))
        best_of = interleaved(sweep, {1: one, 2: two}, repeat)
    walls = {w: timing[0] for w, timing in best_of.items()}
    for workers, (wall, _, work) in best_of.items():
        print(f"  500 runs on {workers} local worker{'s' if workers > 1 else ' '}: {wall:6.1f} s (+ pool start-up; "
              f"workers busy {100 * work / (workers * wall):.0f} % of the time)")
    t = best_of[1][2] / n  # a run's CPU in a worker
    c = max(timing[1] for timing in best_of.values()) / n  # the parent's CPU per run
    print(f"  model T(n) = T0 + N * max(t / n, c) + t: a run t = {1000 * t:.1f} ms CPU, the parent "
          f"c = {1000 * c:.2f} ms per run (dispatch, row, CSV), T0 = {startup:.1f} s pool start-up ({load()})")
    for workers in (1, 2, 4, 8, 16, 32, 64, 128):
        model = startup + n * max(t / workers, c) + t
        measured = f"  (measured {walls[workers] + startup:.1f} s)" if workers in walls else ""
        print(f"    {workers:3d} workers: {model:6.1f} s{measured}")
    print(f"  the parent keeps up with about {t / c:.0f} workers; past that a sweep of runs this short "
          f"is bound by its {1000 * c:.2f} ms per run (longer runs scale further)")
    return {"walls": walls, "t": t, "c": c, "t0": startup}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, default=2, help="best of this many timings (default 2)")
    parser.add_argument("--skip-dask", action="store_true", help="leave out the Dask comparison")
    parser.add_argument("--quick", action="store_true", help="fewer 1 s runs, no 500-run sweep")
    parser.add_argument("--part", type=int, action="append", choices=(1, 2, 3),
                        help="run only this part (repeatable)")
    args = parser.parse_args(argv)
    parts = set(args.part or (1, 2, 3))
    if args.skip_dask:
        parts.discard(2)
    if args.quick and not args.part:
        parts.discard(3)
    if 1 in parts:
        print("1. insertion map, runs per second by local workers")
        local_scaling(args.repeat)
    if 2 in parts:
        print("2. runs of about 1 s: Dask LocalCluster beside local processes")
        dask_against_local(args.repeat, 6 if args.quick else 16)
    if 3 in parts:
        print("3. a 500-run sweep by number of workers")
        five_hundred(args.repeat)
    return 0


if __name__ == "__main__":
    sys.exit(main())
