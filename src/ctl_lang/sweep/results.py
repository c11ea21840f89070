# results.py - the rows of a sweep: what one run reports, sweep.csv / sweep.json, the summary
"""Results of ``ctl sweep``.

One row per run (a plain dict, the same whichever worker made it)::

    run point draw repeat seed   where the run sits and its noise seed
    <one column per parameter>   its value, in the unit of sweep.json's "parameters"
    outcome                      done | fail | stopped (safe stop) | error (the values made the
                                 program invalid, e.g. an unstable design)
    cause                        what ended a run that did not succeed: the fail message
                                 ("jammed"), the stop cause ("force limit"), or "rejected"
    message                      the outcome's full message
    fired_line                   source line of the `until` that ended the last move
    duration                     simulated time of the run, s
    peak_force                   largest force magnitude measured, N
    depth                        insertion depth at the end (worlds that have one), mm
    m<k>_fired_line, m<k>_t_end, m<k>_peak_force, m<k>_<pose>   per move k of the sequence:
                                 which `until` ended it, when, its largest force, its final
                                 tool pose (x, y, az; mm and rad)

``sweep.csv`` gets each row as it arrives (so an interrupted sweep keeps what it finished) and
is rewritten in run order at the end; floats are written with ``repr`` so a row read back for
``--resume`` is the same row. ``sweep.json`` holds the sweep's definition, the summary and the
rows.
"""

from __future__ import annotations

import csv
import json
import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Optional

__all__ = ["columns", "summarise", "CsvLog", "read_rows", "write_rows", "Summary", "summary_of",
           "wilson_interval", "write_json", "SUCCESS"]

SUCCESS = "done"
_PLACE = ("run", "point", "draw", "repeat", "seed")
_RUN = ("outcome", "cause", "message", "fired_line", "duration", "peak_force", "depth")
_MOVE = ("fired_line", "t_end", "peak_force")
_TEXT = {"outcome", "cause", "message"}


def columns(names: Iterable[str], moves: int, directions: Iterable[str]) -> list[str]:
    """The CSV header of a sweep varying ``names`` over a sequence of ``moves`` moves."""
    per_move = [f"m{k}_{c}" for k in range(1, moves + 1) for c in (*_MOVE, *directions)]
    return [*_PLACE, *names, *_RUN, *per_move]


def _is_int(column: str) -> bool:
    return column in _PLACE or column.endswith("fired_line")


def _peak_force(trace, rows=None) -> Optional[float]:
    """Largest force magnitude over ``rows`` of the trace (all rows when None)."""
    import numpy as np

    parts = []
    for name in ("fx", "fy", "fz"):
        try:
            column = np.asarray(trace[name], dtype=float)
        except (KeyError, IndexError, ValueError):
            continue
        parts.append(column if rows is None else column[rows])
    if not parts or parts[0].size == 0:
        return None
    peak = float(np.max(np.sqrt(sum(p * p for p in parts))))
    return peak if math.isfinite(peak) else None


def summarise(result, backend, moves: int, directions: Iterable[str]) -> dict:
    """The outcome columns of a row from a :class:`ctl_lang.runtime.executor.RunResult`."""
    import numpy as np

    last = result.moves[-1] if result.moves else None
    if result.outcome == SUCCESS:
        cause = ""
    elif result.outcome == "fail":
        cause = (last.message if last is not None and last.message else result.message) or "fail"
    else:
        cause = result.cause or result.outcome
    row = {"outcome": result.outcome, "cause": cause, "message": result.message or "",
           "fired_line": last.fired_line if last is not None else None,
           "duration": float(result.sim_time), "peak_force": _peak_force(result.trace), "depth": None}
    depth = getattr(backend, "insertion_depth", None)
    if depth is not None:
        try:
            row["depth"] = float(depth())
        except Exception:  # a world without a depth
            pass
    try:
        move_of_row = np.asarray(result.trace["move"])
    except (KeyError, IndexError):
        move_of_row = None
    for k, move in enumerate(result.moves[:moves], 1):
        row[f"m{k}_fired_line"] = move.fired_line
        row[f"m{k}_t_end"] = float(move.t_end)
        rows = move_of_row == move.index if move_of_row is not None else None
        row[f"m{k}_peak_force"] = _peak_force(result.trace, rows) if rows is not None else None
        for d in directions:
            value = move.final.get(d)
            row[f"m{k}_{d}"] = float(value) if value is not None else None
    return row


# ---- sweep.csv --------------------------------------------------------------------------------

def _text(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    return str(value)


def _value(column: str, text: str):
    if text == "":
        return "" if column in _TEXT else None
    if column in _TEXT:
        return text
    if _is_int(column):
        return int(text)
    return float(text)


class CsvLog:
    """``sweep.csv`` opened for appending rows as runs finish (header first on a new file)."""

    def __init__(self, path: Path, header: list[str], append: bool):
        self.path, self.header = Path(path), header
        fresh = not append or not self.path.exists() or self.path.stat().st_size == 0
        self._file = open(self.path, "w" if fresh else "a", newline="", encoding="utf-8")
        self._writer = csv.writer(self._file)
        if fresh:
            self._writer.writerow(header)
            self._file.flush()

    def append(self, row: dict) -> None:
        self._writer.writerow([_text(row.get(c)) for c in self.header])
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def read_rows(path: Path, header: list[str]) -> dict[int, dict]:
    """Rows of an existing ``sweep.csv`` by run index, for ``--resume``.

    Raises ``ValueError`` when the file has another header (another sweep wrote it). A last
    line cut short by an interrupt is dropped (that run runs again).
    """
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        found = next(reader, None)
        if found is None:
            return {}
        if found != header:
            raise ValueError("its columns are not this sweep's: " + ", ".join(found[:8]) + (" ..." if len(found) > 8 else ""))
        rows = {}
        for cells in reader:
            if len(cells) != len(header):
                continue
            try:
                row = {c: _value(c, t) for c, t in zip(header, cells)}
            except ValueError:
                continue
            rows[row["run"]] = row
    return rows


def write_rows(path: Path, header: list[str], rows: Iterable[dict]) -> None:
    """Write ``sweep.csv`` whole, rows in run order (atomically: a new file, then renamed)."""
    path = Path(path)
    temporary = path.with_name(path.name + ".tmp")
    with open(temporary, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        for row in sorted(rows, key=lambda r: r["run"]):
            writer.writerow([_text(row.get(c)) for c in header])
    temporary.replace(path)


# ---- summary ----------------------------------------------------------------------------------

def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score interval of a success rate (95 % by default); (0, 1) for no runs."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return low, high


@dataclass(frozen=True)
class Summary:
    """Success rate with its 95 % interval, and how many runs ended by each cause."""

    runs: int  # finished runs
    total: int  # runs of the whole sweep
    successes: int
    interval: tuple[float, float]
    causes: dict[str, int]  # "jammed": 3, "force limit": 1, ...
    outcomes: dict[str, int]  # done / fail / stopped / error counts

    @property
    def rate(self) -> float:
        return self.successes / self.runs if self.runs else math.nan

    def to_json(self) -> dict:
        return {"runs": self.runs, "total": self.total, "successes": self.successes,
                "success_rate": None if not self.runs else self.rate,
                "interval_95": list(self.interval), "causes": dict(self.causes),
                "outcomes": dict(self.outcomes)}

    def lines(self) -> list[str]:
        """The printed summary: success rate and interval, then the counts per cause."""
        if not self.runs:
            return ["no run finished"]
        low, high = self.interval
        out = [f"success: {self.successes}/{self.runs} = {100 * self.rate:.1f} % "
               f"(95 % interval {100 * low:.1f} - {100 * high:.1f} %)"]
        if self.causes:
            out.append("not done: " + ", ".join(f"{cause} {n}" for cause, n in self.causes.items()))
        return out


def summary_of(rows: Iterable[dict], total: int) -> Summary:
    rows = list(rows)
    outcomes = Counter(r["outcome"] for r in rows)
    causes = Counter(r["cause"] or r["outcome"] for r in rows if r["outcome"] != SUCCESS)
    successes = outcomes.get(SUCCESS, 0)
    return Summary(len(rows), total, successes, wilson_interval(successes, len(rows)),
                   dict(causes.most_common()), dict(sorted(outcomes.items())))


def write_json(path: Path, definition: dict, summary: Summary, rows: Iterable[dict], extra: dict) -> None:
    def plain(value):
        return None if isinstance(value, float) and not math.isfinite(value) else value

    data = {**definition, "summary": summary.to_json(), **extra,
            "rows": [{k: plain(v) for k, v in row.items()} for row in sorted(rows, key=lambda r: r["run"])]}
    Path(path).write_text(json.dumps(data, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
