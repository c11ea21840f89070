# progress.py - the sweep's status line on a terminal: runs done, rate, time left
"""A redrawn status line on stderr while a sweep runs (terminals only)::

      sweep: 137/500 [########......................]  27 %  4.1 runs/s  ETA 1:29  3 not done

The rate counts the runs finished in this session (resumed rows are done already), so the ETA
is the time the remaining runs take at that rate.
"""

from __future__ import annotations

import sys
import time

__all__ = ["SweepProgress", "clock"]

_WIDTH = 30


def clock(seconds: float) -> str:
    """``1:29``, ``1:02:03``: a duration as a person reads it."""
    seconds = max(0, int(round(seconds)))
    hours, rest = divmod(seconds, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


class SweepProgress:
    """``start(total, already)`` once, ``update(done, not_done)`` after each finished run,
    ``close()`` to clear the line."""

    def __init__(self, stream=None, every: float = 0.2):
        self.stream = stream or sys.stderr
        self.every = every
        self.start(0)
        self.width = 0

    def start(self, total: int, already: int = 0) -> None:
        self.total, self.already = total, already
        self.t0 = time.perf_counter()
        self.last = 0.0

    def line(self, done: int, not_done: int, now: float) -> str:
        elapsed = now - self.t0
        fresh = done - self.already
        rate = fresh / elapsed if elapsed > 0 and fresh > 0 else 0.0
        share = done / self.total if self.total else 1.0
        filled = int(min(max(share, 0.0), 1.0) * _WIDTH)
        eta = clock((self.total - done) / rate) if rate > 0 else "-"
        bad = f"  {not_done} not done" if not_done else ""
        return (f"  sweep: {done}/{self.total} [{'#' * filled}{'.' * (_WIDTH - filled)}] "
                f"{100 * share:3.0f} %  {rate:.1f} runs/s  ETA {eta}{bad}")

    def update(self, done: int, not_done: int) -> None:
        now = time.perf_counter()
        if now - self.last < self.every and done < self.total:
            return
        self.last = now
        text = self.line(done, not_done, now)
        self.width = max(self.width, len(text))
        self.stream.write("\r" + text.ljust(self.width))
        self.stream.flush()

    def close(self) -> None:
        if self.width:
            self.stream.write("\r" + " " * self.width + "\r")
            self.stream.flush()
            self.width = 0
