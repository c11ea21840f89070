# trace.py - the per-tick record of a run: columns, in-memory arrays, streamed CSV
"""The trace: one row per control tick (DESIGN.md §7).

Columns, canonical units (mm, N, N*mm, s, rad):

========================  ====================================================================
``t``                     backend time of the reading, s
``move``                  index of the move in the run sequence (0-based)
``line``                  source line of the move
``x y az``                measured tool pose, world frame
``tf_x tf_y tf_az``       task-frame pose, world frame
``fx fy mz``              measured wrench in the task frame (about its origin)
``vx vy wz``              commanded tool twist in the task frame (at its origin), after
                          constraints and feedforward
``mvx mvy mwz``           measured tool twist in the task frame (at its origin)
``sp_x sp_y sp_az``       setpoint of each direction this tick: a force (N, N*mm) for a force
                          direction, a velocity for a velocity direction, empty (nan) when tracked
``theta``                 tracking estimate θ (rad) when the move has a tracking direction
``distance``              path length of the task-frame origin since the move began, mm
``cmd_x cmd_y cmd_az``    position setpoint the backend integrated from the twists (flange)
``outcome``               empty, except on the last tick of a move: ``next@L``, ``done@L``,
                          ``fail@L`` (L = the line of the `until` that fired) or ``stopped``
========================  ====================================================================

Rows are kept as tuples of floats and packed into numpy blocks of :data:`BLOCK` rows; with a
path, each full block is appended to the CSV file at once, so a long run never holds more than
one block of Python objects and the file on disk is never more than one block behind.
"""

from __future__ import annotations

from itertools import chain
from typing import Optional

import numpy as np

from ..space import PLANAR, SPATIAL

__all__ = ["COLUMNS", "NUMERIC_COLUMNS", "BLOCK", "TraceWriter", "Trace", "read_csv"]

NUMERIC_COLUMNS = PLANAR.trace_columns  # the planar trace (a spatial one: SPATIAL.trace_columns)
COLUMNS = NUMERIC_COLUMNS + ("outcome",)
SPATIAL_COLUMNS = SPATIAL.trace_columns + ("outcome",)
BLOCK = 4096
_INT_COLUMNS = {"move", "line"}


def _row_format(numeric: tuple[str, ...]) -> str:
    return ",".join("%d" if c in _INT_COLUMNS else "%.10g" for c in numeric)


_ROW_FORMAT = _row_format(NUMERIC_COLUMNS)


class Trace:
    """The trace of a finished (or stopped) run: numpy columns by name, and the outcome marks.

    ``trace["fy"]`` is a float array; ``trace.marks`` maps a row index to its outcome text;
    ``trace.path`` is the CSV file written (None when the run wrote none).
    """

    def __init__(self, data: np.ndarray, marks: dict[int, str], path: Optional[str],
                 numeric: tuple[str, ...] = NUMERIC_COLUMNS) -> None:
        self.data = data
        self.marks = dict(marks)
        self.path = path
        self.numeric = numeric
        self._index = {name: i for i, name in enumerate(numeric)}

    @property
    def spatial(self) -> bool:
        return "z" in self._index

    def __len__(self) -> int:
        return self.data.shape[0]

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "outcome":
            out = np.array([""] * len(self), dtype=object)
            for i, text in self.marks.items():
                out[i] = text
            return out
        return self.data[:, self._index[name]]

    @property
    def columns(self) -> tuple[str, ...]:
        return self.numeric + ("outcome",)

    def write_csv(self, path: str) -> str:
        """Write the whole trace as CSV (header line, one row per tick); returns the path."""
        with open(path, "w", encoding="utf-8", newline="\n") as out:
            out.write(",".join(self.columns) + "\n")
            _write_rows(out, self.data, self.marks, 0, _row_format(self.numeric))
        return path


def _write_rows(out, block: np.ndarray, marks: dict[int, str], first: int, fmt: str = _ROW_FORMAT) -> None:
    lines = []
    for k, row in enumerate(block.tolist()):
        text = fmt % tuple(row)
        lines.append(text + "," + marks.get(first + k, ""))
    if lines:
        out.write("\n".join(lines) + "\n")


class TraceWriter:
    """Collects rows during a run (``append``/``mark``) and streams full blocks to the CSV.

    The tick loop appends to :attr:`rows` directly and calls :meth:`pack` when it holds at
    least :data:`BLOCK` rows (checked every 64 ticks, so a block may hold a few more).
    """

    __slots__ = ("rows", "blocks", "marks", "count", "path", "_file", "numeric", "_fmt")

    def __init__(self, path: Optional[str] = None, numeric: tuple[str, ...] = NUMERIC_COLUMNS) -> None:
        self.numeric = numeric
        self._fmt = _row_format(numeric)
        self.rows: list[tuple] = []
        self.blocks: list[np.ndarray] = []
        self.marks: dict[int, str] = {}
        self.count = 0  # rows already packed into blocks
        self.path = path
        self._file = None
        if path is not None:
            self._file = open(path, "w", encoding="utf-8", newline="\n")
            self._file.write(",".join(numeric + ("outcome",)) + "\n")

    def append(self, row: tuple) -> None:
        """Add one row (the tick loop appends to ``rows`` itself and calls :meth:`pack`)."""
        if len(self.rows) >= BLOCK:
            self.pack()
        self.rows.append(row)

    def pack(self) -> None:
        """Turn the collected rows into a numpy block (and append it to the CSV file)."""
        if not self.rows:
            return
        n = len(self.rows)
        # fromiter over the chained rows is twice as fast as np.array on a list of tuples
        block = np.fromiter(chain.from_iterable(self.rows), dtype=float,
                            count=n * len(self.numeric)).reshape(n, len(self.numeric))
        if self._file is not None:
            _write_rows(self._file, block, self.marks, self.count, self._fmt)
            self._file.flush()
        self.blocks.append(block)
        self.count += len(self.rows)
        self.rows = []

    def mark(self, text: str) -> None:
        """Attach an outcome text to the last row appended."""
        n = self.count + len(self.rows)
        if n:
            self.marks[n - 1] = text

    def __len__(self) -> int:
        return self.count + len(self.rows)

    def finish(self) -> Trace:
        """Pack the remaining rows, flush and close the file; returns the :class:`Trace`."""
        self.pack()
        if self._file is not None:
            self._file.flush()
            self._file.close()
            self._file = None
        if self.blocks:
            data = np.concatenate(self.blocks) if len(self.blocks) > 1 else self.blocks[0]
        else:
            data = np.zeros((0, len(self.numeric)))
        return Trace(data, self.marks, self.path, self.numeric)


def read_csv(path: str) -> Trace:
    """Read a trace CSV written by ctl_lang back into a :class:`Trace` (tests, plotting)."""
    with open(path, encoding="utf-8") as f:
        header = tuple(f.readline().strip().split(","))
        if header not in (COLUMNS, SPATIAL_COLUMNS):
            raise ValueError(f"{path}: not a ctl_lang trace (unexpected columns)")
        numeric = header[:-1]
        rows, marks = [], {}
        for k, line in enumerate(f):
            parts = line.rstrip("\n").split(",")
            rows.append([float(p) for p in parts[:-1]])
            if parts[-1]:
                marks[k] = parts[-1]
    data = np.array(rows, dtype=float) if rows else np.zeros((0, len(numeric)))
    return Trace(data, marks, path, numeric)

