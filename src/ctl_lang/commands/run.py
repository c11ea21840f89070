# run.py - `ctl run FILE`: compile a program and execute it against a backend
"""``ctl run FILE [--task T] [-p name=value] [--trace out.csv] [--plot out.png] [--json]
[--seed N] [--backend NAME] [--max-time S]``.

Parse → check → lower → backend by name (entry-point group ``ctl_lang.backends``, default
``pymunk``) → execute. Prints a table per move (which `until` line fired, when, final force and
pose) or, with ``--json``, the summary of DESIGN.md §7. Every run writes a trace: ``--trace``,
or ``<program stem>.trace.csv`` in the current folder; a ``--trace`` ending in ``.mcap`` is written
as MCAP (:mod:`ctl_lang.runtime.mcap_trace`) when the run ends. ``--backend module:factory``
finds ``module`` in the program's folder first. Exit codes: 0 done, 1 fail, 2 program error,
3 safe stop.

Every option is validated before anything runs (a bad value is exit 2, never a crash halfway):
the trace and plot paths (:func:`~ctl_lang.commands.common.output_path`), ``--seed`` (0 to
2**32 - 1), ``--max-time`` (a positive number of seconds, or ``inf`` for no limit; default
:data:`DEFAULT_MAX_TIME`, so a program whose `until` can never fire still ends), ``--backend``
(an installed name, or ``module:factory`` of the user's own code — not the standard library's).
SIGTERM and SIGHUP act as Ctrl-C does: a safe stop, exit 3, the trace flushed and marked.
"""

from __future__ import annotations

import math
import os
import re
import sys

from .common import seconds_value, seed_value

__all__ = ["register", "handle", "run_file", "format_result", "default_trace_path",
           "DEFAULT_MAX_TIME", "plot_file"]

#: Simulated seconds after which ``ctl run`` stops safely (cause ``time limit``) unless
#: ``--max-time`` says otherwise: ten minutes, longer than any example program needs.
DEFAULT_MAX_TIME = 600.0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "run", help="run a program: the compliant moves under force control, with a trace",
        description="Compile a program and execute it against a backend (default: the pymunk "
                    "planar world). Prints which `until` line ended each move, when, and the final "
                    "force and pose; writes the trace as CSV (one row per control tick).",
        epilog="exit codes: 0 done, 1 a task failed, 2 program error, 3 safe stop")
    p.add_argument("file", help="the .ctl program")
    p.add_argument("--task", metavar="T", help="run only task T (with its default arguments)")
    p.add_argument("-p", dest="params", action="append", metavar="NAME=VALUE",
                   help="override a param or task argument, e.g. -p 'speed=20 mm/s' (repeatable)")
    p.add_argument("--trace", metavar="OUT.csv",
                   help="where to write the trace (default: <program>.trace.csv here); a name "
                        "ending in .mcap writes MCAP (Foxglove, PlotJuggler) instead of CSV")
    p.add_argument("--plot", metavar="OUT.png", help="also draw forces, velocities and the tool path")
    p.add_argument("--json", action="store_true", help="print the run summary as JSON")
    p.add_argument("--seed", type=seed_value, default=0,
                   help="seed of the sensor noise, 0 to 2**32-1 (default 0)")
    p.add_argument("--backend", default=None, metavar="NAME",
                   help="backend to run against: an installed name (default pymunk; entry points "
                        "ctl_lang.backends) or module:factory")
    p.add_argument("--max-time", type=seconds_value, default=DEFAULT_MAX_TIME, metavar="S",
                   help="safe stop when the run goes beyond S seconds of simulated time "
                        f"(default {DEFAULT_MAX_TIME:g} s; inf: no limit)")
    p.set_defaults(handler=handle)


def default_trace_path(program_path: str) -> str:
    """``<stem>.trace.csv`` in the current folder (every run writes a trace, DESIGN.md §7)."""
    stem = os.path.splitext(os.path.basename(program_path))[0] or "program"
    return os.path.abspath(f"{stem}.trace.csv")


def plot_file(path: str) -> str:
    """The file a plot is written to: ``path``, with ``.png`` added when it has no extension
    (as matplotlib does), so that the path printed is the file written."""
    if os.path.splitext(path)[1] or os.path.isdir(path) or path.endswith(os.sep):
        return path  # a folder stays one, so that it is refused as such
    return path + ".png"


def handle(args) -> int:
    from ..errors import CtlError
    try:
        return _handle(args)
    except CtlError as exc:  # rejected before any motion: with --json, a JSON answer too
        if not args.json:
            raise
        from .check import error_records
        from .common import print_json
        records = error_records(exc)
        print_json({"outcome": "rejected", "message": exc.render().splitlines()[0] if records else str(exc),
                    "errors": records, "moves": [], "trace": None})
        return exc.exit_code


def _handle(args) -> int:
    from ..cli import EXIT_SAFE_STOP
    from ..runtime.supervise import install_stop_signals
    from .common import output_path, parse_overrides, print_json

    # Ctrl-C, SIGTERM and SIGHUP must reach the tick loop as a safe stop (and end the command
    # with exit 3 anywhere else), even when the shell that started us ignored SIGINT.
    install_stop_signals()
    overrides = parse_overrides(args.params)
    trace_path = output_path(args.trace or default_trace_path(args.file), "trace")
    plot_path = output_path(plot_file(args.plot), "plot") if args.plot else None
    show_progress = not args.json and sys.stderr.isatty()
    result, plan = run_file(args.file, overrides=overrides, task=args.task, seed=args.seed,
                            backend_name=args.backend, trace_path=trace_path,
                            progress=show_progress,
                            max_time=None if math.isinf(args.max_time) else args.max_time)
    if plot_path:
        try:
            from ..runtime.plot import plot_run
            plot_run(result, plot_path, plan=plan)
        except Exception as exc:  # a plot must never hide the outcome of the run
            print(f"warning: could not draw the plot: {exc}", file=sys.stderr)
            plot_path = None
    timing = getattr(result, "timing", None)
    if args.json:
        summary = result.to_json()
        if timing is not None:
            summary["timing"] = timing.to_json()
        print_json(summary)
    else:
        sys.stdout.write(format_result(result, plan, args.file))
        if plot_path:
            print(f"plot:  {plot_path}")
    if timing is not None and timing.late:
        print(f"{args.file}: warning: {timing.late} of {timing.ticks} ticks took longer than the "
              f"robot's period: their commands went out a period late (docs/backends.md, Timing)",
              file=sys.stderr)
    if result.outcome == "stopped":
        print(f"{args.file}: {result.message}", file=sys.stderr)
        return EXIT_SAFE_STOP
    return result.exit_code


def run_file(path: str, *, overrides=None, task=None, seed=0, backend_name=None,
             trace_path=None, progress=False, max_time=None, watchdog=None):
    """Compile the program at ``path`` and execute it; returns ``(RunResult, TaskPlan)``."""
    from ..backends.base import BackendError
    from ..check import check
    from ..compiler import lower
    from ..errors import CtlRuntimeError, Diagnostic, render
    from ..runtime import execute
    from ..syntax import parse
    from .common import read_program

    text = read_program(path)
    program = parse(text, path)
    checked = check(program, text, path)
    if backend_name is None:  # the built-in simulator of the program's space
        from ..backends.base import simulator_for
        backend_name = simulator_for(getattr(checked, "space", None))
    try:  # before lowering: a backend may give its robot model, which the design then uses
        backend = _backend(backend_name, os.path.dirname(os.path.abspath(path)))
    except BackendError as exc:
        raise CtlRuntimeError(Diagnostic(str(exc), file=path,
                                         hint="the default backend is `pymunk`")) from None
    model = _robot_model(backend)
    plan = lower(checked, overrides or {}, task=task, robot_model=model)
    plan.backend_label = _backend_label(backend_name, backend, model)
    warnings = list(getattr(checked, "warnings", []))
    if warnings:
        print(render(warnings, text), file=sys.stderr)
    for w in plan.warnings:
        print(f"{path}:{w.line}:{w.col}: warning: {w.message}"
              + (f"\n    hint: {w.hint}" if getattr(w, "hint", None) else ""), file=sys.stderr)
    # An .mcap trace is written from the in-memory trace once the run has ended (also after a
    # safe stop); any other name is streamed as CSV during the run.
    mcap_path = trace_path if trace_path and trace_path.lower().endswith(".mcap") else None
    timer = None
    if getattr(backend, "realtime", False):  # a real robot: time the executor against its period
        from ..runtime.ticktimer import TickTimer
        timer = TickTimer(backend)
    bar = None
    if progress:
        from ..runtime.progress import ProgressLine, time_horizon
        bar = ProgressLine(delay=1.0)
        bar.start(len(plan.sequence), time_horizon(plan))
    try:
        result = execute(plan, timer or backend, seed=seed,
                         base_dir=os.path.dirname(os.path.abspath(path)),
                         trace_path=None if mcap_path else trace_path, progress=bar,
                         max_time=max_time, watchdog=watchdog)
        if timer is not None:
            result.timing = timer.timing()  # read by format_result and --json
        if mcap_path:
            from ..runtime.supervise import CtrlC, signal_label
            with CtrlC() as held:  # a signal now is noted: the file is written whole first
                _write_mcap(result, plan, mcap_path, backend_name, seed)
            if held.requested:  # (a SIGTERM halfway left an MCAP file no reader could open)
                raise KeyboardInterrupt(signal_label(held.signum))
    except BackendError as exc:  # the world could not be built: point at the `world` statement
        raise CtlRuntimeError(_at_world(checked.program, _world_problem(exc), path), source=text) from None
    finally:
        if bar is not None:
            bar.close()
        close_backend(backend, path)
    return result, plan


def close_backend(backend, path: str, timeout: float = 10.0) -> None:
    """``backend.close()`` under a watchdog: a backend that raises or does not return within
    ``timeout`` s is reported (the run's outcome stands: its robot was already commanded to
    stop) instead of failing or hanging the command."""
    from ..runtime.supervise import close_backend as close
    why = close(backend, timeout)
    if why:
        print(f"{path}: warning: the backend did not close cleanly: {why}", file=sys.stderr)


def _world_problem(exc: BaseException) -> str:
    """What a backend said when the world could not be built; a built-in world's own message
    without the placeholder file name (``<input>: contour: …``) it carries."""
    diagnostics = getattr(exc, "diagnostics", None)
    if diagnostics and len(diagnostics) == 1 and not diagnostics[0].line \
            and diagnostics[0].file in ("<input>", "<world>"):
        d = diagnostics[0]
        return d.message + (f" ({d.hint})" if d.hint else "")
    return str(exc)


def _at_world(program, message: str, path: str):
    """A diagnostic for a backend that could not build the world, at the `world` statement."""
    from ..errors import Diagnostic
    from ..syntax import ast
    world = next((s for s in program.statements if isinstance(s, ast.WorldStmt)), None)
    if world is None:
        return Diagnostic(message, file=path)
    span = world.span
    return Diagnostic(message, span.line, span.col, path,
                      end_col=span.end_col if span.end_line == span.line else None)


def _write_mcap(result, plan, path: str, backend_name: str, seed: int) -> None:
    """The run's trace as MCAP (runtime/mcap_trace.py); the result then names that file."""
    from .. import __version__
    from ..runtime.mcap_trace import write_mcap

    world = plan.world.name or plan.world.path or "-"
    try:
        write_mcap(result.trace, path, result,
                   {"program": plan.source, "world": world, "backend": backend_name,
                    "seed": seed, "ctl_lang": __version__, "outcome": result.outcome})
    except OSError as exc:  # the run happened: say that its trace could not be kept, not crash
        why = f"cannot write the trace {path}: {exc.strerror or exc}"
        print(f"{plan.source}: warning: {why}", file=sys.stderr)
        if result.outcome == "done":  # as for a CSV trace that fails at its end: exit 3
            result.outcome, result.message, result.cause = "stopped", "safe stop: " + why, "trace error"
        return
    result.trace.path = path


def _backend(name: str, program_dir: str | None = None):
    """A backend by entry-point name, or by ``module:factory`` (a backend not installed as a
    package, e.g. a test double or a robot driver under development). ``module`` is looked up
    in the program's folder first, then on the usual import path."""
    from ..backends.base import BackendError, load_backend

    if ":" not in name:
        return load_backend(name)
    import importlib

    module_name, _, attr = name.partition(":")
    if not _FACTORY_NAME.match(name):
        raise BackendError(f"bad backend `{name}`: write an installed name, or module:factory")
    top = module_name.split(".")[0]
    if top in sys.stdlib_module_names or top in sys.builtin_module_names:
        # `--backend os:system` (or os:abort) would call a function of Python's own library
        raise BackendError(f"`{name}` names the Python standard library, not a backend")
    added = program_dir is not None and program_dir not in sys.path
    if added:
        sys.path.insert(0, program_dir)
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        where = f" (looked in {program_dir} and on the import path)" if program_dir else ""
        raise BackendError(f"cannot load backend `{name}`: no module `{module_name}`{where}: "
                           f"{exc}") from None
    finally:
        if added:
            sys.path.remove(program_dir)
    factory = getattr(module, attr, None)
    if not callable(factory):
        raise BackendError(f"cannot load backend `{name}`: module `{module_name}` "
                           f"({getattr(module, '__file__', '?')}) has no factory `{attr}`")
    return _checked_backend(name, factory)


_FACTORY_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)*:[A-Za-z_][A-Za-z0-9_]*$")


def _checked_backend(name: str, factory):
    """``factory()``, which must give an object with the backend protocol's methods; a factory
    that raises or gives something else is a BackendError (exit 2), not an internal error."""
    import inspect

    from ..backends.base import BackendError

    if inspect.isbuiltin(factory):
        raise BackendError(f"`{name}` is a built-in function, not a backend factory")
    try:
        backend = factory()
    except Exception as exc:
        raise BackendError(f"cannot create backend `{name}`: {type(exc).__name__}: {exc}") from None
    missing = [m for m in ("reset", "read", "command", "step") if not callable(getattr(backend, m, None))]
    if missing:
        raise BackendError(f"`{name}` did not give a backend: it has no {', '.join(missing)} "
                           "(a backend implements reset, read, command, step and close)")
    return backend


def _robot_model(backend) -> dict | None:
    """The backend's own robot model (``robot_model()`` or a ``robot_model`` dict), or None."""
    model = getattr(backend, "robot_model", None)
    if callable(model):
        model = model()
    return dict(model) if model else None


def _backend_label(name: str, backend, model) -> str | None:
    """What the run's header says about a backend other than the default simulator."""
    if name == "pymunk" and not model:
        return None
    world = getattr(backend, "world_name", None)
    label = f"backend {name}" + (f" ({world})" if world else "")
    if model:
        label += ", robot model from the backend"
    return label


# ---- the readable table -------------------------------------------------------------------

def _num(x, digits=2) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.{digits}f}"


def format_result(result, plan, path: str) -> str:
    """The per-move table ``ctl run`` prints, and the outcome, trace path and speed lines."""
    from ..space import space_of
    space = space_of(getattr(plan.world, "space", "planar"))
    forces = tuple(space.wrench_column(d) for d in space.directions)
    # the tool's position and its heading; a spatial tool's tilts too when a move ends tilted
    # (more than 0.01 deg: always in the trace and --json)
    tilts = tuple(k for k in ("ax", "ay") if k in space.directions and any(
        math.isfinite(m.final.get(k, 0.0) or 0.0) and abs(m.final.get(k, 0.0) or 0.0) > math.radians(0.01)
        for m in result.moves))
    poses = space.translations + tilts + ("az",)
    header = ("#", "task", "line", "until that fired", "outcome", "t start", "t end",
              *(f"{k} {'N*mm' if k.startswith('m') else 'N'}" for k in forces),
              *(f"{k} {'deg' if k.startswith('a') else 'mm'}" for k in poses))
    rows = []
    for k, m in enumerate(result.moves, 1):
        fired = f"{m.fired_line}: {m.fired_text}" if m.fired_line is not None else (m.message or "-")
        if m.outcome == "fail" and m.message:
            fired += f'  "{m.message}"'
        f = m.final

        def shown(key):
            value = f.get(key)
            if key.startswith("a") and value is not None and math.isfinite(value):
                return _num(value * 180.0 / math.pi)
            return _num(value, 1 if key.startswith("m") else 2)
        rows.append((str(k), m.task, str(m.line), fired, m.outcome, _num(m.t_start), _num(m.t_end),
                     *(shown(key) for key in forces), *(shown(key) for key in poses)))
    world = plan.world.name or plan.world.path or "-"
    backend = getattr(plan, "backend_label", None)  # set by run_file for a non-default backend
    lines = [f"{path}: world {world}{', ' + backend if backend else ''}, {len(plan.sequence)} "
             f"move{'s' if len(plan.sequence) != 1 else ''} in the sequence"]
    if rows:
        widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
        right = {0, 2} | set(range(5, len(header)))

        def fmt(cells):
            return "  ".join(c.rjust(w) if i in right else c.ljust(w)
                             for i, (c, w) in enumerate(zip(cells, widths))).rstrip()
        lines.append(fmt(header))
        lines.append("  ".join("-" * w for w in widths))
        lines.extend(fmt(r) for r in rows)
    speed = ""
    if result.wall_time > 0 and result.sim_time > 0:
        speed = f" ({result.sim_time:.1f} s simulated in {result.wall_time:.2f} s, " \
                f"{result.sim_time / result.wall_time:.0f}x real time)"
    lines.append(f"outcome: {result.outcome} - {result.message}{speed}")
    timing = getattr(result, "timing", None)  # a real-time backend's ticks, timed (ticktimer.py)
    if timing is not None:
        lines.append(timing.text())
    lines.append(f"trace: {result.trace.path or 'not written (see the warning above)'}")
    return "\n".join(lines) + "\n"
