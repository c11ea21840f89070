# stopsignals.py - SIGINT, SIGTERM and SIGHUP as KeyboardInterrupt, for every `ctl` command
"""The stop signals of a ``ctl`` process, kept apart from :mod:`ctl_lang.runtime.supervise`
(which re-exports them) so that :func:`ctl_lang.cli.main` can install them first thing without
importing the runtime: a SIGTERM or SIGHUP while a command starts up, parses, checks, compiles,
formats or fits ends it as a Ctrl-C does (``KeyboardInterrupt``, exit 3, no traceback), never by
the signal; inside a run's tick loop :class:`~ctl_lang.runtime.supervise.CtrlC` turns them into
a safe stop.
"""

from __future__ import annotations

import signal
import threading

__all__ = ["STOP_SIGNALS", "install_stop_signals", "ignore_stop_signals", "signal_label",
           "termination_signal"]

#: The signals that stop a run safely: Ctrl-C, a polite kill, a hang-up of the terminal.
STOP_SIGNALS: tuple[int, ...] = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                                      if hasattr(signal, name))


def signal_label(signum: int | None) -> str:
    """How a stop signal is named to a person: ``Ctrl-C`` for SIGINT, else its name."""
    if signum is None or signum == signal.SIGINT:
        return "Ctrl-C"
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


_termination: list[int] = []  # SIGTERM or SIGHUP received (the process is asked to end)


def termination_signal() -> int | None:
    """The SIGTERM or SIGHUP received by this process, if any: after the safe stop, a command
    that would otherwise go on (the REPL) ends with exit 3. A Ctrl-C is not one."""
    return _termination[0] if _termination else None


def _note(signum: int) -> None:
    if signum != signal.SIGINT and not _termination:
        _termination.append(signum)


def _raise_interrupt(signum, frame) -> None:
    _note(signum)
    raise KeyboardInterrupt(signal_label(signum))


def install_stop_signals(over_ignored: bool = True) -> None:
    """Make SIGINT, SIGTERM and SIGHUP raise ``KeyboardInterrupt`` in the main thread.

    For the whole of a command that runs a robot (``ctl run``, ``ctl repl``, ``ctl reproduce``,
    ...): the CLI turns the exception into exit 3, and while a run is in its tick loop
    :class:`CtrlC` takes the signals over and makes them a safe stop. Installed even over an
    ignored SIGINT (a background job), since a run must remain stoppable; ``over_ignored=False``
    (every other command) leaves an ignored signal ignored. No-op outside the main thread.
    """
    if threading.current_thread() is not threading.main_thread():
        return
    for signum in STOP_SIGNALS:
        try:
            if over_ignored or signal.getsignal(signum) is not signal.SIG_IGN:
                signal.signal(signum, _raise_interrupt)
        except (ValueError, OSError):
            pass


def ignore_stop_signals() -> None:
    """Ignore the stop signals from now on (a command that has its exit code, about to exit).

    Not a mask: a signal sent to the process goes to any thread that does not block it (numpy's
    worker threads), and the interpreter's shutdown puts the default action back for every
    signal Python handled, so a late SIGTERM killed the process. An ignored one stays ignored.
    """
    if threading.current_thread() is not threading.main_thread():
        return
    for signum in STOP_SIGNALS:
        try:
            signal.signal(signum, signal.SIG_IGN)
        except (ValueError, OSError):
            pass
