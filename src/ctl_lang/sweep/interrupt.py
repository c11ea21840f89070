# interrupt.py - Ctrl-C and SIGTERM during a sweep: stop starting runs, keep the finished ones
"""Signal handling of ``ctl sweep`` (kept here, apart from the single-run handling of
``runtime/supervise.py``).

Inside ``with StopOnSignal() as stop:`` the first SIGINT, SIGTERM or SIGHUP only sets ``stop.requested``:
the sweep starts no more runs, waits for those under way and writes what it has. A second
signal raises :class:`KeyboardInterrupt` at once (the rows written so far stay in sweep.csv).
Outside the main thread (where Python cannot install handlers) it does nothing.
"""

from __future__ import annotations

import signal
import threading

__all__ = ["StopOnSignal"]

_SIGNALS = tuple(s for s in (getattr(signal, "SIGINT", None), getattr(signal, "SIGTERM", None),
                             getattr(signal, "SIGHUP", None)) if s is not None)


class StopOnSignal:
    """A flag set by the first SIGINT/SIGTERM/SIGHUP; the second one interrupts."""

    def __init__(self) -> None:
        self.requested = False
        self.signal_name = ""
        self._saved: dict = {}

    def __call__(self) -> bool:
        return self.requested

    def _handle(self, signum, frame) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True
        self.signal_name = signal.Signals(signum).name

    def __enter__(self) -> "StopOnSignal":
        if threading.current_thread() is threading.main_thread():
            for s in _SIGNALS:
                try:
                    self._saved[s] = signal.signal(s, self._handle)
                except (ValueError, OSError):
                    pass
        return self

    def __exit__(self, *exc) -> None:
        for s, old in self._saved.items():
            try:
                signal.signal(s, old)
            except (ValueError, OSError):
                pass
        self._saved.clear()
