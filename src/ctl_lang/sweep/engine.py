# engine.py - many runs of one program: the jobs, the worker function, the executors
"""The sweep engine.

A :class:`Sweep` is one program and the values its parameters take (grid axes, sampled
parameters, noise repeats). :meth:`Sweep.jobs` lists the runs; each :class:`Job` carries the
values of its parameters and its seed, both derived from the base seed and the run's position
alone, so a run is a pure function of (program, values, seed): the same row on any worker, in
any order, on any engine.

:func:`run_job` is what a worker executes: parse (cached per process), put the values into the
syntax tree (:func:`ctl_lang.sweep.targets.apply_values`), check, lower, execute against the
backend, and return one plain ``dict`` row (:mod:`.results` names its columns).

Runs go to a :class:`concurrent.futures.Executor`: :func:`open_executor` gives local processes
(``ProcessPoolExecutor``) or a Dask cluster (``distributed.Client(address).get_executor()``),
and :func:`map_unordered` feeds it a bounded number of jobs at a time, yielding results as they
finish and stopping early when asked to (an interrupt). ``ctl reproduce`` runs its experiments
through the same two functions.
"""

from __future__ import annotations

import functools
import math
import os
import time
from concurrent.futures import FIRST_COMPLETED, Executor, wait
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Iterator, Optional

from ..errors import CtlError, Diagnostic
from .spec import Axis, Sample, literal
from .targets import USAGE_FILE, Target, apply_values

__all__ = ["ProgramSpec", "Job", "Sweep", "run_job", "open_executor", "Engine", "map_unordered",
           "default_workers", "noise_seed"]


@dataclass(frozen=True)
class ProgramSpec:
    """The program every run of a sweep executes, and how it is run.

    ``text`` travels with each job, so a remote worker needs ctl_lang installed but not the
    file; ``path`` names it in messages and locates world files written relative to it.
    ``targets`` maps each varied name to its :class:`Target` and the unit its values are in.
    """

    text: str
    path: str
    targets: dict[str, tuple[Target, Optional[str]]]
    directions: tuple[str, ...]
    task: Optional[str] = None
    backend: str = "pymunk"  # "mujoco" for a spatial program unless given (as ctl run)
    max_time: Optional[float] = None
    moves: int = 0  # moves in the nominal sequence: the per-move columns


@dataclass(frozen=True)
class Job:
    """One run: its index, where it sits (grid point, Monte-Carlo draw, noise repeat), its seed
    and the value of every varied parameter (in the unit of its column)."""

    index: int
    point: int
    draw: int
    repeat: int
    seed: int
    values: tuple[tuple[str, float], ...]


def noise_seed(base_seed: int, index: int) -> int:
    """The seed of run ``index``: derived from (base seed, index) only."""
    import numpy as np

    return int(np.random.SeedSequence(base_seed, spawn_key=(0, index)).generate_state(1)[0])


def _draw_rng(base_seed: int, point: int, draw: int):
    """The generator of one Monte-Carlo draw (its noise repeats share it)."""
    import numpy as np

    return np.random.default_rng(np.random.SeedSequence(base_seed, spawn_key=(1, point, draw)))


@dataclass(frozen=True)
class Sweep:
    """A program, the grid axes and sampled parameters of its runs, and how many of each.

    The runs are the grid points (the product of ``axes``, one point when there are none),
    each with ``draws`` Monte-Carlo draws of ``samples``, each repeated ``seeds`` times with a
    different noise seed: ``len(grid) * draws * seeds`` runs, indexed in that nesting order.
    """

    program: ProgramSpec
    axes: tuple[Axis, ...] = ()
    samples: tuple[Sample, ...] = ()
    draws: int = 1
    seeds: int = 1
    base_seed: int = 0

    @property
    def names(self) -> list[str]:
        return [a.target.name for a in self.axes] + [s.target.name for s in self.samples]

    def grid(self) -> list[tuple[float, ...]]:
        points: list[tuple[float, ...]] = [()]
        for axis in self.axes:
            points = [p + (v,) for p in points for v in axis.values]
        return points

    def __len__(self) -> int:
        return math.prod(len(a.values) for a in self.axes) * self.draws * self.seeds

    def jobs(self) -> list[Job]:
        out = []
        grid_names = [a.target.name for a in self.axes]
        for p, point in enumerate(self.grid()):
            for d in range(self.draws):
                sampled: tuple[tuple[str, float], ...] = ()
                if self.samples:
                    rng = _draw_rng(self.base_seed, p, d)
                    sampled = tuple((s.target.name, s.draw(rng)) for s in self.samples)
                values = tuple(zip(grid_names, point)) + sampled
                for r in range(self.seeds):
                    i = len(out)
                    out.append(Job(i, p, d, r, noise_seed(self.base_seed, i), values))
        return out

    def describe(self) -> str:
        """``tilt x offset (11 x 5), with robot.noise = 2 N, 3 seeds``: the sweep, for the summary."""
        parts = []
        varied = [a for a in self.axes if len(a.values) > 1]
        fixed = [a for a in self.axes if len(a.values) == 1]
        if varied:
            parts.append(" x ".join(a.target.name for a in varied) +
                         " (" + " x ".join(str(len(a.values)) for a in varied) + ")")
        if fixed:
            parts.append("with " + ", ".join(f"{a.target.name} = {a.values[0]:g}{' ' + a.unit if a.unit else ''}"
                                             for a in fixed))
        if self.samples:
            parts.append(f"{self.draws} draws of " + ", ".join(s.target.name for s in self.samples))
        if self.seeds > 1:
            parts.append(f"{self.seeds} seeds")
        return ", ".join(parts) or "one run"

    def to_json(self) -> dict:
        return {"program": self.program.path, "task": self.program.task, "backend": self.program.backend,
                "max_time": self.program.max_time, "parameters": [a.to_json() for a in self.axes] +
                [s.to_json() for s in self.samples], "draws": self.draws, "seeds": self.seeds,
                "base_seed": self.base_seed, "runs": len(self)}


# ---- the worker -----------------------------------------------------------------------------

@functools.lru_cache(maxsize=8)
def _parsed(text: str, path: str):
    from ..syntax import parse

    return parse(text, path)


@functools.lru_cache(maxsize=8)
def _installed_backend(name: str) -> Callable[[], Any]:
    """The constructor of an installed backend, found once per process (a scan costs ms)."""
    from importlib.metadata import entry_points

    from ..backends.base import GROUP, load_backend

    found = [ep for ep in entry_points(group=GROUP) if ep.name == name]
    return found[0].load() if found else functools.partial(load_backend, name)


def _new_backend(program: ProgramSpec):
    """A fresh backend for one run, found as ``ctl run --backend`` finds it."""
    if ":" in program.backend:  # module:factory, looked up in the program's folder first
        from ..commands.run import _backend

        return _backend(program.backend, os.path.dirname(os.path.abspath(program.path)))
    return _installed_backend(program.backend)()


def _robot_model(backend):
    """The backend's own robot model, which the compiler then designs with (as ``ctl run``)."""
    model = getattr(backend, "robot_model", None)
    if callable(model):
        model = model()
    return dict(model) if model else None


def compile_job(program: ProgramSpec, values: Iterable[tuple[str, float]], robot_model=None):
    """The TaskPlan of one run: the program with ``values`` in its syntax tree, checked, lowered."""
    from ..check import check
    from ..compiler import lower

    tree = _parsed(program.text, program.path)
    nodes = {program.targets[name][0]: literal(value, program.targets[name][1]) for name, value in values}
    tree = apply_values(tree, nodes, program.directions)
    checked = check(tree, program.text, program.path)
    if robot_model:
        return lower(checked, {}, task=program.task, robot_model=robot_model)
    return lower(checked, {}, task=program.task)


#: Wall clock (s) one tick of a sweep's run may take before its backend counts as hung: far
#: beyond what a loaded machine makes of a simulated tick (a few ms).
HUNG_TICK = 60.0


def run_job(program: ProgramSpec, job: Job) -> dict:
    """Execute one run and return its row (a plain dict, see :mod:`.results`).

    Never raises for a problem of the run itself: a program the values make invalid (an
    unstable design, a negative friction drawn from a normal law) gives outcome ``error``.
    """
    from ..backends.base import BackendError
    from ..runtime import execute
    from .results import summarise

    started, cpu = time.perf_counter(), time.process_time()
    row: dict = {"run": job.index, "point": job.point, "draw": job.draw, "repeat": job.repeat,
                 "seed": job.seed, **dict(job.values)}
    backend = None
    try:
        backend = _new_backend(program)  # first: a backend may bring the robot model to design with
        plan = compile_job(program, job.values, _robot_model(backend))
        base_dir = os.path.dirname(os.path.abspath(program.path))
        # a slow tick on a loaded machine must not change a row: only a backend that has hung
        # (HUNG_TICK of wall clock for one tick) stops its run, instead of the whole sweep
        result = execute(plan, backend, seed=job.seed, base_dir=base_dir, watchdog=HUNG_TICK,
                         max_time=program.max_time)
        row.update(summarise(result, backend, program.moves, program.directions))
    except CtlError as exc:
        first = exc.diagnostics[0] if exc.diagnostics else Diagnostic(str(exc))
        row.update(outcome="error", cause="rejected", message=first.message)
    except BackendError as exc:  # the backend could not start or build the world
        row.update(outcome="error", cause="backend error", message=str(exc))
    except Exception as exc:  # a bug of ours or of a backend: the row says so, the sweep goes on
        row.update(outcome="error", cause="internal error", message=f"{type(exc).__name__}: {exc}")
    finally:
        if backend is not None:
            from ..runtime.supervise import close_backend
            close_backend(backend, HUNG_TICK)  # a close() that hangs must not hang the sweep
    # not columns of sweep.csv (they vary with the machine's load): for benchmarks and sweep.json
    row["wall_time"] = time.perf_counter() - started
    row["cpu_time"] = time.process_time() - cpu
    return row


# ---- executors ------------------------------------------------------------------------------

def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def _ignore_interrupts() -> None:
    """Worker initializer: Ctrl-C reaches the whole process group, but only the parent decides
    what an interrupt means (workers finish the run they have, then get shut down)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _start_helpers_deaf_to_hangup() -> None:
    """Start multiprocessing's forkserver and resource tracker with SIGHUP blocked.

    A terminal that closes sends SIGHUP to the whole process group: the helpers died of it (the
    resource tracker printed tracebacks, the pool broke) while the parent was stopping the sweep
    in order. A blocked signal stays blocked through fork and exec, so the helpers and every
    worker forked from the forkserver never see it; the parent's mask is restored at once (a
    SIGHUP that came meanwhile is delivered to it then).
    """
    import signal
    from multiprocessing import forkserver, resource_tracker

    hangup = getattr(signal, "SIGHUP", None)
    if hangup is None or not hasattr(signal, "pthread_sigmask"):
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {hangup})
    try:
        resource_tracker.ensure_running()
        forkserver.ensure_running()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


@dataclass
class Engine:
    """An open executor, how many runs it takes at once, and its name for the summary."""

    executor: Executor
    capacity: int
    name: str
    close: Callable[[], None] = field(default=lambda: None)


@contextmanager
def open_executor(workers: Optional[int] = None, scheduler: Optional[str] = None) -> Iterator[Engine]:
    """Local worker processes (default: one per core), or the Dask cluster at ``scheduler``."""
    if scheduler:
        engine = _dask(scheduler)
    else:
        engine = _local(default_workers() if workers is None else workers)
    try:
        yield engine
    finally:
        engine.close()


def _local(workers: int) -> Engine:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    if workers < 1:
        raise CtlError(Diagnostic("--workers must be at least 1", file=USAGE_FILE))
    # forkserver: clean workers, no fork of a parent that may hold threads
    context = multiprocessing.get_context("forkserver" if os.name == "posix" else "spawn")
    if os.name == "posix":
        _start_helpers_deaf_to_hangup()
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_ignore_interrupts)

    def close():
        pool.shutdown(wait=True, cancel_futures=True)
    return Engine(pool, workers, f"{workers} local worker{'s' if workers != 1 else ''}", close)


def _dask(address: str) -> Engine:
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - a dependency of ctl_lang
        raise CtlError(Diagnostic("--scheduler needs the `distributed` package", file=USAGE_FILE,
                                  hint="pip install distributed")) from None
    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise CtlError(Diagnostic(f"--scheduler {address}: cannot reach the Dask scheduler ({exc})",
                                  file=USAGE_FILE, hint="give its address as tcp://HOST:8786")) from None
    threads = sum(client.nthreads().values()) or 1

    def close():
        client.close()
    return Engine(client.get_executor(pure=False), threads, f"Dask cluster {address} ({threads} threads)", close)


def map_unordered(engine: Engine, fn: Callable, items: Iterable, *, should_stop: Callable[[], bool] = lambda: False,
                  window: Optional[int] = None) -> Iterator[tuple[Any, Any]]:
    """Yield ``(item, fn(item))`` as runs finish, keeping at most ``window`` runs in flight.

    When ``should_stop()`` turns true no more runs are started and the ones not yet running
    are cancelled; the runs already under way are still yielded as they finish. An exception
    raised by ``fn`` in a worker is raised here.
    """
    pending = iter(items)
    window = window or max(4, 2 * engine.capacity)
    inflight: dict = {}
    stopping = False

    def fill():
        while not stopping and len(inflight) < window:
            item = next(pending, _END)
            if item is _END:
                return
            inflight[engine.executor.submit(fn, item)] = item

    fill()
    while inflight:
        done, _ = wait(list(inflight), timeout=0.2, return_when=FIRST_COMPLETED)
        for future in done:
            item = inflight.pop(future)
            if future.cancelled():
                continue
            yield item, future.result()
        if not stopping and should_stop():
            stopping = True
            for future in list(inflight):
                if future.cancel():
                    inflight.pop(future)
        fill()


_END = object()
