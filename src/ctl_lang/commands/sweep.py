# sweep.py - `ctl sweep PROGRAM`: many runs over tolerances, locally or on a Dask cluster
"""``ctl sweep PROGRAM [--vary NAME=A..B:N ...] [--sample NAME=normal(M,SD) ... --runs N]
[--seeds K] [--seed S] [--workers N | --scheduler tcp://HOST:8786] [--out DIR] [--resume]
[--task T] [--backend NAME] [--max-time S] [--no-figure] [--json]``.

Builds the sweep (:mod:`ctl_lang.sweep.build`: every name, unit and range checked first), runs it
(:mod:`ctl_lang.sweep.session`), prints the summary: success rate with its 95 % interval and the
count of each fail cause. Writes ``DIR/sweep.csv``, ``sweep.json`` and ``sweep.png``. Exit code
0 when every run finished (whatever their outcomes), 2 for bad usage or a rejected program, 3
when the sweep was interrupted or its engine failed (a worker process died): the finished rows
are kept and ``--resume`` goes on.
"""

from __future__ import annotations

import math
import sys

from .common import seconds_value

__all__ = ["register", "handle", "format_summary"]


def register(subparsers) -> None:
    import argparse

    p = subparsers.add_parser(
        "sweep", help="run a program many times over its tolerances: a success map",
        description="Run one program many times: a grid (--vary) or a Monte-Carlo sample (--sample)\n"
                    "over world parameters (tilt, offset, friction, ...), robot settings\n"
                    "(robot.compliance, robot.noise, ...) and the program's params. Writes sweep.csv\n"
                    "(one row per run), sweep.json and the map sweep.png; prints the success rate\n"
                    "and the count of each fail cause.",
        epilog="examples:\n"
               "  ctl sweep programs/insertion.ctl --vary tilt=-4deg..4deg:9 --vary offset=0mm..2mm:5\n"
               "  ctl sweep programs/insertion.ctl --sample 'friction=normal(0.1,0.03)' --runs 200\n"
               "exit codes: 0 every run finished, 2 bad usage or program, 3 interrupted (--resume)",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", help="the .ctl program")
    p.add_argument("--vary", action="append", default=[], metavar="NAME=A..B:N",
                   help="grid over NAME: N values from A to B (units as in the language, e.g. "
                        "tilt=-3deg..3deg:13), or NAME=V1,V2,... (repeatable)")
    p.add_argument("--sample", action="append", default=[], metavar="NAME=LAW",
                   help="Monte-Carlo: draw NAME from normal(MEAN,SD) or uniform(LOW,HIGH) in each "
                        "of --runs runs (repeatable)")
    p.add_argument("--runs", type=int, metavar="N", help="Monte-Carlo draws (with --sample)")
    p.add_argument("--seeds", type=int, default=1, metavar="K",
                   help="run every point K times with different noise seeds (default 1)")
    p.add_argument("--seed", type=int, default=0, metavar="S",
                   help="base seed: the seed and the draws of run i derive from (S, i) (default 0)")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="send the runs to the Dask cluster at ADDRESS, e.g. tcp://HOST:8786")
    p.add_argument("--out", default=".", metavar="DIR",
                   help="folder for sweep.csv, sweep.json, sweep.png (default: here)")
    p.add_argument("--resume", action="store_true",
                   help="keep the rows of DIR/sweep.csv and run only the missing ones")
    p.add_argument("--task", metavar="T", help="run only task T (with its default arguments)")
    p.add_argument("--backend", default=None, metavar="NAME",
                   help="backend to run against, as for ctl run (default: pymunk for planar "
                        "programs, mujoco for spatial ones)")
    p.add_argument("--max-time", type=seconds_value, metavar="S",
                   help="safe stop a run that goes beyond S seconds of simulated time (inf: no limit)")
    p.add_argument("--no-figure", action="store_true", help="skip sweep.png")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(handler=handle)


def handle(args) -> int:
    from ..cli import EXIT_OK, EXIT_SAFE_STOP
    from ..errors import CtlError, Diagnostic
    from ..sweep import build_sweep, open_executor, run_sweep
    from ..sweep.progress import SweepProgress
    from .common import print_json

    if args.workers is not None and args.scheduler:
        raise CtlError(Diagnostic("give --workers or --scheduler, not both", file="<command line>",
                                  hint="a Dask cluster has its own workers"))
    max_time = None if args.max_time is None or math.isinf(args.max_time) else args.max_time
    sweep = build_sweep(args.file, args.vary, args.sample, runs=args.runs, seeds=args.seeds,
                        seed=args.seed, task=args.task, backend=args.backend, max_time=max_time)
    bar = SweepProgress() if sys.stderr.isatty() and not args.json else None
    try:
        with open_executor(args.workers, args.scheduler) as engine:
            run = run_sweep(sweep, engine, args.out, resume=args.resume, figure=not args.no_figure,
                            progress=bar)
    finally:
        if bar is not None:
            bar.close()
    if args.json:
        print_json({**sweep.to_json(), "summary": run.summary.to_json(), "engine": run.engine,
                    "wall_time": round(run.wall_time, 3), "ran": run.ran, "resumed": run.resumed,
                    "interrupted": run.interrupted, "failure": run.failure, "files": run.files})
    else:
        sys.stdout.write(format_summary(run))
    if "figure_error" in run.files:
        print(f"warning: could not draw the map: {run.files['figure_error']}", file=sys.stderr)
    if run.failure:
        print(f"{args.file}: the engine failed: {run.failure}", file=sys.stderr)
    if run.interrupted:
        print(f"{args.file}: sweep interrupted: {len(run.rows)} of {len(sweep)} runs finished "
              f"({run.ran} in this session), kept in {run.files['csv']}; run the same command "
              f"with --resume to finish it", file=sys.stderr)
        return EXIT_SAFE_STOP
    return EXIT_OK


def format_summary(run) -> str:
    """What ``ctl sweep`` prints: the sweep, the success rate, the causes, the files."""
    sweep = run.sweep
    rate = f", {run.ran / run.wall_time:.1f} runs/s" if run.ran and run.wall_time > 0 else ""
    resumed = f" ({run.resumed} from an earlier sweep.csv)" if run.resumed else ""
    lines = [f"{sweep.program.path}: {len(sweep)} runs, {sweep.describe()}",
             f"ran {run.ran} on {run.engine} in {run.wall_time:.1f} s{rate}{resumed}"]
    lines += run.summary.lines()
    lines.append("files: " + ", ".join(v for k, v in run.files.items() if k != "figure_error"))
    return "\n".join(lines) + "\n"
