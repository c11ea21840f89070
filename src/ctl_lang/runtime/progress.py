# progress.py - one status line on a terminal while a run goes on
"""The status line that ``ctl run`` and ``ctl repl`` show on stderr during a long run.

The executor calls the object as ``progress(t, move_index)`` once per tick; the line appears only
after ``delay`` seconds of wall time (short runs stay quiet) and is redrawn in place::

      running: move 2/2  t =   41.20 s  [############..................]  240x real time

The bar appears when the plan's ``time > …`` limits give a horizon.
"""

from __future__ import annotations

import sys
import time

__all__ = ["ProgressLine", "time_horizon"]

_WIDTH = 30


class ProgressLine:
    """A redrawn one-line progress display (``note`` is appended, e.g. how to stop)."""

    def __init__(self, stream=None, delay: float = 1.0, note: str = "") -> None:
        self.stream = stream or sys.stderr
        self.delay, self.note = delay, note
        self.start()

    def start(self, n_moves: int = 1, horizon: float = 0.0) -> None:
        """Begin a run of ``n_moves`` moves; ``horizon`` is its longest robot time (0: unknown)."""
        self.n, self.horizon = max(n_moves, 1), horizon
        self.t0, self.shown, self.width = time.perf_counter(), False, 0

    def __call__(self, t: float, move: int) -> None:
        elapsed = time.perf_counter() - self.t0
        if elapsed < self.delay:
            return
        self.shown = True
        where = f"move {move + 1}/{self.n}  " if self.n > 1 else ""
        bar = ""
        if self.horizon:
            filled = int(min(max(t / self.horizon, 0.0), 1.0) * _WIDTH)
            bar = "[" + "#" * filled + "." * (_WIDTH - filled) + "]  "
        rate = t / elapsed if elapsed > 0 else 0.0
        line = f"  running: {where}t = {t:8.2f} s  {bar}{rate:5.0f}x real time  {self.note}"
        self.width = max(self.width, len(line))
        self.stream.write("\r" + line)
        self.stream.flush()

    def close(self) -> None:
        """Clear the line (if it was shown)."""
        if self.shown:
            self.stream.write("\r" + " " * self.width + "\r")
            self.stream.flush()
            self.shown = False


def time_horizon(plan) -> float:
    """The longest run the `time > …` limits allow (sum over moves), or 0 when unknown."""
    from ..syntax import ast

    total = 0.0
    for move in plan.sequence:
        best = None
        for u in move.until:
            c = u.cond
            if isinstance(c, ast.Compare) and isinstance(c.left, ast.Measure) and \
                    c.left.quantity == "time" and c.op in (">", ">=") and isinstance(c.right, ast.Quantity):
                best = c.right.value if best is None else min(best, c.right.value)
        if best is None:
            return 0.0
        total += best
    return total
