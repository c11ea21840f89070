# supervise.py - supervision of a run: limits, non-finite readings, backend faults, watchdog, safe stop
"""What stops a run safely, and how.

Every fault below ends the run in a **safe stop**: zero velocity is commanded (tried even when
the backend is broken, under the watchdog so a hung backend cannot hang the stop too), the trace
is kept and flushed, and the result says why (outcome ``stopped``, exit code 3):

* a supervision limit of the ``robot`` block exceeded by a *reading*: ``limit force`` (norm of
  the measured translational force), ``limit torque`` (|mz|), ``limit velocity`` (norm of the
  measured translational tool speed);
* a non-finite number (nan, inf) anywhere in a reading;
* the backend raising an exception in ``read``, ``command`` or ``step``;
* the backend not answering: a control tick (its ``read``, ``command`` and ``step``) taking more
  than the watchdog time of wall clock (default ``max(10 periods, 0.5 s)``; a simulation runs far
  faster than real time, so only a hung backend gets near it);
* Ctrl-C, and the two signals that ask a process to end, SIGTERM (``kill``, a service manager)
  and SIGHUP (the terminal went away): all three act alike (``KeyboardInterrupt`` inside the
  tick loop), so ``ctl run`` ends with exit 3 and a trace marked ``stopped``, never killed by the
  signal with the robot still moving.

Ctrl-C is a flag, not an exception, while a run holds :class:`CtrlC` (main thread only): the
handler of :data:`STOP_SIGNALS` sets ``CtrlC.requested`` and the tick loop raises ``KeyboardInterrupt`` itself,
once per tick, at a point where the backend is between calls. Python runs a signal handler in
whatever Python code the main thread is executing, and that may be a callback from C inside the
backend — pymunk's contact iteration (``Body.each_arbiter``) calls back into Python from
``cpBodyEachArbiter`` — where cffi prints an exception and drops it: a ``KeyboardInterrupt``
raised there was lost and the move went on. A second Ctrl-C before the loop took the first
raises at once (a backend stuck in Python code or in a system call is interrupted).
Outside the tick loop (compiling, writing the trace) :func:`install_stop_signals` makes SIGTERM
and SIGHUP raise ``KeyboardInterrupt`` as SIGINT does, so every command that runs a robot ends
the same clean way (exit 3) wherever the signal lands.

The watchdog is a daemon thread that looks at the time the current tick began (one float the
tick loop writes). When a tick overruns and the executor runs in the main thread, the thread
sends ``SIGUSR1`` to the main thread; the handler installed for the run raises :class:`BackendHang`
in the main thread, interrupting a backend stuck in Python code or in a blocking system call.
Elsewhere (executor in another thread, or no ``SIGUSR1`` on the platform) the overrun is noticed
as soon as the call returns.
"""

from __future__ import annotations

import math
import signal
import threading
import time
from typing import Optional

__all__ = ["Fault", "BackendHang", "Limits", "Watchdog", "CtrlC", "nonfinite_fields",
           "default_watchdog", "STOP_SIGNALS", "install_stop_signals", "signal_label",
           "termination_signal"]

# The stop signals live in ctl_lang.stopsignals (no heavy imports), so that the `ctl` command
# installs them before it loads anything: a signal while it starts up is no death either.
from ..stopsignals import (STOP_SIGNALS, _note, _raise_interrupt, install_stop_signals,  # noqa: F401
                           signal_label, termination_signal)


def amount(value: float) -> str:
    """A measured magnitude in a stop's message: one decimal, or three digits and an exponent
    for a reading far out of range (1e308 N was printed with its 309 digits)."""
    return f"{value:.1f}" if abs(value) < 1e9 else f"{value:.3g}"


class Fault(Exception):
    """A reason for a safe stop found by the executor: ``kind`` (short) and ``message`` (for people)."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind, self.message = kind, message


class BackendHang(BaseException):
    """Raised in the main thread by the watchdog: a backend call did not return in time.

    A BaseException, like KeyboardInterrupt, so that a backend's own ``except Exception``
    cannot swallow it.
    """


class Limits:
    """Supervision limits from ``RobotPlan.limits`` as squared thresholds (inf = no limit)."""

    __slots__ = ("force", "torque", "velocity", "force2", "velocity2")

    def __init__(self, limits: dict) -> None:
        limits = limits or {}
        self.force = _limit(limits.get("force"))
        self.torque = _limit(limits.get("torque"))
        self.velocity = _limit(limits.get("velocity"))
        self.force2 = self.force * self.force
        self.velocity2 = self.velocity * self.velocity

    def explain(self, fx: float, fy: float, mz: float, vx: float, vy: float) -> Optional[Fault]:
        """The fault for a reading that exceeds a limit, or None (called only when one did)."""
        f = math.hypot(fx, fy)
        if f > self.force:
            return Fault("force limit", f"force limit exceeded: |F| = {amount(f)} N > {self.force:g} N")
        if abs(mz) > self.torque:
            return Fault("torque limit",
                         f"torque limit exceeded: |mz| = {amount(abs(mz))} N*mm > {self.torque:g} N*mm")
        v = math.hypot(vx, vy)
        if v > self.velocity:
            return Fault("velocity limit",
                         f"velocity limit exceeded: |v| = {amount(v)} mm/s > {self.velocity:g} mm/s")
        return None


def _limit(value) -> float:
    return math.inf if value is None or value <= 0 else float(value)


_STATE_FIELDS = ("t", "pose.x", "pose.y", "pose.az", "twist.vx", "twist.vy", "twist.wz",
                 "wrench.fx", "wrench.fy", "wrench.mz")


def nonfinite_fields(values: tuple) -> list[str]:
    """Names of the non-finite fields of a reading given as (t, x, y, az, vx, vy, wz, fx, fy, mz)."""
    return [name for name, v in zip(_STATE_FIELDS, values) if not math.isfinite(v)]


def default_watchdog(period: float, realtime: bool = True) -> float:
    """The default watchdog time: 10 control periods of wall clock, but at least 0.5 s — for a
    backend that runs in real time (a robot: ``realtime = True``). A simulator does not: on a
    loaded machine one of its periods may take far longer than the period without anything
    having hung, so it gets 10 s."""
    return max(10.0 * period, 0.5) if realtime else max(10.0 * period, 10.0)


class Watchdog:
    """Detects a control tick that takes longer than ``timeout`` seconds of wall clock.

    The tick loop writes ``beat = time.perf_counter()`` when a tick begins and ``beat = 0.0``
    when it leaves the loop; ``fired`` tells that the watchdog went off. Use as a context
    manager around the run.
    """

    def __init__(self, timeout: float) -> None:
        self.timeout = float(timeout)
        self.beat = 0.0
        self.fired = False
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self._previous = None
        self._can_signal = False

    def __enter__(self) -> "Watchdog":
        if self.timeout <= 0 or not math.isfinite(self.timeout):
            return self
        if threading.current_thread() is threading.main_thread() and hasattr(signal, "SIGUSR1"):
            try:
                self._previous = signal.signal(signal.SIGUSR1, self._on_signal)
                self._can_signal = True
            except (ValueError, OSError):
                self._can_signal = False
        self._thread = threading.Thread(target=self._watch, name="ctl-watchdog", daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.beat = 0.0
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
        if self._can_signal:
            signal.signal(signal.SIGUSR1, self._previous or signal.SIG_DFL)
            self._can_signal = False

    def overran(self) -> bool:
        """True when the tick in progress has taken too long (the non-preemptive check)."""
        beat = self.beat
        return self.fired or (beat > 0.0 and time.perf_counter() - beat > self.timeout)

    def _on_signal(self, signum, frame) -> None:
        if self.fired and self.beat > 0.0:
            raise BackendHang(f"the backend did not answer within {self.timeout:g} s")

    def _watch(self) -> None:
        poll = min(max(self.timeout / 4.0, 0.005), 0.25)
        while not self._stop.wait(poll):
            beat = self.beat
            if beat > 0.0 and not self.fired and time.perf_counter() - beat > self.timeout:
                self.fired = True
                if self._can_signal:
                    # to the main thread itself, so that a blocking system call there gets EINTR
                    signal.pthread_kill(threading.main_thread().ident, signal.SIGUSR1)


def close_backend(backend, timeout: float = 10.0):
    """``backend.close()`` under a watchdog; returns why it did not close cleanly (it raised, or
    did not return within ``timeout`` s), or None. The run is over: its outcome stands."""
    try:
        with Watchdog(timeout) as guard:
            guard.beat = time.perf_counter()
            backend.close()
            guard.beat = 0.0
    except (Exception, BackendHang) as exc:
        return str(exc) or type(exc).__name__
    return None


class CtrlC:
    """Ctrl-C (and SIGTERM, SIGHUP) during a run as a flag the tick loop polls (see the module
    docstring): it cannot be lost in a C callback of the backend. Use as a context manager
    around the run; ``requested`` is the flag, ``signum`` the signal that set it.

    Installed only in the main thread, and for each signal only over Python's own handler (or
    another Python callable): a signal that is ignored, or handled outside Python, is left as it
    is (:func:`install_stop_signals` is how a command says that it wants them).
    """

    def __init__(self) -> None:
        self.requested = False
        self.signum: Optional[int] = None
        self._previous: dict[int, object] = {}
        self._installed = False

    def __enter__(self) -> "CtrlC":
        if threading.current_thread() is threading.main_thread():
            for signum in STOP_SIGNALS:
                try:
                    previous = signal.getsignal(signum)
                    if callable(previous):
                        signal.signal(signum, self._on_sigint)
                        self._previous[signum] = previous
                except (ValueError, OSError):
                    pass
            self._installed = bool(self._previous)
        return self

    def __exit__(self, *exc) -> None:
        for signum, previous in self._previous.items():
            try:
                signal.signal(signum, previous)
            except (ValueError, OSError):
                pass
        self._previous = {}
        self._installed = False

    def describe(self) -> str:
        """The stop's cause for people: ``interrupted (Ctrl-C)``, ``interrupted (SIGTERM)``."""
        return f"interrupted ({signal_label(self.signum)})"

    def _on_sigint(self, signum, frame) -> None:
        _note(signum)
        if self.requested:
            raise KeyboardInterrupt(signal_label(signum))  # a second one: the loop did not get to the first
        self.requested = True
        self.signum = signum
