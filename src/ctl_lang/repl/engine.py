# engine.py - the REPL's narrow view of the pipeline: check, lower, backend, execute, outputs
"""Everything the REPL asks of the rest of ctl_lang, in one place.

The session (:mod:`ctl_lang.repl.session`) never imports the checker, compiler, runtime or
backend directly; it calls these functions. Heavy imports (pymunk, matplotlib) happen on first
use, so the REPL starts fast and ``:help`` works even before a world is built.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Optional

from ..errors import CtlError, CtlRuntimeError, Diagnostic

__all__ = ["MoveRecord", "check_and_lower", "new_backend", "reset_backend", "run_plan",
           "move_records", "write_trace", "write_plot", "format_program", "world_names",
           "read_state"]


@dataclass(frozen=True)
class MoveRecord:
    """What one executed move did, in canonical units (the REPL's view of a RunResult move)."""

    task: str
    line: int  # line of the move in the text that was compiled
    fired_line: Optional[int]  # line of the until line that fired, None if none did
    outcome: str  # next | done | fail | stopped
    message: str
    t_start: float  # s, backend clock
    t_end: float
    final: dict  # fx fy mz (N, N*mm, task frame) and x y az (mm, rad, world)
    fired_index: Optional[int] = None  # which line of the move's until block fired
    fired_text: Optional[str] = None  # that line's condition, as the compiler resolved it


def check_and_lower(program, text: str, path: str):
    """Check and lower a whole program; returns ``(checked, plan)`` or raises CtlError."""
    from ..check import check
    from ..compiler import lower

    checked = check(program, text, path)
    plan = lower(checked, {}, None)
    return checked, plan


def new_backend(name: str = "pymunk"):
    """A backend object kept for the whole session, found as ``ctl run --backend`` finds it (an
    installed name, or ``module:factory`` with ``module`` in the current folder first)."""
    import os

    from ..backends.base import BackendError
    from ..commands.run import _backend
    try:
        return _backend(name, os.getcwd())
    except BackendError as exc:
        raise CtlRuntimeError(Diagnostic(str(exc), file="<backend>")) from None


def reset_backend(backend, plan, seed: int = 0, base_dir: str | None = None) -> None:
    """Put the world in its start state for the plan's robot and world."""
    from ..backends.base import BackendError, BackendOptions
    try:
        backend.reset(BackendOptions(robot=plan.robot, world=plan.world, seed=seed,
                                     base_dir=base_dir or os.getcwd()))
    except BackendError as exc:
        raise CtlRuntimeError(Diagnostic(str(exc), file="<world>")) from None


def run_plan(plan, backend, carry=None, **options):
    """Execute the plan's sequence from the backend's current state (no reset).

    ``carry`` is the previous execution's ``RunResult.carry`` (None after a reset): the task
    frame and the force laws' error history continue as they do between the moves of one
    ``ctl run``. Ctrl-C inside the tick loop gives a result with outcome ``stopped``.
    """
    from ..runtime import execute
    if _accepts(execute, "stop_at_end"):
        # the simulated world does not advance between two entries: keep the commands that are
        # still in the delay line, exactly as between two moves of one `ctl run`
        options.setdefault("stop_at_end", False)
    return execute(plan, backend, reset=False, carry=carry, **options)


def _accepts(func, name: str) -> bool:
    import inspect
    try:
        return name in inspect.signature(func).parameters
    except (TypeError, ValueError):
        return False


def _get(obj, name, default=None):
    if isinstance(obj, dict):
        return obj.get(name, default)
    return getattr(obj, name, default)


def move_records(result) -> list[MoveRecord]:
    """The per-move records of a RunResult."""
    out = []
    for m in _get(result, "moves", []) or []:
        final = _get(m, "final", {}) or {}
        if not isinstance(final, dict):
            final = final._asdict() if hasattr(final, "_asdict") else dict(vars(final))
        out.append(MoveRecord(
            task=str(_get(m, "task", "main")), line=int(_get(m, "line", 0) or 0),
            fired_line=_get(m, "fired_line"), outcome=str(_get(m, "outcome", "")),
            message=str(_get(m, "message", "") or ""),
            t_start=float(_get(m, "t_start", 0.0)), t_end=float(_get(m, "t_end", 0.0)),
            final=final, fired_index=_get(m, "fired_index"), fired_text=_get(m, "fired_text")))
    return out


def write_trace(result, path: str) -> None:
    """Write the run's trace as CSV (DESIGN.md §7 columns)."""
    result.trace.write_csv(path)


def write_plot(result, path: str, plan=None, *, title: str | None = None,
               base_dir: str | None = None, lines=None) -> None:
    """Draw the run's traces (force and velocity per direction, tool path) into a PNG — the
    same picture as ``ctl run --plot``. ``lines(session_line) -> line`` renumbers the moves'
    lines into the text the person typed."""
    import dataclasses

    from ..runtime.plot import plot_run
    if lines is not None and dataclasses.is_dataclass(result):
        moves = [m._replace(line=lines(m.line),
                            fired_line=lines(m.fired_line) if m.fired_line else m.fired_line)
                 if hasattr(m, "_replace") else m for m in result.moves]
        result = dataclasses.replace(result, moves=moves)
    plot_run(result, path, plan=plan, title=title, base_dir=base_dir)


def format_program(program, source: str | None = None) -> str:
    """The formatter's text for a Program (``ctl fmt``); ``source`` keeps its comments."""
    from ..syntax.fmt import format_program as fmt
    return fmt(program, source)


def world_names() -> list[str]:
    """Names of the built-in worlds (for completion and messages)."""
    from ..backends import worlds
    for attr in ("BUILTIN", "WORLDS", "BUILTIN_WORLDS"):
        names = getattr(worlds, attr, None)
        if names:
            return sorted(names)
    params = getattr(worlds, "WORLD_PARAMS", None)
    if isinstance(params, dict) and params:
        return sorted(params)
    return ["contour", "insertion", "wall"]


def read_state(backend):
    """The backend's current State, read under a watchdog: a backend that raises, hangs or
    gives no State is a clean error of the entry (the session goes on), not an internal one."""
    import time

    from ..runtime.supervise import BackendHang, Watchdog
    try:
        with Watchdog(10.0) as guard:
            guard.beat = time.perf_counter()
            state = backend.read()
            guard.beat = 0.0
        float(state.t)
        return state
    except (Exception, BackendHang) as exc:
        raise CtlRuntimeError(Diagnostic(f"the backend failed in read(): {type(exc).__name__}: {exc}",
                                         file="<backend>")) from None


def internal(exc: BaseException) -> CtlError:
    """Wrap an unexpected exception so the session can show it and go on."""
    from ..errors import internal_error_message
    return CtlError(Diagnostic(internal_error_message(exc).splitlines()[0]))
