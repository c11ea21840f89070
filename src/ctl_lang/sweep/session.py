# session.py - run a Sweep into a folder: sweep.csv as rows finish, then sweep.json and sweep.png
"""One sweep from start (or ``--resume``) to its files.

:func:`run_sweep` opens ``sweep.csv`` (fresh, or kept for ``resume``: the rows there are not run
again), sends the remaining jobs through :func:`~ctl_lang.sweep.engine.map_unordered` to the
engine, appends every row as it arrives, and at the end (finished or interrupted) rewrites the
CSV in run order and writes ``sweep.json`` and the map ``sweep.png``.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from ..errors import CtlError, Diagnostic
from .engine import Engine, Sweep, map_unordered, run_job
from .interrupt import StopOnSignal
from .results import CsvLog, Summary, columns, read_rows, summary_of, write_json, write_rows
from .targets import USAGE_FILE

__all__ = ["SweepRun", "run_sweep", "CSV_NAME", "JSON_NAME", "FIGURE_NAME", "INTERRUPTED"]

CSV_NAME, JSON_NAME, FIGURE_NAME = "sweep.csv", "sweep.json", "sweep.png"
INTERRUPTED = "interrupted"  # the stop cause of a run cut short by a signal: not a finished row


@dataclass
class SweepRun:
    """What :func:`run_sweep` did: every finished row, how many ran now, where the files are."""

    sweep: Sweep
    rows: dict[int, dict]  # run index -> row (resumed and new)
    ran: int  # rows finished in this session
    resumed: int  # rows taken from an earlier sweep.csv
    wall_time: float  # s of this session
    engine: str
    interrupted: bool = False
    failure: Optional[str] = None  # why the engine gave up, when it did (the rows so far are kept)
    files: dict[str, str] = field(default_factory=dict)

    @property
    def complete(self) -> bool:
        return len(self.rows) == len(self.sweep)

    @property
    def summary(self) -> Summary:
        return summary_of(self.rows.values(), len(self.sweep))

    def header(self) -> list[str]:
        p = self.sweep.program
        return columns(self.sweep.names, p.moves, p.directions)


def run_sweep(sweep: Sweep, engine: Engine, out: str | Path = ".", *, resume: bool = False,
              figure: bool = True, progress=None,
              stop: Optional[Callable[[], bool]] = None) -> SweepRun:
    """Run every job of ``sweep`` not already in ``out/sweep.csv`` (with ``resume``) on ``engine``.

    ``progress`` (a :class:`~ctl_lang.sweep.progress.SweepProgress` or alike) hears
    ``start(total, already)`` once and ``update(done, not_done)`` after each row; ``stop()``
    (default: the first SIGINT/SIGTERM) ends the sweep early, keeping the rows that finished.
    """
    folder = Path(out)
    _prepare(folder)
    csv_path = folder / CSV_NAME
    p = sweep.program
    header = columns(sweep.names, p.moves, p.directions)
    jobs = sweep.jobs()
    rows = _resumed(csv_path, header, jobs) if resume else {}
    todo = [j for j in jobs if j.index not in rows]
    run = SweepRun(sweep, rows, 0, len(rows), 0.0, engine.name)
    started = time.perf_counter()
    try:
        if rows:  # a clean file to append to (a line cut short by a kill is gone)
            write_rows(csv_path, header, rows.values())
        log = CsvLog(csv_path, header, append=resume)
    except OSError as exc:  # before any run: the folder is no place for the results
        raise _cannot_write(csv_path, exc) from None
    not_done = sum(1 for r in rows.values() if r["outcome"] != "done")
    if progress is not None:
        progress.start(len(jobs), len(rows))
    signals = StopOnSignal()
    try:
        with signals:
            should_stop = stop or signals
            work = functools.partial(run_job, p)
            for _job, row in map_unordered(engine, work, todo, should_stop=should_stop):
                if row.get("cause") == INTERRUPTED:
                    continue  # a run cut short is not a result: it runs again on --resume
                rows[row["run"]] = row
                run.ran += 1
                not_done += row["outcome"] != "done"
                try:
                    log.append(row)
                except OSError as exc:  # a full disk: stop starting runs, say why
                    run.failure = f"cannot write {csv_path}: {exc.strerror or exc}"
                    break
                if progress is not None:
                    progress.update(len(rows), not_done)
    except KeyboardInterrupt:  # a second signal: leave at once with what is written
        pass
    except Exception as exc:  # the engine itself failed (a worker process died, a lost cluster)
        run.failure = f"{type(exc).__name__}: {exc}".rstrip(": ")
    finally:
        run.interrupted = len(rows) < len(jobs)  # a signal after the last run is no interrupt
        try:
            log.close()
        except OSError:
            pass  # reported above, or by the rewrite below
        run.wall_time = time.perf_counter() - started
    try:
        run.files = _write_outputs(run, folder, header, figure)
    except OSError as exc:
        error = _cannot_write(Path(exc.filename or folder), exc)
        error.exit_code = 3  # runs were made and their rows could not all be kept
        raise error from None
    return run


def _prepare(folder: Path) -> None:
    """``--out``: a folder (made if missing) where sweep.csv, sweep.json, sweep.png can be
    written; anything else is a usage error before a run starts."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise CtlError(Diagnostic(f"--out {folder}: is a file, not a folder", file=USAGE_FILE,
                                  hint="--out names the folder of sweep.csv, sweep.json and sweep.png")) from None
    except OSError as exc:
        raise CtlError(Diagnostic(f"--out {folder}: cannot make the folder: {exc.strerror or exc}",
                                  file=USAGE_FILE)) from None
    for name in (CSV_NAME, JSON_NAME, FIGURE_NAME):
        if (folder / name).is_dir():
            raise CtlError(Diagnostic(f"--out {folder}: {name} there is a folder", file=USAGE_FILE,
                                      hint="remove it, or give another --out"))


def _cannot_write(path: Path, exc: OSError) -> CtlError:
    return CtlError(Diagnostic(f"cannot write {path}: {exc.strerror or exc}", file=USAGE_FILE))


def _resumed(csv_path: Path, header: list[str], jobs) -> dict[int, dict]:
    """The rows of an earlier run of this same sweep, checked against its jobs."""
    if not csv_path.exists():
        return {}
    try:
        rows = read_rows(csv_path, header)
    except ValueError as exc:
        raise CtlError(Diagnostic(f"--resume: {csv_path} was written by another sweep: {exc}",
                                  file=USAGE_FILE, hint="give the same options as the first time, "
                                  "or drop --resume to start over")) from None
    by_index = {j.index: j for j in jobs}
    for index, row in rows.items():
        job = by_index.get(index)
        same = job is not None and row["seed"] == job.seed and all(
            row.get(name) == value for name, value in job.values)
        if not same:
            raise CtlError(Diagnostic(f"--resume: run {index} in {csv_path} has other values or "
                                      "another seed than this sweep's", file=USAGE_FILE,
                                      hint="give the same options (and --seed) as the first time, "
                                           "or drop --resume to start over"))
    return rows


def _write_outputs(run: SweepRun, folder: Path, header: list[str], figure: bool) -> dict[str, str]:
    files = {}
    try:
        write_rows(folder / CSV_NAME, header, run.rows.values())
        files["csv"] = str(folder / CSV_NAME)
        extra = {"engine": run.engine, "wall_time": round(run.wall_time, 3), "ran": run.ran,
                 "resumed": run.resumed, "interrupted": run.interrupted, "failure": run.failure}
        write_json(folder / JSON_NAME, run.sweep.to_json(), run.summary, run.rows.values(), extra)
        files["json"] = str(folder / JSON_NAME)
    except OSError as exc:  # name the file (a full disk does not)
        exc.filename = exc.filename or str(folder / (JSON_NAME if files else CSV_NAME))
        raise
    if figure and run.rows:
        try:
            from .figure import draw_map
            draw_map(run.sweep, list(run.rows.values()), folder / FIGURE_NAME)
            files["figure"] = str(folder / FIGURE_NAME)
        except Exception as exc:  # a figure must never cost the rows
            files["figure_error"] = f"{type(exc).__name__}: {exc}"
    return files
