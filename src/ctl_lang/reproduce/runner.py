# runner.py - run the experiments (.ctl programs plus overrides) in parallel, deterministically
"""Running experiments for ``ctl reproduce``.

An experiment run is a :class:`Run`: one program of ``reproduce/experiments/`` and the ``-p``
overrides it runs with (world parameters are params of the program, so they are overridden the
same way). :func:`run_all` compiles and executes every run through the public pipeline —
``compile_program`` then ``execute`` on the world of the program's space, as ``ctl run`` picks
it (pymunk for a planar world, MuJoCo for a spatial one) — in a process pool over the
machine's cores, and returns each run's trace as numpy columns in a :class:`RunData`. A run
with ``bench`` set is no program but a measurement of ctl_lang's own (the arm's coupling
figure, :mod:`.spatial`), run in the same pool.

Runs are independent and seeded, so the same runs give the same numbers whatever the number of
workers or the order in which they finish.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from importlib import resources
from typing import Iterable, Optional

import numpy as np

__all__ = ["Run", "RunData", "run_all", "run_one", "experiment_path", "experiment_text",
           "EXPERIMENTS", "EXECUTOR_DELAY"]

EXPERIMENTS = "ctl_lang.reproduce.experiments"
# Computation delay (ticks) the runs execute with: the executor's default, as `ctl run` does
# (the command computed from a reading is sent in the same tick). The theory uses the same.
EXECUTOR_DELAY = 0


@dataclass(frozen=True)
class Run:
    """One simulation: a program of ``experiments/``, its ``-p`` overrides, task and seed.

    ``task`` (None: the program's own ``run`` statements) picks one task of the program, as
    ``ctl run --task`` does. ``cost`` is a rough relative wall time, used only to start the
    long runs first.
    """

    key: str
    program: str
    overrides: tuple[tuple[str, str], ...] = ()
    task: Optional[str] = None
    seed: int = 0
    cost: float = 1.0
    bench: Optional[str] = None  # not a program: a measurement spatial.run_bench makes ("coupling")

    def command_line(self) -> str:
        """The equivalent ``ctl run`` command, for the report: it runs as printed from the
        current folder (the experiment's path relative to it when it lies below, else absolute)."""
        import shlex

        if self.bench:
            from .spatial import bench_command
            return bench_command(self)

        path = experiment_path(self.program)
        relative = os.path.relpath(path)
        parts = ["ctl run", shlex.quote(relative if not relative.startswith("..") else path)]
        if self.task:
            parts.append(f"--task {shlex.quote(self.task)}")
        parts += [f"-p {shlex.quote(f'{k}={v}')}" for k, v in self.overrides]
        if self.seed:
            parts.append(f"--seed {self.seed}")
        return " ".join(parts)


@dataclass
class RunData:
    """What one run left: the trace by column, the outcome, the moves and the plan JSON.

    ``error`` is set (and the trace empty) when the run could not be compiled or executed.
    """

    run: Run
    trace: dict[str, np.ndarray] = field(default_factory=dict)
    outcome: str = ""
    message: str = ""
    moves: list[dict] = field(default_factory=list)
    plan: dict = field(default_factory=dict)
    wall_time: float = 0.0
    error: Optional[str] = None

    @property
    def ok(self) -> bool:
        return self.error is None

    def column(self, name: str) -> np.ndarray:
        return self.trace[name]


def experiment_path(program: str) -> str:
    """Path of an experiment program shipped in the package."""
    return str(resources.files(EXPERIMENTS).joinpath(program))


def experiment_text(program: str) -> str:
    return resources.files(EXPERIMENTS).joinpath(program).read_text(encoding="utf-8")


def _columns(trace) -> dict[str, np.ndarray]:
    """The executor's trace as a dict of float arrays (the numeric columns of DESIGN.md §7)."""
    from ..runtime.trace import NUMERIC_COLUMNS

    names = getattr(trace, "numeric", NUMERIC_COLUMNS)  # a spatial trace has six directions
    return {name: np.array(trace[name], dtype=float) for name in names}


def _backend_for(plan):
    """The simulator ``ctl run`` picks for the plan's space: pymunk (planar) or MuJoCo (spatial)."""
    from ..backends.base import load_backend, simulator_for
    return load_backend(simulator_for(getattr(plan.world, "space", None)))


def run_one(run: Run) -> RunData:
    """Compile and execute one run in this process (the worker of :func:`run_all`)."""
    from .. import compile_program, execute
    from ..errors import CtlError

    if run.bench:
        from .spatial import run_bench
        return run_bench(run)
    started = time.perf_counter()
    data = RunData(run)
    backend = None
    try:
        text = experiment_text(run.program)
        path = experiment_path(run.program)
        if run.task is None:
            plan = compile_program(text, path, dict(run.overrides))
        else:  # the same front half as compile_program, for one task of the program
            from ..check import check
            from ..compiler import lower
            from ..syntax import parse

            plan = lower(check(parse(text, path), text, path), dict(run.overrides), run.task)
        data.plan = plan.to_json()
        backend = _backend_for(plan)
        result = execute(plan, backend, seed=run.seed, watchdog=0, delay=EXECUTOR_DELAY)
        data.trace = _columns(result.trace)
        data.outcome, data.message = result.outcome, result.message or ""
        data.moves = [m.to_json() for m in result.moves]
    except CtlError as exc:
        data.error = exc.render()
    except Exception as exc:  # a run that breaks must not hide the other claims
        data.error = f"{type(exc).__name__}: {exc}"
    finally:
        if backend is not None:
            try:
                backend.close()
            except Exception:
                pass
    data.wall_time = time.perf_counter() - started
    return data


def run_all(runs: Iterable[Run], workers: Optional[int] = None) -> dict[str, RunData]:
    """Run every distinct run (by key) and return their data by key.

    With ``workers == 1`` (or a single run) everything runs in this process. Otherwise the
    sweep engine's pool of ``workers`` processes (default: the cores available;
    :func:`ctl_lang.sweep.engine.open_executor`) takes the runs longest first; results are
    keyed, so the outcome does not depend on which worker finishes first.
    """
    unique: dict[str, Run] = {}
    for run in runs:
        seen = unique.get(run.key)
        if seen is not None and seen != run:
            raise ValueError(f"two different runs share the key {run.key!r}")
        unique[run.key] = run
    ordered = sorted(unique.values(), key=lambda r: (-r.cost, r.key))
    # the sweep engine's worker processes: one way to run many (ctl sweep uses the same)
    from ..sweep.engine import default_workers, map_unordered, open_executor

    workers = default_workers() if workers is None else max(1, workers)
    workers = min(workers, len(ordered)) if ordered else 1
    if workers == 1:
        return {r.key: run_one(r) for r in ordered}
    with open_executor(workers) as engine:
        finished = {d.run.key: d for _, d in map_unordered(engine, run_one, ordered, window=len(ordered))}
    return {r.key: finished[r.key] for r in ordered}

